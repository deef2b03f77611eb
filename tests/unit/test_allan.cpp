// The Allan deviation and its noise-term fit (calib/allan.hpp) against exact solutions and
// simulated noise of known density: a ramp's deviation is r tau / sqrt(2) exactly; points made
// from the model are fitted back exactly; white noise and a random walk of known strengths are
// recovered from their samples; recordings that are not at rest, too short or gapped are refused.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

#include "azimuth/calib/allan.hpp"

using namespace azimuth;

TEST(Allan, ARampHasTheDeviationRTauOverRootTwoExactly) {
  const double r = 0.25, tau0 = 0.01;
  std::vector<double> x(5000);
  for (std::size_t k = 0; k < x.size(); ++k) x[k] = 3.0 + r * static_cast<double>(k) * tau0;
  const auto pts = calib::allanDeviation(x, tau0);
  ASSERT_GT(pts.size(), 20u);
  EXPECT_EQ(pts.front().clusters, 1);
  EXPECT_LE(pts.back().clusters, static_cast<long>((x.size() - 1) / 4));
  for (const auto& p : pts) EXPECT_NEAR(p.adev, r * p.tau / std::sqrt(2.0), 1e-9 * p.adev);
}

TEST(Allan, TheFitRecoversTheThreeTermsFromPointsOfTheModel) {
  calib::AllanFit truth;
  truth.white = 2e-3;
  truth.instability = 5e-5;
  truth.rate_random_walk = 1e-5;
  std::vector<calib::AllanPoint> pts;
  for (int j = 0; j <= 50; ++j) {
    const double tau = 0.01 * std::pow(10.0, j / 10.0);
    pts.push_back({tau, truth.model(tau), static_cast<long>(std::lround(tau / 0.01))});
  }
  const auto fit = calib::fitAllan(pts, 1000000);
  EXPECT_NEAR(fit.white / truth.white, 1, 1e-6);
  EXPECT_NEAR(fit.instability / truth.instability, 1, 1e-6);
  EXPECT_NEAR(fit.rate_random_walk / truth.rate_random_walk, 1, 1e-6);
  // A term absent from the points is 0, not negative.
  truth.instability = 0;
  for (auto& p : pts) p.adev = truth.model(p.tau);
  EXPECT_EQ(calib::fitAllan(pts, 1000000).instability, 0.0);
}

TEST(Allan, WhiteNoiseAndARandomWalkOfKnownStrengthAreRecovered) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n01(0, 1);
  const double rate = 100, tau0 = 1 / rate, density = 0.01, walk = 2e-3;  // unit/sqrt(Hz), /sqrt(s)
  std::vector<double> x(300000);
  double b = 0;
  for (auto& v : x) {
    b += walk * std::sqrt(tau0) * n01(rng);
    v = b + density * std::sqrt(rate) * n01(rng);
  }
  const auto fit = calib::fitAllan(calib::allanDeviation(x, tau0), static_cast<long>(x.size()));
  EXPECT_NEAR(fit.white / density, 1, 0.03);
  EXPECT_NEAR(fit.rate_random_walk / walk, 1, 0.35);
}

namespace {
std::vector<io::ImuSample> still(int n, double rate) {
  std::mt19937 rng(3);
  std::normal_distribution<double> n01(0, 1);
  std::vector<io::ImuSample> s(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    auto& x = s[static_cast<std::size_t>(k)];
    x.t = k / rate;
    x.gyr_b = Vec3<double>(n01(rng), n01(rng), n01(rng)) * 1e-3;
    x.acc_b = Vec3<double>(0, 0, -9.81) + Vec3<double>(n01(rng), n01(rng), n01(rng)) * 1e-2;
    x.mag_b = Vec3<double>(20, 0, 40);
    x.line = k + 2;
  }
  return s;
}
}  // namespace

TEST(Allan, RecordingsThatCannotGiveTheNoiseAreRefusedSayingWhy) {
  const auto expectRefused = [](const std::vector<io::ImuSample>& s, const char* why) {
    try {
      calib::calibrateNoise(s, false);
      ADD_FAILURE() << why << ": accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
    }
  };
  expectRefused(still(500, 100), "at least 1000 samples");
  expectRefused(still(3000, 100), "at least 60 s at rest");
  auto moving = still(8000, 100);
  for (std::size_t k = 4000; k < moving.size(); ++k) moving[k].acc_b = Vec3<double>(0, -9.81, 0);
  expectRefused(moving, "not at rest");
  auto gapped = still(8000, 100);
  for (std::size_t k = 5000; k < gapped.size(); ++k) gapped[k].t += 2;
  expectRefused(gapped, "a gap of");
  auto missing = still(8000, 100);
  missing[100].gyr_b.x() = std::nan("");
  expectRefused(missing, "line 102 has a missing reading");
  const auto ok = calib::calibrateNoise(still(8000, 100), false);
  EXPECT_EQ(ok.axes.size(), 6u);
  EXPECT_NEAR(ok.rate_hz, 100, 1e-9);
}
