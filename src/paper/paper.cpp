#include "azimuth/paper/paper.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <ostream>
#include <sstream>

#include "azimuth/calib/fits.hpp"
#include "azimuth/core/models/attitude.hpp"
#include "azimuth/eval/html.hpp"
#include "azimuth/eval/plot.hpp"
#include "azimuth/paper/sessions.hpp"
#include "azimuth/paper/values.hpp"
#include "azimuth/run/any_filter.hpp"
#include "azimuth/run/offline.hpp"
#include "azimuth/sim/simulator.hpp"

namespace azimuth::paper_report {

namespace fs = std::filesystem;
using V = Vec3<double>;

namespace {
std::string f(const char* fmt, double v) {
  char b[64];
  std::snprintf(b, sizeof(b), fmt, v);
  return b;
}

// Everything the report says goes to the console as text and to the page as HTML: paragraphs,
// tables (HtmlTable, rendered as aligned text on the console) and figures.
struct Report {
  std::ostream& os;
  eval::HtmlPage page;
  void section(const std::string& s) {
    os << "\n" << s << "\n";
    page.h2(s);
  }
  void paragraph(const std::string& s) {
    os << s << "\n";
    page.paragraph(s);
  }
  void table(const eval::HtmlTable& t) {
    os << "\n" << t.caption << "\n";
    std::vector<std::size_t> w(t.header.size(), 0);
    for (std::size_t j = 0; j < t.header.size(); ++j) w[j] = t.header[j].size();
    for (const auto& row : t.rows)
      for (std::size_t j = 0; j < row.size() && j < w.size(); ++j)
        w[j] = std::max(w[j], row[j].text.size());
    const auto line = [&](const std::vector<std::string>& cells) {
      std::string l = " ";
      for (std::size_t j = 0; j < cells.size() && j < w.size(); ++j)
        l += " " + cells[j] + std::string(w[j] - cells[j].size() + 1, ' ');
      while (!l.empty() && l.back() == ' ') l.pop_back();
      os << l << "\n";
    };
    line(t.header);
    for (const auto& row : t.rows) {
      std::vector<std::string> cells;
      for (const auto& c : row) cells.push_back(c.text);
      line(cells);
    }
    if (!t.note.empty()) os << "  " << t.note << "\n";
    page.raw(eval::toHtml(t));
  }
  void figure(const std::string& caption, const std::vector<std::string>& images,
              const std::string& note = "") {
    os << caption << " (" << images.size() << (images.size() == 1 ? " plot)" : " plots)") << "\n";
    page.raw(eval::figureHtml(caption, images, note));
  }
};

eval::HtmlCell num(const char* fmt, double v, bool reference = false) {
  return {f(fmt, v), false, true, reference};
}
eval::HtmlCell text(const std::string& s) {
  return {s, false, false, false};
}

// Table 4 / Fig. 2: heading by eqs. 1-2 from the calibrated magnetometer, with the tilt of the
// calibrated accelerometer (eqs. 9-10), each held 1 s (averaged), over 24 headings.
std::vector<double> headingErrors(const LinearSensorModel<double>& mag,
                                  const LinearSensorModel<double>& acc, const sim::SensorConfig& s,
                                  const sim::EarthField& field, double pitch_deg, double roll_deg,
                                  std::vector<double>* headings) {
  std::vector<double> err;
  for (int h = 0; h < 24; ++h) {
    const double yaw = deg2rad(15.0 * h);
    sim::SensorConfig sh = s;
    sh.seed = s.seed * 1000 + static_cast<unsigned>(h);
    const auto xs = sim::simulate(
        sim::staticPose(quatFromEuler(yaw, deg2rad(pitch_deg), deg2rad(roll_deg))), 1.0, sh, field);
    V m = V::Zero(), a = V::Zero();
    for (const auto& x : xs) {
      m += mag.apply(x.mag_raw);
      a += acc.apply(x.acc_raw);
    }
    const Tilt<double> t = tiltFromAccel(a);
    const double psi = magneticHeading(m, t.pitch, t.roll);
    err.push_back(rad2deg(wrapPi(psi - yaw)));
    if (headings) headings->push_back(15.0 * h);
  }
  return err;
}

double maxAbs(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m = std::max(m, std::fabs(x));
  return m;
}

struct ModeResult {
  double yaw = 0, pitch = 0, roll = 0;  // max abs errors [deg]
  double yaw_settled = 0;               // max abs yaw error after the first second [deg]
};
constexpr double kSettleTime = 1.0;  ///< [s] the start a filter's first measurements settle in

// The paper's modes in the order of its Table 5 (static, pitch-dynamic, roll-dynamic). Its Fig. 3
// is the static mode, Fig. 4 the roll-dynamic, Fig. 5 the pitch-dynamic: the page shows the
// figures in the paper's order and the tables in Table 5's.
struct Mode {
  std::string scenario, title, fig, paper_fig;
};
const std::vector<Mode> kModes = {{"mode1-static", "Mode 1 (static)", "fig3", "Fig. 3"},
                                  {"mode2b-pitch", "Mode 2(b) (pitch dynamic)", "fig5", "Fig. 5"},
                                  {"mode2a-roll", "Mode 2(a) (roll dynamic)", "fig4", "Fig. 4"}};
/// Table 5 as printed: maximum yaw error [deg] of the q-KF, EKF and CF in each mode.
constexpr double kPaperTable5[3][3] = {{0.1, 0.2, 0.8}, {2.5, 3.2, 3.8}, {2.8, 3.6, 3.9}};

/// Each angle of one mode over time, of the reference and of each estimate, and its error [deg].
struct ModeTraces {
  std::vector<double> t;
  std::map<std::string, std::array<std::vector<double>, 3>> angle, error;  // yaw, pitch, roll
  void push(const std::string& who, const EulerZYX<double>& e, const EulerZYX<double>& et) {
    angle[who][0].push_back(rad2deg(wrapTwoPi(e.yaw)));
    angle[who][1].push_back(rad2deg(e.pitch));
    angle[who][2].push_back(rad2deg(e.roll));
    error[who][0].push_back(rad2deg(wrapPi(e.yaw - et.yaw)));
    error[who][1].push_back(rad2deg(e.pitch - et.pitch));
    error[who][2].push_back(rad2deg(wrapPi(e.roll - et.roll)));
  }
};

// The reproduction, one method per step of the page, in the page's order.
class PaperReport {
 public:
  PaperReport(const Options& o, std::ostream& os) : o_(o), os_(os), r_{os, {}} {}
  int run();

