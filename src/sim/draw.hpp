#pragma once
// Random draws in a stated order. C++ leaves unspecified the order in which the arguments of one
// call (or the operands of one `*`) are evaluated, so `Vec3(d(rng), d(rng), d(rng))` is a different
// vector under GCC and under clang, and every simulated sensor would depend on the compiler. Each
// draw here is its own statement. The order (z, then y, then x) is the one GCC chose when the
// figures in docs/ were measured, so the GCC realizations are unchanged.
#include <random>

#include "azimuth/core/math/types.hpp"

namespace azimuth::sim::detail {

// (x, y, z) = three draws of d, drawn z first.
template <class Dist, class Rng>
Vec3<double> draw3(Dist& d, Rng& rng) {
  const double z = d(rng);
  const double y = d(rng);
  const double x = d(rng);
  return Vec3<double>(x, y, z);
}

}  // namespace azimuth::sim::detail
