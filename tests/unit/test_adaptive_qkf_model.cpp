// The adaptive q-KF's error-state model against independent evidence: the transition F of the
// error [d_n; d_b] against a numerical derivative of the strapdown step, and the filter's
// covariance prediction against the dense F P F^T + Q.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "azimuth/core/adaptive_qkf.hpp"

using namespace azimuth;
using Q = Quaternion<double>;
using V = Vec3<double>;
using M6 = Eigen::Matrix<double, 6, 6>;

namespace {
// One strapdown step as the filter takes it: q <- q exp((w - b) dt).
Q step(const Q& q, const V& b, const V& w, double dt) {
  return (q * Q::exp((w - b) * dt)).normalized();
}

M6 transition(const Q& q, double dt) {
  M6 F = M6::Identity();
  F.topRightCorner<3, 3>() = -q.toRotationMatrix() * dt;
  return F;
}
}  // namespace

// d_n' = d_n - R(q) d_b dt: perturb the attitude in n (q_true = exp(d_n) q) and the bias
// (b_true = b + d_b), take the same gyro step with both, and differentiate the error after it.
TEST(AdaptiveQkfModel, TransitionMatchesTheNumericalDerivativeOfTheStrapdownStep) {
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0, 1);
  const double h = 1e-6;
  // Largest |numerical - F| over the 6x6 entries for one step of length dt.
  auto residual = [&](const Q& q, const V& b, const V& w, double dt) {
    const Q q1 = step(q, b, w, dt);
    M6 numeric;
    for (int j = 0; j < 6; ++j) {
      Eigen::Matrix<double, 6, 1> d = Eigen::Matrix<double, 6, 1>::Zero();
      d(j) = h;
      auto propagated = [&](double sign) {
        const Q qp = Q::exp(sign * d.head<3>()) * q;
        const V bp = b + sign * d.tail<3>();
        return (step(qp, bp, w, dt) * q1.conjugate()).log();  // error in n after the step
      };
      numeric.block<3, 1>(0, j) = (propagated(1) - propagated(-1)) / (2 * h);
      numeric.block<3, 1>(3, j) = d.tail<3>() / h;  // the bias error is constant
    }
    return (numeric - transition(q, dt)).cwiseAbs().maxCoeff();
  };
  for (int trial = 0; trial < 50; ++trial) {
    const Q q = Q(n(rng), n(rng), n(rng), n(rng)).normalized();
    const V b = 0.01 * V(n(rng), n(rng), n(rng)), w = 3.0 * V(n(rng), n(rng), n(rng));
    // F is first order in dt: the exact bias block is -R(q) (I + [w dt / 2]x + ...) dt, so the
    // residual is about |w| dt^2 / 2, and a ten times shorter step leaves a hundredth of it.
    const double dt = 0.01, r = residual(q, b, w, dt), r10 = residual(q, b, w, dt / 10);
    EXPECT_LT(r, w.norm() * dt * dt) << trial;
    EXPECT_LT(r10, 0.02 * r) << trial;
  }
}

// The filter writes F P F^T by blocks; it must equal the dense product plus
// Q = diag((N_g^2 + (c |w - b|)^2) dt I, N_b^2 dt I). A gyro-only step (accelerometer and
// magnetometer missing) is a prediction alone.
TEST(AdaptiveQkfModel, CovariancePredictionIsFPFtPlusQ) {
  AdaptiveQkfParams<double> p;
  AdaptiveQkf<double> f(p);
  const double dt = 0.01;
  // Some motion with all sensors, so that P has tilt-heading-bias cross-covariances.
  for (int k = 0; k < 300; ++k) {
    const double t = k * dt;
    const V w(0.3 * std::sin(t), 0.2 * std::cos(2 * t), 0.5);
    const V acc = f.quaternion().conjugate().rotate(V(0, 0, -kStandardGravity<double>));
    const V mag = f.quaternion().conjugate().rotate(V(20, 0, 40));
    f.update(w, acc, mag, k == 0 ? 0.0 : dt);
  }
  const double nan = std::nan("");
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0, 1);
  for (int k = 0; k < 20; ++k) {
    const auto before = f.state();
    const double cross = before.P.topRightCorner<3, 3>().cwiseAbs().maxCoeff();
    ASSERT_GT(cross, 0);
    const V w = V(n(rng), n(rng), n(rng));
    f.update(w, V(nan, nan, nan), V(nan, nan, nan), dt);
    const M6 F = transition(before.q_nb, dt);
    M6 expected = F * before.P * F.transpose();
    const double nw = p.gyr_rate_noise * (w - before.bias_b).norm();
    expected.diagonal().head<3>().array() +=
        (p.gyr_noise_density * p.gyr_noise_density + nw * nw) * dt;
    expected.diagonal().tail<3>().array() += p.bias_random_walk * p.bias_random_walk * dt;
    EXPECT_LT((f.state().P - expected).cwiseAbs().maxCoeff(),
              1e-12 * expected.cwiseAbs().maxCoeff() + 1e-18)
        << k;
  }
}
