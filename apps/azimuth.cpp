// The azimuth command-line tool: thin subcommands over the host libraries.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <iostream>
#include <stdexcept>

#include "azimuth/core/status.hpp"
#include "azimuth/eval/report.hpp"
#include "azimuth/io/csv.hpp"
#include "azimuth/run/any_filter.hpp"
#include "azimuth/run/fuse.hpp"

namespace {

constexpr const char* kStatusHelp =
    "status column: StatusFlag bits (include/azimuth/core/status.hpp)\n"
    "  1 initialised from acc (+mag) on this row   2 not initialised yet (outputs nan)\n"
    "  4 gyro missing (zero rate predicted)        8 acc missing (prediction only)\n"
    "  16 mag missing (tilt-only update)           32 acc unusable (|acc| ~ 0)\n"
    "  64 mag unusable (no horizontal field)       128 tilt fused\n"
    "  256 heading fused                           512 bad dt (no prediction)\n"
    "  1024 heading unknown (no magnetometer fused yet)\n"
    "  2048 numerical error (innovation covariance not positive definite: not fused)";

std::string filterHelp() {
  std::string s = "filters and their parameters (--param name=value):\n";
  for (const auto& f : azimuth::run::availableFilters()) {
    s += "  " + f.name + ": " + f.description + "\n";
    for (const auto& p : f.params) {
      char buf[64];
      std::snprintf(buf, sizeof(buf), "%g", p.default_value);
      s += "    " + p.name + " = " + buf + "  " + p.help + "\n";
    }
  }
  return s;
}

int runFuse(const std::string& input, const std::string& output, const std::string& filter_name,
            const std::vector<std::string>& params, const std::string& frame, double rate,
            bool six_d) {
  auto filter = azimuth::run::makeFilter(filter_name, azimuth::run::parseParamList(params));
  azimuth::run::FuseOptions opt;
  opt.frame = frame == "enu" ? azimuth::NavFrame::kEnu : azimuth::NavFrame::kNed;
  opt.rate_hz = rate;
  opt.ignore_mag = six_d;
  const auto sum = azimuth::run::fuseToCsv(input, output, *filter, opt);
  std::fprintf(stderr,
               "fuse: %ld rows, filter %s, frame %s; tilt fused %ld, heading fused %ld; "
               "not initialised %ld; missing gyr %ld, acc %ld, mag %ld%s\n",
               sum.rows, filter_name.c_str(), frame.c_str(), sum.tilt_updates, sum.heading_updates,
               sum.not_initialised, sum.gyr_missing, sum.acc_missing, sum.mag_missing,
               sum.has_mag ? "" : " (no magnetometer: 6D, heading free)");
  return 0;
}

struct EvalArgs {
  std::string data, out = "eval-output", baselines, groups_file, mask, ref_frame = "enu";
  std::vector<std::string> filters, group_rules;
  double rate = 0;
  unsigned jobs = 0;
};

int runEval(const EvalArgs& a) {
  namespace ev = azimuth::eval;
  std::vector<ev::FilterSpec> specs;
  const std::vector<std::string> names =
      a.filters.empty() ? std::vector<std::string>{"qkf", "ekf", "cf", "madgwick", "mahony"}
                        : a.filters;
  for (const auto& f : names) specs.push_back(ev::parseFilterSpec(f));
  const auto files = ev::listRecordings(a.data);
  ev::EvalOptions o;
  o.ref_frame = a.ref_frame == "ned" ? azimuth::NavFrame::kNed : azimuth::NavFrame::kEnu;
  o.rate_hz = a.rate;
  o.mask_column = a.mask;
  o.jobs = a.jobs;
  o.progress = true;
  const auto results = ev::evaluate(files, specs, o);
  ev::Baselines baselines;
  if (!a.baselines.empty()) baselines = ev::loadBaselines(a.baselines);
  std::map<std::string, std::vector<std::string>> groups;
  if (!a.groups_file.empty()) groups = ev::loadGroups(a.groups_file);
  std::vector<std::string> trials;
  for (const auto& f : files) trials.push_back(ev::trialName(f));
  for (const auto& [t, g] : ev::groupsFromPatterns(trials, a.group_rules))
    groups[t].insert(groups[t].end(), g.begin(), g.end());
  const auto means = ev::groupMeans(results, groups, baselines);
  ev::printTables(std::cout, results, means, baselines);
  ev::writeReport(a.out, results, means, baselines);
  std::cout << "\nwrote " << a.out
            << "/results.csv, results.json, groups.csv, plots/*.svg, index.html\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"azimuth: magnetic orientation from magnetometer, accelerometer and gyroscope"};
  app.require_subcommand(1);

  // ---- fuse ----
  auto* fuse = app.add_subcommand("fuse", "fuse an IMU recording (CSV) into orientation");
  std::string input, output = "-", filter_name = "qkf", frame = "ned";
  std::vector<std::string> params;
  double rate = 0;
  bool six_d = false;
  fuse->add_option("INPUT", input,
                   "IMU CSV (gzip accepted, '-' = stdin): t_s [s], gyr_x..z [rad/s], "
                   "acc_x..z [m/s^2], mag_x..z [uT, optional]")
      ->required();
  fuse->add_option("-o,--output", output, "output CSV ('-' = stdout)")->capture_default_str();
  fuse->add_option("--filter", filter_name, "filter by name")->capture_default_str();
  fuse->add_option("--param", params, "filter parameter name=value (repeatable)");
  fuse->add_option("--frame", frame, "navigation frame of the output")
      ->check(CLI::IsMember({"ned", "enu"}))
      ->capture_default_str();
  fuse->add_option("--rate", rate,
                   "sample rate [Hz]: dt = 1/rate instead of time-stamp differences")
      ->check(CLI::PositiveNumber);
  fuse->add_flag("--6d", six_d, "ignore the magnetometer (6D fusion, heading from the gyro only)");
  fuse->footer(std::string(kStatusHelp) + "\n" + filterHelp());

  // ---- eval ----
  auto* evalc =
      app.add_subcommand("eval", "score filters on recordings with a reference orientation");
  EvalArgs ea;
  evalc->add_option("--data", ea.data, "directory of recordings (*.csv, *.csv.gz) with qw..qz")
      ->required();
  evalc->add_option("--filter", ea.filters,
                    "filter to score, NAME or NAME:key=value,key=value (repeatable; default: all)");
  evalc->add_option("--out", ea.out, "output directory")->capture_default_str();
  evalc->add_option("--baselines", ea.baselines,
                    "CSV of published per-trial figures (<filter>_total_deg, ...) to show beside");
  evalc->add_option("--groups", ea.groups_file, "CSV with columns trial, groups ('|'-separated)");
  evalc->add_option("--group", ea.group_rules, "group rule NAME=REGEX on trial names (repeatable)");
  evalc->add_option("--mask", ea.mask, "0/1 column of the samples to score (default: movement)");
  evalc->add_option("--ref-frame", ea.ref_frame, "earth frame of the reference")
      ->check(CLI::IsMember({"ned", "enu"}))
      ->capture_default_str();
  evalc->add_option("--rate", ea.rate, "sample rate [Hz]: dt = 1/rate")->check(CLI::PositiveNumber);
  evalc->add_option("--jobs", ea.jobs, "worker threads (default: the machine's cores)");
  evalc->footer(filterHelp());

  // ---- filters ----
  auto* filters = app.add_subcommand("filters", "list the filters and their parameters");

  CLI11_PARSE(app, argc, argv);
  try {
    if (*fuse) return runFuse(input, output, filter_name, params, frame, rate, six_d);
    if (*evalc) return runEval(ea);
    if (*filters) {
      std::cout << filterHelp();
      return 0;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "azimuth: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
