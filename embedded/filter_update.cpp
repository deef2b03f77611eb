// A float filter update as firmware would call it: one function, every callee inlined or in this
// object, so its code size is the size of one update on the target. The filter is chosen at
// compile time: -DAZIMUTH_EMBEDDED_FILTER=PaperQkf (the paper's q-KF, default) or Qkf;
// -DAZIMUTH_EMBEDDED_WITH_PARAMS constructs it from parameters (checked) instead of the defaults.
#include "azimuth/core/filters.hpp"

#ifndef AZIMUTH_EMBEDDED_FILTER
#define AZIMUTH_EMBEDDED_FILTER PaperQkf
#endif

namespace {
#ifdef AZIMUTH_EMBEDDED_WITH_PARAMS
// Constructed from parameters, which the constructor checks against the parameter table.
azimuth::AZIMUTH_EMBEDDED_FILTER<float> g_filter{azimuth::AZIMUTH_EMBEDDED_FILTER<float>::Params()};
#else
azimuth::AZIMUTH_EMBEDDED_FILTER<float> g_filter;  // the defaults: nothing to check
#endif
}  // namespace

extern "C" unsigned azimuth_filter_update_f(const float gyr[3], const float acc[3],
                                            const float mag[3], float dt, float q_out[4]) {
  const unsigned flags = g_filter.update(azimuth::Vec3<float>(gyr[0], gyr[1], gyr[2]),
                                         azimuth::Vec3<float>(acc[0], acc[1], acc[2]),
                                         azimuth::Vec3<float>(mag[0], mag[1], mag[2]), dt);
  const auto& q = g_filter.quaternion();
  q_out[0] = q.w;
  q_out[1] = q.x;
  q_out[2] = q.y;
  q_out[3] = q.z;
  return flags;
}

int main() {
  const float g[3] = {0.01f, 0.0f, 0.0f}, a[3] = {0.0f, 0.0f, -9.81f}, m[3] = {20.0f, 0.0f, 40.0f};
  float q[4];
  unsigned f = 0;
  for (int i = 0; i < 10; ++i) f |= azimuth_filter_update_f(g, a, m, 0.01f, q);
  return static_cast<int>(f & 1u);
}
