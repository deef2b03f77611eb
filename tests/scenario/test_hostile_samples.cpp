// Every filter against samples outside the physically possible: NaN, infinities, huge finite
// values (1e200, 1e308), subnormals and bad time steps, injected at every position of a short
// recording into each sensor in turn. The state stays finite, the output is a unit quaternion on
// every later row, and the sample's status says what was refused.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "azimuth/core/status.hpp"
#include "azimuth/run/any_filter.hpp"
#include "support/synthetic.hpp"

using namespace azimuth;
using V = Vec3<double>;

namespace {
enum class Target { kGyr, kAcc, kMag, kDt };

struct Case {
  Target target;
  double value;
  const char* name;
};

bool unitAndFinite(const Quaternion<double>& q) {
  return q.allFinite() && std::fabs(q.norm() - 1.0) < 1e-6;
}

// The bits the sample's status must carry: its sensor's missing bit (none for a subnormal, which
// is a valid reading), bad dt after the first row, implausible for a finite value beyond the
// possible.
std::uint32_t expectedBits(const Case& cs, std::size_t pos) {
  const bool subnormal = cs.value == 1e-310 && cs.target != Target::kDt;
  std::uint32_t want = 0;
  if (!subnormal) {
    switch (cs.target) {
      case Target::kGyr:
        want = kStatusGyrMissing;
        break;
      case Target::kAcc:
        want = kStatusAccMissing;
        break;
      case Target::kMag:
        want = kStatusMagMissing;
        break;
      case Target::kDt:
        want = pos == 0 ? 0u : std::uint32_t{kStatusBadDt};
        break;
    }
  }
  if (std::isfinite(cs.value) && std::fabs(cs.value) > 1 && cs.target != Target::kDt)
    want |= kStatusImplausible;
  return want;
}

struct Outcome {
  std::uint32_t bad_status = 0;  ///< the status of the hostile sample
  bool finite = true;            ///< every later output a finite unit quaternion
};

// 60 rows of the recording through a new filter, the hostile value at row pos.
Outcome runWith(const std::string& filter, const std::vector<synth::SyntheticSample>& xs,
                const Case& cs, std::size_t pos) {
  auto f = run::makeFilter(filter);
  Outcome o;
  for (std::size_t k = 0; k < 60; ++k) {
    V g = xs[k].gyr_b, a = xs[k].acc_b, m = xs[k].mag_b;
    double dt = 0.01;
    if (k == pos) {
      V* v = cs.target == Target::kGyr ? &g : cs.target == Target::kAcc ? &a : &m;
      if (cs.target == Target::kDt)
        dt = cs.value;
      else
        v->x() = cs.value;
    }
    const std::uint32_t st = f->update(g, a, m, dt);
    if (k == pos) o.bad_status = st;
    if (k > pos && !(st & kStatusNotInitialised) && !unitAndFinite(f->quaternion()))
      o.finite = false;
  }
  return o;
}
}  // namespace

TEST(HostileSamples, EveryFilterRefusesImpossibleSamplesAndStaysFinite) {
  synth::SyntheticConfig c;
  c.duration_s = 1;
  const auto xs = synth::simulate(synth::smoothRotation(), c);
  ASSERT_GE(xs.size(), 60u);
  const double inf = std::numeric_limits<double>::infinity(), nan = std::nan("");
  const std::vector<Case> cases = {
      {Target::kGyr, nan, "gyr nan"},
      {Target::kGyr, inf, "gyr inf"},
      {Target::kGyr, 1e308, "gyr 1e308"},
      {Target::kGyr, 1e200, "gyr 1e200"},
      {Target::kAcc, nan, "acc nan"},
      {Target::kAcc, -inf, "acc -inf"},
      {Target::kAcc, 1e308, "acc 1e308"},
      {Target::kAcc, 1e200, "acc 1e200"},
      {Target::kMag, nan, "mag nan"},
      {Target::kMag, inf, "mag inf"},
      {Target::kMag, 1e308, "mag 1e308"},
      {Target::kMag, 1e200, "mag 1e200"},
      {Target::kDt, nan, "dt nan"},
      {Target::kDt, -0.01, "dt -0.01"},
      {Target::kDt, 1e308, "dt 1e308"},
      {Target::kDt, 1e-310, "dt 1e-310"},
      {Target::kGyr, 1e-310, "gyr subnormal"},
      {Target::kAcc, 1e-310, "acc subnormal"},
  };
  for (const auto& info : run::availableFilters()) {
    int failures = 0;
    for (const auto& cs : cases) {
      for (std::size_t pos = 0; pos < 60 && failures < 3; ++pos) {
        const Outcome o = runWith(info.name, xs, cs, pos);
        const std::uint32_t want = expectedBits(cs, pos);
        const bool subnormal = cs.value == 1e-310 && cs.target != Target::kDt;
        const bool flags_ok =
            (o.bad_status & want) == want &&
            (!subnormal || !(o.bad_status & (kStatusGyrMissing | kStatusAccMissing)));
        EXPECT_TRUE(o.finite) << info.name << ": " << cs.name << " at row " << pos
                              << " left a non-finite or non-unit output";
        EXPECT_TRUE(flags_ok) << info.name << ": " << cs.name << " at row " << pos << ": status "
                              << o.bad_status << ", expected bits " << want;
        if (!o.finite || !flags_ok) ++failures;
      }
    }
  }
}
