// azimuth eval and azimuth ablate: filters scored on recordings (docs/evaluation.md).
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <stdexcept>

#include "azimuth/eval/ablation.hpp"
#include "azimuth/eval/report.hpp"
#include "azimuth/run/any_filter.hpp"
#include "cli_common.hpp"

namespace azimuth_cli {

namespace {
struct EvalArgs {
  std::string data, out = "eval-output", baselines, groups_file, split_file, mask,
                    ref_frame = "enu";
  std::vector<std::string> filters, group_rules, params;
  double rate = 0;
  unsigned jobs = 0, imu_lag = 0, late_reference = 0;
};

// The filters to score (default: every filter of `azimuth filters`), each with --param k=v
// appended; a filter without that parameter is named.
std::vector<azimuth::eval::FilterSpec> filterSpecs(const EvalArgs& a) {
  std::vector<std::string> names = a.filters;
  if (names.empty())
    for (const auto& f : azimuth::run::availableFilters()) names.push_back(f.name);
  std::vector<azimuth::eval::FilterSpec> specs;
  for (const auto& f : names) {
    std::string spec = f;
    if (!a.params.empty()) {
      const auto info = azimuth::run::filterInfo(f.substr(0, f.find(':')));
      for (const auto& kv : a.params) {
        const std::string key = kv.substr(0, kv.find('='));
        bool has = false;
        for (const auto& p : info.params) has = has || p.name == key;
        if (!has)
          throw std::invalid_argument(
              "--param " + kv + ": filter " + info.name + " has no parameter '" + key +
              "' (--param applies to every --filter; NAME:" + kv + " sets it for one)");
        spec += (spec.find(':') == std::string::npos ? ":" : ",") + kv;
      }
    }
    specs.push_back(azimuth::eval::parseFilterSpec(spec));
  }
  return specs;
}

// Every run that could be scored, and every failure (file and reason); after each trial's
// filters, with --late-reference, the reference itself N rows late.
struct Scored {
  std::vector<azimuth::eval::TrialResult> results;
  std::vector<azimuth::eval::EvalFailure> failures;
};
Scored score(const EvalArgs& a, const std::vector<std::string>& files,
             const std::vector<azimuth::eval::FilterSpec>& specs,
             const azimuth::eval::EvalOptions& o) {
  namespace ev = azimuth::eval;
  auto run = ev::evaluateEach(files, specs, o);
  Scored out;
  for (std::size_t i = 0; i < files.size(); ++i) {
    bool any_ok = false;
    for (std::size_t j = 0; j < specs.size(); ++j) {
      const std::size_t k = i * specs.size() + j;
      if (run.errors[k].empty()) {
        out.results.push_back(std::move(run.results[k]));
        any_ok = true;
      } else {
        out.failures.push_back({run.results[k].trial, run.results[k].filter, run.errors[k]});
      }
    }
    if (a.late_reference > 0 && any_ok) {
      try {
        out.results.push_back(ev::scoreDelayedReference(files[i], a.late_reference, o));
      } catch (const std::exception& e) {
        out.failures.push_back(
            {ev::trialName(files[i]), ev::delayedReferenceLabel(a.late_reference), e.what()});
      }
    }
  }
  return out;
}

// The groups of each trial: from --groups FILE, --split FILE and the --group NAME=PATTERN rules.
std::map<std::string, std::vector<std::string>> groupsOf(const EvalArgs& a,
                                                         const std::vector<std::string>& files) {
  namespace ev = azimuth::eval;
  std::map<std::string, std::vector<std::string>> groups;
  if (!a.groups_file.empty()) groups = ev::loadGroups(a.groups_file);
  if (!a.split_file.empty())
    for (const auto& [t, g] : ev::loadSplit(a.split_file))
      groups[t].insert(groups[t].end(), g.begin(), g.end());
  std::vector<std::string> trials;
  for (const auto& f : files) trials.push_back(ev::trialName(f));
  for (const auto& [t, g] : ev::groupsFromPatterns(trials, a.group_rules))
    groups[t].insert(groups[t].end(), g.begin(), g.end());
  return groups;
}

int runEval(const EvalArgs& a) {
  namespace ev = azimuth::eval;
  const std::vector<ev::FilterSpec> specs = filterSpecs(a);
  std::vector<std::string> skipped;
  const auto files = ev::listRecordings(a.data, &skipped);
  for (const auto& why : skipped) std::fprintf(stderr, "eval: skipped %s\n", why.c_str());
  ev::EvalOptions o;
  o.ref_frame = a.ref_frame == "ned" ? azimuth::NavFrame::kNed : azimuth::NavFrame::kEnu;
  o.rate_hz = a.rate;
  o.mask_column = a.mask;
  o.jobs = a.jobs;
  o.imu_lag = a.imu_lag;
  o.progress = true;
  const auto groups = groupsOf(a, files);  // before scoring: a bad groups file fails at once
  // Every file that can be scored is; every failure is reported (file and reason), in the
  // summary and results.json, and makes the exit status non-zero.
  const Scored s = score(a, files, specs, o);
  ev::Baselines baselines;
  if (!a.baselines.empty()) baselines = ev::loadBaselines(a.baselines);
  const auto means = ev::groupMeans(s.results, groups, baselines);
  ev::printTables(std::cout, s.results, means, baselines);
  ev::writeReport(a.out, s.results, means, baselines, s.failures);
  std::cout << "\nwrote " << a.out
            << "/results.csv, results.json, groups.csv, plots/*.svg, index.html\n";
  if (s.failures.empty()) return 0;
  std::fprintf(stderr, "eval: %zu of %zu runs failed:\n", s.failures.size(),
               files.size() * specs.size());
  for (const auto& f : s.failures)
    std::fprintf(stderr, "  %s, %s: %s\n", f.trial.c_str(), f.filter.c_str(), f.reason.c_str());
  return 1;
}

struct AblateArgs {
  std::vector<std::string> dirs;
  std::string filter = "qkf";
  double rate = 0;
};
}  // namespace

Command addEval(CLI::App& app) {
  auto args = std::make_shared<EvalArgs>();
  EvalArgs& ea = *args;
  // ---- eval ----
  auto* evalc =
      app.add_subcommand("eval", "score filters on recordings with a reference orientation");
  evalc->add_option("--data", ea.data, "directory of recordings (*.csv, *.csv.gz) with qw..qz")
      ->required();
  evalc
      ->add_option(
          "--filter", ea.filters,
          "filter to score, NAME or NAME:key=value,key=value (repeatable; default: every filter)")
      ->allow_extra_args(false);
  evalc
      ->add_option("--param", ea.params,
                   "parameter k=v for every --filter (repeatable; NAME:k=v for one filter)")
      ->allow_extra_args(false);
  evalc->add_option("-o,--output,--out", ea.out, "output directory")->capture_default_str();
  evalc->add_option("--baselines", ea.baselines,
                    "CSV of published per-trial figures (<filter>_total_deg, ...) to show beside");
  evalc->add_option("--groups", ea.groups_file, "CSV with columns trial, groups ('|'-separated)");
  evalc->add_option("--split", ea.split_file,
                    "CSV with columns trial, half: each half becomes a group 'half N' (the tuning "
                    "split: tune on one half, validate on the other)");
  evalc->add_option(
      "--group", ea.group_rules,
      "group rule NAME=PATTERN, a glob on trial names such as magnets=*magnet* (repeatable)");
  evalc->add_option("--mask", ea.mask, "0/1 column of the samples to score (default: movement)");
  evalc->add_option("--ref-frame", ea.ref_frame, "earth frame of the reference")
      ->check(CLI::IsMember({"ned", "enu"}))
      ->capture_default_str();
  evalc->add_option("--rate", ea.rate, "sample rate [Hz]: dt = 1/rate")->check(finiteIn(0.1, 1e5));
  evalc->add_option("--jobs", ea.jobs, "worker threads (default: the machine's cores)")
      ->check(CLI::Range(0u, 256u));
  evalc
      ->add_option("--imu-lag", ea.imu_lag,
                   "the IMU rows lag the reference by this many rows: score row k's estimate "
                   "against row k-N's reference (default 0, as published figures are)")
      ->check(CLI::Range(0u, 1000u))
      ->capture_default_str();
  evalc
      ->add_option("--late-reference", ea.late_reference,
                   "also score the reference itself N rows late: the error floor that a "
                   "synchronisation offset of N rows sets for every filter (0 = off)")
      ->check(CLI::Range(0u, 1000u))
      ->capture_default_str();
  evalc->footer(filterNames());

  return {evalc, [args] { return runEval(*args); }};
}

Command addAblate(CLI::App& app) {
  auto args = std::make_shared<AblateArgs>();
  // ---- ablate ----
  auto* ablc = app.add_subcommand(
      "ablate", "score a filter with each of its features off in turn (Markdown table)");
  ablc->add_option("--data", args->dirs, "directory of recordings (repeatable)")->required();
  ablc->add_option("--filter", args->filter, "filter")->capture_default_str();
  ablc->add_option("--rate", args->rate, "sample rate [Hz]: dt = 1/rate")
      ->check(finiteIn(0.1, 1e5));

  return {ablc, [args] {
            azimuth::eval::EvalOptions o;
            o.rate_hz = args->rate;
            const auto rows = azimuth::eval::ablate(args->filter, args->dirs, o);
            std::vector<std::string> names;
            for (const auto& d : args->dirs)
              names.push_back(std::filesystem::path(d).filename().string());
            azimuth::eval::printAblation(std::cout, rows, names);
            return 0;
          }};
}

}  // namespace azimuth_cli