 private:
  void introduction();
  void magnetometerFits();
  void table1();
  void table1Sensitivities();
  void figure1();
  void accelerometer();
  void gyroscope();
  void table4();
  void figure2();
  void fusionSetup();
  /// The gyro calibration's standard error of the bias, the largest of the three axes [deg/s].
  double gyrBiasSigmaDeg() const { return gyr_.fit_dps.K_std.row(3).maxCoeff(); }
  ModeTraces runMode(std::size_t mi);
  void modeFigure(std::size_t mi, ModeTraces& tr);
  void table5();
  std::string qkfNote();
  void attitudeTable();
  void summary();

  const Options& o_;
  std::ostream& os_;
  Report r_;
  nlohmann::json shown_;  // one figure of each table as the page shows it (summary.json)
  const sim::EarthField field_;
  sim::SensorConfig sensors_;
  calib::MagCalibration sep_, ell_, tra_;
  calib::AccelCalibration acc_;
  calib::GyroCalibration gyr_;
  SensorCalibration<double> cal_;
  std::vector<std::pair<std::string, std::map<std::string, double>>> filters_;
  std::map<std::string, std::string> pretty_;
  std::map<std::string, const char*> colors_;
  std::vector<Mode> modes_ = kModes;
  std::map<std::string, std::vector<ModeResult>> results_;
  std::vector<ModeResult> measured_;
};

}  // namespace

int PaperReport::run() {
  fs::create_directories(fs::path(o_.out_dir) / "plots");
  r_.page.title = "Chu et al. 2017, reproduced on the simulator";
  os_ << r_.page.title << "\n";
  sensors_ = paper::sensors(field_);
  sensors_.seed = o_.seed;
  introduction();
  // ---- Section 3: calibration ----
  magnetometerFits();
  table1();
  table1Sensitivities();
  figure1();
  accelerometer();
  gyroscope();
  // ---- Table 4 / Fig. 2 ----
  table4();
  figure2();
  // ---- Section 5: the fusion modes ----
  fusionSetup();
  std::vector<ModeTraces> traces;
  for (std::size_t mi = 0; mi < modes_.size(); ++mi) traces.push_back(runMode(mi));
  // The figures in the paper's order (Fig. 3 static, Fig. 4 roll, Fig. 5 pitch dynamic); Table 5
  // keeps its own (static, pitch, roll).
  std::vector<std::size_t> order(modes_.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return modes_[a].paper_fig < modes_[b].paper_fig;
  });
  for (std::size_t mi : order) modeFigure(mi, traces[mi]);
  table5();
  attitudeTable();
  summary();
  return 0;
}

void PaperReport::introduction() {
  r_.paragraph(
      "Chu et al., \"Magnetic Orientation System Based on Magnetometer, Accelerometer and "
      "Gyroscope\", CAAI Trans. Intell. Technol. 2017: its calibrations (section 3), heading "
      "accuracy (Table 4) and fusion modes (section 5) rerun on Azimuth's simulator of the sensors "
      "and the 3-D rotation platform (seed " +
      std::to_string(o_.seed) +
      "). The simulated sensors "
      "carry the paper's calibration results as their true errors; noise per sample: gyro " +
      f("%.3f", rad2deg(sensors_.gyr_noise)) + " deg/s, accelerometer " +
      f("%.3f", sensors_.acc_noise) + " m/s^2, magnetometer " + f("%.3f", sensors_.mag_noise) +
      " uT; " + f("%.0f", sensors_.rate_hz) + " Hz, quantised to LSB; field " +
      f("%.0f", field_.magnitude_uT) + " uT, dip " + f("%.0f", field_.dip_deg) +
      " deg. Columns marked 'paper' hold the paper's printed values; every other figure is "
      "computed now.");
}

