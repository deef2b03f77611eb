#include "azimuth/paper/paper.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <ostream>
#include <sstream>

#include "azimuth/calib/fits.hpp"
#include "azimuth/core/attitude.hpp"
#include "azimuth/eval/plot.hpp"
#include "azimuth/run/any_filter.hpp"
#include "azimuth/sim/sessions.hpp"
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

struct Report {
  std::ostream& os;
  std::ostringstream html;
  void line(const std::string& s) {
    os << s << "\n";
    html << s << "\n";
  }
};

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
};

}  // namespace

int run(const Options& o, std::ostream& os) {
  fs::create_directories(fs::path(o.out_dir) / "plots");
  Report r{os, {}};
  const sim::EarthField field;
  sim::SensorConfig sensors = sim::SensorConfig::paper(field);
  sensors.seed = o.seed;
  r.line("Azimuth reproduction of Chu et al. 2017 on the simulator (seed " +
         std::to_string(o.seed) + ")");
  r.line("Simulated sensors: the paper's calibration results as truth; noise per sample: gyro " +
         f("%.3f", rad2deg(sensors.gyr_noise)) + " deg/s, acc " + f("%.3f", sensors.acc_noise) +
         " m/s^2, mag " + f("%.3f", sensors.mag_noise) + " uT; " + f("%.0f", sensors.rate_hz) +
         " Hz; quantised to LSB. Field " + f("%.0f", field.magnitude_uT) + " uT, dip " +
         f("%.0f", field.dip_deg) + " deg.");
  r.line(
      "Columns marked 'paper' are the paper's printed values; every other figure is computed now.");

  // ---- Section 3: calibration ----
  const auto mag_sc = sim::runScenario("mag-turntable", sensors, field);
  const auto session = sim::magSession(mag_sc.samples);
  const auto sep = calib::calibrateMag(session, calib::MagMethod::kErrorSeparation);
  // The platform-free methods get their own session: free rotation through all directions.
  const auto free_session =
      sim::magSession(sim::runScenario("mag-free-rotation", sensors, field).samples);
  const auto ell = calib::calibrateMag(free_session, calib::MagMethod::kEllipsoid);
  const auto tra = calib::calibrateMag(free_session, calib::MagMethod::kTraditional);
  const MagErrorModel<double> truth = paper::magnetometer();
  r.line("");
  r.line("Table 1: angles between the sensing axes and the body axes [deg] (error separation)");
  const Mat3<double> ang = sep.model.axisAngles() * (180.0 / kPi<double>);
  const Mat3<double> ang_t = truth.axisAngles() * (180.0 / kPi<double>);
  const Mat3<double> ang_p = paper::table1AnglesDeg();
  const char* ax = "xyz";
  r.line("  (simulated truth = the printed angles with each row normalised to a unit vector)");
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      r.line(std::string("  <") + ax[i] + "_m " + ax[j] + "_b: ours " + f("%8.4f", ang(i, j)) +
             "  truth " + f("%8.4f", ang_t(i, j)) + "  paper " + f("%8.4f", ang_p(i, j)) +
             "  (std " + f("%.4f", sep.angle_std_deg(i, j)) + ")");
  r.line("  k_m [LSB per H_e] and b_m [LSB]:");
  for (int i = 0; i < 3; ++i)
    r.line(std::string("    ") + ax[i] + ": k ours " + f("%8.2f", sep.model.k(i)) + " paper " +
           f("%8.2f", truth.k(i)) + "   b ours " + f("%8.2f", sep.model.b(i)) + " paper " +
           f("%8.2f", truth.b(i)));
  r.line("  estimated dip " + f("%.3f", sep.dip_deg) + " deg (simulated " +
         f("%.1f", field.dip_deg) + "), residual " + f("%.2f", sep.residual_rms_lsb) +
         " LSB, coverage " + f("%.2f", sep.coverage) + ", corrected |h| spread " +
         f("%.5f", sep.norm_spread));
  {  // Fig. 1 data and plot
    std::ofstream c(fs::path(o.out_dir) / "fig1_characteristic_curves.csv");
    c << "axis,field_he,raw_lsb,fitted_lsb\n";
    eval::LineChart ch{"Fig. 1: magnetometer outputs vs field along the sensing axis",
                       "field along axis [H_e]",
                       "raw output [LSB]",
                       {},
                       900,
                       400};
    for (int i = 0; i < 3; ++i) {
      eval::Series fit{std::string(1, ax[i]) + "_m fitted", {}, {}, "", false};
      eval::Series raw{std::string(1, ax[i]) + "_m raw", {}, {}, "", true};
      std::vector<std::pair<double, std::pair<double, double>>> pts;
      for (const auto& p : sep.curves)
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
    eval::writeFile((fs::path(o.out_dir) / "plots/fig1.svg").string(), eval::toSvg(ch));
  }

  const auto acc_sc = sim::runScenario("accel-six-position", sensors, field);
  const auto acc = calib::calibrateAccel(sim::accelSession(acc_sc.samples));
  // Back to the paper's units: A^b = diag(1, -1, -1) f_b / g.
  const Mat3<double> S =
      Mat3<double>(Vec3<double>(1.0, -1.0, -1.0).asDiagonal()) / kStandardGravity<double>;
  const Mat3<double> A = S * acc.fit.model.M;
  const V A0 = S * acc.fit.model.o;
  const auto t3 = paper::accelerometerTable3();
  r.line("");
  r.line("Table 3: accelerometer coefficients (A^b = A raw + A0, Table 2 signs, g units)");
  for (int i = 0; i < 3; ++i) {
    std::string row = "  ";
    for (int j = 0; j < 3; ++j)
      row += "A" + std::to_string(i + 1) + std::to_string(j + 1) + " " + f("%11.7f", A(i, j)) +
             " (paper " + f("%10.7f", t3.M(i, j)) + ")  ";
    row += "A" + std::to_string(i + 1) + "0 " + f("%10.7f", A0(i)) + " (paper " +
           f("%10.7f", t3.o(i)) + ")";
    r.line(row);
  }
  r.line("  residual " + f("%.4f", acc.fit.residual_rms) + " m/s^2, corrected |g| spread " +
         f("%.4f", acc.norm_spread) + " m/s^2 over the six positions");

  const auto gyr_sc = sim::runScenario("gyro-rates", sensors, field);
  const auto gyr = calib::calibrateGyro(sim::gyroSession(gyr_sc.samples));
  const auto e17 = paper::gyroscopeEq17();
  r.line("");
  r.line(
      "Eq. 17: gyroscope K (eq. 14 layout, deg/s), three positions x six rates (+-20, +-100, +-300 "
      "deg/s)");
  for (int i = 0; i < 4; ++i) {
    std::string row = "  ";
    for (int j = 0; j < 3; ++j) {
      const double p = i < 3 ? e17.M(j, i) : e17.o(j);
      row += f("%11.7f", gyr.fit_dps.K(i, j)) + " (paper " + f("%10.7f", p) + ")  ";
    }
    r.line(row);
  }

  // ---- Table 4 / Fig. 2 ----
  r.line("");
  r.line(
      "Table 4: maximum heading error of the three magnetometer calibrations over 24 headings "
      "[deg]");
  r.line(
      "  (heading by eqs. 1-2 with the calibrated accelerometer's tilt, 1 s averages; error "
      "separation");
  r.line("  fitted on the turntable session, ellipsoid and traditional on 60 s of free rotation)");
  r.line("  attitude              error-sep (paper)   ellipsoid (paper)   traditional (paper)");
  const double paper4[3][3] = {{0.2, 0.4, 0.8}, {0.3, 0.8, 1.0}, {0.4, 1.2, 1.6}};
  const std::pair<double, double> att4[3] = {{0, 0}, {-30, -30}, {-60, 60}};
  for (int k = 0; k < 3; ++k) {
    const auto [p, rl] = att4[k];
    const double es =
        maxAbs(headingErrors(sep.linear, acc.fit.model, sensors, field, p, rl, nullptr));
    const double el =
        maxAbs(headingErrors(ell.linear, acc.fit.model, sensors, field, p, rl, nullptr));
    const double tr =
        maxAbs(headingErrors(tra.linear, acc.fit.model, sensors, field, p, rl, nullptr));
    r.line("  pitch " + f("%4.0f", p) + ", roll " + f("%4.0f", rl) + "     " + f("%5.2f", es) +
           " (" + f("%.1f", paper4[k][0]) + ")         " + f("%5.2f", el) + " (" +
           f("%.1f", paper4[k][1]) + ")          " + f("%5.2f", tr) + " (" +
           f("%.1f", paper4[k][2]) + ")");
  }
  {
    eval::LineChart ch{"Fig. 2: heading errors after error-separation calibration",
                       "platform heading [deg]",
                       "heading error [deg]",
                       {},
                       900,
                       380};
    for (auto [p, rl] : std::vector<std::pair<double, double>>{
             {0, 0}, {30, 30}, {30, -30}, {-30, 30}, {-60, 60}, {60, -60}, {-60, -60}}) {
      eval::Series s{"pitch " + f("%.0f", p) + ", roll " + f("%.0f", rl), {}, {}, "", false};
      s.y = headingErrors(sep.linear, acc.fit.model, sensors, field, p, rl, &s.x);
      ch.series.push_back(s);
    }
    eval::writeFile((fs::path(o.out_dir) / "plots/fig2.svg").string(), eval::toSvg(ch));
  }

  // ---- Section 5: the fusion modes ----
  SensorCalibration<double> cal;
  cal.has_gyr = cal.has_acc = cal.has_mag = true;
  cal.gyr = gyr.fit.model;
  cal.acc = acc.fit.model;
  cal.mag = sep.linear;  // H_e units: the filters' mag noise is rescaled below
  const double mag_noise_he = sensors.mag_noise / field.magnitude_uT;
  const std::vector<std::pair<std::string, std::map<std::string, double>>> filters = {
      {"qkf-paper",
       {{"gyr_noise", sensors.gyr_noise}, {"acc_noise", 0.2}, {"mag_noise", 10 * mag_noise_he}}},
      {"qkf", {{"gyr_noise_deg", rad2deg(sensors.gyr_noise) / std::sqrt(sensors.rate_hz)}}},
      {"ekf",
       {{"gyr_noise", sensors.gyr_noise}, {"acc_noise", 0.2}, {"mag_noise", 10 * mag_noise_he}}},
      {"cf", {}},
  };
  r.line("");
  r.line(
      "Fusion modes (calibrated with the fits above, 100 Hz, 60 s; errors against the simulated "
      "truth)");
  r.line("  filter parameters: qkf-paper and ekf: gyr_noise = the simulated " +
         f("%.4f", sensors.gyr_noise) +
         " rad/s, acc_noise 0.2 m/s^2 (noise plus the hand's accelerations), mag_noise 10x the "
         "simulated;");
  r.line(
      "  qkf (adaptive): gyro density from the simulated noise, other parameters at their "
      "defaults; cf: defaults.");
  struct Mode {
    std::string scenario, title, fig;
  };
  const std::vector<Mode> modes = {{"mode1-static", "Mode 1 (static)", "fig3"},
                                   {"mode2b-pitch", "Mode 2(b) (pitch dynamic)", "fig5"},
                                   {"mode2a-roll", "Mode 2(a) (roll dynamic)", "fig4"}};
  const double paper5[3][3] = {{0.1, 0.2, 0.8}, {2.5, 3.2, 3.8}, {2.8, 3.6, 3.9}};
  std::map<std::string, std::vector<ModeResult>> results;
  std::vector<ModeResult> measured;
  for (size_t mi = 0; mi < modes.size(); ++mi) {
    const auto sc = sim::runScenario(modes[mi].scenario, sensors, field);
    // Measured: acc + mag alone (eqs. 9, 10, 1, 2).
    ModeResult mres;
    std::vector<double> t, ref_y, ref_p, ref_r, mea_y, mea_p, mea_r, est_y, est_p, est_r;
    for (const auto& x : sc.samples) {
      V g = x.gyr_raw, a = x.acc_raw, m = x.mag_raw;
      cal.apply(g, a, m);
      Quaternion<double> z;
      attitudeFromAccMag(a, m, 0.0, z);
      const auto ez = eulerFromQuat(z), et = eulerFromQuat(x.q_nb);
      mres.yaw = std::max(mres.yaw, std::fabs(rad2deg(wrapPi(ez.yaw - et.yaw))));
      mres.pitch = std::max(mres.pitch, std::fabs(rad2deg(ez.pitch - et.pitch)));
      mres.roll = std::max(mres.roll, std::fabs(rad2deg(wrapPi(ez.roll - et.roll))));
      t.push_back(x.t);
      ref_y.push_back(rad2deg(wrapTwoPi(et.yaw)));
      ref_p.push_back(rad2deg(et.pitch));
      ref_r.push_back(rad2deg(et.roll));
      mea_y.push_back(rad2deg(wrapTwoPi(ez.yaw)));
      mea_p.push_back(rad2deg(ez.pitch));
      mea_r.push_back(rad2deg(ez.roll));
    }
    measured.push_back(mres);
    for (const auto& [name, params] : filters) {
      auto flt = run::makeFilter(name, params);
      ModeResult res;
      for (size_t k = 0; k < sc.samples.size(); ++k) {
        const auto& x = sc.samples[k];
        V g = x.gyr_raw, a = x.acc_raw, m = x.mag_raw;
        cal.apply(g, a, m);
        flt->update(g, a, m, k == 0 ? 0.0 : 1.0 / sensors.rate_hz);
        const auto e = eulerFromQuat(flt->quaternion()), et = eulerFromQuat(x.q_nb);
        res.yaw = std::max(res.yaw, std::fabs(rad2deg(wrapPi(e.yaw - et.yaw))));
        res.pitch = std::max(res.pitch, std::fabs(rad2deg(e.pitch - et.pitch)));
        res.roll = std::max(res.roll, std::fabs(rad2deg(wrapPi(e.roll - et.roll))));
        if (name == "qkf-paper") {
          est_y.push_back(rad2deg(wrapTwoPi(e.yaw)));
          est_p.push_back(rad2deg(e.pitch));
          est_r.push_back(rad2deg(e.roll));
        }
      }
      results[name].push_back(res);
    }
    // Figs. 3-5: measured vs estimated (the paper's q-KF) vs reference.
    std::ostringstream svg;
    for (const auto& [label, ref, mea, est] :
         std::vector<std::tuple<std::string, std::vector<double>*, std::vector<double>*,
                                std::vector<double>*>>{{"yaw", &ref_y, &mea_y, &est_y},
                                                       {"pitch", &ref_p, &mea_p, &est_p},
                                                       {"roll", &ref_r, &mea_r, &est_r}}) {
      eval::LineChart ch{
          modes[mi].title + ": " + label, "time [s]", label + " [deg]", {}, 900, 300};
      ch.series.push_back({"Measured (acc + mag)", t, *mea, "#1f77b4", false});
      ch.series.push_back({"Estimated (q-KF, paper)", t, *est, "#2ca02c", false});
      ch.series.push_back({"Reference", t, *ref, "#000000", true});
      eval::writeFile(
          (fs::path(o.out_dir) / ("plots/" + modes[mi].fig + "_" + label + ".svg")).string(),
          eval::toSvg(ch));
    }
  }
  r.line("");
  r.line("Table 5: maximum heading (yaw) error [deg]");
  r.line(
      "  mode                      measured  qkf-paper (paper)  ekf (paper)  cf (paper)   qkf "
      "adaptive");
  for (size_t mi = 0; mi < modes.size(); ++mi)
    r.line("  " + modes[mi].title + std::string(26 - modes[mi].title.size(), ' ') +
           f("%6.2f", measured[mi].yaw) + "    " + f("%6.2f", results["qkf-paper"][mi].yaw) + " (" +
           f("%.1f", paper5[mi][0]) + ")     " + f("%6.2f", results["ekf"][mi].yaw) + " (" +
           f("%.1f", paper5[mi][1]) + ")  " + f("%6.2f", results["cf"][mi].yaw) + " (" +
           f("%.1f", paper5[mi][2]) + ")   " + f("%6.2f", results["qkf"][mi].yaw));
  r.line("");
  r.line(
      "Maximum attitude errors, pitch / roll [deg] (paper: Mode 1 ~0.1; Mode 2(a) pitch 0.3 with "
      "q-KF,");
  r.line("2.5 measured; Mode 2(b) roll 1.8 with q-KF, 2.5 measured)");
  for (size_t mi = 0; mi < modes.size(); ++mi) {
    std::string row = "  " + modes[mi].title + std::string(26 - modes[mi].title.size(), ' ') +
                      "measured " + f("%5.2f", measured[mi].pitch) + "/" +
                      f("%5.2f", measured[mi].roll);
    for (const char* n : {"qkf-paper", "ekf", "cf", "qkf"})
      row += "  " + std::string(n) + " " + f("%5.2f", results[n][mi].pitch) + "/" +
             f("%5.2f", results[n][mi].roll);
    r.line(row);
  }

  std::ofstream html(fs::path(o.out_dir) / "index.html");
  html << "<!doctype html><html><head><meta charset='utf-8'><title>azimuth paper</title></head>"
          "<body style='font-family:sans-serif'><h1>Chu et al. 2017, reproduced on the "
          "simulator</h1><pre>"
       << r.html.str() << "</pre>";
  for (const char* p : {"fig1", "fig2", "fig3_yaw", "fig3_pitch", "fig3_roll", "fig4_yaw",
                        "fig4_pitch", "fig4_roll", "fig5_yaw", "fig5_pitch", "fig5_roll"})
    html << "<img src='plots/" << p << ".svg'><br>\n";
  html << "<p>Data: <a href='fig1_characteristic_curves.csv'>Fig. 1 characteristic "
          "curves</a></p></body></html>\n";
  os << "\nwrote " << o.out_dir << "/index.html (tables and Figs. 1-5 as SVG)\n";
  return 0;
}

}  // namespace azimuth::paper_report
