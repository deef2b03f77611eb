// The online hard-iron sphere fit against samples with a known offset: recovery while turning,
// what it says at rest, the same in float, and forgetting of an offset that changed.
#include <gtest/gtest.h>

#include <random>

#include "azimuth/core/math/euler.hpp"
#include "azimuth/core/math/quaternion.hpp"
#include "azimuth/core/parts/hard_iron_gate.hpp"

using namespace azimuth;
using parts::HardIronEstimator;
using parts::HardIronFit;

namespace {
// Field samples of a sensor turning about a tumbling axis: m_b = R(t)^T h_n + b_b + noise.
template <typename T>
HardIronFit<T> fitTurning(HardIronEstimator<T>& est, const Vec3<double>& h_n,
                          const Vec3<double>& b_b, double seconds, double rate_dps, unsigned seed,
                          double t0 = 0, double unit = 1) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0, 0.5);  // uT per axis
  est.setScale(T(h_n.norm() * unit));
  const double dt = 0.01;
  for (double t = t0; t < t0 + seconds; t += dt) {
    const Vec3<double> axis(std::sin(0.31 * t), std::cos(0.17 * t), 0.5);
    const auto q = Quaternion<double>::exp(axis.normalized() * deg2rad(rate_dps) * t);
    const Vec3<double> m =
        q.conjugate().rotate(h_n) + b_b + Vec3<double>(noise(rng), noise(rng), noise(rng));
    est.update((unit * m).cast<T>(), T(5), T(dt));
  }
  return est.fit();
}
const Vec3<double> kField(20, -3, 40);  // NED [uT]: 44.8 uT, dip 63 deg
}  // namespace

TEST(HardIron, RecoversTheOffsetAndTheFieldWhileTurning) {
  for (unsigned seed = 1; seed <= 5; ++seed) {
    std::mt19937 rng(100 + seed);
    std::uniform_real_distribution<double> u(-30, 30);
    const Vec3<double> b(u(rng), u(rng), u(rng));
    HardIronEstimator<double> est;
    const auto f = fitTurning(est, kField, b, 20, 60, seed);
    EXPECT_LT((f.offset_b - b).norm(), 0.3) << b.transpose();
    EXPECT_NEAR(f.radius, kField.norm(), 0.3);
    EXPECT_LT(f.offset_sigma, 0.2);
    EXPECT_NEAR(f.residual_rms, 0.5, 0.25);  // the radial part of the noise
    // The reported sigma is honest: the error is within a few sigma.
    EXPECT_LT((f.offset_b - b).norm(), 5 * f.offset_sigma + 0.05);
  }
}

// Any unit: the same field in nT (x 1000) and in gauss (/ 100) gives the same fit, scaled.
TEST(HardIron, TheFitIsTheSameInAnyUnit) {
  const Vec3<double> b(8, -20, 15);
  HardIronEstimator<double> ut, nt, gauss;
  const auto fu = fitTurning(ut, kField, b, 20, 60, 5);
  const auto fn = fitTurning(nt, kField, b, 20, 60, 5, 0, 1000.0);
  const auto fg = fitTurning(gauss, kField, b, 20, 60, 5, 0, 0.01);
  EXPECT_LT((fn.offset_b / 1000.0 - fu.offset_b).norm(), 1e-6);
  EXPECT_LT((fg.offset_b / 0.01 - fu.offset_b).norm(), 1e-6);
  EXPECT_NEAR(fn.residual_rms / 1000.0, fu.residual_rms, 1e-6);
}

TEST(HardIron, FloatAgreesWithDouble) {
  const Vec3<double> b(8, -20, 15);
  HardIronEstimator<double> d;
  HardIronEstimator<float> s;
  const auto fd = fitTurning(d, kField, b, 30, 60, 7);
  const auto fs = fitTurning(s, kField, b, 30, 60, 7);
  EXPECT_LT((fs.offset_b.cast<double>() - fd.offset_b).norm(), 0.05);
  EXPECT_NEAR(static_cast<double>(fs.radius), fd.radius, 0.05);
}