void PaperReport::magnetometerFits() {
  const auto mag_sc = sim::runScenario("mag-turntable", sensors_, field_);
  const auto session = paper::magSession(mag_sc.samples);
  sep_ = calib::calibrateMag(session, calib::MagMethod::kErrorSeparation);
  // The platform-free methods get their own session: free rotation through all directions.
  const auto free_session =
      paper::magSession(sim::runScenario("mag-free-rotation", sensors_, field_).samples);
  ell_ = calib::calibrateMag(free_session, calib::MagMethod::kEllipsoid);
  tra_ = calib::calibrateMag(free_session, calib::MagMethod::kTraditional);
}

void PaperReport::table1() {
  const MagErrorModel<double> truth = paper::magnetometer();
  const char* ax = "xyz";
  r_.section("Magnetometer calibration by error separation (eqs. 6-7)");
  const Mat3<double> ang = sep_.model.axisAngles() * (180.0 / kPi<double>);
  const Mat3<double> ang_t = truth.axisAngles() * (180.0 / kPi<double>);
  const Mat3<double> ang_p = paper::table1AnglesDeg();
  {
    eval::HtmlTable t;
    t.caption = "Table 1: angles between the sensing axes and the body axes [deg]";
    t.header = {"angle", "fitted", "std", "simulated truth", "paper"};
    double worst = 0, worst_sigmas = 0, worst_printed = 0;
    std::string printed_at;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        t.rows.push_back({text(std::string("angle(") + ax[i] + "_m, " + ax[j] + "_b)"),
                          num("%.4f", ang(i, j)), num("%.4f", sep_.angle_std_deg(i, j)),
                          num("%.4f", ang_t(i, j)), num("%.4f", ang_p(i, j), true)});
        const double d = std::fabs(ang(i, j) - ang_t(i, j));
        worst = std::max(worst, d);
        worst_sigmas = std::max(worst_sigmas, d / sep_.angle_std_deg(i, j));
        const double dp = std::fabs(ang_t(i, j) - ang_p(i, j));
        if (dp > worst_printed) {
          worst_printed = dp;
          printed_at = std::string(1, ax[i]) + "_m, " + ax[j] + "_b";
        }
      }
    shown_["table1_angle_xx"] = f("%.4f", ang(0, 0));
    t.note = "The fit recovers the simulated axis angles to " + f("%.4f", worst) +
             " deg at most (" + f("%.1f", worst_sigmas) +
             " of its own standard deviations). The simulated truth is the paper's printed angles "
             "with each row normalised to a unit direction; where the printed rows are not unit "
             "vectors the two differ, by up to " +
             f("%.2f", worst_printed) + " deg at (" + printed_at +
             "): a printed angle that cannot belong to a unit sensing axis together "
             "with the other two of its row (a typo of the extracted text, or of the paper).";
    r_.table(t);
  }
}

void PaperReport::table1Sensitivities() {
  const MagErrorModel<double> truth = paper::magnetometer();
  const char* ax = "xyz";
  {
    eval::HtmlTable t;
    t.caption = "Table 1 (continued): sensitivity k_m [LSB per H_e] and bias b_m [LSB]";
    t.header = {"axis", "k fitted", "k paper", "b fitted", "b paper"};
    double dk = 0, db = 0;
    for (int i = 0; i < 3; ++i) {
      t.rows.push_back({text(std::string(1, ax[i]) + "_m"), num("%.2f", sep_.model.k(i)),
                        num("%.2f", truth.k(i), true), num("%.2f", sep_.model.b(i)),
                        num("%.2f", truth.b(i), true)});
      dk = std::max(dk, std::fabs(sep_.model.k(i) - truth.k(i)));
      db = std::max(db, std::fabs(sep_.model.b(i) - truth.b(i)));
    }
    shown_["table1_k_x"] = f("%.2f", sep_.model.k(0));
    t.note = "Sensitivities agree with the paper's to " + f("%.2f", dk) +
             " LSB per H_e and biases to " + f("%.2f", db) + " LSB; the fit estimates the dip as " +
             f("%.3f", sep_.dip_deg) + " deg (simulated " + f("%.1f", field_.dip_deg) +
             "), with a residual of " + f("%.2f", sep_.residual_rms_lsb) +
             " LSB, direction coverage " + f("%.2f", sep_.coverage) +
             " and a corrected field norm spread of " + f("%.5f", sep_.norm_spread) + ".";
    r_.table(t);
  }
}

