// Uses the installed core as a firmware or host project would: every filter of the core, the
// default one first, float and double, resting level and facing magnetic north.
#include <azimuth/core/filters.hpp>
#include <cstdio>

namespace {
template <typename F>
int check(const char* name) {
  using T = typename F::Scalar;
  F f;
  const azimuth::Vec3<T> gyr(T(0), T(0), T(0)), acc(T(0), T(0), T(-9.81)), mag(T(20), T(0), T(40));
  for (int i = 0; i < 200; ++i) f.update(gyr, acc, mag, T(0.01));
  const double h = static_cast<double>(azimuth::rad2deg(f.heading()));
  const double off = h > 180 ? 360 - h : h;
  std::printf("%-24s heading %.3f deg\n", name, h);
  return off < 0.5 ? 0 : 1;
}
}  // namespace

int main() {
  int bad = 0;
  bad += check<azimuth::Qkf<float>>("Qkf<float>");
  bad += check<azimuth::Qkf<double>>("Qkf<double>");
  bad += check<azimuth::PaperQkf<float>>("PaperQkf<float>");
  bad += check<azimuth::PaperQkf<double>>("PaperQkf<double>");
  bad += check<azimuth::Ekf<float>>("Ekf<float>");
  bad += check<azimuth::Ekf<double>>("Ekf<double>");
  bad += check<azimuth::Complementary<float>>("Complementary<float>");
  bad += check<azimuth::Complementary<double>>("Complementary<double>");
  bad += check<azimuth::Madgwick<float>>("Madgwick<float>");
  bad += check<azimuth::Madgwick<double>>("Madgwick<double>");
  bad += check<azimuth::Mahony<float>>("Mahony<float>");
  bad += check<azimuth::Mahony<double>>("Mahony<double>");
  return bad == 0 ? 0 : 1;
}
