// azimuth fuse: a recording through a filter (and the options stream shares).
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <stdexcept>

#include <unistd.h>

#include "azimuth/calib/calibration_file.hpp"
#include "azimuth/io/axes.hpp"
#include "azimuth/io/units.hpp"
#include "azimuth/run/fuse.hpp"
#include "azimuth/run/recording.hpp"
#include "azimuth/run/sensor_files.hpp"
#include "cli_common.hpp"
#include "fuse_args.hpp"

namespace azimuth_cli {

/// The noise parameters of a calibration file (calibrate noise): with --use-noise, set for the
/// filters that have them, each unless --param gives it; without it, only said to be there (on the
/// zoo they did not help: docs/calibration.md).
void addNoiseParameters(const std::map<std::string, double>& noise, const std::string& file,
                        const std::string& filter, bool use,
                        std::map<std::string, double>& overrides) {
  if (noise.empty()) {
    if (use)
      throw std::invalid_argument("--use-noise: " + file +
                                  " has no noise section (azimuth calibrate noise REST.csv -o " +
                                  file + ")");
    return;
  }
  if (!use) {
    std::fprintf(stderr,
                 "fuse: %s holds the sensor's measured noise (calibrate noise); --use-noise "
                 "makes it %s's parameters\n",
                 file.c_str(), filter.c_str());
    return;
  }
  const auto info = azimuth::run::filterInfo(filter);
  std::string used, kept;
  char b[64];
  for (const auto& [k, v] : noise) {
    const std::string& name = k;  // C++17 lambdas cannot capture a structured binding
    const bool has = std::any_of(info.params.begin(), info.params.end(),
                                 [&name](const auto& p) { return p.name == name; });
    if (!has) continue;
    if (overrides.count(k)) {
      kept += " " + k;
      continue;
    }
    overrides[k] = v;
    std::snprintf(b, sizeof(b), " %s=%.4g", k.c_str(), v);
    used += b;
  }
  if (used.empty() && kept.empty())
    throw std::invalid_argument("--use-noise: " + file + "'s noise parameters are qkf's; " +
                                filter + " has none of them");
  std::fprintf(stderr, "fuse: noise parameters from %s:%s%s%s\n", file.c_str(), used.c_str(),
               kept.empty() ? "" : "; --param given for", kept.c_str());
}

/// The sensor a --columns gyr:T,X,Y,Z (acc:, mag:) names the file columns of; null for a
/// table's --columns.
const char* sensorColumns(const std::string& spec) {
  for (const char* k : {"gyr", "acc", "mag"})
    if (spec.rfind(std::string(k) + ":", 0) == 0) return k;
  return nullptr;
}

/// --offset-s acc=S, mag=S (repeatable): a sensor's clock offset [s], true time = stamp + S; with
/// a drift, S+Pppm (or S-Pppm): true time = stamp + S + P 1e-6 (stamp - its first stamp).
void parseClockOffsets(const std::vector<std::string>& items, azimuth::run::FuseOptions& o) {
  for (const auto& it : items) {
    const auto eq = it.find('=');
    const std::string k = it.substr(0, eq);
    const char* v = eq == std::string::npos ? "" : it.c_str() + eq + 1;
    char* end = nullptr;
    const double s = *v ? std::strtod(v, &end) : NAN;
    double ppm = 0;
    if (*v && (*end == '+' || *end == '-')) {  // S+Pppm: the drift follows the offset
      const char* p = end;
      ppm = std::strtod(p, &end);
      if (end == p || std::strcmp(end, "ppm") != 0 || !(std::abs(ppm) <= 1e4))
        ppm = NAN;
      else
        end += 3;
    }
    if ((k != "acc" && k != "mag") || !std::isfinite(s) || !std::isfinite(ppm) || *end != '\0' ||
        std::abs(s) > 10)
      throw std::invalid_argument("--offset-s: '" + it +
                                  "' is not acc=SECONDS or mag=SECONDS (within +-10 s), with a "
                                  "drift SECONDS+PPMppm (within +-10000 ppm)");
    (k == "acc" ? o.acc_offset_s : o.mag_offset_s) = s;
    (k == "acc" ? o.acc_drift_ppm : o.mag_drift_ppm) = ppm;
  }
}

/// Filter, units, columns, calibration and true north from the options fuse and stream share.
/// A --columns list without '=' names the columns of an input without a header line in order.
PreparedFuse prepareFuse(const FuseArgs& a, std::vector<std::string>* header_order) {
  namespace io = azimuth::io;
  PreparedFuse pf;
  std::vector<std::string> params = a.params;
  pf.name = splitFilterSpec(a.filter, params);
  auto overrides = azimuth::run::parseParamList(params);
  if (a.use_noise && a.calibration.empty())
    throw std::invalid_argument(
        "--use-noise: give --calibration FILE with a noise section "
        "(azimuth calibrate noise REST.csv -o FILE)");
  azimuth::calib::CalibrationFile cal_file;  // read once: its models and its noise section
  if (!a.calibration.empty()) {
    cal_file = azimuth::calib::loadCalibrationFile(a.calibration);
    addNoiseParameters(cal_file.noise, a.calibration, pf.name, a.use_noise, overrides);
  }
  pf.filter = azimuth::run::makeFilter(pf.name, overrides);
  azimuth::run::FuseOptions& opt = pf.opt;
  opt.input.units.gyr = io::parseGyrUnit(a.gyr_unit);
  opt.input.units.acc = io::parseAccUnit(a.acc_unit);
  opt.input.units.mag = io::parseMagUnit(a.mag_unit);
  opt.input.units.time = io::parseTimeUnit(a.time_unit);
  std::vector<std::string> table_columns;
  for (const auto& c : a.columns)
    if (!sensorColumns(c)) table_columns.push_back(c);
  io::ColumnsOption columns = io::parseColumnsOptions(table_columns, true);
  opt.input.columns = std::move(columns.map);
  opt.input.header = columns.order;
  if (header_order) *header_order = std::move(columns.order);
  if (!a.calibration.empty()) {
    opt.calibration = cal_file.sensors;
    // The calibration maps raw counts to SI: a unit for a sensor it covers cannot apply.
    const auto& c = opt.calibration;
    if (c.has_gyr && a.gyr_unit != "rad/s")
      throw std::invalid_argument("--gyr-unit: " + a.calibration +
                                  " calibrates the gyroscope (raw LSB in, rad/s out); drop it");
    if (c.has_acc && a.acc_unit != "m/s2")
      throw std::invalid_argument("--acc-unit: " + a.calibration +
                                  " calibrates the accelerometer (raw LSB in, m/s^2 out); drop it");
    if (c.has_mag && a.mag_unit != "uT")
      throw std::invalid_argument("--mag-unit: " + a.calibration +
                                  " calibrates the magnetometer (raw LSB in, its own unit out); "
                                  "drop it");
  }
  applyAxesOptions(a.mount, opt.calibration, a.calibration);
  opt.frame = a.frame == "enu" ? azimuth::NavFrame::kEnu : azimuth::NavFrame::kNed;
  opt.rate_hz = a.rate;
  opt.input.rate_hz = a.rate;  // also lets a file without a time column be read
  opt.ignore_mag = a.six_d;
  opt.digits = a.digits;
  opt.outputs = azimuth::run::parseOutputs(a.outputs);
  parseClockOffsets(a.offsets, opt);
  opt.merge_rows = a.merge;
  opt.unit_check = !a.no_unit_check;
  if (std::isfinite(a.declination_deg) && a.place.given())
    throw std::invalid_argument("--declination and --lat/--lon both give true north: use one");
  std::string& north = pf.north;
  if (std::isfinite(a.declination_deg)) {
    opt.declination_rad = azimuth::deg2rad(a.declination_deg);
  } else if (a.place.given()) {
    const auto f = a.place.field();
    opt.declination_rad = f.declination_rad;
    char b[160];
    std::snprintf(b, sizeof(b), "; declination %.2f deg (WMM2025 at %.4f, %.4f)",
                  azimuth::rad2deg(f.declination_rad), a.place.lat, a.place.lon);
    north = b;
  }
  return pf;
}

void applyAxesOptions(const AxesArgs& a, azimuth::SensorCalibration<double>& cal,
                      const std::string& file) {
  namespace io = azimuth::io;
  if (!a.given()) return;
  if (cal.has_mount)
    throw std::invalid_argument(
        "--axes: " + file +
        " gives the mounting already (its \"mounting\" section); use the file or the options");
  // --axes turns the whole part (its gyroscope's and accelerometer's axes) into the body frame;
  // a sensor's own option says how its axes lie in the part's: v_b = R_axes R_sensor v_s.
  io::setMounting(cal, a.axes, a.gyr, a.acc, a.mag,
                  {"--axes", "--gyr-axes", "--acc-axes", "--mag-axes"});
}

int noOrientationError(const char* what, long lines, long rows, long not_initialised,
                       long malformed) {
  if (rows > 0 && not_initialised < rows) return 0;
  if (rows == 0 && malformed > 0)
    std::fprintf(stderr,
                 "azimuth: error: %s: none of the %ld lines could be read as a sample (all "
                 "malformed): check the columns (--columns) and the separator\n",
                 what, lines);
  else if (rows == 0)
    std::fprintf(stderr, "azimuth: error: %s: the input has no data rows\n", what);
  else
    std::fprintf(stderr,
                 "azimuth: error: %s: no row has an orientation (not initialised %ld of %ld: no "
                 "accelerometer reading was usable, NaN or beyond 50 g): check the units and the "
                 "columns; the rows were written, every one NaN\n",
                 what, not_initialised, rows);
  return 1;
}

/// A folder or a zip as INPUT: its files as --gyr, --acc, --mag (a zip's extracted into a
/// scratch directory of this run), the layout said; other arguments as given.
FuseArgs recordingArgs(const FuseArgs& given, PreparedFuse& pf, azimuth::run::RecordingFiles& rec) {
  FuseArgs a = given;
  if (!azimuth::run::isRecording(given.input)) return a;
  rec = azimuth::run::recordingFiles(given.input);
  a.input.clear();
  a.gyr_file = rec.gyr;
  a.acc_file = rec.acc;
  a.mag_file = rec.mag;
  if (!rec.layout.empty()) std::fprintf(stderr, "fuse: %s\n", rec.layout.c_str());
  if (rec.time_ns && pf.opt.input.units.time == azimuth::io::TimeUnit::kS) {
    pf.opt.input.units.time = azimuth::io::TimeUnit::kNs;
    std::fprintf(stderr, "fuse: time in ns, as Sensor Logger writes it\n");
  }
  return a;
}

/// fuse --gyr G.csv --acc A.csv [--mag M.csv]: the files merged by time (run/sensor_files.hpp).
azimuth::run::FuseSummary fuseSensorFiles(const FuseArgs& given, PreparedFuse& pf) {
  namespace run = azimuth::run;
  azimuth::run::RecordingFiles rec;  // (a zip's extracted members live as long as it)
  const FuseArgs a = recordingArgs(given, pf, rec);
  if (!a.input.empty())
    throw std::invalid_argument(
        "fuse: give INPUT (one table) or --gyr/--acc/--mag (one file per "
        "sensor), not both");
  if (a.gyr_file.empty() || a.acc_file.empty())
    throw std::invalid_argument(
        "fuse: one file per sensor needs --gyr FILE and --acc FILE (--mag FILE for the heading)");
  const auto& units = pf.opt.input.units;
  const auto columnsOf = [&](const std::string& kind) {
    std::string spec;
    for (const auto& c : a.columns)
      if (const char* k = sensorColumns(c); k && kind == k) spec = c.substr(4);
    return spec;
  };
  run::SensorSeries g = run::readSensorFile(a.gyr_file, "gyr", units, columnsOf("gyr"));
  run::SensorSeries acc = run::readSensorFile(a.acc_file, "acc", units, columnsOf("acc"));
  if (!rec.gravity.empty()) {  // Sensor Logger: the acceleration without gravity, and gravity
    long left_out = 0;
    acc = run::addGravity(acc, run::readSensorFile(rec.gravity, "acc", units, columnsOf("acc")),
                          rec.acc_sign, left_out);
    if (left_out > 0)
      std::fprintf(stderr,
                   "fuse: warning: %ld accelerometer samples had no gravity sample at their "
                   "time and were left out\n",
                   left_out);
  }
  run::SensorSeries mag;
  const bool has_mag = !a.mag_file.empty();
  if (has_mag) mag = run::readSensorFile(a.mag_file, "mag", units, columnsOf("mag"));
  std::vector<run::SensorSeries*> all = {&g, &acc};
  if (has_mag) all.push_back(&mag);
  for (auto* s : all)
    if (const auto n = rec.shown.find(s->path); n != rec.shown.end()) s->path = n->second;
  // Integer stamps take a clock offset as a whole number of their units, exactly.
  azimuth::run::FuseOptions opt = pf.opt;
  const double unit_s = azimuth::io::toSi(units.time);
  for (auto [s, off] : {std::pair<run::SensorSeries*, double*>{&acc, &opt.acc_offset_s},
                        {&mag, &opt.mag_offset_s}}) {
    if (*off == 0 || s->stamp.empty() || !s->integer_stamps) continue;
    const auto step = static_cast<std::int64_t>(std::llround(*off / unit_s));
    for (auto& v : s->stamp_int) v += step;
    for (auto& v : s->stamp) v += static_cast<double>(step);
    *off = 0;
  }
  const std::string origin = run::alignSeries(all, units.time);
  long before = 0;
  const auto rows = run::mergeChecked(g, acc, has_mag ? &mag : nullptr, opt, a.gyr_file, &before);
  const auto rate = [](const run::SensorSeries& s) { return s.period > 0 ? 1 / s.period : 0.0; };
  std::fprintf(stderr,
               "fuse: one file per sensor, merged by time from %s; one row per gyro sample\n",
               origin.c_str());
  for (const auto* s : all)
    std::fprintf(stderr, "  %s %s: %zu samples at %.4g Hz (%s)\n", s->kind.c_str(), s->path.c_str(),
                 s->t.size(), rate(*s), s->columns.c_str());
  std::vector<std::string> paths = {a.gyr_file, a.acc_file};
  if (has_mag) paths.push_back(a.mag_file);
  azimuth::io::refuseSameFile(paths, a.output);
  auto sum = run::fuseSamplesToCsv(rows, has_mag, a.gyr_file + " (with its sensors)", a.output,
                                   *pf.filter, pf.opt);
  sum.unused_before_gyro = before;
  return sum;
}

/// --offline (or --filter qkf-offline): qkf smoothed, reading the whole input before a row is
/// written; the default columns gain the smoothed sigmas. A terminal has no end to read to.
void prepareOffline(const FuseArgs& given, FuseArgs& a) {
  std::vector<std::string> params = a.params;
  const std::string name = splitFilterSpec(a.filter, params);
  if (given.offline && name != "qkf" && name != "qkf-offline")
    throw std::invalid_argument(
        "--offline smooths qkf (it keeps the covariance a smoother needs); "
        "--filter " +
        name + " cannot be smoothed");
  if (!given.offline && name != "qkf-offline") return;
  if (name == "qkf") a.filter.replace(0, 3, "qkf-offline");
  if (a.outputs == "default") a.outputs = "default,sigma";
  if (a.input == "-" && ::isatty(STDIN_FILENO))
    throw std::invalid_argument(
        "--offline reads the whole recording before writing a row, and a terminal has no end: "
        "give a file, or a pipe that ends (stream --record FILE, then fuse --offline FILE)");
  if (a.input == "-")
    std::fprintf(stderr, "fuse: --offline: reading all of standard input before writing a row\n");
}

int runFuse(const FuseArgs& given) {
  FuseArgs a = given;
  prepareOffline(given, a);
  PreparedFuse pf = prepareFuse(a);
  auto& filter = pf.filter;
  const auto& opt = pf.opt;
  const std::string& name = pf.name;
  const std::string& north = pf.north;
  const bool per_sensor = !a.gyr_file.empty() || !a.acc_file.empty() || !a.mag_file.empty() ||
                          azimuth::run::isRecording(a.input);
  const auto sum = per_sensor ? fuseSensorFiles(a, pf)
                              : azimuth::run::fuseToCsv(a.input, a.output, *filter, opt);
  std::fprintf(stderr,
               "fuse: %ld rows, filter %s, frame %s; tilt fused %ld, heading fused %ld; "
               "not initialised %ld; missing gyr %ld, acc %ld, mag %ld; gaps %ld (%.3g s lost)%s\n",
               sum.rows, name.c_str(), a.frame.c_str(), sum.tilt_updates, sum.heading_updates,
               sum.not_initialised, sum.gyr_missing, sum.acc_missing, sum.mag_missing, sum.gaps,
               sum.gap_s, sum.has_mag ? "" : " (no magnetometer: 6D, heading free)");
  if (sum.merged && a.merge)
    std::fprintf(stderr,
                 "fuse: --merge: the rows' readings merged by time, one row per gyro "
                 "sample\n");
  else if (sum.merged)
    std::fprintf(stderr,
                 "fuse: one sensor per line, merged by time: one row per gyro sample; %ld lines "
                 "of other sensors skipped\n",
                 sum.skipped_lines);
  if (sum.unused_before_gyro > 0)
    std::fprintf(stderr,
                 "fuse: %ld accelerometer and magnetometer samples before the first gyro sample "
                 "were not used (no rotation to carry them by)\n",
                 sum.unused_before_gyro);
  if (sum.mag_scale != 1.0 && sum.has_mag)
    std::fprintf(stderr,
                 "fuse: magnetometer in an arbitrary unit, scaled by %.6g to a %g uT field\n",
                 sum.mag_scale, azimuth::run::kNominalFieldUt);
  if (!north.empty()) std::fprintf(stderr, "fuse: heading_true_deg%s\n", north.c_str());
  if (!sum.cut_last_line.empty())
    std::fprintf(stderr,
                 "fuse: warning: the input ends in a cut line (no line ending), not fused: %s; "
                 "the %ld rows before it are written\n",
                 sum.cut_last_line.c_str(), sum.rows);
  // Initialised, then nothing fused over many rows: every time step was refused. The unit check
  // stops this before fusing; past --no-unit-check it is said, not hidden.
  if (sum.rows - sum.not_initialised > 10 && sum.tilt_updates == 0 && sum.heading_updates == 0)
    std::fprintf(stderr,
                 "fuse: warning: no sample after the first was fused (tilt fused 0): every time "
                 "step was refused; time stamps that do not advance (dt 0) or jump by more than "
                 "5 s? --rate HZ uses a fixed rate\n");
  return noOrientationError("fuse", sum.rows, sum.rows, sum.not_initialised, 0);
}

/// The options fuse and stream share: filter, units, columns, calibration, frame, true north.
void addFuseOptions(CLI::App* c, FuseArgs& a) {
  c->add_option("--filter", a.filter, "filter NAME or NAME:k=v,k=v (azimuth filters)")
      ->capture_default_str();
  c->add_option("--param", a.params, "filter parameter k=v (repeatable)")->allow_extra_args(false);
  c->add_option("--frame", a.frame, "navigation frame of the output")
      ->check(CLI::IsMember({"ned", "enu"}))
      ->capture_default_str();
  c->add_option("--rate", a.rate,
                "sample rate [Hz, 0.1 .. 1e5]: dt = 1/rate instead of time-stamp differences")
      ->check(finiteIn(0.1, 1e5).description(""))
      ->type_name("HZ");
  c->add_flag("--6d", a.six_d, "ignore the magnetometer (6D fusion, heading from the gyro only)");
  c->add_option("--calibration", a.calibration,
                "calibration JSON (azimuth calibrate): the columns hold raw readings [LSB]");
  c->add_flag("--use-noise", a.use_noise,
              "the calibration's measured noise (calibrate noise) as the filter's noise "
              "parameters (--param still wins)");
  c->add_option("--gyr-unit", a.gyr_unit, "unit of the gyro columns")
      ->check(CLI::IsMember({"rad/s", "deg/s"}))
      ->capture_default_str();
  c->add_option("--acc-unit", a.acc_unit, "unit of the accelerometer columns: m/s2 (default) or g")
      ->check(CLI::IsMember({"m/s2", "g"}).description(""))
      ->type_name("UNIT");
  c->add_option("--mag-unit", a.mag_unit,
                "unit of the magnetometer columns (any: only directions and ratios are used)")
      ->check(CLI::IsMember({"uT", "nT", "G", "mG", "any"}))
      ->capture_default_str();
  c->add_option("--time-unit", a.time_unit, "unit of the time column")
      ->check(CLI::IsMember({"s", "ms", "us", "ns"}))
      ->capture_default_str();
  addAxesOptions(c, a.mount);
  c->add_flag("--merge", a.merge,
              "a table with one row per sensor reading (empty cells): merged by time, one row per "
              "gyro sample");
  c->add_option("--offset-s", a.offsets,
                "acc=S or mag=S: that sensor's clock offset [s] (true time = stamp + S; S+Pppm "
                "drifting), for one file per sensor or one sensor per line (repeatable)")
      ->allow_extra_args(false);
  c->add_flag("--no-unit-check", a.no_unit_check,
              "fuse even when the first seconds do not look like the stated units");
  c->add_option("--columns", a.columns,
                "column names: gyr_x=GyroX,acc_x=AccX,... or a file of name=header lines; "
                "without '=' (t_ms,ax,ay,...) the columns of an input with no header line, in "
                "order: any names, mapped by another --columns (repeatable); gyr:T,X,Y,Z (acc:, "
                "mag:) the columns of a --gyr (--acc, --mag) file")
      ->allow_extra_args(false);
  c->add_option("--declination", a.declination_deg,
                "magnetic declination [deg, east positive, -180 .. 180]: adds heading_true_deg")
      ->check(finiteIn(-180, 180).description(""))
      ->type_name("DEG");
  addPlaceOptions(c, a.place, "true north from the World Magnetic Model (adds heading_true_deg)");
  c->add_option("--outputs", a.outputs,
                "columns after t_s: default (quaternion,euler,heading,bias,status), all, or a "
                "list of quaternion, euler, heading, bias, status, gravity, lin_acc, lin_acc_n, "
                "sigma, disturbance, hard_iron (docs/recordings.md)")
      ->check(parsedBy(
          "--outputs", [](const std::string& v) { azimuth::run::parseOutputs(v); }, "LIST"))
      ->capture_default_str();
  c->add_option("--digits", a.digits, "significant digits of the quaternion (17: all of a double)")
      ->check(CLI::Range(3, 17))
      ->capture_default_str();
}

/// A mounting spec checked as the options are parsed (a bad one is a usage error, exit 2).
CLI::Validator axesSpec(const std::string& option) {
  return parsedBy(
      option, [option](const std::string& v) { azimuth::io::parseAxes(v, option); }, "AXES");
}

void addAxesOptions(CLI::App* c, AxesArgs& a) {
  c->add_option("--axes", a.axes,
                "the sensor's axes in the body frame: y,x,-z (body x = sensor y, body y = sensor "
                "x, body z = -sensor z; the 24 right-handed orders), q:w,x,y,z (q_bs) or "
                "rpy_deg:roll,pitch,yaw")
      ->check(axesSpec("--axes"));
  c->add_option("--gyr-axes", a.gyr,
                "the gyroscope's axes in the part's (those of the accelerometer; same forms as "
                "--axes, applied before it)")
      ->check(axesSpec("--gyr-axes"));
  c->add_option("--acc-axes", a.acc,
                "the accelerometer's axes in the part's (those of the gyroscope; same forms)")
      ->check(axesSpec("--acc-axes"));
  c->add_option("--mag-axes", a.mag,
                "the magnetometer's axes in the part's (those of the gyroscope and accelerometer; "
                "same forms): many 9-axis parts need y,x,-z")
      ->check(axesSpec("--mag-axes"));
}

Command addFuse(CLI::App& app) {
  auto args = std::make_shared<FuseArgs>();
  FuseArgs& fa = *args;
  // ---- fuse ----
  auto* fuse = app.add_subcommand("fuse", "fuse an IMU recording (CSV) into orientation");
  fuse->add_option("INPUT", fa.input,
                   "IMU CSV (gzip accepted, '-' = stdin; separator , ; or tab): t_s, gyr_x..z, "
                   "acc_x..z, mag_x..z (optional); a folder of Gyroscope.csv, Accelerometer.csv, "
                   "Magnetometer.csv; or --gyr/--acc/--mag");
  fuse->add_option("--gyr", fa.gyr_file,
                   "one file per sensor: the gyroscope's (time and x, y, z), which drives: one "
                   "row per gyro sample");
  fuse->add_option("--acc", fa.acc_file, "one file per sensor: the accelerometer's");
  fuse->add_option("--mag", fa.mag_file, "one file per sensor: the magnetometer's (optional)");
  fuse->add_option("-o,--output", fa.output, "output CSV ('-' = stdout)")->capture_default_str();
  fuse->add_flag("--offline", fa.offline,
                 "smooth over the whole recording (qkf-offline; reads it all first): adds the "
                 "smoothed sigmas");
  addFuseOptions(fuse, fa);
  // No input at all is a usage error (exit 2), as a missing required argument is.
  fuse->parse_complete_callback([&fa] {
    if (fa.input.empty() && fa.gyr_file.empty() && fa.acc_file.empty() && fa.mag_file.empty())
      throw CLI::RequiredError("INPUT (a CSV, '-' for stdin) or --gyr and --acc");
  });
  fuse->footer(filterNames() + "\nstatus column bits: azimuth filters --status");

  return {fuse, [args] { return runFuse(*args); }};
}

}  // namespace azimuth_cli
