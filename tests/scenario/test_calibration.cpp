// Calibration fits on simulated sessions with known parameters (the paper's values and random
// ones), with noise and quantisation; degenerate sessions give errors naming what is missing.
#include <gtest/gtest.h>

#include <random>

#include "azimuth/calib/calibration_file.hpp"
#include "azimuth/core/models/attitude.hpp"
#include "azimuth/paper/sessions.hpp"
#include "azimuth/paper/values.hpp"
#include "azimuth/sim/simulator.hpp"

using namespace azimuth;
using V = Vec3<double>;

namespace {
sim::EarthField field() {
  return {};
}  // 50 uT, dip 60 deg

calib::MagSession magSession(const sim::SensorConfig& s) {
  return paper::magSession(sim::runScenario("mag-turntable", s, field()).samples);
}

// Heading by eqs. 1-2 with the true tilt, from the calibrated field, against the truth [rad].
double maxHeadingError(const LinearSensorModel<double>& model, const sim::SensorConfig& s,
                       double pitch_deg, double roll_deg) {
  sim::SensorConfig quiet = s;
  quiet.noise = false;
  quiet.quantise = false;
  double worst = 0;
  for (int h = 0; h < 24; ++h) {
    const double yaw = deg2rad(15.0 * h);
    const auto q = quatFromEuler(yaw, deg2rad(pitch_deg), deg2rad(roll_deg));
    const auto x = sim::simulate(sim::staticPose(q), 0, quiet, field());
    const V h_b = model.apply(x[0].mag_raw);
    const double psi = magneticHeading(h_b, deg2rad(pitch_deg), deg2rad(roll_deg));
    worst = std::max(worst, std::fabs(wrapPi(psi - yaw)));
  }
  return worst;
}

sim::SensorConfig randomSensor(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  sim::SensorConfig s = paper::sensors(field());
  for (int i = 0; i < 3; ++i) {
    s.mag.k(i) *= 1 + 0.1 * u(rng);
    s.mag.b(i) = 300 * u(rng);
    V row = s.mag.C.row(i).transpose() + V(0.05 * u(rng), 0.05 * u(rng), 0.05 * u(rng));
    s.mag.C.row(i) = row.normalized().transpose();
  }
  s.acc.M = s.acc.M * (Mat3<double>::Identity() + 0.02 * Mat3<double>::Random());
  s.acc.o += V(0.3 * u(rng), 0.3 * u(rng), 0.3 * u(rng));
  s.gyr.M = s.gyr.M * (Mat3<double>::Identity() + 0.02 * Mat3<double>::Random());
  s.gyr.o += V(0.02 * u(rng), 0.02 * u(rng), 0.02 * u(rng));
  s.seed = seed;
  return s;
}
}  // namespace

TEST(Calibration, ErrorSeparationRecoversThePapersMagnetometer) {
  for (unsigned seed : {1u, 2u, 3u}) {
    const sim::SensorConfig s = seed == 1 ? paper::sensors(field()) : randomSensor(seed);
    const auto c = calib::calibrateMag(magSession(s), calib::MagMethod::kErrorSeparation);
    const MagErrorModel<double> truth = s.mag;
    // Bounds from the noise: 5 standard errors of the fit (its residuals come from the
    // simulated noise of 0.05 uT/sample ~ 1.75 LSB and quantisation, averaged over 1 s holds),
    // plus the dip estimate's share.
    EXPECT_NEAR(c.dip_deg, 60.0, 0.05) << seed;
    for (int i = 0; i < 3; ++i) {
      const double k_true = truth.k(i) * field().magnitude_uT;  // LSB per H_e
      EXPECT_NEAR(c.model.k(i), k_true, 5 * c.k_std(i) + 1e-4 * k_true) << seed << " axis " << i;
      EXPECT_NEAR(c.model.b(i), truth.b(i), 5 * c.b_std(i) + 0.05) << seed << " axis " << i;
      const double dir_err =
          rad2deg(std::acos(std::min(1.0, c.model.C.row(i).dot(truth.C.row(i)))));
      EXPECT_LT(dir_err, 5 * c.angle_std_deg(i, 0) + 0.005) << seed << " axis " << i;
    }
    EXPECT_GT(c.coverage, 0.5);
    EXPECT_LT(c.norm_spread, 0.002);
    // The recovered model reproduces the heading within 0.05 deg at Table 4's attitudes.
    for (auto [p, r] : {std::pair{0.0, 0.0}, {-30.0, -30.0}, {-60.0, 60.0}})
      EXPECT_LT(rad2deg(maxHeadingError(c.linear, s, p, r)), 0.05) << seed << " " << p << " " << r;
    ASSERT_EQ(c.curves.size(), 3 * 108u);  // Fig. 1 data: every held attitude, each axis
  }
}

