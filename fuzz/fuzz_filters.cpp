// libFuzzer target: every filter's update, float and double, on arbitrary samples. The input is
// read as records of 10 doubles (gyro [rad/s], accelerometer [m/s^2], magnetometer, dt [s]);
// after every update the orientation must be finite and of unit norm (abort otherwise).
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "azimuth/core/filters.hpp"

namespace {
template <typename F, typename T>
void run(const double* rec, std::size_t n) {
  F f;
  for (std::size_t i = 0; i < n; ++i) {
    const double* r = rec + 10 * i;
    const azimuth::Vec3<T> g{static_cast<T>(r[0]), static_cast<T>(r[1]), static_cast<T>(r[2])};
    const azimuth::Vec3<T> a{static_cast<T>(r[3]), static_cast<T>(r[4]), static_cast<T>(r[5])};
    const azimuth::Vec3<T> m{static_cast<T>(r[6]), static_cast<T>(r[7]), static_cast<T>(r[8])};
    f.update(g, a, m, static_cast<T>(r[9]));
    const auto& q = f.quaternion();
    const T norm = std::sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
    if (!(std::isfinite(norm) && std::fabs(norm - T(1)) < T(1e-3))) std::abort();
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::size_t n = size / (10 * sizeof(double));
  if (n == 0) return 0;
  double rec[10 * 64];
  const std::size_t k = n < 64 ? n : 64;
  std::memcpy(rec, data, k * 10 * sizeof(double));
  using namespace azimuth;
  run<Qkf<float>, float>(rec, k);
  run<Qkf<double>, double>(rec, k);
  run<PaperQkf<float>, float>(rec, k);
  run<PaperQkf<double>, double>(rec, k);
  run<Ekf<double>, double>(rec, k);
  run<Complementary<double>, double>(rec, k);
  run<Madgwick<float>, float>(rec, k);
  run<Mahony<float>, float>(rec, k);
  return 0;
}