// At rest the samples are a noise cloud about one point, and the best sphere is a small one
// around it: the fit says so (radius near the noise, not the earth's field), which is how the
// filter, comparing the radius with the learnt field norm, rejects it.
TEST(HardIron, AtRestTheFitIsTheNoiseCloudNotTheField) {
  HardIronEstimator<double> est;
  est.setScale(kField.norm());
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0, 0.5);
  for (int k = 0; k < 6000; ++k)  // 60 s still: one direction only
    est.update(Vec3<double>(kField + Vec3<double>(noise(rng), noise(rng), noise(rng))), 5, 0.01);
  const auto f = est.fit();
  EXPECT_TRUE(f.offset_b.allFinite());
  EXPECT_LT(f.radius, 5.0);
  EXPECT_LT((f.offset_b - kField).norm(), 2.0);
}

TEST(HardIron, ForgetsAnOffsetThatChanged) {
  HardIronEstimator<double> est;
  fitTurning(est, kField, Vec3<double>(10, 0, 0), 20, 60, 11);
  // Without a reset the memory (tau 5 s) lets the old offset fade: after 30 s, e^-6 of it.
  const Vec3<double> b2(-5, 12, 3);
  const auto f = fitTurning(est, kField, b2, 30, 60, 12, 20);
  EXPECT_LT((f.offset_b - b2).norm(), 0.3);
  // And reset() starts afresh.
  est.reset();
  EXPECT_GT(est.fit().offset_sigma, 1e6);
}

// ---- HardIronGate: the decision -------------------------------------------------------------

namespace {
using V = Vec3<double>;
using Gate = parts::HardIronGate<double>;
using Ref = parts::MagReference<double>;

// 40 Hz intervals of a body turning through all directions in a 50 uT field (dip 60), with an
// offset attached to the sensor from t_on to t_off; the reference learns the clean field first
// unless `corrupt` scales the first 20 samples' field by 0.2.
struct GateRun {
  bool ever_on = false, on_at_end = false;
  double first_on = -1;
};
GateRun runGate(const V& offset, double t_on, double t_off, bool corrupt) {
  const double dt = 0.025;
  const auto rc = Ref::setup(dt);
  Ref::Params rp;
  Ref::State ref;
  Gate::State g;
  const V h_n(25, 0, 43.3);
  GateRun out;
  for (int k = 0; k < 40 * 120; ++k) {
    const double t = k * dt;
    const Quaternion<double> q =
        quatFromEuler(0.7 * t, 0.6 * std::sin(0.3 * t), 0.5 * std::sin(0.23 * t + 1));
    V m_b = q.conjugate().rotate(h_n);
    if (corrupt && k < 20) m_b *= 0.2;
    if (t >= t_on && t < t_off) m_b += offset;
    const V h_raw = q.rotate(m_b);
    const V h_corr = g.in_use ? V(h_raw - q.rotate(g.offset_b)) : h_raw;
    const auto d = Ref::update(rp, rc, ref, h_corr, 0.7, 0.001, dt);
    const bool was = false;
    Gate::update(g, rp, ref, rc.k_cur, h_raw, m_b, d.disturbed, was, 0.001, dt);
    out.ever_on = out.ever_on || g.in_use;
    if (g.in_use && out.first_on < 0) out.first_on = t;
  }
  out.on_at_end = g.in_use;
  return out;
}
}  // namespace

// A magnet attached while turning is found and subtracted; once it is removed the subtraction is
// dropped; corrupt first samples (the field at a fifth) switch nothing on.
TEST(HardIronGate, AMagnetIsSubtractedWhileAttachedAndCorruptFirstSamplesAreNotOne) {
  const auto magnet = runGate(V(12, -8, 5), 40, 80, false);
  EXPECT_TRUE(magnet.ever_on);
  EXPECT_GT(magnet.first_on, 40.0);
  EXPECT_LT(magnet.first_on, 60.0);
  EXPECT_FALSE(magnet.on_at_end);  // removed at 80 s
  EXPECT_FALSE(runGate(V::Zero(), 0, 0, false).ever_on);
  EXPECT_FALSE(runGate(V::Zero(), 0, 0, true).ever_on);
}
