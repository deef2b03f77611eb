#include "azimuth/eval/score.hpp"

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "azimuth/io/csv.hpp"
#include "azimuth/run/fuse.hpp"
#include "azimuth/run/offline.hpp"

namespace azimuth::eval {

namespace fs = std::filesystem;

FilterSpec parseFilterSpec(const std::string& spec) {
  FilterSpec f;
  f.label = spec;
  const size_t colon = spec.find(':');
  f.name = spec.substr(0, colon);
  if (colon != std::string::npos) {
    std::vector<std::string> items;
    std::string rest = spec.substr(colon + 1);
    size_t start = 0;
    while (start <= rest.size()) {
      const size_t comma = rest.find(',', start);
      items.push_back(
          rest.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    f.params = run::parseParamList(items);
  }
  run::makeFilter(f.name, f.params);  // validates name and parameters now
  return f;
}

std::string trialName(const std::string& path) {
  std::string n = fs::path(path).filename().string();
  for (const char* ext : {".gz", ".csv"})
    if (n.size() > std::strlen(ext) &&
        n.compare(n.size() - std::strlen(ext), std::string::npos, ext) == 0)
      n.erase(n.size() - std::strlen(ext));
  return n;
}

std::vector<std::string> listRecordings(const std::string& dir, std::vector<std::string>* skipped) {
  if (!fs::is_directory(dir)) throw std::runtime_error(dir + ": not a directory");
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string p = e.path().string();
    auto ends = [&](const std::string& s) {
      return p.size() > s.size() && p.compare(p.size() - s.size(), std::string::npos, s) == 0;
    };
    std::error_code ec;
    const bool regular = e.is_regular_file(ec);
    if (ec) {  // a link loop, a dangling link: not a recording, and not a reason to stop
      if (skipped) skipped->push_back(p + ": " + ec.message());
      continue;
    }
    if (regular && (ends(".csv") || ends(".csv.gz"))) {
      const std::string n = trialName(p);
      // Not recordings: metadata (published figures, zoo draws, the tuning split) and eval's own
      // tables (an `eval -o DIR` into its --data directory, run again).
      if (n != "baselines" && n != "zoo" && n != "splits" && n != "results" && n != "groups")
        out.push_back(p);
    }
  }
  std::sort(out.begin(), out.end());
  if (out.empty()) throw std::runtime_error(dir + ": no recordings (*.csv, *.csv.gz)");
  return out;
}

namespace {

/// Fills r's RMSE, maximum and decimated error series from per-row errors: the maximum of each
/// plot bin, so that spikes stay visible.
/// `row`: each error's input row; where rows were not scored between two errors the series gets
/// a NaN point, which plots as a gap.
void summarise(const std::vector<double>& t, const std::vector<OrientationError>& e,
               const std::vector<std::size_t>& row, const EvalOptions& o, TrialResult& r) {
  ErrorStats stats;
  for (const auto& x : e) stats.add(x);
  double run_start = -1;
  for (std::size_t i = 0; i < e.size(); ++i) {
    if (i > 0 && row[i] != row[i - 1] + 1) run_start = -1;  // unscored rows between: a new run
    if (e[i].inclination > o.tilt_limit) {
      if (run_start < 0) run_start = t[i];
      r.tilt_excursion_s = std::max(r.tilt_excursion_s, t[i] - run_start);
    } else {
      run_start = -1;
    }
  }
  r.scored = stats.count();
  r.rmse = stats.rmse();
  r.max = stats.max();
  const std::size_t n = t.size(), bins = std::max<std::size_t>(1, o.plot_points);
  const std::size_t step = std::max<std::size_t>(1, (n + bins - 1) / bins);
  const double nan = std::nan("");
  for (std::size_t start = 0; start < n;) {
    // One run of consecutive scored rows, decimated; a gap after it.
    std::size_t end = start + 1;
    while (end < n && row[end] == row[end - 1] + 1) ++end;
    for (std::size_t i = start; i < end; i += step) {
      const std::size_t j = std::min(end, i + step);
      std::size_t k = i;
      for (std::size_t m = i; m < j; ++m)
        if (e[m].total > e[k].total) k = m;
      r.t.push_back(t[k]);
      r.total.push_back(e[k].total);
      r.heading.push_back(e[k].heading);
      r.inclination.push_back(e[k].inclination);
    }
    if (end < n) {
      r.t.push_back(0.5 * (t[end - 1] + t[end]));
      r.total.push_back(nan);
      r.heading.push_back(nan);
      r.inclination.push_back(nan);
    }
    start = end;
  }
}

}  // namespace

TrialResult evaluateTrial(const std::string& file, const FilterSpec& spec, const EvalOptions& o) {
  io::ImuCsvReader in(file, o.mask_column);
  if (!in.hasReference())
    throw io::InputError(file, 1, "qw", "no reference columns (qw, qx, qy, qz) to score against");
  auto filter = run::makeFilter(spec.name, spec.params);
  run::FuseOptions fo;
  fo.frame = o.ref_frame;
  fo.rate_hz = o.rate_hz;
  TrialResult r;
  r.trial = trialName(file);
  r.filter = spec.label;
  std::vector<double> t;
  std::vector<OrientationError> errors;
  struct Ref {
    Quaternion<double> q;
    bool scored;
  };
  std::vector<std::size_t> scored_rows;
  std::size_t n_row = 0;
  std::deque<Ref> refs;  // the last imu_lag + 1 rows' references
  const auto sink = [&](const run::FusedRow& row) {
    const std::size_t k = n_row++;
    refs.push_back({row.in->q_ref, row.in->movement && row.in->has_ref});
    if (refs.size() > o.imu_lag + 1) refs.pop_front();
    if (refs.size() < o.imu_lag + 1) return;  // no reference row that far back yet
    const Ref& ref = refs.front();
    if (!ref.scored || !row.q_nb.allFinite()) return;
    t.push_back(row.in->t);
    scored_rows.push_back(k);
    errors.push_back(orientationError(row.q_nb, ref.q));
  };
  const auto sum = filter->offline() ? run::smoothStream(in, *filter, fo, sink)
                                     : run::fuseStream(in, *filter, fo, sink);
  r.rows = static_cast<std::size_t>(sum.rows);
  const auto nis = filter->innovations();
  r.tilt_nis = nis.tilt_nis;
  r.heading_nis = nis.heading_nis;
  summarise(t, errors, scored_rows, o, r);
  return r;
}

TrialResult scoreDelayedReference(const std::string& file, unsigned delay, const EvalOptions& o) {
  io::ImuCsvReader in(file, o.mask_column);
  if (!in.hasReference())
    throw io::InputError(file, 1, "qw", "no reference columns (qw, qx, qy, qz) to score against");
  TrialResult r;
  r.trial = trialName(file);
  r.filter = delayedReferenceLabel(delay);
  std::vector<double> t;
  std::vector<OrientationError> errors;
  std::vector<std::size_t> scored_rows;
  std::deque<io::ImuSample> rows;  // the last delay + 1 rows
  io::ImuSample s;
  while (in.next(s)) {
    ++r.rows;
    rows.push_back(s);
    if (rows.size() > delay + 1) rows.pop_front();
    if (rows.size() < delay + 1) continue;
    const io::ImuSample& late = rows.front();  // what the late estimator outputs at this row
    if (!(s.movement && s.has_ref && late.has_ref)) continue;
    t.push_back(s.t);
    scored_rows.push_back(r.rows);
    errors.push_back(orientationError(late.q_ref, s.q_ref));
  }
  summarise(t, errors, scored_rows, o, r);
  return r;
}

std::string delayedReferenceLabel(unsigned delay) {
  return "reference, " + std::to_string(delay) + (delay == 1 ? " row late" : " rows late");
}

std::vector<TrialResult> evaluate(const std::vector<std::string>& files,
                                  const std::vector<FilterSpec>& filters, const EvalOptions& o) {
  EvalRun run = evaluateEach(files, filters, o);
  for (const auto& e : run.errors)
    if (!e.empty()) throw std::runtime_error(e);
  return std::move(run.results);
}

EvalRun evaluateEach(const std::vector<std::string>& files, const std::vector<FilterSpec>& filters,
                     const EvalOptions& o) {
  const std::size_t n = files.size() * filters.size();
  EvalRun run;
  run.results.resize(n);
  run.errors.resize(n);
  auto& out = run.results;
  auto& errors = run.errors;
  std::atomic<std::size_t> next{0}, done{0};
  std::mutex io_mutex;
  const unsigned hw = std::max(1u, std::thread::hardware_concurrency());
  const unsigned jobs = static_cast<unsigned>(
      std::min<std::size_t>(o.jobs ? o.jobs : hw, std::max<std::size_t>(1, n)));
  auto worker = [&]() {
    for (std::size_t i; (i = next.fetch_add(1)) < n;) {
      try {
        out[i] = evaluateTrial(files[i / filters.size()], filters[i % filters.size()], o);
      } catch (const std::exception& e) {
        errors[i] = e.what();
      }
      const std::size_t d = done.fetch_add(1) + 1;
      if (o.progress) {
        std::lock_guard<std::mutex> lock(io_mutex);
        std::fprintf(stderr, "\reval: %zu/%zu trial runs", d, n);
        if (d == n) std::fprintf(stderr, "\n");
      }
    }
  };
  std::vector<std::thread> pool;
  for (unsigned k = 0; k < jobs; ++k) pool.emplace_back(worker);
  for (auto& th : pool) th.join();
  for (std::size_t i = 0; i < n; ++i)
    if (!errors[i].empty()) {
      out[i].trial = trialName(files[i / filters.size()]);
      out[i].filter = filters[i % filters.size()].label;
    }
  return run;
}

namespace {
// Calls row(trial, value) for each row of a per-trial table with the columns `trial` and one of
// `value_names` (the first is the one named when it is missing).
template <typename Row>
void forEachTrialRow(const std::string& path, const std::vector<std::string>& value_names,
                     Row row) {
  io::CsvReader csv(path);
  const int tc = csv.findColumn({"trial"}), vc = csv.findColumn(value_names);
  if (tc < 0) throw io::InputError(path, 1, "trial", "missing column");
  if (vc < 0) throw io::InputError(path, 1, value_names.front(), "missing column");
  while (csv.next()) row(std::string(csv.field(tc)), std::string(csv.field(vc)), csv.lineNumber());
}
}  // namespace

std::map<std::string, std::vector<std::string>> loadGroups(const std::string& path) {
  std::map<std::string, std::vector<std::string>> out;
  forEachTrialRow(
      path, {"groups", "group"}, [&](const std::string& trial, const std::string& g, long) {
        auto& v = out[trial];
        size_t start = 0;
        while (true) {
          const size_t bar = g.find('|', start);
          const std::string name =
              g.substr(start, bar == std::string::npos ? std::string::npos : bar - start);
          if (!name.empty()) v.push_back(name);
          if (bar == std::string::npos) break;
          start = bar + 1;
        }
      });
  return out;
}

std::map<std::string, std::vector<std::string>> loadSplit(const std::string& path) {
  std::map<std::string, std::vector<std::string>> out;
  forEachTrialRow(
      path, {"half", "split"}, [&](const std::string& trial, const std::string& half, long line) {
        if (half.empty() || trial.empty())
          throw io::InputError(path, line, half.empty() ? "half" : "trial", "empty field");
        out[trial].push_back("half " + half);
      });
  return out;
}

namespace {
// Glob match: '*' any run of characters, '?' any one character.
bool globMatch(const char* p, const char* t) {
  for (; *p; ++p, ++t) {
    if (*p == '*') {
      while (p[1] == '*') ++p;
      for (const char* u = t;; ++u) {
        if (globMatch(p + 1, u)) return true;
        if (!*u) return false;
      }
    }
    if (!*t || (*p != '?' && *p != *t)) return false;
  }
  return *t == '\0';
}
}  // namespace

std::map<std::string, std::vector<std::string>> groupsFromPatterns(
    const std::vector<std::string>& trials, const std::vector<std::string>& rules) {
  std::map<std::string, std::vector<std::string>> out;
  for (const auto& rule : rules) {
    const size_t eq = rule.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == rule.size())
      throw std::invalid_argument("group rule '" + rule + "' is not NAME=PATTERN");
    const std::string name = rule.substr(0, eq), pattern = rule.substr(eq + 1);
    for (const auto& t : trials)
      if (globMatch(pattern.c_str(), t.c_str())) out[t].push_back(name);
  }
  return out;
}

Baselines loadBaselines(const std::string& path) {
  io::CsvReader csv(path);
  const int tc = csv.findColumn({"trial"});
  if (tc < 0) throw io::InputError(path, 1, "trial", "missing column");
  struct Cols {
    int total = -1, heading = -1, inclination = -1;
  };
  std::map<std::string, Cols> cols;
  const auto& h = csv.header();
  for (size_t i = 0; i < h.size(); ++i) {
    for (const auto& [suffix, member] : std::vector<std::pair<std::string, int Cols::*>>{
             {"_total_deg", &Cols::total},
             {"_heading_deg", &Cols::heading},
             {"_inclination_deg", &Cols::inclination}}) {
      if (h[i].size() > suffix.size() &&
          h[i].compare(h[i].size() - suffix.size(), std::string::npos, suffix) == 0)
        cols[h[i].substr(0, h[i].size() - suffix.size())].*member = static_cast<int>(i);
    }
  }
  Baselines out;
  while (csv.next()) {
    const std::string trial(csv.field(tc));
    for (const auto& [name, c] : cols) {
      if (c.total < 0 || c.heading < 0 || c.inclination < 0) continue;
      out[name][trial] = {csv.number(c.total), csv.number(c.heading), csv.number(c.inclination)};
    }
  }
  return out;
}

}  // namespace azimuth::eval