void PaperReport::figure1() {
  const char* ax = "xyz";
  {  // Fig. 1 data and plot: raw points as markers, the fit as a line.
    std::ostringstream c;
    c << "axis,field_he,raw_lsb,fitted_lsb\n";
    eval::LineChart ch{"Fig. 1: magnetometer outputs vs the field along each sensing axis",
                       "field along axis [H_e]",
                       "output [LSB]",
                       {},
                       900,
                       400};
    for (int i = 0; i < 3; ++i) {
      eval::Series fit{std::string(1, ax[i]) + "_m fitted", {}, {}, "", false};
      eval::Series raw{std::string(1, ax[i]) + "_m raw", {}, {}, "", false, true};
      std::vector<std::pair<double, std::pair<double, double>>> pts;
      for (const auto& p : sep_.curves)
        if (p.axis == i) {
          c << ax[i] << "," << p.field << "," << p.raw << "," << p.fitted << "\n";
          pts.push_back({p.field, {p.raw, p.fitted}});
        }
      std::sort(pts.begin(), pts.end());
      for (const auto& [x, y] : pts) {
        fit.x.push_back(x);
        fit.y.push_back(y.second);
        raw.x.push_back(x);
        raw.y.push_back(y.first);
      }
      ch.series.push_back(fit);
      ch.series.push_back(raw);
    }
    eval::writeFile((fs::path(o_.out_dir) / "fig1_characteristic_curves.csv").string(), c.str());
    eval::writeFile((fs::path(o_.out_dir) / "plots/fig1.svg").string(), eval::toSvg(ch));
    r_.figure(
        "Fig. 1: characteristic curves of the three magnetometer axes", {"plots/fig1.svg"},
        "Each axis's raw output (markers) against the field along it on the turntable "
        "session, with the fitted line k_m h + b_m: the straight lines of the paper's Fig. 1. "
        "Data: fig1_characteristic_curves.csv.");
  }
}

void PaperReport::accelerometer() {
  const auto acc_sc = sim::runScenario("accel-six-position", sensors_, field_);
  acc_ = calib::calibrateAccel(paper::accelSession(acc_sc.samples));
  // Back to the paper's units: A^b = diag(1, -1, -1) f_b / g.
  const Mat3<double> S =
      Mat3<double>(Vec3<double>(1.0, -1.0, -1.0).asDiagonal()) / kStandardGravity<double>;
  const Mat3<double> A = S * acc_.fit.model.M;
  const V A0 = S * acc_.fit.model.o;
  const auto t3 = paper::accelerometerTable3();
  r_.section("Accelerometer calibration, six positions (eq. 8)");
  {
    eval::HtmlTable t;
    t.caption = "Table 3: accelerometer coefficients (A^b = A raw + A0, g units, Table 2 signs)";
    t.header = {"coefficient", "fitted", "paper"};
    double dm = 0, dz = 0;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        t.rows.push_back({text("A" + std::to_string(i + 1) + std::to_string(j + 1)),
                          num("%.7f", A(i, j)), num("%.7f", t3.M(i, j), true)});
        dm = std::max(dm, std::fabs(A(i, j) - t3.M(i, j)));
      }
    for (int i = 0; i < 3; ++i) {
      t.rows.push_back({text("A" + std::to_string(i + 1) + "0"), num("%.7f", A0(i)),
                        num("%.7f", t3.o(i), true)});
      dz = std::max(dz, std::fabs(A0(i) - t3.o(i)));
    }
    shown_["table3_A10"] = f("%.7f", A0(0));
    t.note =
        "The 12 coefficients of the six-position least squares: the matrix agrees with the "
        "paper's to " +
        f("%.1e", dm) + " and the offsets to " + f("%.1e", dz) + " g (" + f("%.2f", dz * 1000.0) +
        " mg, the quantisation and noise of the simulated sensor). Residual " +
        f("%.4f", acc_.fit.residual_rms) + " m/s^2; the corrected |g| spreads by " +
        f("%.4f", acc_.norm_spread) + " m/s^2 over the six positions.";
    r_.table(t);
  }
}

void PaperReport::gyroscope() {
  const auto gyr_sc = sim::runScenario("gyro-rates", sensors_, field_);
  gyr_ = calib::calibrateGyro(paper::gyroSession(gyr_sc.samples));
  const auto e17 = paper::gyroscopeEq17();
  r_.section("Gyroscope calibration, three positions at six rates (eqs. 12-17)");
  {
    eval::HtmlTable t;
    t.caption = "Eq. 17: gyroscope coefficients K (eq. 14 layout, deg/s)";
    t.header = {"row",     "column x fitted", "x paper", "column y fitted",
                "y paper", "column z fitted", "z paper"};
    double dk = 0, d0 = 0;
    for (int i = 0; i < 4; ++i) {
      std::vector<eval::HtmlCell> row{text(i < 3 ? "K" + std::to_string(i + 1) : "K0 (bias)")};
      for (int j = 0; j < 3; ++j) {
        const double p = i < 3 ? e17.M(j, i) : e17.o(j);
        row.push_back(num("%.7f", gyr_.fit_dps.K(i, j)));
        row.push_back(num("%.7f", p, true));
        (i < 3 ? dk : d0) = std::max(i < 3 ? dk : d0, std::fabs(gyr_.fit_dps.K(i, j) - p));
      }
      t.rows.push_back(row);
    }
    shown_["eq17_K0_x"] = f("%.7f", gyr_.fit_dps.K(3, 0));
    t.note =
        "Three positions at +-20, +-100 and +-300 deg/s: the scale and cross-axis terms agree "
        "with eq. 17 to " +
        f("%.1e", dk) + " and the biases to " + f("%.4f", d0) +
        " deg/s, within what 0.05 deg/s of noise per sample allows.";
    r_.table(t);
  }
}

