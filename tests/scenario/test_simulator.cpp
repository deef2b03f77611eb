// The simulator: exact readings with noise off, gyro integration reproduces the trajectory,
// seeds reproduce, every named scenario runs.
#include <gtest/gtest.h>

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

TEST(Simulator, EveryScenarioRuns) {
  for (const auto& [name, desc] : sim::scenarioList()) {
    const bool session = name == "mag-turntable" || name == "mag-free-rotation" ||
                         name == "accel-six-position" || name == "gyro-rates";
    // A calibration session's length is its procedure's: a duration is refused for it.
    if (session) {
      EXPECT_THROW(sim::runScenario(name, paper::sensors(), {}, 5), std::invalid_argument);
    }
    const auto sc = sim::runScenario(name, paper::sensors(), {}, session ? 0.0 : 5.0);
    EXPECT_GT(sc.samples.size(), 100u) << name;
    EXPECT_FALSE(desc.empty());
  }
  EXPECT_THROW(sim::runScenario("nope", paper::sensors(), {}), std::invalid_argument);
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