TEST(Calibration, ErrorSeparationWithKnownDipAndFieldInMicrotesla) {
  const sim::SensorConfig s = paper::sensors(field());
  calib::MagOptions o;
  o.dip_deg = 60.0;
  o.field_uT = 50.0;
  const auto c = calib::calibrateMag(magSession(s), calib::MagMethod::kErrorSeparation, o);
  EXPECT_EQ(c.field_unit, "uT");
  EXPECT_NEAR(c.model.k(0), s.mag.k(0), 1e-3 * s.mag.k(0));
  sim::SensorConfig quiet = s;
  quiet.noise = quiet.quantise = false;
  const auto x = sim::simulate(sim::staticPose(quatFromEuler(0.3, 0.2, -0.4)), 0, quiet, field());
  EXPECT_LT((c.linear.apply(x[0].mag_raw) - x[0].mag_b).norm(), 0.05);  // uT
}

TEST(Calibration, FreeRotationMethodsProduceTheSameModelForm) {
  const sim::SensorConfig s = paper::sensors(field());
  const auto session = magSession(s);
  const auto sep = calib::calibrateMag(session, calib::MagMethod::kErrorSeparation);
  const auto ell = calib::calibrateMag(session, calib::MagMethod::kEllipsoid);
  const auto tra = calib::calibrateMag(session, calib::MagMethod::kTraditional);
  // The ellipsoid's corrected field norm is flat; neither free method can see the sensing axes'
  // misalignment (up to 3 deg in Table 1), so their headings are worse than error separation's.
  EXPECT_LT(ell.norm_spread, 0.002);
  const double e_sep = maxHeadingError(sep.linear, s, -60, 60);
  const double e_ell = maxHeadingError(ell.linear, s, -60, 60);
  const double e_tra = maxHeadingError(tra.linear, s, -60, 60);
  EXPECT_LT(e_sep, e_ell);
  EXPECT_LT(e_sep, e_tra);
  EXPECT_GT(rad2deg(e_tra), 0.1);
}

TEST(Calibration, AccelerometerSixPositionRecoversTable3) {
  for (unsigned seed : {1u, 5u}) {
    const sim::SensorConfig s = seed == 1 ? paper::sensors(field()) : randomSensor(seed);
    const auto sc = sim::runScenario("accel-six-position", s, field());
    calib::AccelSession a = paper::accelSession(sc.samples);
    const auto c = calib::calibrateAccel(a);
    // Six averaged positions determine the 12 coefficients exactly up to the averaged noise
    // (0.01 m/s^2 / sqrt(200) per axis) and quantisation: model outputs agree within 0.005 m/s^2
    // over the sphere of gravity directions.
    for (int i = 0; i < 50; ++i) {
      const V f = kStandardGravity<double> * V::Random().normalized();
      EXPECT_LT((c.fit.model.apply(s.acc.raw(f)) - f).norm(), 0.005) << seed;
    }
    EXPECT_LT(c.norm_spread, 0.01);
    // Without labels: automatic segmentation in Table 2's order gives the same fit.
    a.position.assign(a.position.size(), "");
    const auto c2 = calib::calibrateAccel(a);
    EXPECT_LT((c2.fit.model.M - c.fit.model.M).norm(), 1e-3 * c.fit.model.M.norm());
  }
}