void PaperReport::table4() {
  r_.section("Heading accuracy of three magnetometer calibrations (eqs. 1-2, 9-10)");
  {
    eval::HtmlTable t;
    t.caption = "Table 4: maximum heading error over 24 headings [deg]";
    t.header = {"attitude", "error separation", "paper", "ellipsoid",
                "paper",    "traditional",      "paper"};
    const double paper4[3][3] = {{0.2, 0.4, 0.8}, {0.3, 0.8, 1.0}, {0.4, 1.2, 1.6}};
    const std::pair<double, double> att4[3] = {{0, 0}, {-30, -30}, {-60, 60}};
    bool ranked = true;
    double es_max = 0;
    for (int k = 0; k < 3; ++k) {
      const auto [p, rl] = att4[k];
      const double es =
          maxAbs(headingErrors(sep_.linear, acc_.fit.model, sensors_, field_, p, rl, nullptr));
      const double el =
          maxAbs(headingErrors(ell_.linear, acc_.fit.model, sensors_, field_, p, rl, nullptr));
      const double tr =
          maxAbs(headingErrors(tra_.linear, acc_.fit.model, sensors_, field_, p, rl, nullptr));
      ranked = ranked && es < el && es < tr;
      es_max = std::max(es_max, es);
      std::vector<eval::HtmlCell> row{text("pitch " + f("%.0f", p) + ", roll " + f("%.0f", rl)),
                                      num("%.2f", es),
                                      num("%.1f", paper4[k][0], true),
                                      num("%.2f", el),
                                      num("%.1f", paper4[k][1], true),
                                      num("%.2f", tr),
                                      num("%.1f", paper4[k][2], true)};
      // The best of our three methods in this row.
      const int best = es <= el && es <= tr ? 1 : (el <= tr ? 3 : 5);
      row[static_cast<std::size_t>(best)].best = true;
      t.rows.push_back(row);
    }
    shown_["table4_error_separation_level"] = t.rows[0][1].text;
    t.note = std::string(
                 "Heading by eqs. 1-2 with the calibrated accelerometer's tilt (1 s "
                 "averages); error separation fitted on the turntable session, ellipsoid "
                 "and traditional on 60 s of free rotation. ") +
             (ranked ? "The paper's ranking holds: error separation is the most accurate at "
                       "every attitude. "
                     : "The paper's ranking does not hold at every attitude here. ") +
             "Its errors (at most " + f("%.2f", es_max) +
             " deg) are smaller than the paper's 0.2-0.4 deg because the simulated magnetometer "
             "has exactly the errors the model of eq. 6 describes and the turntable's angles are "
             "exact; a real sensor adds unmodelled errors and platform misalignment. The "
             "ellipsoid and traditional fits cannot separate the axis misalignment from a "
             "rotation of the sensor, which leaves degree-sized errors.";
    r_.table(t);
  }
}

void PaperReport::figure2() {
  {
    eval::LineChart ch{"Fig. 2: heading errors after error-separation calibration",
                       "platform heading [deg]",
                       "heading error [deg]",
                       {},
                       900,
                       380};
    for (auto [p, rl] : std::vector<std::pair<double, double>>{
             {0, 0}, {30, 30}, {30, -30}, {-30, 30}, {-60, 60}, {60, -60}, {-60, -60}}) {
      eval::Series sr{"pitch " + f("%.0f", p) + ", roll " + f("%.0f", rl), {}, {}, "", false};
      sr.y = headingErrors(sep_.linear, acc_.fit.model, sensors_, field_, p, rl, &sr.x);
      ch.series.push_back(sr);
    }
    eval::writeFile((fs::path(o_.out_dir) / "plots/fig2.svg").string(), eval::toSvg(ch));
    r_.figure("Fig. 2: heading errors after the error-separation calibration", {"plots/fig2.svg"},
              "Heading error over the 24 platform headings at seven attitudes, as in the paper's "
              "Fig. 2.");
  }
}

void PaperReport::fusionSetup() {
  cal_.has_gyr = cal_.has_acc = cal_.has_mag = true;
  cal_.gyr = gyr_.fit.model;
  cal_.acc = acc_.fit.model;
  cal_.mag = sep_.linear;  // H_e units: the filters' mag noise is rescaled below
  const double mag_noise_he = sensors_.mag_noise / field_.magnitude_uT;
  // qkf is told what the calibration leaves of the gyro, as the paper's filters are told its
  // noise: the white density, and the bias's standard error from the fit of eqs. 14-17 (its
  // default, 0.5 deg/s, is the turn-on bias of an uncalibrated gyro; the paper's q-KF and EKF
  // take the calibrated bias as exact).
  const std::map<std::string, double> qkf_params = {
      {"gyr_noise_deg", rad2deg(sensors_.gyr_noise) / std::sqrt(sensors_.rate_hz)},
      {"bias_sigma_deg", gyrBiasSigmaDeg()}};
  filters_ = {
      {"qkf-paper",
       {{"gyr_noise", sensors_.gyr_noise}, {"acc_noise", 0.2}, {"mag_noise", 10 * mag_noise_he}}},
      {"ekf",
       {{"gyr_noise", sensors_.gyr_noise}, {"acc_noise", 0.2}, {"mag_noise", 10 * mag_noise_he}}},
      {"cf", {}},
      {"qkf", qkf_params},
      {"qkf-offline", qkf_params},
  };
  pretty_ = {{"qkf-paper", "q-KF (paper)"},
             {"ekf", "EKF"},
             {"cf", "CF"},
             {"qkf", "qkf (Azimuth default)"},
             {"qkf-offline", "qkf-offline (smoothed)"}};
  colors_ = {{"qkf-paper", "#2ca02c"},
             {"ekf", "#d62728"},
             {"cf", "#ff7f0e"},
             {"qkf", "#9467bd"},
             {"qkf-offline", "#8c564b"}};
  r_.section("Fusion: the three modes (section 5)");
  r_.paragraph(
      "Each mode runs 60 s at 100 Hz through the calibrations fitted above; errors are against "
      "the simulated truth. Filter parameters: q-KF (paper) and EKF with gyr_noise the simulated " +
      f("%.4f", sensors_.gyr_noise) +
      " rad/s, acc_noise 0.2 m/s^2 (noise plus the hand's accelerations) and mag_noise 10x the "
      "simulated; qkf (Azimuth's default filter) with the gyro density of the simulated noise, "
      "bias_sigma_deg " +
      f("%.4f", gyrBiasSigmaDeg()) +
      " deg/s (the standard error of the gyro calibration's bias, eq. 17: the bias the "
      "calibration leaves) and its other defaults, and the same smoothed over the whole run "
      "(qkf-offline, "
      "docs/offline.md); CF at its defaults. 'Measured' is the attitude from the accelerometer "
      "and magnetometer alone (eqs. 9, 10, 1, 2).");
}

