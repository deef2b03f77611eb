// azimuth calibrate: the sensor calibrations (docs/calibration.md), from a session or live.
#include <cmath>
#include <cstdio>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "azimuth/calib/calibration_file.hpp"
#include "azimuth/calib/session_csv.hpp"
#include "azimuth/eval/noise_page.hpp"
#include "azimuth/io/axes.hpp"
#include "azimuth/io/csv.hpp"
#include "azimuth/io/imu_csv.hpp"
#include "azimuth/io/output.hpp"
#include "azimuth/io/units.hpp"
#include "azimuth/live/live_calibration.hpp"
#include "azimuth/live/source.hpp"
#include "cli_common.hpp"
#include "fuse_args.hpp"

namespace azimuth_cli {

namespace {
// ---- calibrate ----
struct CalibArgs {
  std::string sensor, session, out = "calibration.json", method = "auto", positions;
  std::string live, serve, columns;  ///< calibrate mag --live SOURCE
  std::string format = "c-header";   ///< calibrate export
  int baud = 115200;
  double min_coverage = 0.9, max_spread = 0.01;
  long live_min_samples = 300;
  std::string mag_unit;  ///< the magnetometer calibration's output unit: uT (default) or any
  Place place;
  double dip_deg = std::nan(""), field_uT = 0;
  std::size_t min_samples = 100;
  AxesArgs mount;                            ///< calibrate mount
  std::string calibration, time_unit = "s";  ///< calibrate apply and noise
  std::string page;                          ///< calibrate noise --page
};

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

// --method auto: error separation needs the turntable's encoder readings; a session without
// them (a sensor turned by hand) is fitted with the ellipsoid. Says which, and why. A method
// asked for that the session cannot feed is refused with the one that fits it.
std::string chooseMagMethod(const CalibArgs& a, const azimuth::calib::MagSession& s) {
  std::size_t with_encoders = 0;
  for (const auto& p : s.platform_deg) with_encoders += p.allFinite();
  if (a.method == "auto") {
    const char* m = with_encoders > 0 ? "error-separation" : "ellipsoid";
    std::printf("method: %s (auto: %s)\n", m,
                with_encoders > 0
                    ? "the session has the turntable's encoder readings, platform_*_deg"
                    : "no turntable encoder columns (platform_*_deg): a sensor turned by hand");
    return m;
  }
  if (a.method == "error-separation" && with_encoders == 0)
    throw std::invalid_argument(
        "calibrate mag --method error-separation needs a turntable: the session has no encoder "
        "readings (columns platform_yaw_deg, platform_pitch_deg, platform_roll_deg); a sensor "
        "turned by hand through every direction is fitted by --method ellipsoid (the default, "
        "auto, chooses it)");
  return a.method;
}

// What each fit prints: its coefficients in the paper's form and its quality figures.
void printMag(const azimuth::calib::MagCalibration& c, std::size_t samples) {
  namespace cb = azimuth::calib;
  const char* ax = "xyz";
  std::printf("magnetometer, %s method, %zu samples\n", cb::magMethodName(c.method), samples);
  const azimuth::Mat3<double> ang = c.model.axisAngles() * (180.0 / azimuth::kPi<double>);
  // The other fits than error separation print their values and quality figures only.
  const bool has_std = c.hasStandardErrors();
  std::printf("Table 1: angles between sensing axes and body axes [deg]\n");
  for (int i = 0; i < 3; ++i) {
    std::printf("  %c_m: %9.4f %9.4f %9.4f", ax[i], ang(i, 0), ang(i, 1), ang(i, 2));
    if (has_std) std::printf("   (direction std %.4f)", c.angle_std_deg(i, 0));
    std::printf("\n");
  }
  const char* unit = c.field_unit == "uT" ? "uT" : "H_e (Earth field)";
  for (int i = 0; i < 3; ++i) {
    if (has_std)
      std::printf("  k_%c = %.2f +- %.2f LSB per %s    b_%c = %.2f +- %.2f LSB\n", ax[i],
                  c.model.k(i), c.k_std(i), unit, ax[i], c.model.b(i), c.b_std(i));
    else
      std::printf("  k_%c = %.2f LSB per %s    b_%c = %.2f LSB\n", ax[i], c.model.k(i), unit, ax[i],
                  c.model.b(i));
  }
  if (has_std)
    std::printf("  dip %.3f deg\n", c.dip_deg);
  else
    std::printf("  (no standard errors: the %s fit does not give them; its quality is below)\n",
                cb::magMethodName(c.method));
  std::printf("quality: residual %.3f LSB, direction coverage %.2f, corrected |h| spread %.5f\n",
              c.residual_rms_lsb, c.coverage, c.norm_spread);
}

void printAccel(const azimuth::calib::AccelCalibration& c) {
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
  std::printf("quality: residual %.5f m/s^2, corrected |g| spread %.5f m/s^2\n", c.fit.residual_rms,
              c.norm_spread);
}

void printGyro(const azimuth::calib::GyroCalibration& c) {
  std::printf("gyroscope, %zu constant-rate runs; K of eq. 17 (eq. 14 layout, deg/s per LSB):\n",
              c.runs);
  for (int i = 0; i < 4; ++i)
    std::printf("  %12.7f %12.7f %12.7f\n", c.fit_dps.K(i, 0), c.fit_dps.K(i, 1),
                c.fit_dps.K(i, 2));
  std::printf("quality: residual %.4f deg/s\n", c.fit_dps.residual_rms);
}

azimuth::calib::AccelOptions accelOptionsFor(const CalibArgs& a, bool has_positions) {
  azimuth::calib::AccelOptions o;
  o.min_samples = a.min_samples;
  if (!a.positions.empty() && has_positions)
    throw std::invalid_argument("--positions orders an unlabelled session, but " + a.session +
                                " has a 'position' column: its labels are used; drop --positions");
  if (!a.positions.empty()) {
    o.order.clear();
    std::stringstream ss(a.positions);
    for (std::string p; std::getline(ss, p, ',');) o.order.push_back(p);
  }
  return o;
}

int runCalibrate(const CalibArgs& a) {
  namespace cb = azimuth::calib;
  azimuth::io::refuseSameFile({a.session}, a.out);
  azimuth::io::CsvReader csv(a.session);
  // An existing regular file is merged into; a device or a pipe (-o /dev/stdout) is only written.
  std::string doc = azimuth::io::writesAtomically(a.out) ? cb::readTextOrEmpty(a.out) : "";
  if (a.sensor == "mag") {
    const cb::MagOptions o = magOptionsFor(a);  // before the session is read: fails fast
    const cb::MagSession s = cb::readMagSession(csv);
    const auto c = cb::calibrateMag(s, cb::magMethodFromName(chooseMagMethod(a, s)), o);
    printMag(c, s.raw.size());
    doc = cb::withMagnetometer(doc, c);
  } else if (a.sensor == "accel") {
    bool has_positions = false;
    const cb::AccelSession s = cb::readAccelSession(csv, &has_positions);
    const auto c = cb::calibrateAccel(s, accelOptionsFor(a, has_positions));
    printAccel(c);
    doc = cb::withAccelerometer(doc, c);
  } else {
    const auto c = cb::calibrateGyro(cb::readGyroSession(csv));
    printGyro(c);
    doc = cb::withGyroscope(doc, c);
  }
  azimuth::io::writeFileAtomic(a.out, doc);
  std::printf("wrote %s\n", a.out.c_str());
  return 0;
}

// calibrate export CAL.json --format F [-o OUT]: to stdout unless -o is given.
int runCalibrateExport(const CalibArgs& a, bool out_given) {
  namespace cb = azimuth::calib;
  if (!a.live.empty()) throw std::invalid_argument("calibrate export reads a file, not --live");
  const auto file = cb::loadCalibrationFile(a.session);
  const std::string text = cb::exportCalibration(file.sensors, cb::exportFormatFromName(a.format),
                                                 a.session, file.noise);
  if (!out_given) {
    std::fwrite(text.data(), 1, text.size(), stdout);
    return 0;
  }
  azimuth::io::refuseSameFile({a.session}, a.out);
  azimuth::io::writeFileAtomic(a.out, text);
  std::fprintf(stderr, "calibrate export: %s -> %s (%s)\n", a.session.c_str(), a.out.c_str(),
               a.format.c_str());
  return 0;
}

// calibrate mount --mag-axes y,x,-z [-o CAL.json]: the mounting section of the calibration file.
int runCalibrateMount(const CalibArgs& a) {
  namespace cb = azimuth::calib;
  if (!a.session.empty())
    throw std::invalid_argument("calibrate mount takes no SESSION (" + a.session +
                                "): the axes come from --axes, --gyr-axes, --acc-axes, --mag-axes");
  if (!a.mount.given())
    throw std::invalid_argument(
        "calibrate mount: give the axes: --axes (the part's in the body frame), --gyr-axes, "
        "--acc-axes or --mag-axes (a sensor's in the part's), e.g. --mag-axes y,x,-z");
  azimuth::SensorCalibration<double> c;
  applyAxesOptions(a.mount, c, a.out);
  const std::string doc = cb::withMounting(cb::readTextOrEmpty(a.out), c);
  cb::parseCalibration(doc, a.out);  // what fuse will read back
  std::printf(
      "mounting (each sensor's axes in the body frame): gyroscope %s, accelerometer %s, "
      "magnetometer %s\n",
      azimuth::io::describeAxes(c.gyr_mount).c_str(),
      azimuth::io::describeAxes(c.acc_mount).c_str(),
      azimuth::io::describeAxes(c.mag_mount).c_str());
  azimuth::io::writeFileAtomic(a.out, doc);
  std::printf("wrote %s\n", a.out.c_str());
  return 0;
}

/// How apply and noise read a recording: --columns and --time-unit; the reference not read.
azimuth::io::ImuCsvOptions recordingOptions(const CalibArgs& a) {
  namespace io = azimuth::io;
  io::ImuCsvOptions o;
  o.read_reference = false;
  o.units.time = io::parseTimeUnit(a.time_unit);
  io::ColumnsOption columns = io::parseColumnsOption(a.columns, true);
  o.columns = std::move(columns.map);
  o.header = std::move(columns.order);
  return o;
}

// calibrate apply RAW.csv --calibration CAL.json [-o OUT.csv]: raw readings to SI, to stdout
// unless -o is given, in the layout fuse reads (t_s, gyr_*, acc_*, mag_*).
int runCalibrateApply(const CalibArgs& a, bool out_given) {
  namespace io = azimuth::io;
  if (a.calibration.empty())
    throw std::invalid_argument(
        "calibrate apply: give --calibration CAL.json (the models to apply)");
  const auto cal = azimuth::calib::loadCalibration(a.calibration);
  const std::string out_path = out_given ? a.out : "-";
  io::refuseSameFile({a.session, a.calibration}, out_path);
  io::ImuCsvReader in(a.session, recordingOptions(a));
  io::CsvWriter out(out_path);
  std::vector<std::string> header = {"t_s", "gyr_x", "gyr_y", "gyr_z", "acc_x", "acc_y", "acc_z"};
  const bool mag = in.hasMag();
  if (mag)
    for (const char* c : {"mag_x", "mag_y", "mag_z"}) header.push_back(c);
  out.writeHeader(header);
  io::ImuSample s;
  long rows = 0;
  while (in.next(s)) {
    cal.apply(s.gyr_b, s.acc_b, s.mag_b);
    out.fieldTime(s.t);
    for (const auto* v : {&s.gyr_b, &s.acc_b, &s.mag_b}) {
      if (v == &s.mag_b && !mag) break;
      for (int i = 0; i < 3; ++i) out.field((*v)(i), 10);
    }
    out.endRow();
    ++rows;
  }
  out.close();
  const auto what = [&](bool model, const char* sensor, const char* unit) {
    return std::string(sensor) + (model ? std::string(" calibrated to ") + unit : " as read");
  };
  std::fprintf(
      stderr, "calibrate apply: %ld rows, %s, %s%s%s%s -> %s\n", rows,
      what(cal.has_gyr, "gyroscope", "rad/s").c_str(),
      what(cal.has_acc, "accelerometer", "m/s^2").c_str(), mag ? ", " : "",
      mag ? what(cal.has_mag, "magnetometer", cal.mag_unit_any ? "Earth-field units" : "uT").c_str()
          : "",
      cal.has_mount ? "; the mounting applied" : "", out_path == "-" ? "stdout" : out_path.c_str());
  return 0;
}

/// A recording's samples through `cal` (raw -> SI), its columns and time unit from the options.
std::vector<azimuth::io::ImuSample> readCalibrated(const CalibArgs& a,
                                                   const azimuth::SensorCalibration<double>& cal,
                                                   bool& has_mag) {
  namespace io = azimuth::io;
  io::ImuCsvReader in(a.session, recordingOptions(a));
  std::vector<io::ImuSample> out;
  io::ImuSample s;
  while (in.next(s)) {
    cal.apply(s.gyr_b, s.acc_b, s.mag_b);
    out.push_back(s);
  }
  has_mag = in.hasMag();
  return out;
}

// calibrate noise REST.csv [--calibration CAL.json] [-o CAL.json] [--page noise.html].
int runCalibrateNoise(const CalibArgs& a) {
  namespace cb = azimuth::calib;
  const azimuth::SensorCalibration<double> cal = a.calibration.empty()
                                                     ? azimuth::SensorCalibration<double>()
                                                     : cb::loadCalibration(a.calibration);
  bool has_mag = false;
  const auto samples = readCalibrated(a, cal, has_mag);
  const auto nc = cb::calibrateNoise(samples, has_mag);
  std::printf("noise: %ld samples at %.5g Hz over %.1f s at rest%s\n", nc.samples, nc.rate_hz,
              nc.duration_s,
              a.calibration.empty() ? "" : (" (through " + a.calibration + ")").c_str());
  std::printf("  sensor axis  N (white density)  B (bias instability)  K (rate random walk)\n");
  for (const auto& x : nc.axes) {
    const char* u = x.sensor == "gyr" ? "rad/s" : x.sensor == "acc" ? "m/s^2" : "unit";
    std::printf("  %-6s %-4c %10.4g %s/sqrt(Hz) %10.4g %s %10.4g %s/sqrt(s)\n", x.sensor.c_str(),
                'x' + x.axis, x.fit.white, u, x.fit.instability, u, x.fit.rate_random_walk, u);
  }
  std::printf("the default filter's parameters for this sensor:");
  for (const auto& [k, v] : nc.filter_params) std::printf(" %s=%.4g", k.c_str(), v);
  if (nc.filter_params.size() < 4)
    std::printf(" (no rate random walk shows in %.0f s: bias_drift_deg keeps its default)",
                nc.duration_s);
  std::printf("\n");
  const std::string doc = cb::withNoise(cb::readTextOrEmpty(a.out), nc);
  cb::parseCalibration(doc, a.out);
  azimuth::io::writeFileAtomic(a.out, doc);
  std::printf("wrote %s (fuse --calibration %s uses them)\n", a.out.c_str(), a.out.c_str());
  if (!a.page.empty()) {
    azimuth::io::writeFileAtomic(a.page, azimuth::eval::noisePage(nc, a.session));
    std::printf("wrote %s\n", a.page.c_str());
  }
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
  azimuth::io::ColumnsOption columns = azimuth::io::parseColumnsOption(a.columns, true);
  o.input.columns = std::move(columns.map);
  o.header = std::move(columns.order);
  lv::installStopHandlers();
  std::fprintf(stderr,
               "calibrate: reading %s; turn the sensor slowly through every direction (Ctrl-C "
               "stops and writes what was fitted)\n",
               o.source.describe().c_str());
  const auto sum = lv::runLiveMagCalibration(o, stderr);
  return sum.samples > 0 ? 0 : 1;
}
/// calibrate mag --live SOURCE and its options.
void addLiveOptions(CLI::App* calc, CalibArgs& ca) {
  calc->add_option("--live", ca.live,
                   "mag: calibrate from a live SOURCE (device, tcp://HOST:PORT or -) while the "
                   "sensor is turned");
  calc->add_option("--serve", ca.serve, "--live: show coverage and fit on a page at [HOST:]PORT");
  calc->add_option("--baud", ca.baud, "--live: serial baud rate")->capture_default_str();
  calc->add_option("--columns", ca.columns,
                   "--live and apply: NAME=HEADER,... or the columns in order");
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
}
}  // namespace

Command addCalibrate(CLI::App& app) {
  auto args = std::make_shared<CalibArgs>();
  CalibArgs& ca = *args;
  // ---- calibrate ----
  auto* calc = app.add_subcommand("calibrate", "fit sensor calibrations from a session recording");
  calc->add_option("SENSOR", ca.sensor,
                   "mag, accel or gyro (fit), noise (Allan deviation of a recording at rest: the "
                   "filter's noise parameters), mount (record how the sensors' axes lie, "
                   "--axes / --mag-axes ...), apply (raw readings to SI with --calibration), or "
                   "export (write a calibration file for firmware or other tools)")
      ->required()
      ->check(CLI::IsMember({"mag", "accel", "gyro", "noise", "mount", "apply", "export"}));
  calc->add_option(
      "SESSION", ca.session,
      "session CSV (layouts in docs/calibration.md); for export, the calibration JSON; for "
      "apply, the raw recording");
  calc->add_option("--calibration", ca.calibration,
                   "apply and noise: the calibration JSON whose models (and mounting) to apply "
                   "to the raw readings");
  calc->add_option("--page", ca.page, "noise: an HTML page of the Allan deviations and the fits");
  calc->add_option("--time-unit", ca.time_unit,
                   "apply and noise: unit of the time column (written as t_s)")
      ->check(CLI::IsMember({"s", "ms", "us", "ns"}))
      ->capture_default_str();
  calc->add_option("--format", ca.format,
                   "export: c-header (az_calibration for include/azimuth/azimuth.h), matlab, json")
      ->check(CLI::IsMember({"c-header", "matlab", "json"}))
      ->capture_default_str();
  addLiveOptions(calc, ca);
  calc->add_option("-o,--output", ca.out, "calibration JSON (added to when it exists)")
      ->capture_default_str();
  calc->add_option("--method", ca.method,
                   "magnetometer method: auto (error-separation when the session has the "
                   "turntable's encoder columns platform_*_deg, else ellipsoid: a sensor turned "
                   "by hand), error-separation, ellipsoid, traditional")
      ->check(CLI::IsMember({"auto", "error-separation", "ellipsoid", "traditional"}))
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

  addAxesOptions(calc, ca.mount);

  return {calc, [args, calc] {
            const CalibArgs& a = *args;
            if (a.sensor == "mount") return runCalibrateMount(a);
            if (a.mount.given())
              throw std::invalid_argument(
                  "--axes and the --*-axes options are for calibrate mount: a fit is made in "
                  "the sensor's own axes; record how they lie with azimuth calibrate mount "
                  "--mag-axes ... -o " +
                  a.out);
            if (!a.live.empty()) return runCalibrateLive(a);
            if (a.session.empty())
              throw std::invalid_argument(
                  a.sensor == "export"  ? "calibrate export: give the calibration JSON to export"
                  : a.sensor == "apply" ? "calibrate apply: give the raw recording (CSV) to apply "
                                          "--calibration to"
                                        : "calibrate: give a SESSION file (or, for mag, --live "
                                          "SOURCE)");
            if (a.sensor == "export") return runCalibrateExport(a, calc->count("--output") > 0);
            if (a.sensor == "apply") return runCalibrateApply(a, calc->count("--output") > 0);
            if (a.sensor == "noise") return runCalibrateNoise(a);
            return runCalibrate(a);
          }};
}

}  // namespace azimuth_cli
