// The baseline filters: Jacobians against numerical derivatives, interface behaviour.
#include <gtest/gtest.h>

#include <random>

#include "azimuth/core/filters.hpp"
#include "azimuth/core/math/lowpass.hpp"
#include "azimuth/run/any_filter.hpp"

using namespace azimuth;
using Q = Quaternion<double>;
using V = Vec3<double>;

TEST(Jacobian, RotateInverseMatchesNumericalDerivative) {
  std::mt19937 rng(9);
  std::normal_distribution<double> n(0, 1);
  for (int i = 0; i < 100; ++i) {
    const Q q(n(rng), n(rng), n(rng), n(rng));  // not normalised: the quadratic form is general
    const V v(n(rng), n(rng), n(rng));
    const auto j = rotateInverseJacobian(q, v);
    for (int k = 0; k < 4; ++k) {
      Vec4<double> d = Vec4<double>::Zero();
      d(k) = 1e-6;
      const V fd = (rotateInverseQuadratic(Q::fromWxyz(q.wxyz() + d), v) -
                    rotateInverseQuadratic(Q::fromWxyz(q.wxyz() - d), v)) /
                   2e-6;
      EXPECT_LT((j.col(k) - fd).norm(), 1e-6 * (1 + fd.norm())) << i << " " << k;
    }
    // For a unit q the quadratic form is the inverse rotation.
    const Q u = q.normalized();
    EXPECT_TRUE(rotateInverseQuadratic(u, v).isApprox(u.conjugate().rotate(v), 1e-12));
  }
}

TEST(Jacobian, EkfMeasurementModelMatchesNumericalDerivative) {
  const Q q = quatFromEuler(0.4, -0.7, 2.0);
  const V m_ref = V(0.45, 0.1, 0.88).normalized();
  Eigen::Matrix<double, 6, 1> h, hp, hm;
  Eigen::Matrix<double, 6, 4> H, Hd;
  Ekf<double>::measurementModel(q, m_ref, h, H);
  EXPECT_TRUE(h.head<3>().isApprox(q.conjugate().rotate(V(0, 0, -1)), 1e-12));
  EXPECT_TRUE(h.tail<3>().isApprox(q.conjugate().rotate(m_ref), 1e-12));
  for (int k = 0; k < 4; ++k) {
    Vec4<double> d = Vec4<double>::Zero();
    d(k) = 1e-6;
    Ekf<double>::measurementModel(Q::fromWxyz(q.wxyz() + d), m_ref, hp, Hd);
    Ekf<double>::measurementModel(Q::fromWxyz(q.wxyz() - d), m_ref, hm, Hd);
    EXPECT_LT((H.col(k) - (hp - hm) / 2e-6).norm(), 1e-7) << k;
  }
}

TEST(Jacobian, MadgwickGradientIsTheGradientOfTheObjective) {
  const Q q = quatFromEuler(-1.1, 0.3, 0.5);
  const V a = V(0.1, -0.3, -0.95).normalized(), m = V(0.4, 0.2, 0.8).normalized();
  Eigen::Matrix<double, 6, 1> f;
  Eigen::Matrix<double, 6, 4> J;
  Madgwick<double>::objective(q, a, &m, f, J);
  // d/dq (|f|^2 / 2) = J^T f, with b held at its value (as Madgwick does).
  const V h = q.rotate(m);
  const V b(std::hypot(h.x(), h.y()), 0, h.z());
  auto half_sq = [&](const Q& p) {
    return 0.5 * ((rotateInverseQuadratic(p, V(0, 0, -1)) - a).squaredNorm() +
                  (rotateInverseQuadratic(p, b) - m).squaredNorm());
  };
  const Vec4<double> grad = J.transpose() * f;
  for (int k = 0; k < 4; ++k) {
    Vec4<double> d = Vec4<double>::Zero();
    d(k) = 1e-6;
    EXPECT_NEAR(grad(k),
                (half_sq(Q::fromWxyz(q.wxyz() + d)) - half_sq(Q::fromWxyz(q.wxyz() - d))) / 2e-6,
                1e-7);
  }
}

// The registry holds exactly the filters docs/filters.md lists, the default first; each is made
// by its name, takes every parameter of its table at its default (the value read back is the
// value set), and refuses an unknown filter or parameter.
TEST(Filters, RegistryNamesEveryFilterAndRejectsUnknowns) {
  std::vector<std::string> names;
  for (const auto& f : run::availableFilters()) names.push_back(f.name);
  const std::vector<std::string> expected = {"qkf", "qkf-offline", "qkf-paper", "ekf",
                                             "cf",  "madgwick",    "mahony"};
  EXPECT_EQ(names, expected);
  for (const auto& info : run::availableFilters()) {
    auto f = run::makeFilter(info.name);
    EXPECT_EQ(f->name(), info.name);
    EXPECT_FALSE(info.params.empty()) << info.name;
    for (const auto& p : info.params) {
      auto g = run::makeFilter(info.name, {{p.name, p.default_value}});
      ASSERT_EQ(g->parameters().count(p.name), 1u) << info.name << " " << p.name;
      EXPECT_NEAR(g->parameters().at(p.name), p.default_value,
                  1e-12 * std::max(1.0, std::fabs(p.default_value)))
          << info.name << " " << p.name;
    }
    EXPECT_THROW(run::makeFilter(info.name, {{"no_such_parameter", 1.0}}), std::invalid_argument)
        << info.name;
  }
  EXPECT_THROW(run::makeFilter("vqf"), std::invalid_argument);
  auto m = run::makeFilter("madgwick", {{"beta", 0.3}});
  EXPECT_DOUBLE_EQ(m->parameters().at("beta"), 0.3);
}

TEST(Lowpass, StartsInSteadyStateAndRejectsFastOscillations) {
  Butterworth2<double> lp;
  lp.reset(V(0, 0, -9.81));  // before the coefficients are known
  lp.configure(3.0, 0.01);
  EXPECT_TRUE(lp.filter(V(0, 0, -9.81)).isApprox(V(0, 0, -9.81), 1e-12));
  // A 1 Hz, 2 m/s^2 back-and-forth acceleration is attenuated below 1.5%.
  double worst = 0;
  for (int k = 0; k < 3000; ++k) {
    const double a = 2.0 * std::sin(2 * kPi<double> * 0.01 * k);
    const V y = lp.filter(V(a, 0, -9.81));
    if (k > 1000) worst = std::max(worst, std::fabs(y.x()));
  }
  EXPECT_LT(worst, 0.03);
  EXPECT_GT(worst, 0.001);
}