TEST(Calibration, GyroscopeThreePositionsSixRatesRecoversEq17) {
  for (unsigned seed : {1u, 7u}) {
    const sim::SensorConfig s = seed == 1 ? paper::sensors(field()) : randomSensor(seed);
    const auto sc = sim::runScenario("gyro-rates", s, field());
    calib::GyroSession g = paper::gyroSession(sc.samples);
    const auto c = calib::calibrateGyro(g);
    EXPECT_EQ(c.runs, 18u);
    const auto truth = s.seed == 1 ? paper::gyroscopeEq17() : LinearSensorModel<double>{};
    if (seed == 1) {
      // eq. 17's K recovered: every entry within 5 standard errors (+1e-6 for the printed digits).
      Eigen::Matrix<double, 4, 3> K;
      K.topRows<3>() = truth.M.transpose();
      K.row(3) = truth.o.transpose();
      for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 3; ++j)
          EXPECT_NEAR(c.fit_dps.K(i, j), K(i, j), 5 * c.fit_dps.K_std(i, j) + 1e-6) << i << j;
    }
    for (int i = 0; i < 20; ++i) {
      const V w = deg2rad(200.0) * V::Random();
      EXPECT_LT(rad2deg((c.fit.model.apply(s.gyr.raw(w)) - w).norm()), 0.05) << seed;
    }
    // Without labels: automatic segmentation into rest and constant-rate runs, in the default
    // order, gives the same K.
    g.rate_dps.assign(g.rate_dps.size(), std::nan(""));
    g.axis.assign(g.axis.size(), "");
    const auto c2 = calib::calibrateGyro(g);
    EXPECT_EQ(c2.runs, 18u);
    EXPECT_LT((c2.fit_dps.K - c.fit_dps.K).norm(), 1e-3 * c.fit_dps.K.norm()) << seed;
  }
}

