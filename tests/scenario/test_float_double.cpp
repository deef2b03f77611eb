// Float follows double, for every filter of the core (the default one first): the same 120 s of
// simulated motion with noise, fed to both precisions; firmware runs float, the host double.
#include <gtest/gtest.h>

#include <cstdio>

#include "azimuth/core/filters.hpp"
#include "azimuth/eval/metrics.hpp"
#include "support/synthetic.hpp"

using namespace azimuth;

template <template <typename> class F>
struct Pair {
  static double worstDifferenceDeg() {
    synth::SyntheticConfig c;
    c.duration_s = 120;
    c.gyr_bias = Vec3<double>(0.004, -0.003, 0.002);
    const auto xs = synth::simulate(synth::smoothRotation(), c);
    F<double> d;
    F<float> f;
    double worst = 0;
    for (std::size_t k = 0; k < xs.size(); ++k) {
      const double dt = k == 0 ? 0.0 : xs[k].t - xs[k - 1].t;
      d.update(xs[k].gyr_b, xs[k].acc_b, xs[k].mag_b, dt);
      f.update(xs[k].gyr_b.template cast<float>(), xs[k].acc_b.template cast<float>(),
               xs[k].mag_b.template cast<float>(), static_cast<float>(dt));
      if (k > 100)
        worst = std::max(
            worst,
            eval::orientationError(d.quaternion(), f.quaternion().template cast<double>()).total);
    }
    return rad2deg(worst);
  }
};

TEST(FloatDouble, EveryFilterInFloatFollowsDouble) {
  const std::pair<const char*, double> results[] = {
      {"qkf (Qkf)", Pair<Qkf>::worstDifferenceDeg()},
      {"qkf-paper (PaperQkf)", Pair<PaperQkf>::worstDifferenceDeg()},
      {"ekf", Pair<Ekf>::worstDifferenceDeg()},
      {"cf", Pair<Complementary>::worstDifferenceDeg()},
      {"madgwick", Pair<Madgwick>::worstDifferenceDeg()},
      {"mahony", Pair<Mahony>::worstDifferenceDeg()},
  };
  for (const auto& [name, worst] : results) {
    std::printf("%-18s float vs double: at most %.5f deg over 120 s\n", name, worst);
    EXPECT_LT(worst, 0.05) << name;
  }
}
