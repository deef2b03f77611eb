// The azimuth command-line tool: thin subcommands over the host libraries.
#include <CLI/CLI.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <cstdio>
#include <iostream>
#include <stdexcept>

#include "azimuth/calib/calibration_file.hpp"
#include "azimuth/core/status.hpp"
#include "azimuth/eval/ablation.hpp"
#include "azimuth/eval/report.hpp"
#include "azimuth/io/csv.hpp"
#include "azimuth/paper/paper.hpp"
#include "azimuth/run/any_filter.hpp"
#include "azimuth/run/fuse.hpp"
#include "azimuth/sim/simulator.hpp"
#include "azimuth/sim/zoo.hpp"

namespace {

constexpr const char* kStatusHelp =
    "status column: StatusFlag bits (include/azimuth/core/status.hpp)\n"
    "  1 initialised from acc (+mag) on this row   2 not initialised yet (outputs nan)\n"
    "  4 gyro missing (zero rate predicted)        8 acc missing (prediction only)\n"
    "  16 mag missing (tilt-only update)           32 acc unusable (|acc| ~ 0)\n"
    "  64 mag unusable (no horizontal field)       128 tilt fused\n"
    "  256 heading fused                           512 bad dt (no prediction)\n"
    "  1024 heading unknown (no magnetometer fused yet)\n"
    "  2048 numerical error (innovation covariance not positive definite: not fused)\n"
    "  adaptive q-KF only: 4096 rest (bias measured)   8192 accelerometer down-weighted > 10x or "
    "held\n"
    "  16384 magnetometer rejected (field disturbed)   32768 new magnetic field accepted\n"
    "  65536 hard-iron offset subtracted (a magnet attached to the sensor)";

std::string filterHelp() {
  std::string s = "filters and their parameters (--param name=value):\n";
  for (const auto& f : azimuth::run::availableFilters()) {
    s += "  " + f.name + ": " + f.description + "\n";
    for (const auto& p : f.params) {
      char buf[64];
      std::snprintf(buf, sizeof(buf), "%g", p.default_value);
      s += "    " + p.name + " = " + buf + " " + (p.unit == "-" ? "" : p.unit) + "  " + p.help + "\n";
    }
  }
  return s;
}

int runFuse(const std::string& input, const std::string& output, const std::string& filter_name,
            const std::vector<std::string>& params, const std::string& frame, double rate,
            bool six_d, const std::string& calibration) {
  auto filter = azimuth::run::makeFilter(filter_name, azimuth::run::parseParamList(params));
  azimuth::run::FuseOptions opt;
  if (!calibration.empty()) opt.calibration = azimuth::calib::loadCalibration(calibration);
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

// ---- calibrate ----
struct CalibArgs {
  std::string sensor, session, out = "calibration.json", method = "error-separation", positions;
  double dip_deg = std::nan(""), field_uT = 0;
  std::size_t min_samples = 100;
};

std::vector<azimuth::Vec3<double>> readVec3(azimuth::io::CsvReader& csv,
                                            const std::vector<int>& cols) {
  return {azimuth::Vec3<double>(csv.number(cols[0]), csv.number(cols[1]), csv.number(cols[2]))};
}

std::vector<int> requireCols(const azimuth::io::CsvReader& csv, const std::string& prefix) {
  std::vector<int> c;
  for (const char* a : {"_x", "_y", "_z"}) {
    const int i = csv.findColumn({prefix + a});
    if (i < 0) throw azimuth::io::InputError(csv.path(), 1, prefix + a, "missing column");
    c.push_back(i);
  }
  return c;
}

int runCalibrate(const CalibArgs& a) {
  namespace cb = azimuth::calib;
  using azimuth::rad2deg;
  azimuth::io::CsvReader csv(a.session);
  std::string doc = cb::readTextOrEmpty(a.out);
  const char* ax = "xyz";
  if (a.sensor == "mag") {
    const auto cols = requireCols(csv, "mag");
    const int py = csv.findColumn({"platform_yaw_deg"}),
              pp = csv.findColumn({"platform_pitch_deg"}),
              pr = csv.findColumn({"platform_roll_deg"});
    cb::MagSession s;
    while (csv.next()) {
      const azimuth::Vec3<double> r = readVec3(csv, cols)[0];
      if (!r.allFinite()) continue;
      s.raw.push_back(r);
      s.platform_deg.push_back(
          py >= 0 && pp >= 0 && pr >= 0
              ? azimuth::Vec3<double>(csv.number(py), csv.number(pp), csv.number(pr))
              : azimuth::Vec3<double>::Constant(std::nan("")));
    }
    cb::MagOptions o;
    if (std::isfinite(a.dip_deg)) o.dip_deg = a.dip_deg;
    o.field_uT = a.field_uT;
    const auto c = cb::calibrateMag(s, cb::magMethodFromName(a.method), o);
    std::printf("magnetometer, %s method, %zu samples\n", cb::magMethodName(c.method),
                s.raw.size());
    const azimuth::Mat3<double> ang = c.model.axisAngles() * (180.0 / azimuth::kPi<double>);
    std::printf("Table 1: angles between sensing axes and body axes [deg]\n");
    for (int i = 0; i < 3; ++i)
      std::printf("  %c_m: %9.4f %9.4f %9.4f   (direction std %.4f)\n", ax[i], ang(i, 0), ang(i, 1),
                  ang(i, 2), c.angle_std_deg(i, 0));
    for (int i = 0; i < 3; ++i)
      std::printf("  k_%c = %.2f +- %.2f LSB per %s    b_%c = %.2f +- %.2f LSB\n", ax[i],
                  c.model.k(i), c.k_std(i), c.field_unit.c_str(), ax[i], c.model.b(i), c.b_std(i));
    if (c.method == cb::MagMethod::kErrorSeparation) std::printf("  dip %.3f deg\n", c.dip_deg);
    std::printf("quality: residual %.3f LSB, direction coverage %.2f, corrected |h| spread %.5f\n",
                c.residual_rms_lsb, c.coverage, c.norm_spread);
    doc = cb::withMagnetometer(doc, c);
  } else if (a.sensor == "accel") {
    const auto cols = requireCols(csv, "acc");
    const int pc = csv.findColumn({"position"});
    cb::AccelSession s;
    while (csv.next()) {
      const azimuth::Vec3<double> r = readVec3(csv, cols)[0];
      if (!r.allFinite()) continue;
      s.raw.push_back(r);
      s.position.push_back(pc >= 0 ? csv.fields()[static_cast<size_t>(pc)] : "");
    }
    cb::AccelOptions o;
    o.min_samples = a.min_samples;
    if (!a.positions.empty()) {
      o.order.clear();
      std::stringstream ss(a.positions);
      for (std::string p; std::getline(ss, p, ',');) o.order.push_back(p);
    }
    const auto c = cb::calibrateAccel(s, o);
    std::printf("accelerometer, six-position least squares, %zu positions\n", c.positions.size());
    std::printf(
        "f_b [m/s^2] = M raw + o (eq. 8); coefficients in the paper's form (Table 3, g units, "
        "Table 2 signs):\n");
    const azimuth::Mat3<double> S =
        azimuth::Mat3<double>(azimuth::Vec3<double>(1, -1, -1).asDiagonal()) /
        azimuth::kStandardGravity<double>;
    const azimuth::Mat3<double> A = S * c.fit.model.M;
    const azimuth::Vec3<double> A0 = S * c.fit.model.o;
    for (int i = 0; i < 3; ++i)
      std::printf("  A%d1 %11.7f  A%d2 %11.7f  A%d3 %11.7f  A%d0 %11.7f\n", i + 1, A(i, 0), i + 1,
                  A(i, 1), i + 1, A(i, 2), i + 1, A0(i));
    std::printf("quality: residual %.5f m/s^2, corrected |g| spread %.5f m/s^2\n",
                c.fit.residual_rms, c.norm_spread);
    doc = cb::withAccelerometer(doc, c);
  } else {
    const auto cols = requireCols(csv, "gyr");
    // Without rate_dps / axis columns the session is segmented automatically (default order).
    const int rc = csv.findColumn({"rate_dps"}), ac = csv.findColumn({"axis"});
    if ((rc < 0) != (ac < 0))
      throw azimuth::io::InputError(csv.path(), 1, rc < 0 ? "rate_dps" : "axis",
                                    "missing column (rate_dps and axis go together)");
    cb::GyroSession s;
    while (csv.next()) {
      const azimuth::Vec3<double> r = readVec3(csv, cols)[0];
      if (!r.allFinite()) continue;
      s.raw.push_back(r);
      s.rate_dps.push_back(rc >= 0 ? csv.number(rc) : std::nan(""));
      s.axis.push_back(ac >= 0 ? csv.fields()[static_cast<size_t>(ac)] : "");
    }
    const auto c = cb::calibrateGyro(s);
    std::printf("gyroscope, %zu constant-rate runs; K of eq. 17 (eq. 14 layout, deg/s per LSB):\n",
                c.runs);
    for (int i = 0; i < 4; ++i)
      std::printf("  %12.7f %12.7f %12.7f\n", c.fit_dps.K(i, 0), c.fit_dps.K(i, 1),
                  c.fit_dps.K(i, 2));
    std::printf("quality: residual %.4f deg/s\n", c.fit_dps.residual_rms);
    doc = cb::withGyroscope(doc, c);
  }
  std::ofstream f(a.out);
  f << doc;
  if (!f) throw std::runtime_error(a.out + ": cannot write");
  std::printf("wrote %s\n", a.out.c_str());
  return 0;
}

struct EvalArgs {
  std::string data, out = "eval-output", baselines, groups_file, mask, ref_frame = "enu";
  std::vector<std::string> filters, group_rules;
  double rate = 0;
  unsigned jobs = 0, imu_lag = 0, late_reference = 0;
};

int runEval(const EvalArgs& a) {
  namespace ev = azimuth::eval;
  std::vector<ev::FilterSpec> specs;
  const std::vector<std::string> names =
      a.filters.empty()
          ? std::vector<std::string>{"qkf", "qkf-paper", "ekf", "cf", "madgwick", "mahony"}
          : a.filters;
  for (const auto& f : names) specs.push_back(ev::parseFilterSpec(f));
  const auto files = ev::listRecordings(a.data);
  ev::EvalOptions o;
  o.ref_frame = a.ref_frame == "ned" ? azimuth::NavFrame::kNed : azimuth::NavFrame::kEnu;
  o.rate_hz = a.rate;
  o.mask_column = a.mask;
  o.jobs = a.jobs;
  o.imu_lag = a.imu_lag;
  o.progress = true;
  auto results = ev::evaluate(files, specs, o);
  if (a.late_reference > 0) {
    // After each trial's filters, the reference itself, N rows late.
    std::vector<ev::TrialResult> merged;
    for (std::size_t i = 0; i < files.size(); ++i) {
      for (std::size_t j = 0; j < specs.size(); ++j)
        merged.push_back(std::move(results[i * specs.size() + j]));
      merged.push_back(ev::scoreDelayedReference(files[i], a.late_reference, o));
    }
    results = std::move(merged);
  }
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
  std::string calibration_file;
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

  fuse->add_option(
      "--calibration", calibration_file,
      "calibration JSON (azimuth calibrate): the input columns hold raw readings [LSB]");

  // ---- calibrate ----
  auto* calc = app.add_subcommand("calibrate", "fit sensor calibrations from a session recording");
  CalibArgs ca;
  calc->add_option("SENSOR", ca.sensor, "mag, accel or gyro")
      ->required()
      ->check(CLI::IsMember({"mag", "accel", "gyro"}));
  calc->add_option("SESSION", ca.session, "session CSV (layouts in docs/calibration.md)")
      ->required();
  calc->add_option("-o,--output", ca.out, "calibration JSON (added to when it exists)")
      ->capture_default_str();
  calc->add_option("--method", ca.method, "magnetometer method")
      ->check(CLI::IsMember({"error-separation", "ellipsoid", "traditional"}))
      ->capture_default_str();
  calc->add_option("--dip-deg", ca.dip_deg, "magnetic inclination if known (else estimated)");
  calc->add_option("--field-uT", ca.field_uT,
                   "field magnitude: express the magnetometer output in uT");
  calc->add_option(
      "--positions", ca.positions,
      "accelerometer: order of the positions for automatic segmentation (comma-separated)");
  calc->add_option("--min-samples", ca.min_samples, "accelerometer: samples per position")
      ->capture_default_str();

  // ---- simulate ----
  std::string scen_help = "scenario:";
  for (const auto& [n, d] : azimuth::sim::scenarioList()) scen_help += "\n  " + n + ": " + d;
  scen_help +=
      "\n  zoo: the sensor zoo, -o names a directory: one recording per simulated sensor and "
      "motion (BROAD layout, score with azimuth eval --data DIR) and zoo.csv";
  auto* simc =
      app.add_subcommand("simulate", "simulate sensors and platform: raw readings and truth");
  std::string scenario, raw_out = "raw.csv", truth_out;
  unsigned seed = 1;
  double duration = 0;
  simc->add_option("SCENARIO", scenario, scen_help)->required();
  simc->add_option("-o,--output", raw_out, "raw readings [LSB] with session columns")
      ->capture_default_str();
  simc->add_option("--truth", truth_out,
                   "truth in the BROAD layout (SI readings, reference in ENU)");
  simc->add_option("--seed", seed, "random seed")->capture_default_str();
  simc->add_option("--duration", duration, "duration [s] of the motion scenarios (0 = default)");
  int zoo_count = 36;
  simc->add_option("--count", zoo_count, "zoo: number of members")->capture_default_str();
  simc->footer(scen_help);

  // ---- paper ----
  auto* paperc = app.add_subcommand("paper", "reproduce the paper's experiments on the simulator");
  azimuth::paper_report::Options po;
  paperc->add_option("--out", po.out_dir, "output directory")->capture_default_str();
  paperc->add_option("--seed", po.seed, "random seed")->capture_default_str();

  // ---- eval ----
  auto* evalc =
      app.add_subcommand("eval", "score filters on recordings with a reference orientation");
  EvalArgs ea;
  evalc->add_option("--data", ea.data, "directory of recordings (*.csv, *.csv.gz) with qw..qz")
      ->required();
  evalc->add_option(
      "--filter", ea.filters,
      "filter to score, NAME or NAME:key=value,key=value (repeatable; default: every filter)");
  evalc->add_option("--out", ea.out, "output directory")->capture_default_str();
  evalc->add_option("--baselines", ea.baselines,
                    "CSV of published per-trial figures (<filter>_total_deg, ...) to show beside");
  evalc->add_option("--groups", ea.groups_file, "CSV with columns trial, groups ('|'-separated)");
  evalc->add_option(
      "--group", ea.group_rules,
      "group rule NAME=PATTERN, a glob on trial names such as magnets=*magnet* (repeatable)");
  evalc->add_option("--mask", ea.mask, "0/1 column of the samples to score (default: movement)");
  evalc->add_option("--ref-frame", ea.ref_frame, "earth frame of the reference")
      ->check(CLI::IsMember({"ned", "enu"}))
      ->capture_default_str();
  evalc->add_option("--rate", ea.rate, "sample rate [Hz]: dt = 1/rate")->check(CLI::PositiveNumber);
  evalc->add_option("--jobs", ea.jobs, "worker threads (default: the machine's cores)");
  evalc
      ->add_option("--imu-lag", ea.imu_lag,
                   "the IMU rows lag the reference by this many rows: score row k's estimate "
                   "against row k-N's reference (default 0, as published figures are)")
      ->capture_default_str();
  evalc
      ->add_option("--late-reference", ea.late_reference,
                   "also score the reference itself N rows late: the error floor that a "
                   "synchronisation offset of N rows sets for every filter (0 = off)")
      ->capture_default_str();
  evalc->footer(filterHelp());

  // ---- ablate ----
  auto* ablc = app.add_subcommand(
      "ablate", "score a filter with each of its features off in turn (Markdown table)");
  std::vector<std::string> abl_dirs;
  std::string abl_filter = "qkf";
  double abl_rate = 0;
  ablc->add_option("--data", abl_dirs, "directory of recordings (repeatable)")->required();
  ablc->add_option("--filter", abl_filter, "filter")->capture_default_str();
  ablc->add_option("--rate", abl_rate, "sample rate [Hz]: dt = 1/rate")->check(CLI::PositiveNumber);

  // ---- filters ----
  auto* filters = app.add_subcommand("filters", "list the filters and their parameters");

  CLI11_PARSE(app, argc, argv);
  try {
    if (*fuse)
      return runFuse(input, output, filter_name, params, frame, rate, six_d, calibration_file);
    if (*calc) return runCalibrate(ca);
    if (*simc && scenario == "zoo") {
      const int n = azimuth::sim::writeZoo(raw_out, seed, zoo_count);
      std::fprintf(stderr, "simulate: zoo of %d recordings (seed %u) -> %s/\n", n, seed,
                   raw_out.c_str());
      return 0;
    }
    if (*simc) {
      const auto sc = azimuth::sim::runScenario(
          scenario,
          [&] {
            auto s = azimuth::sim::SensorConfig::paper();
            s.seed = seed;
            return s;
          }(),
          {}, duration);
      azimuth::sim::writeRawCsv(raw_out, sc.samples);
      if (!truth_out.empty()) azimuth::sim::writeTruthCsv(truth_out, sc.samples);
      std::fprintf(stderr, "simulate: %s, %zu samples -> %s%s%s\n", sc.name.c_str(),
                   sc.samples.size(), raw_out.c_str(), truth_out.empty() ? "" : ", ",
                   truth_out.c_str());
      return 0;
    }
    if (*paperc) return azimuth::paper_report::run(po, std::cout);
    if (*evalc) return runEval(ea);
    if (*ablc) {
      azimuth::eval::EvalOptions o;
      o.rate_hz = abl_rate;
      const auto rows = azimuth::eval::ablate(abl_filter, abl_dirs, o);
      std::vector<std::string> names;
      for (const auto& d : abl_dirs) names.push_back(std::filesystem::path(d).filename().string());
      azimuth::eval::printAblation(std::cout, rows, names);
      return 0;
    }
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