namespace {
// fit() must throw a CalibrationError whose message contains `needle`.
template <typename Fit>
void expectRefusal(const Fit& fit, const std::string& needle) {
  try {
    fit();
    ADD_FAILURE() << "accepted; expected an error with '" << needle << "'";
  } catch (const calib::CalibrationError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}
}  // namespace

TEST(Calibration, DegenerateSessionsNameWhatIsMissing) {
  const sim::SensorConfig s = paper::sensors(field());
  // Accelerometer: a position missing.
  const auto sc = sim::runScenario("accel-six-position", s, field());
  calib::AccelSession a;
  for (const auto& x : sc.samples)
    if (x.position != "x_up") {
      a.raw.push_back(x.acc_raw);
      a.position.push_back(x.position);
    }
  expectRefusal([&] { calib::calibrateAccel(a); }, "position 'x_up' missing");
  // Too few samples in a position.
  calib::AccelSession few;
  for (const auto& x : sc.samples) {
    if (x.position.empty()) continue;
    if (x.position == "y_down" &&
        std::count(few.position.begin(), few.position.end(), "y_down") >= 40)
      continue;
    few.raw.push_back(x.acc_raw);
    few.position.push_back(x.position);
  }
  expectRefusal([&] { calib::calibrateAccel(few); }, "'y_down' has 40 samples");
  // Saturated readings.
  calib::AccelSession sat = a;
  for (const auto& x : sc.samples)
    if (x.position == "x_up") {
      sat.raw.push_back(V(32767, x.acc_raw.y(), x.acc_raw.z()));
      sat.position.push_back("x_up");
    }
  expectRefusal([&] { calib::calibrateAccel(sat); }, "saturated");
  // All samples at one attitude: the magnetometer methods refuse.
  calib::MagSession one;
  for (int i = 0; i < 500; ++i) {
    one.raw.push_back(V(100, 200, -300) + V::Random());
    one.platform_deg.push_back(V(10, 0, 0));
  }
  EXPECT_THROW(calib::calibrateMag(one, calib::MagMethod::kErrorSeparation),
               calib::CalibrationError);
  EXPECT_THROW(calib::calibrateMag(one, calib::MagMethod::kEllipsoid), calib::CalibrationError);
  // Gyroscope: an axis missing.
  const auto gs = sim::runScenario("gyro-rates", s, field());
  calib::GyroSession g;
  for (const auto& x : gs.samples)
    if (x.axis != "z") {
      g.raw.push_back(x.gyr_raw);
      g.rate_dps.push_back(x.axis.empty() ? std::nan("") : x.rate_dps);
      g.axis.push_back(x.axis);
    }
  expectRefusal([&] { calib::calibrateGyro(g); }, "no spin about the z axis");
}

TEST(Calibration, FileRoundTripAndInvalidFilesNameTheField) {
  const sim::SensorConfig s = paper::sensors(field());
  const auto mag = calib::calibrateMag(magSession(s), calib::MagMethod::kErrorSeparation);
  std::string doc = calib::withMagnetometer("", mag);
  const auto sc = sim::runScenario("accel-six-position", s, field());
  doc = calib::withAccelerometer(doc, calib::calibrateAccel(paper::accelSession(sc.samples)));
  const auto c = calib::parseCalibration(doc, "cal.json");
  EXPECT_TRUE(c.has_mag && c.has_acc && !c.has_gyr);
  EXPECT_TRUE(c.mag.M.isApprox(mag.linear.M, 1e-12));
  auto bad = [&](const std::string& text, const std::string& needle) {
    expectRefusal([&] { calib::parseCalibration(text, "cal.json"); }, needle);
  };
  bad("{", "not valid JSON");
  bad(R"({"schema":"azimuth-calibration","version":1,"gyroscope":{"o":[-5.8e29964,0,0]}})",
      "cal.json: not valid JSON");  // found by fuzz_calibration: a number beyond double
  bad(R"({"schema":"other","version":1})", "field 'schema'");
  bad(R"({"schema":"azimuth-calibration"})", "field 'version' missing");
  bad(R"({"schema":"azimuth-calibration","version":1,"gyroscope":{"o":[0,0,0]}})",
      "field 'gyroscope.M' missing");
  bad(R"({"schema":"azimuth-calibration","version":1,"gyroscope":{"M":[[1,0],[0,1]],"o":[0,0,0]}})",
      "field 'gyroscope.M' must be a 3x3");
  bad(R"({"schema":"azimuth-calibration","version":1,"accelerometer":{"M":[[1,0,0],[0,1,0],[0,0,1]],"o":[0,"a",0]}})",
      "field 'accelerometer.o'");
  // Finite but absurd: each refused by name, with the file name first (they used to be accepted
  // and give garbage with rc 0).
  const auto sec = [](const std::string& m, const std::string& o) {
    return R"({"schema":"azimuth-calibration","version":1,"gyroscope":{"M":)" + m + R"(,"o":)" + o +
           "}}";
  };
  bad(sec("[[1e308,0,0],[0,1e308,0],[0,0,1e308]]", "[0,0,0]"),
      "cal.json: field 'gyroscope.M' has an entry beyond");
  bad(sec("[[1,0,0],[0,1,0],[0,0,1]]", "[1.7e308,0,0]"),
      "cal.json: field 'gyroscope.o' is not finite or beyond");
  bad(sec("[[1,0,0],[0,1,0],[0,0,1e-400]]", "[0,0,0]"),
      "cal.json: field 'gyroscope.M' is singular");
  bad(sec("[[1,0,0],[0,1,0],[0,0,1e-5]]", "[0,0,0]"), "ill-conditioned");
  bad(sec("[[1,1,0],[1,1.0000001,0],[0,0,1]]", "[0,0,0]"), "ill-conditioned");
  bad(R"({"schema":"azimuth-calibration","version":4294967297,"gyroscope":{"M":[[1,0,0],[0,1,0],[0,0,1]],"o":[0,0,0]}})",
      "cal.json: field 'version' must be 1");
  bad(R"({"schema":"azimuth-calibration","version":1.0000001})",
      "cal.json: field 'version' must be 1");
  // A sound one passes.
  EXPECT_NO_THROW(calib::parseCalibration(
      sec("[[0.002,0,0],[0,0.002,0],[0,0,0.0021]]", "[0.01,0,0]"), "cal.json"));
}
