// The simulator: exact readings with noise off, gyro integration reproduces the trajectory,
// seeds reproduce, every named scenario runs.
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <string>
#include <tuple>

#include "azimuth/core/math/euler.hpp"
#include "azimuth/paper/values.hpp"
#include "azimuth/sim/simulator.hpp"

using namespace azimuth;
using V = Vec3<double>;

TEST(Simulator, AtRestTheSensorsReadGravityAndTheFieldThroughTheErrorModels) {
  sim::SensorConfig s = paper::sensors();
  s.noise = false;
  s.quantise = false;
  const sim::EarthField field;
  const auto q = quatFromEuler(0.7, -0.3, 1.1);
  const auto xs = sim::simulate(sim::staticPose(q), 0.1, s, field);
  for (const auto& x : xs) {
    const V f_b = q.conjugate().rotate(V(0, 0, -kStandardGravity<double>));
    const V h_b = q.conjugate().rotate(field.ned());
    EXPECT_LT((s.acc.apply(x.acc_raw) - f_b).norm(), 1e-9);
    EXPECT_LT((s.mag.apply(x.mag_raw) - h_b).norm(), 1e-9);
    EXPECT_LT(s.gyr.apply(x.gyr_raw).norm(), 1e-9);
    EXPECT_LT((x.mag_raw - s.mag.raw(h_b)).norm(), 1e-9);  // eq. 6 forward
  }
}

TEST(Simulator, IntegratingTheGyroReproducesTheTrajectory) {
  sim::SensorConfig s = sim::SensorConfig::ideal();
  const auto xs = sim::simulate(sim::handMoved("roll", 40, 10, 0.1, 2), 20, s, {});
  Quaternion<double> q = xs[0].q_nb;
  double worst = 0;
  for (size_t k = 1; k < xs.size(); ++k) {
    q = (q * Quaternion<double>::exp(xs[k].gyr_b / s.rate_hz)).normalized();
    worst = std::max(worst, (q * xs[k].q_nb.conjugate()).angle());
  }
  EXPECT_LT(worst, 1e-9);
}

TEST(Simulator, TheSameSeedGivesTheSameSamples) {
  const auto s = paper::sensors();
  const auto a = sim::runScenario("random-motion", s, {}, 5),
             b = sim::runScenario("random-motion", s, {}, 5);
  ASSERT_EQ(a.samples.size(), b.samples.size());
  for (size_t i = 0; i < a.samples.size(); ++i)
    ASSERT_EQ(a.samples[i].mag_raw, b.samples[i].mag_raw);
  auto s2 = s;
  s2.seed = 2;
  const auto c = sim::runScenario("random-motion", s2, {}, 5);
  EXPECT_NE(a.samples[10].mag_raw, c.samples[10].mag_raw);
}

// Every named scenario runs and holds what its description says: 100 Hz samples with unit
// truth quaternions; the calibration sessions their procedure's annotations (the turntable's 108
// held attitudes with encoder angles, the six labelled positions, 18 constant-rate runs of three
// axes at +-20, +-100, +-300 deg/s), a motion scenario the duration asked for (a session refuses
// one), the static mode a constant attitude, the magnet scenario its disturbance from 40 to 60 s.
TEST(Simulator, EveryScenarioRuns) {
  const auto sensors = paper::sensors();
  for (const auto& [name, desc] : sim::scenarioList()) {
    EXPECT_FALSE(desc.empty());
    const bool session = name == "mag-turntable" || name == "mag-free-rotation" ||
                         name == "accel-six-position" || name == "gyro-rates";
    if (session) {
      EXPECT_THROW(sim::runScenario(name, sensors, {}, 5), std::invalid_argument);
    }
    const auto sc =
        sim::runScenario(name, sensors, {}, session || name == "magnet" ? 0.0 : 5.0);
    ASSERT_GT(sc.samples.size(), 100u) << name;
    for (std::size_t k = 0; k < sc.samples.size(); ++k) {
      ASSERT_NEAR(sc.samples[k].q_nb.norm(), 1.0, 1e-12) << name;
      if (k > 0) {
        ASSERT_NEAR(sc.samples[k].t - sc.samples[k - 1].t, 0.01, 1e-9) << name;
      }
    }
    if (!session && name != "magnet") {
      EXPECT_EQ(sc.samples.size(), 501u) << name;
    }
    std::set<std::tuple<long, long, long>> held;
    std::set<std::string> positions;
    std::set<std::pair<std::string, long>> runs;
    for (const auto& x : sc.samples) {
      if (x.platform_deg.allFinite())
        held.insert({std::lround(x.platform_deg(0)), std::lround(x.platform_deg(1)),
                     std::lround(x.platform_deg(2))});
      if (!x.position.empty()) positions.insert(x.position);
      if (std::isfinite(x.rate_dps)) runs.insert({x.axis, std::lround(x.rate_dps)});
    }
    EXPECT_EQ(held.size(), name == "mag-turntable" ? 108u : 0u) << name;
    EXPECT_EQ(positions.size(), name == "accel-six-position" ? 6u : 0u) << name;
    EXPECT_EQ(runs.size(), name == "gyro-rates" ? 18u : 0u) << name;
    for (const auto& [axis, rate] : runs) {
      EXPECT_TRUE(axis == "x" || axis == "y" || axis == "z") << axis;
      EXPECT_TRUE(std::labs(rate) == 20 || std::labs(rate) == 100 || std::labs(rate) == 300)
          << rate;
    }
    if (name == "mode1-static") {
      EXPECT_LT((sc.samples.back().q_nb * sc.samples.front().q_nb.conjugate()).angle(), 1e-12);
    }
    if (name == "magnet") {
      const double earth = sim::EarthField().magnitude_uT;
      for (const auto& x : sc.samples) {
        const bool inside = x.t >= 40 && x.t < 60;
        EXPECT_EQ(std::fabs(x.mag_b.norm() - earth) > 1.0, inside) << "t " << x.t;
        if (std::fabs(x.mag_b.norm() - earth) > 1.0 && !inside) break;
      }
    }
  }
  EXPECT_THROW(sim::runScenario("nope", sensors, {}), std::invalid_argument);
}

TEST(Simulator, HandMotionFeelsItsLeverArm) {
  sim::SensorConfig s = sim::SensorConfig::ideal();
  const auto near = sim::simulate(sim::handMoved("pitch", 40, 0, 0.0, 4), 20, s, {});
  const auto far = sim::simulate(sim::handMoved("pitch", 40, 0, 0.2, 4), 20, s, {});
  double dev_near = 0, dev_far = 0;
  for (size_t k = 0; k < near.size(); ++k) {
    dev_near = std::max(dev_near, std::fabs(near[k].acc_b.norm() - kStandardGravity<double>));
    dev_far = std::max(dev_far, std::fabs(far[k].acc_b.norm() - kStandardGravity<double>));
  }
  EXPECT_LT(dev_near, 1e-6);
  EXPECT_GT(dev_far, 0.1);
}
