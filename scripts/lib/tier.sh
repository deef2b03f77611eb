# Shared by the tier scripts: run ctest with a JUnit report, print skipped tests with their
# reasons, and keep one summary line per tier for the end of the run.
# shellcheck shell=bash

tier_summary_file() { echo "${AZIMUTH_TIER_SUMMARY:-$root/build/tier-summary.txt}"; }

# ctest_tier NAME BUILD_DIR [ctest args...]: runs ctest in BUILD_DIR, then records
# "NAME: P passed, F failed, S skipped in T s" and the skip reasons. Returns ctest's status.
ctest_tier() {
  local name=$1 dir=$2
  shift 2
  local junit="$dir/junit-$name.xml" start rc=0
  start=$(date +%s)
  (cd "$dir" && ctest --output-on-failure -j"$(nproc)" --output-junit "$junit" "$@") || rc=$?
  local secs=$(( $(date +%s) - start ))
  local counts
  counts=$(awk '
    /<testcase / {
      n++
      match($0, /name="[^"]*"/); name = substr($0, RSTART + 6, RLENGTH - 7)
      match($0, /status="[^"]*"/); st = substr($0, RSTART + 8, RLENGTH - 9)
      if (st == "fail") { f++; failed = failed "\n    failed: " name }
      else if (st == "notrun" || st == "disabled") { s++; cur = name; want = 1 }
      else p++
    }
    want && /: Skipped$/ { getline; reasons = reasons "\n    skipped: " cur ": " $0; want = 0 }
    /<\/testcase>/ { if (want) { reasons = reasons "\n    skipped: " cur; want = 0 } }
    END { printf "%d passed, %d failed, %d skipped%s%s", p, f, s, failed, reasons }' "$junit" 2>/dev/null || echo "no report")
  local line
  line="$name: ${counts%%$'\n'*} in ${secs} s"
  echo "$line"
  [ "$counts" != "${counts#*$'\n'}" ] && echo "${counts#*$'\n'}"
  {
    echo "$line"
    [ "$counts" != "${counts#*$'\n'}" ] && echo "${counts#*$'\n'}"
  } >>"$(tier_summary_file)"
  return $rc
}

# step_tier NAME COMMAND...: a tier that is a command, not ctest (the embedded check).
step_tier() {
  local name=$1
  shift
  local start rc=0 out
  start=$(date +%s)
  out=$("$@" 2>&1) || rc=$?
  echo "$out"
  local secs=$(( $(date +%s) - start )) result
  case $rc in
    0) result="passed" ;;
    77) result="skipped: $(echo "$out" | tail -n 1)" ;;
    *) result="FAILED (exit $rc)" ;;
  esac
  echo "$name: $result in ${secs} s" | tee -a "$(tier_summary_file)"
  [ $rc -eq 77 ] && return 0
  return $rc
}