ModeTraces PaperReport::runMode(std::size_t mi) {
  const auto sc = sim::runScenario(modes_[mi].scenario, sensors_, field_);
  // Measured: acc + mag alone (eqs. 9, 10, 1, 2).
  ModeResult mres;
  ModeTraces tr;
  auto& t = tr.t;
  const auto push = [&tr](const std::string& who, const EulerZYX<double>& e,
                          const EulerZYX<double>& et) { tr.push(who, e, et); };
  for (const auto& x : sc.samples) {
    V g = x.gyr_raw, a = x.acc_raw, m = x.mag_raw;
    cal_.apply(g, a, m);
    Quaternion<double> z;
    attitudeFromAccMag(a, m, 0.0, z);
    const auto ez = eulerFromQuat(z), et = eulerFromQuat(x.q_nb);
    mres.yaw = std::max(mres.yaw, std::fabs(rad2deg(wrapPi(ez.yaw - et.yaw))));
    mres.pitch = std::max(mres.pitch, std::fabs(rad2deg(ez.pitch - et.pitch)));
    mres.roll = std::max(mres.roll, std::fabs(rad2deg(wrapPi(ez.roll - et.roll))));
    t.push_back(x.t);
    push("reference", et, et);
    push("measured", ez, et);
  }
  measured_.push_back(mres);
  for (const auto& [name, params] : filters_) {
    auto flt = run::makeFilter(name, params);
    ModeResult res;
    // The smoothed filter takes the whole run first (the calibration applied by the Smoother).
    std::vector<Quaternion<double>> smoothed;
    if (flt->offline()) {
      run::FuseOptions fo;
      fo.calibration = cal_;
      fo.rate_hz = sensors_.rate_hz;
      run::Smoother sm(*flt, fo);
      io::ImuSample s;
      for (const auto& x : sc.samples) {
        s.t = x.t;
        s.gyr_b = x.gyr_raw;
        s.acc_b = x.acc_raw;
        s.mag_b = x.mag_raw;
        sm.add(s);
      }
      sm.run([&](std::size_t, const run::FusedRow& r) { smoothed.push_back(r.q_nb); });
    }
    for (size_t k = 0; k < sc.samples.size(); ++k) {
      const auto& x = sc.samples[k];
      if (!flt->offline()) {
        V g = x.gyr_raw, a = x.acc_raw, m = x.mag_raw;
        cal_.apply(g, a, m);
        flt->update(g, a, m, k == 0 ? 0.0 : 1.0 / sensors_.rate_hz);
      }
      const Quaternion<double> q = flt->offline() ? smoothed[k] : flt->quaternion();
      const auto e = eulerFromQuat(q), et = eulerFromQuat(x.q_nb);
      res.yaw = std::max(res.yaw, std::fabs(rad2deg(wrapPi(e.yaw - et.yaw))));
      if (x.t >= kSettleTime)
        res.yaw_settled = std::max(res.yaw_settled, std::fabs(rad2deg(wrapPi(e.yaw - et.yaw))));
      res.pitch = std::max(res.pitch, std::fabs(rad2deg(e.pitch - et.pitch)));
      res.roll = std::max(res.roll, std::fabs(rad2deg(wrapPi(e.roll - et.roll))));
      push(name, e, et);
    }
    results_[name].push_back(res);
  }
  return tr;
}

