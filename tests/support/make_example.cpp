// Writes examples/synthetic_rotation.csv.gz: 20 s of smooth rotation at 100 Hz from the test
// support simulator (noise: gyro 0.002 rad/s, acc 0.05 m/s^2, mag 0.5 uT per sample; field
// 50 uT, dip 60 deg), with its ground truth in the BROAD layout (reference in ENU).
#include <zlib.h>

#include <cstdio>
#include <string>

#include "azimuth/core/math/frames.hpp"
#include "support/synthetic.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_example OUT.csv.gz\n");
    return 2;
  }
  azimuth::synth::SyntheticConfig c;
  c.duration_s = 20;
  c.seed = 2026;
  const auto samples = azimuth::synth::simulate(azimuth::synth::smoothRotation(), c);
  gzFile f = gzopen(argv[1], "wb9");
  if (!f) return 1;
  gzprintf(
      f,
      "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z,qw,qx,qy,qz,movement,ref_valid\n");
  for (const auto& s : samples) {
    const auto q = azimuth::nedToFrame(s.q_nb, azimuth::NavFrame::kEnu);
    gzprintf(f, "%.4f,%.7f,%.7f,%.7f,%.5f,%.5f,%.5f,%.4f,%.4f,%.4f,%.9f,%.9f,%.9f,%.9f,1,1\n", s.t,
             s.gyr_b.x(), s.gyr_b.y(), s.gyr_b.z(), s.acc_b.x(), s.acc_b.y(), s.acc_b.z(),
             s.mag_b.x(), s.mag_b.y(), s.mag_b.z(), q.w, q.x, q.y, q.z);
  }
  gzclose(f);
  return 0;
}
