// The azimuth command-line tool: thin subcommands over the host libraries.
#include <CLI/CLI.hpp>

#include <cmath>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <cstdio>
#include <iostream>
#include <stdexcept>

#include "azimuth/calib/calibration_file.hpp"
#include "azimuth/core/status.hpp"
#include "azimuth/core/wmm.hpp"
#include "azimuth/eval/ablation.hpp"
#include "azimuth/eval/report.hpp"
#include "azimuth/io/csv.hpp"
#include "azimuth/io/output.hpp"
#include "azimuth/io/units.hpp"
#include "azimuth/live/source.hpp"
#include "azimuth/live/stream.hpp"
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
    "  default filter (qkf) only: 4096 rest (bias measured)\n"
    "  8192 accelerometer down-weighted > 10x or rejected (sustained acceleration)\n"
    "  16384 magnetometer rejected (field disturbed)   32768 new magnetic field accepted\n"
    "  65536 hard-iron offset subtracted (a magnet attached to the sensor)\n"
    "  131072 gap (samples lost before this row)     262144 gyro saturated (clipped)\n"
    "  524288 implausible reading refused            1048576 tilt re-acquired\n"
    "  2097152 heading re-acquired";

/// A finite number in [lo, hi] (CLI11's own range checks let NaN through).
CLI::Validator finiteIn(double lo, double hi) {
  return CLI::Validator(
      [lo, hi](std::string& s) -> std::string {
        double v = 0;
        try {
          std::size_t used = 0;
          v = std::stod(s, &used);
          if (used != s.size()) return "'" + s + "' is not a number";
        } catch (const std::exception&) {
          return "'" + s + "' is not a number";
        }
        if (!std::isfinite(v) || v < lo || v > hi) {
          char b[96];
          std::snprintf(b, sizeof(b), "%s is outside [%g, %g]", s.c_str(), lo, hi);
          return b;
        }
        return "";
      },
      "finite in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
}

std::string paramLines(const azimuth::run::FilterInfo& f) {
  std::string s;
  for (const auto& p : f.params) {
    char buf[64];
    std::snprintf(buf, sizeof(buf), "%g", p.default_value);
    s += "    " + p.name + " = " + buf + " " + (p.unit == "-" ? "" : p.unit) + "  " + p.help + "\n";
  }
  return s;
}

/// Every filter with its parameters (`azimuth filters`), or one (`azimuth filters NAME`).
std::string filterHelp(const std::string& only = "") {
  if (!only.empty()) {
    const auto f = azimuth::run::filterInfo(only);
    return f.name + ": " + f.description + "\nparameters (--param name=value, or --filter " +
           f.name + ":name=value,...):\n" + paramLines(f);
  }
  std::string s = "filters and their parameters (--param name=value):\n";
  for (const auto& f : azimuth::run::availableFilters())
    s += "  " + f.name + ": " + f.description + "\n" + paramLines(f);
  return s;
}

/// The short list for --help footers.
std::string filterNames() {
  std::string s = "filters:";
  for (const auto& f : azimuth::run::availableFilters()) s += " " + f.name;
  return s + " (qkf is the default); a filter's parameters: azimuth filters NAME";
}

/// "NAME" or "NAME:k=v,k=v" -> the name, with the parameters added to `params`.
std::string splitFilterSpec(const std::string& spec, std::vector<std::string>& params) {
  const std::size_t colon = spec.find(':');
  if (colon == std::string::npos) return spec;
  std::stringstream ss(spec.substr(colon + 1));
  for (std::string item; std::getline(ss, item, ',');) params.push_back(item);
  return spec.substr(0, colon);
}

/// A date as the World Magnetic Model wants it: YYYY-MM-DD or a decimal year; empty: today (UTC).
double parseDecimalYear(const std::string& s) {
  if (s.empty()) {
    const std::time_t now = std::time(nullptr);
    std::tm utc{};
    gmtime_r(&now, &utc);
    return azimuth::wmm::decimalYear(utc.tm_year + 1900, utc.tm_mon + 1, utc.tm_mday,
                                     utc.tm_hour * 3600.0 + utc.tm_min * 60.0 + utc.tm_sec);
  }
  int y = 0, m = 0, d = 0;
  char tail = 0;
  if (std::sscanf(s.c_str(), "%4d-%2d-%2d%c", &y, &m, &d, &tail) == 3) {
    static constexpr int kDays[12] = {31, 29, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
    const bool leap = (y % 4 == 0 && y % 100 != 0) || y % 400 == 0;
    if (m < 1 || m > 12 || d < 1 || d > kDays[m - 1] || (m == 2 && d == 29 && !leap))
      throw std::invalid_argument("--date '" + s + "' is not a calendar date");
    return azimuth::wmm::decimalYear(y, m, d);
  }
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(s, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != s.size() || !(v > 1900 && v < 2100))
    throw std::invalid_argument("--date '" + s + "' is neither YYYY-MM-DD nor a decimal year");
  return v;
}

/// Where the sensor is, for the World Magnetic Model (--lat, --lon, --alt, --date).
struct Place {
  double lat = std::nan(""), lon = std::nan(""), alt_m = 0;
  std::string date;
  bool given() const { return std::isfinite(lat) || std::isfinite(lon); }
  azimuth::wmm::Field field() const {
    if (!std::isfinite(lat) || !std::isfinite(lon))
      throw std::invalid_argument("--lat and --lon go together");
    const double year = parseDecimalYear(date);
    const auto f = azimuth::wmm::field({lat, lon, alt_m, year});
    if (!f.in_validity)
      std::fprintf(stderr,
                   "azimuth: warning: %.2f is outside the World Magnetic Model 2025's validity "
                   "(2025.0-2030.0); the field is extrapolated\n",
                   year);
    return f;
  }
};

void addPlaceOptions(CLI::App* c, Place& p, const std::string& what) {
  c->add_option("--lat", p.lat, "latitude [deg, north positive] for " + what)
      ->check(finiteIn(-90, 90));
  c->add_option("--lon", p.lon, "longitude [deg, east positive]")->check(finiteIn(-180, 360));
  c->add_option("--alt", p.alt_m, "height above the WGS-84 ellipsoid [m] (default 0)")
      ->check(finiteIn(-1e4, 1e6));
  c->add_option("--date", p.date, "date YYYY-MM-DD or decimal year (default: today)");
}

/// The parameter tables of every filter as Markdown (docs/parameters.md is this output; a CLI test
/// checks that the file matches).
std::string filterMarkdown() {
  std::string s =
      "# Filter parameters\n\n"
      "Generated by `azimuth filters --markdown` from the parameter tables of the core\n"
      "(`include/azimuth/core/params.hpp` and each filter's `Params::table()`); do not edit by "
      "hand.\n"
      "Values are typed in the unit shown (`--param name=value`); a value outside its range is\n"
      "refused by name. \"0 = off\": 0 is also accepted and switches the feature off. Advanced\n"
      "parameters are ones a user rarely needs to touch.\n";
  const auto cell = [](std::string t) {  // a '|' would end the table cell
    for (std::size_t i = 0; (i = t.find('|', i)) != std::string::npos; i += 2) t.insert(i, "\\");
    return t;
  };
  for (const auto& f : azimuth::run::availableFilters()) {
    s += "\n## `" + f.name + "`\n\n" + f.description + "\n\n";
    s += "| name | unit | default | range | meaning |\n|---|---|---|---|---|\n";
    for (const auto& p : f.params) {
      char def[32], range[80];
      std::snprintf(def, sizeof(def), "%g", p.default_value);
      if (p.is_switch)
        std::snprintf(range, sizeof(range), "0 or 1");
      else
        std::snprintf(range, sizeof(range), "%g .. %g%s", p.min, p.max,
                      p.zero_is_off ? ", 0 = off" : "");
      s += "| `" + p.name + "`" + (p.advanced ? " (advanced)" : "") + " | " +
           (p.unit == "-" ? std::string("") : p.unit) + " | " + def + " | " + range + " | " +
           cell(p.help) + " |\n";
    }
  }
  return s;
}

struct FuseArgs {
  std::string input, output = "-", filter = "qkf", frame = "ned", calibration, columns;
  std::vector<std::string> params;
  std::string gyr_unit = "rad/s", acc_unit = "m/s2", mag_unit = "uT", time_unit = "s";
  double rate = 0, declination_deg = std::nan("");
  bool six_d = false, no_unit_check = false;
  int digits = 9;
  Place place;
};

struct PreparedFuse {
  std::unique_ptr<azimuth::run::AnyFilter> filter;
  azimuth::run::FuseOptions opt;
  std::string name, north;
};

/// Filter, units, columns, calibration and true north from the options fuse and stream share.
/// A --columns list without '=' names the columns of a headerless device in order (stream).
PreparedFuse prepareFuse(const FuseArgs& a, std::vector<std::string>* header_order = nullptr) {
  namespace io = azimuth::io;
  PreparedFuse pf;
  std::vector<std::string> params = a.params;
  pf.name = splitFilterSpec(a.filter, params);
  pf.filter = azimuth::run::makeFilter(pf.name, azimuth::run::parseParamList(params));
  azimuth::run::FuseOptions& opt = pf.opt;
  opt.input.units.gyr = io::parseGyrUnit(a.gyr_unit);
  opt.input.units.acc = io::parseAccUnit(a.acc_unit);
  opt.input.units.mag = io::parseMagUnit(a.mag_unit);
  opt.input.units.time = io::parseTimeUnit(a.time_unit);
  if (header_order && a.columns.find('=') == std::string::npos &&
      a.columns.find(',') != std::string::npos) {
    std::stringstream ss(a.columns);
    for (std::string c; std::getline(ss, c, ',');) header_order->push_back(c);
  } else if (!a.columns.empty()) {
    opt.input.columns = io::parseColumnMap(a.columns);
  }
  if (!a.calibration.empty()) {
    opt.calibration = azimuth::calib::loadCalibration(a.calibration);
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
  opt.frame = a.frame == "enu" ? azimuth::NavFrame::kEnu : azimuth::NavFrame::kNed;
  opt.rate_hz = a.rate;
  opt.input.rate_hz = a.rate;  // also lets a file without a time column be read
  opt.ignore_mag = a.six_d;
  opt.digits = a.digits;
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

int runFuse(const FuseArgs& a) {
  PreparedFuse pf = prepareFuse(a);
  auto& filter = pf.filter;
  const auto& opt = pf.opt;
  const std::string& name = pf.name;
  const std::string& north = pf.north;
  const auto sum = azimuth::run::fuseToCsv(a.input, a.output, *filter, opt);
  std::fprintf(stderr,
               "fuse: %ld rows, filter %s, frame %s; tilt fused %ld, heading fused %ld; "
               "not initialised %ld; missing gyr %ld, acc %ld, mag %ld; gaps %ld (%.3g s lost)%s\n",
               sum.rows, name.c_str(), a.frame.c_str(), sum.tilt_updates, sum.heading_updates,
               sum.not_initialised, sum.gyr_missing, sum.acc_missing, sum.mag_missing, sum.gaps,
               sum.gap_s, sum.has_mag ? "" : " (no magnetometer: 6D, heading free)");
  if (sum.mag_scale != 1.0 && sum.has_mag)
    std::fprintf(stderr,
                 "fuse: magnetometer in an arbitrary unit, scaled by %.6g to a %g uT field\n",
                 sum.mag_scale, azimuth::run::kNominalFieldUt);
  if (!north.empty()) std::fprintf(stderr, "fuse: heading_true_deg%s\n", north.c_str());
  return 0;
}

/// The options fuse and stream share: filter, units, columns, calibration, frame, true north.
void addFuseOptions(CLI::App* c, FuseArgs& a) {
  c->add_option("--filter", a.filter, "filter NAME or NAME:k=v,k=v (azimuth filters)")
      ->capture_default_str();
  c->add_option("--param", a.params, "filter parameter k=v (repeatable)")->allow_extra_args(false);
  c->add_option("--frame", a.frame, "navigation frame of the output")
      ->check(CLI::IsMember({"ned", "enu"}))
      ->capture_default_str();
  c->add_option("--rate", a.rate, "sample rate [Hz]: dt = 1/rate instead of time-stamp differences")
      ->check(finiteIn(0.1, 1e5));
  c->add_flag("--6d", a.six_d, "ignore the magnetometer (6D fusion, heading from the gyro only)");
  c->add_option("--calibration", a.calibration,
                "calibration JSON (azimuth calibrate): the columns hold raw readings [LSB]");
  c->add_option("--gyr-unit", a.gyr_unit, "unit of the gyro columns")
      ->check(CLI::IsMember({"rad/s", "deg/s"}))
      ->capture_default_str();
  c->add_option("--acc-unit", a.acc_unit, "unit of the accelerometer columns")
      ->check(CLI::IsMember({"m/s2", "g"}))
      ->capture_default_str();
  c->add_option("--mag-unit", a.mag_unit,
                "unit of the magnetometer columns (any: only directions and ratios are used)")
      ->check(CLI::IsMember({"uT", "nT", "G", "mG", "any"}))
      ->capture_default_str();
  c->add_option("--time-unit", a.time_unit, "unit of the time column")
      ->check(CLI::IsMember({"s", "ms", "us", "ns"}))
      ->capture_default_str();
  c->add_flag("--no-unit-check", a.no_unit_check,
              "fuse even when the first seconds do not look like the stated units");
  c->add_option("--columns", a.columns,
                "column names: gyr_x=GyroX,acc_x=AccX,... or a file of name=header lines");
  c->add_option("--declination", a.declination_deg,
                "magnetic declination [deg, east positive]: adds heading_true_deg")
      ->check(finiteIn(-180, 180));
  addPlaceOptions(c, a.place, "true north from the World Magnetic Model (adds heading_true_deg)");
  c->add_option("--digits", a.digits, "significant digits of the quaternion (17: all of a double)")
      ->check(CLI::Range(3, 17))
      ->capture_default_str();
}

// ---- calibrate ----
struct CalibArgs {
  std::string sensor, session, out = "calibration.json", method = "error-separation", positions;
  std::string live, serve, columns;  ///< calibrate mag --live SOURCE
  int baud = 115200;
  double min_coverage = 0.9, max_spread = 0.01;
  long live_min_samples = 300;
  std::string mag_unit;  ///< the magnetometer calibration's output unit: uT (default) or any
  Place place;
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

// The magnetometer calibration's output unit: uT needs the field's strength (given, or the World
// Magnetic Model's at the place and date); "any" keeps Earth-field units (|h| = 1).
azimuth::calib::MagOptions magOptionsFor(const CalibArgs& a) {
  azimuth::calib::MagOptions o;
  if (std::isfinite(a.dip_deg)) o.dip_deg = a.dip_deg;
  // The output unit: uT needs the field's strength (given, or the World Magnetic Model's at the
  // place and date); "any" keeps Earth-field units (|h| = 1), and only directions and ratios.
  if (a.mag_unit == "any") {
    if (a.field_uT > 0 || a.place.given())
      throw std::invalid_argument(
          "--mag-unit any stores Earth-field units; --field-uT and --lat/--lon give uT: use one");
  } else if (a.field_uT > 0) {
    if (a.place.given())
      throw std::invalid_argument("--field-uT and --lat/--lon both give the field: use one");
    o.field_uT = a.field_uT;
  } else if (a.place.given()) {
    const auto f = a.place.field();
    o.field_uT = f.f_nT / 1000.0;
    std::printf(
        "field from the World Magnetic Model 2025: %.2f uT, dip %.2f deg, declination "
        "%.2f deg\n",
        o.field_uT, azimuth::rad2deg(f.inclination_rad), azimuth::rad2deg(f.declination_rad));
  } else {
    throw std::invalid_argument(
        "calibrate mag: to write the magnetometer in uT the field's strength is needed: give "
        "--field-uT F (your local field, e.g. 48.5), or --lat and --lon [--date] for the World "
        "Magnetic Model's, or --mag-unit any to store Earth-field units (|h| = 1: only "
        "directions and ratios)");
  }
  return o;
}

int runCalibrate(const CalibArgs& a) {
  namespace cb = azimuth::calib;
  using azimuth::rad2deg;
  azimuth::io::refuseSameFile({a.session}, a.out);
  azimuth::io::CsvReader csv(a.session);
  // An existing regular file is merged into; a device or a pipe (-o /dev/stdout) is only written.
  std::string doc = azimuth::io::writesAtomically(a.out) ? cb::readTextOrEmpty(a.out) : "";
  const char* ax = "xyz";
  if (a.sensor == "mag") {
    const cb::MagOptions o =
        magOptionsFor(a);  // before the session is read: a missing unit fails fast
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
                  c.model.k(i), c.k_std(i), c.field_unit == "uT" ? "uT" : "H_e (Earth field)",
                  ax[i], c.model.b(i), c.b_std(i));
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
      s.position.push_back(pc >= 0 ? std::string(csv.field(pc)) : "");
    }
    cb::AccelOptions o;
    o.min_samples = a.min_samples;
    if (!a.positions.empty() && pc >= 0)
      throw std::invalid_argument(
          "--positions orders an unlabelled session, but " + a.session +
          " has a 'position' column: its labels are used; drop --positions");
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
      s.axis.push_back(ac >= 0 ? std::string(csv.field(ac)) : "");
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
  azimuth::io::writeFileAtomic(a.out, doc);
  std::printf("wrote %s\n", a.out.c_str());
  return 0;
}

int runCalibrateLive(const CalibArgs& a) {
  namespace lv = azimuth::live;
  if (a.sensor != "mag")
    throw std::invalid_argument(
        "--live calibrates the magnetometer only (calibrate mag --live SOURCE)");
  if (!a.session.empty())
    throw std::invalid_argument("--live reads SOURCE; drop the session file " + a.session);
  lv::LiveCalibrationOptions o;
  o.source = lv::Source::parse(a.live, a.baud);
  o.fit = magOptionsFor(a);
  o.output = a.out;
  o.serve = a.serve;
  o.min_coverage = a.min_coverage;
  o.max_norm_spread = a.max_spread;
  o.min_samples = a.live_min_samples;
  if (!a.columns.empty()) {
    if (a.columns.find('=') == std::string::npos && a.columns.find(',') != std::string::npos) {
      std::stringstream ss(a.columns);
      for (std::string c; std::getline(ss, c, ',');) o.header.push_back(c);
    } else {
      o.input.columns = azimuth::io::parseColumnMap(a.columns);
    }
  }
  lv::installStopHandlers();
  std::fprintf(stderr,
               "calibrate: reading %s; turn the sensor slowly through every direction (Ctrl-C "
               "stops and writes what was fitted)\n",
               o.source.describe().c_str());
  const auto sum = lv::runLiveMagCalibration(o, stderr);
  return sum.samples > 0 ? 0 : 1;
}

struct EvalArgs {
  std::string data, out = "eval-output", baselines, groups_file, mask, ref_frame = "enu";
  std::vector<std::string> filters, group_rules, params;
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
  for (const auto& f : names) {
    // --param k=v applies to every filter named: each must have the parameter.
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
    specs.push_back(ev::parseFilterSpec(spec));
  }
  const auto files = ev::listRecordings(a.data);
  ev::EvalOptions o;
  o.ref_frame = a.ref_frame == "ned" ? azimuth::NavFrame::kNed : azimuth::NavFrame::kEnu;
  o.rate_hz = a.rate;
  o.mask_column = a.mask;
  o.jobs = a.jobs;
  o.imu_lag = a.imu_lag;
  o.progress = true;
  // Every file that can be scored is; every failure is reported (file and reason), in the
  // summary and results.json, and makes the exit status non-zero.
  auto run = ev::evaluateEach(files, specs, o);
  std::vector<ev::TrialResult> results;
  std::vector<ev::EvalFailure> failures;
  for (std::size_t i = 0; i < files.size(); ++i) {
    bool any_ok = false;
    for (std::size_t j = 0; j < specs.size(); ++j) {
      const std::size_t k = i * specs.size() + j;
      if (run.errors[k].empty()) {
        results.push_back(std::move(run.results[k]));
        any_ok = true;
      } else {
        failures.push_back({run.results[k].trial, run.results[k].filter, run.errors[k]});
      }
    }
    // After each trial's filters, the reference itself, N rows late.
    if (a.late_reference > 0 && any_ok) {
      try {
        results.push_back(ev::scoreDelayedReference(files[i], a.late_reference, o));
      } catch (const std::exception& e) {
        failures.push_back(
            {ev::trialName(files[i]), ev::delayedReferenceLabel(a.late_reference), e.what()});
      }
    }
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
  ev::writeReport(a.out, results, means, baselines, failures);
  std::cout << "\nwrote " << a.out
            << "/results.csv, results.json, groups.csv, plots/*.svg, index.html\n";
  if (!failures.empty()) {
    std::fprintf(stderr, "eval: %zu of %zu runs failed:\n", failures.size(),
                 files.size() * specs.size());
    for (const auto& f : failures)
      std::fprintf(stderr, "  %s, %s: %s\n", f.trial.c_str(), f.filter.c_str(), f.reason.c_str());
    return 1;
  }
  return 0;
}

struct StreamArgs {
  FuseArgs fuse;
  std::string source, record, serve;
  int baud = 115200;
  bool host_time = false;
  double reconnect_timeout = 0;
};

void printLatency(const char* what, const azimuth::live::LatencyStats& l) {
  std::fprintf(stderr,
               "%s: latency from a line's arrival to its row written, over %ld rows: p50 %.3f ms, "
               "p90 %.3f ms, p99 %.3f ms, max %.3f ms\n",
               what, l.count, l.p50_ms, l.p90_ms, l.p99_ms, l.max_ms);
}

int runStream(const StreamArgs& a) {
  namespace lv = azimuth::live;
  lv::StreamOptions o;
  PreparedFuse pf = prepareFuse(a.fuse, &o.header);
  o.source = lv::Source::parse(a.source, a.baud);
  o.fuse = pf.opt;
  o.host_time = a.host_time;
  // With host time a device needs no time column (the reader treats a stated rate that way).
  if (a.host_time && !(o.fuse.input.rate_hz > 0)) o.fuse.input.rate_hz = 1.0;
  o.output = a.fuse.output;
  o.record = a.record;
  o.serve = a.serve;
  o.reconnect_timeout_s = a.reconnect_timeout;
  if (!o.record.empty()) azimuth::io::refuseSameFile({o.record}, o.output);
  lv::installStopHandlers();
  std::fprintf(stderr, "stream: reading %s, filter %s%s (Ctrl-C stops)\n",
               o.source.describe().c_str(), pf.name.c_str(), pf.north.c_str());
  const auto sum = lv::runStream(o, *pf.filter, stderr);
  std::fprintf(stderr,
               "stream: %ld lines, %ld rows fused in %.1f s; %ld malformed; %ld reconnections; "
               "%ld lines lost (by the time stamps, in %ld gaps)\n",
               sum.lines, sum.rows, sum.seconds, sum.malformed, sum.reconnects, sum.lost, sum.gaps);
  for (const auto& m : sum.malformed_examples) std::fprintf(stderr, "  malformed: %s\n", m.c_str());
  if (sum.malformed > static_cast<long>(sum.malformed_examples.size()))
    std::fprintf(stderr, "  (and %ld more malformed lines)\n",
                 sum.malformed - static_cast<long>(sum.malformed_examples.size()));
  printLatency("stream", sum.latency);
  if (sum.unit_mismatch) {
    std::fprintf(stderr, "azimuth: error: %s\n", sum.unit_message.c_str());
    return 1;
  }
  return 0;
}

struct ReplayArgs {
  std::string recording, to;
  double speed = 1, seconds = 0;
  int baud = 115200;
};

int runReplay(const ReplayArgs& a) {
  namespace lv = azimuth::live;
  lv::ReplayOptions o;
  o.recording = a.recording;
  o.to = lv::Source::parse(a.to, a.baud);
  o.speed = a.speed;
  o.seconds = a.seconds;
  lv::installStopHandlers();
  const auto sum = lv::runReplay(o, stderr);
  std::fprintf(stderr,
               "replay: %ld lines, %ld sent, %ld dropped (target gone), %ld reconnections\n",
               sum.lines, sum.sent, sum.dropped, sum.reconnects);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"azimuth: magnetic orientation from magnetometer, accelerometer and gyroscope"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("azimuth ") + AZIMUTH_VERSION);

  // ---- fuse ----
  auto* fuse = app.add_subcommand("fuse", "fuse an IMU recording (CSV) into orientation");
  FuseArgs fa;
  fuse->add_option("INPUT", fa.input,
                   "IMU CSV (gzip accepted, '-' = stdin; separator , ; or tab): t_s, gyr_x..z, "
                   "acc_x..z, mag_x..z (optional)")
      ->required();
  fuse->add_option("-o,--output", fa.output, "output CSV ('-' = stdout)")->capture_default_str();
  addFuseOptions(fuse, fa);
  fuse->footer(filterNames() + "\nstatus column bits: azimuth filters --status");

  // ---- stream ----
  auto* streamc = app.add_subcommand(
      "stream", "fuse lines from a device, a TCP connection or stdin as they arrive");
  StreamArgs sa;
  streamc
      ->add_option("SOURCE", sa.source, "/dev/ttyUSB0 (serial, 8N1), tcp://HOST:PORT, or - (stdin)")
      ->required();
  streamc->add_option("-o,--output", sa.fuse.output, "fused rows, fuse's layout ('-' = stdout)")
      ->capture_default_str();
  addFuseOptions(streamc, sa.fuse);
  streamc->add_option("--baud", sa.baud, "serial baud rate")->capture_default_str();
  streamc->add_flag("--host-time", sa.host_time,
                    "time stamps from this computer's clock on arrival");
  streamc->add_option("--record", sa.record, "save every raw line as it came (flushed at once)");
  streamc->add_option("--serve", sa.serve,
                      "live page at [HOST:]PORT (PORT alone: 127.0.0.1, loopback only)");
  streamc
      ->add_option("--reconnect-timeout", sa.reconnect_timeout,
                   "give up when the device stays away this long [s] (0: wait for ever)")
      ->check(finiteIn(0, 1e6));
  streamc->footer(filterNames() +
                  "\n--columns t_s,gyr_x,... (no '=') names a headerless device's "
                  "columns in order");

  // ---- replay ----
  auto* replayc = app.add_subcommand(
      "replay", "play a recording out in real time to a pseudo-terminal, a serial port or TCP");
  ReplayArgs ra;
  replayc->add_option("RECORDING", ra.recording, "CSV with t_s (gzip accepted)")->required();
  replayc->add_option("--to", ra.to, "a device (pty, serial), tcp://HOST:PORT (listens), or -")
      ->required();
  replayc->add_option("--speed", ra.speed, "1 = real time, 2 = twice as fast, 0 = no waiting")
      ->check(finiteIn(0, 1000))
      ->capture_default_str();
  replayc->add_option("--seconds", ra.seconds, "play only the first seconds (0: all)")
      ->check(finiteIn(0, 1e7));
  replayc->add_option("--baud", ra.baud, "serial baud rate")->capture_default_str();

  // ---- calibrate ----
  auto* calc = app.add_subcommand("calibrate", "fit sensor calibrations from a session recording");
  CalibArgs ca;
  calc->add_option("SENSOR", ca.sensor, "mag, accel or gyro")
      ->required()
      ->check(CLI::IsMember({"mag", "accel", "gyro"}));
  calc->add_option("SESSION", ca.session, "session CSV (layouts in docs/calibration.md)");
  calc->add_option("--live", ca.live,
                   "mag: calibrate from a live SOURCE (device, tcp://HOST:PORT or -) while the "
                   "sensor is turned");
  calc->add_option("--serve", ca.serve, "--live: show coverage and fit on a page at [HOST:]PORT");
  calc->add_option("--baud", ca.baud, "--live: serial baud rate")->capture_default_str();
  calc->add_option("--columns", ca.columns, "--live: NAME=HEADER,... or the columns in order");
  calc->add_option("--min-coverage", ca.min_coverage,
                   "--live: direction coverage to reach (fraction of 26 bins)")
      ->check(finiteIn(0.1, 1))
      ->capture_default_str();
  calc->add_option("--max-spread", ca.max_spread,
                   "--live: corrected |h| spread to reach (std/mean)")
      ->check(finiteIn(1e-4, 0.5))
      ->capture_default_str();
  calc->add_option("--live-min-samples", ca.live_min_samples, "--live: samples at least")
      ->check(CLI::Range(30L, 100000000L))
      ->capture_default_str();
  calc->add_option("-o,--output", ca.out, "calibration JSON (added to when it exists)")
      ->capture_default_str();
  calc->add_option("--method", ca.method, "magnetometer method")
      ->check(CLI::IsMember({"error-separation", "ellipsoid", "traditional"}))
      ->capture_default_str();
  calc->add_option("--dip-deg", ca.dip_deg, "magnetic inclination if known (else estimated)")
      ->check(finiteIn(-90, 90));
  calc->add_option("--field-uT", ca.field_uT,
                   "field magnitude: express the magnetometer output in uT")
      ->check(finiteIn(1, 1000));
  calc->add_option("--mag-unit", ca.mag_unit,
                   "magnetometer output unit: uT (needs --field-uT or --lat/--lon) or any "
                   "(Earth-field units)")
      ->check(CLI::IsMember({"uT", "any"}));
  addPlaceOptions(calc, ca.place, "the field's strength from the World Magnetic Model");
  calc->add_option(
      "--positions", ca.positions,
      "accelerometer: order of the positions for automatic segmentation (comma-separated)");
  calc->add_option("--min-samples", ca.min_samples, "accelerometer: samples per position")
      ->check(CLI::Range(1, 10000000))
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
  simc->add_option("--duration", duration, "duration [s] of the motion scenarios (0 = default)")
      ->check(finiteIn(0, 86400));
  int zoo_count = 36;
  simc->add_option("--count", zoo_count, "zoo: number of members")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  simc->footer(scen_help);

  // ---- paper ----
  auto* paperc = app.add_subcommand("paper", "reproduce the paper's experiments on the simulator");
  azimuth::paper_report::Options po;
  paperc->add_option("-o,--output,--out", po.out_dir, "output directory")->capture_default_str();
  paperc->add_option("--seed", po.seed, "random seed")->capture_default_str();

  // ---- eval ----
  auto* evalc =
      app.add_subcommand("eval", "score filters on recordings with a reference orientation");
  EvalArgs ea;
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

  // ---- ablate ----
  auto* ablc = app.add_subcommand(
      "ablate", "score a filter with each of its features off in turn (Markdown table)");
  std::vector<std::string> abl_dirs;
  std::string abl_filter = "qkf";
  double abl_rate = 0;
  ablc->add_option("--data", abl_dirs, "directory of recordings (repeatable)")->required();
  ablc->add_option("--filter", abl_filter, "filter")->capture_default_str();
  ablc->add_option("--rate", abl_rate, "sample rate [Hz]: dt = 1/rate")->check(finiteIn(0.1, 1e5));

  // ---- filters ----
  auto* filters = app.add_subcommand("filters", "list the filters and their parameters");
  bool filters_markdown = false, filters_status = false;
  std::string filters_name;
  filters->add_option("NAME", filters_name, "one filter's parameters");
  filters->add_flag("--markdown", filters_markdown,
                    "the parameter tables as Markdown (docs/parameters.md)");
  filters->add_flag("--status", filters_status, "the bits of fuse's status column");

  CLI11_PARSE(app, argc, argv);
  try {
    if (*fuse) return runFuse(fa);
    if (*calc && !ca.live.empty()) return runCalibrateLive(ca);
    if (*calc && ca.session.empty())
      throw std::invalid_argument("calibrate: give a SESSION file (or, for mag, --live SOURCE)");
    if (*calc) return runCalibrate(ca);
    if (*streamc) return runStream(sa);
    if (*replayc) return runReplay(ra);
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
      std::cout << (filters_status     ? std::string(kStatusHelp) + "\n"
                    : filters_markdown ? filterMarkdown()
                                       : filterHelp(filters_name));
      return 0;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "azimuth: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