void PaperReport::modeFigure(std::size_t mi, ModeTraces& tr) {
  // Figs. 3-5: each angle of every filter beside the reference, and its error (estimate minus
  // reference) beside it, so that a fraction of a degree shows on a swing of tens of degrees.
  std::vector<std::string> images;
  const char* labels[3] = {"yaw", "pitch", "roll"};
  for (int k = 0; k < 3; ++k) {
    const std::string label = labels[k];
    eval::LineChart ch{modes_[mi].paper_fig + ": " + modes_[mi].title + ", " + label,
                       "time [s]",
                       label + " [deg]",
                       {},
                       600,
                       300};
    eval::LineChart ce{modes_[mi].paper_fig + ": " + label + " error (estimate - reference)",
                       "time [s]",
                       label + " error [deg]",
                       {},
                       600,
                       300};
    ch.series.push_back({"measured (acc + mag)", tr.t, tr.angle["measured"][k], "#1f77b4", false});
    for (const auto& fl : filters_) {
      const std::string& name = fl.first;
      ch.series.push_back({pretty_.at(name), tr.t, tr.angle[name][k], colors_.at(name), false});
      ce.series.push_back({pretty_.at(name), tr.t, tr.error[name][k], colors_.at(name), false});
    }
    ch.series.push_back({"reference", tr.t, tr.angle["reference"][k], "#000000", true});
    const std::string base = "plots/" + modes_[mi].fig + "_" + label;
    eval::writeFile((fs::path(o_.out_dir) / (base + ".svg")).string(), eval::toSvg(ch));
    eval::writeFile((fs::path(o_.out_dir) / (base + "_error.svg")).string(), eval::toSvg(ce));
    images.push_back(base + ".svg");
    images.push_back(base + "_error.svg");
  }
  r_.figure(modes_[mi].paper_fig + ": " + modes_[mi].title +
                ": yaw, pitch and roll of every filter against the reference, each with its error",
            images,
            "Left: the angle of the measured attitude (acc + mag alone), of each filter and of the "
            "reference (dashed). Right: each filter's error, estimate minus reference, on a scale "
            "that shows tenths of a degree (the measured attitude's error, up to " +
                f("%.1f", std::max({measured_[mi].yaw, measured_[mi].pitch, measured_[mi].roll})) +
                " deg, is left out of it; Table 5 gives its maxima).");
}

/// Where qkf stands in Table 5: at or below the paper's q-KF and the EKF, and within 0.05 deg of
/// the CF (issue 24's bar), mode by mode, and its maxima after the first second.
std::string PaperReport::qkfNote() {
  int below = 0, near_cf = 0;
  std::string settled;
  for (size_t mi = 0; mi < modes_.size(); ++mi) {
    const double q = results_["qkf"][mi].yaw;
    below += q <= results_["qkf-paper"][mi].yaw && q <= results_["ekf"][mi].yaw;
    near_cf += q <= results_["cf"][mi].yaw + 0.05;
    settled += (mi ? " / " : "") + f("%.2f", results_["qkf"][mi].yaw_settled);
  }
  return "qkf (the default filter, told the calibrated gyro's noise and bias uncertainty) is at "
         "or below the q-KF and the EKF in " +
         std::to_string(below) + " of 3 modes and within 0.05 deg of the CF in " +
         std::to_string(near_cf) + " of 3; after its first second, while its first " +
         "measurements settle, its maxima are " + settled + " deg.";
}

void PaperReport::table5() {
  const auto& paper5 = kPaperTable5;
  {
    eval::HtmlTable t;
    t.caption = "Table 5: maximum heading (yaw) error [deg]";
    t.header = {"mode",
                "measured",
                "q-KF (paper)",
                "paper",
                "EKF",
                "paper",
                "CF",
                "paper",
                "qkf (Azimuth default)",
                "qkf-offline (smoothed)"};
    int paper_order = 0;
    for (size_t mi = 0; mi < modes_.size(); ++mi) {
      std::vector<eval::HtmlCell> row{text(modes_[mi].title),
                                      num("%.2f", measured_[mi].yaw),
                                      num("%.2f", results_["qkf-paper"][mi].yaw),
                                      num("%.1f", paper5[mi][0], true),
                                      num("%.2f", results_["ekf"][mi].yaw),
                                      num("%.1f", paper5[mi][1], true),
                                      num("%.2f", results_["cf"][mi].yaw),
                                      num("%.1f", paper5[mi][2], true),
                                      num("%.2f", results_["qkf"][mi].yaw),
                                      num("%.2f", results_["qkf-offline"][mi].yaw)};
      std::size_t best = 1;
      for (std::size_t c : {2u, 4u, 6u, 8u, 9u})
        if (std::stod(row[c].text) < std::stod(row[best].text)) best = c;
      row[best].best = true;
      t.rows.push_back(row);
      if (results_["qkf-paper"][mi].yaw < results_["ekf"][mi].yaw &&
          results_["ekf"][mi].yaw < results_["cf"][mi].yaw)
        ++paper_order;
    }
    double worst_ratio = 1e300;  // measured / q-KF heading maximum, the least improvement
    bool below_paper = true;
    for (size_t mi = 0; mi < modes_.size(); ++mi) {
      worst_ratio = std::min(worst_ratio, measured_[mi].yaw / results_["qkf-paper"][mi].yaw);
      below_paper = below_paper && results_["qkf-paper"][mi].yaw <= paper5[mi][0] &&
                    results_["ekf"][mi].yaw <= paper5[mi][1] &&
                    results_["cf"][mi].yaw <= paper5[mi][2];
    }
    const double static_qkf = results_["qkf-paper"][0].yaw;
    shown_["table5_qkf_paper_static"] = t.rows[0][2].text;
    double lo = 1e300, hi = 0;  // paper / simulated over the dynamic modes
    for (size_t mi = 1; mi < modes_.size(); ++mi)
      for (int c = 0; c < 3; ++c) {
        const char* n = c == 0 ? "qkf-paper" : (c == 1 ? "ekf" : "cf");
        const double ratio = paper5[mi][c] / results_[n][mi].yaw;
        lo = std::min(lo, ratio);
        hi = std::max(hi, ratio);
      }
    t.note =
        "The q-KF reduces the heading error of the measured attitude (acc + mag alone) at "
        "least " +
        f("%.0f", worst_ratio) +
        "-fold in every mode (the paper: 0.4 to 0.1 static, "
        "more than 10 to 2.8 and 6.5 to 2.5 dynamic); its static maximum, " +
        f("%.2f", static_qkf) + " deg, " +
        (std::fabs(static_qkf - paper5[0][0]) <= 0.05 ? "matches" : "is to be compared with") +
        " the paper's 0.1 deg. " +
        (below_paper ? "Every simulated error is at or below the paper's. "
                     : "Some simulated errors exceed the paper's. ") +
        "The paper ranks q-KF < EKF < CF in every mode; here that order holds in " +
        std::to_string(paper_order) +
        " of 3 modes. The simulated hand motion is smooth and the calibrated sensors are left "
        "with white noise only, so the CF's fixed blend loses little, while the paper's "
        "platform, moved by hand, adds vibration and errors no model here has; the paper's "
        "dynamic figures are " +
        f("%.0f", lo) + "-" + f("%.0f", hi) + " times the simulated ones. " + qkfNote();
    r_.table(t);
  }
}

