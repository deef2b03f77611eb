// Uses the installed core: one q-KF update at rest, level, heading north.
#include <azimuth/core/qkf.hpp>
#include <cstdio>

int main() {
  azimuth::Qkf<float> f;
  const azimuth::Vec3<float> gyr(0, 0, 0), acc(0, 0, -9.81f), mag(20, 0, 40);
  f.update(gyr, acc, mag, 0.01f);
  f.update(gyr, acc, mag, 0.01f);
  const float h = azimuth::rad2deg(f.heading());
  std::printf("heading %.3f deg\n", static_cast<double>(h));
  return (h < 0.01f || h > 359.99f) ? 0 : 1;
}