void PaperReport::attitudeTable() {
  {
    eval::HtmlTable t;
    t.caption = "Maximum pitch / roll errors [deg]";
    t.header = {"mode",
                "measured",
                "q-KF (paper)",
                "EKF",
                "CF",
                "qkf (Azimuth default)",
                "qkf-offline (smoothed)",
                "paper"};
    const char* paper_att[3] = {"about 0.1 (q-KF)", "roll 1.8 with q-KF, 2.5 measured",
                                "pitch 0.3 with q-KF, 2.5 measured"};
    for (size_t mi = 0; mi < modes_.size(); ++mi) {
      std::vector<eval::HtmlCell> row{text(modes_[mi].title)};
      const auto pr = [](const ModeResult& m) {
        return eval::HtmlCell{f("%.2f", m.pitch) + " / " + f("%.2f", m.roll), false, true, false};
      };
      row.push_back(pr(measured_[mi]));
      for (const char* n : {"qkf-paper", "ekf", "cf", "qkf", "qkf-offline"})
        row.push_back(pr(results_[n][mi]));
      row.push_back({paper_att[mi], false, false, true});
      t.rows.push_back(row);
    }
    // The paper reports the axis held still: pitch in Mode 2(a), roll in Mode 2(b).
    shown_["attitude_qkf_paper_static"] = t.rows[0][2].text;
    t.note =
        "The paper reports the error of the axis held still while the other is moved by hand: "
        "0.3 deg (pitch, Mode 2(a)) and 1.8 deg (roll, Mode 2(b)) with its q-KF, 2.5 deg "
        "measured. Here the held axis stays within " +
        f("%.2f", results_["qkf-paper"][2].pitch) + " and " +
        f("%.2f", results_["qkf-paper"][1].roll) + " deg with the q-KF and " +
        f("%.2f", measured_[2].pitch) + " / " + f("%.2f", measured_[1].roll) +
        " deg measured; the moved axis, which the paper could not observe (its platform's "
        "reading was unknown while moving), is within " +
        f("%.2f", std::max(results_["qkf-paper"][1].pitch, results_["qkf-paper"][2].roll)) +
        " deg, where the accelerations of the hand on the 10 cm lever arm reach the "
        "measured attitude (" +
        f("%.1f", std::max(measured_[1].pitch, measured_[2].roll)) + " deg).";
    r_.table(t);
  }
}

void PaperReport::summary() {
  {
    nlohmann::json j;
    j["seed"] = o_.seed;
    for (size_t mi = 0; mi < modes_.size(); ++mi) {
      j["table5"][modes_[mi].scenario]["measured"] = measured_[mi].yaw;
      for (const auto& fl : filters_)
        j["table5"][modes_[mi].scenario][fl.first] = results_[fl.first][mi].yaw;
    }
    j["units"] = "deg";
    j["shown"] = shown_;
    eval::writeFile((fs::path(o_.out_dir) / "summary.json").string(), j.dump(2) + "\n");
  }
  r_.page.raw(
      "<p>Data: <a href='fig1_characteristic_curves.csv'>Fig. 1 characteristic curves</a>, "
      "<a href='summary.json'>summary.json</a> (Table 5's figures).</p>\n");
  eval::writeFile((fs::path(o_.out_dir) / "index.html").string(), r_.page.str());
  os_ << "\nwrote " << o_.out_dir << "/index.html (Tables 1, 3, 4, 5, eq. 17 and Figs. 1-5)\n";
}

int run(const Options& o, std::ostream& os) {
  return PaperReport(o, os).run();
}

}  // namespace azimuth::paper_report
