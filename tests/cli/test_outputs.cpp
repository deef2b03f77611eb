// fuse --outputs (issue 27.3) read as a user reads the CSV: the columns of each group in order;
// gravity and the navigation-frame linear acceleration against the simulator's truth; the
// identities that tie them to the accelerometer; the 1-sigma tilt covering the tilt error; the
// disturbance flag over the simulated magnet; the hard-iron offset with a magnet attached.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "azimuth/core/math/quaternion.hpp"
#include "cli/cli_support.hpp"

using namespace clitest;
using V = azimuth::Vec3<double>;

namespace {
/// A CSV as columns by name.
std::map<std::string, std::vector<double>> table(const fs::path& p) {
  const auto ls = lines(readText(p));
  std::vector<std::string> names;
  std::map<std::string, std::vector<double>> t;
  for (std::size_t k = 0; k < ls.size(); ++k) {
    const std::vector<std::string> f = csvFields(ls[k]);
    if (k == 0) {
      names = f;
      continue;
    }
    for (std::size_t c = 0; c < f.size() && c < names.size(); ++c)
      t[names[c]].push_back(std::strtod(f[c].c_str(), nullptr));
  }
  return t;
}
V vec(std::map<std::string, std::vector<double>>& t, const std::string& p, std::size_t k) {
  return V(t[p + "x"][k], t[p + "y"][k], t[p + "z"][k]);
}
azimuth::Quaternion<double> quat(std::map<std::string, std::vector<double>>& t, std::size_t k) {
  return azimuth::Quaternion<double>(t["qw"][k], t["qx"][k], t["qy"][k], t["qz"][k]);
}
}  // namespace

TEST(Outputs, EveryGroupHasItsColumnsAndTheDefaultIsAsBefore) {
  const std::string truth = tmp("truth.csv").string();
  ASSERT_EQ(runCli("simulate random-motion --duration 5 -o " + tmp("raw.csv").string() +
                   " --truth " + truth)
                .code,
            0);
  ASSERT_EQ(runCli("fuse " + truth + " --outputs all -o " + tmp("all.csv").string()).code, 0);
  EXPECT_EQ(lines(readText(tmp("all.csv")))[0],
            "t_s,qw,qx,qy,qz,yaw_deg,pitch_deg,roll_deg,heading_deg,bias_x,bias_y,bias_z,status,"
            "gravity_x,gravity_y,gravity_z,lin_acc_x,lin_acc_y,lin_acc_z,lin_acc_n_x,lin_acc_n_y,"
            "lin_acc_n_z,tilt_sigma_deg,heading_sigma_deg,bias_sigma_x,bias_sigma_y,bias_sigma_z,"
            "mag_disturbed,acc_disturbed,hard_iron_x,hard_iron_y,hard_iron_z");
  ASSERT_EQ(runCli("fuse " + truth + " -o " + tmp("d.csv").string()).code, 0);
  ASSERT_EQ(runCli("fuse " + truth + " --outputs default -o " + tmp("d2.csv").string()).code, 0);
  EXPECT_TRUE(sameText(readText(tmp("d.csv")), readText(tmp("d2.csv"))));
  EXPECT_EQ(lines(readText(tmp("d.csv")))[0],
            "t_s,qw,qx,qy,qz,yaw_deg,pitch_deg,roll_deg,heading_deg,bias_x,bias_y,bias_z,status");
  ASSERT_EQ(runCli("fuse " + truth + " --outputs sigma,heading -o " + tmp("s.csv").string()).code,
            0);
  EXPECT_EQ(lines(readText(tmp("s.csv")))[0],
            "t_s,heading_deg,tilt_sigma_deg,heading_sigma_deg,bias_sigma_x,bias_sigma_y,"
            "bias_sigma_z");
  const Result bad = runCli("fuse " + truth + " --outputs gravity,up -o " + tmp("x.csv").string());
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.out.find("'up' is not an output (quaternion, euler,"), std::string::npos)
      << bad.out;
}

TEST(Outputs, GravityAndLinearAccelerationMatchTheTruthAndTheAccelerometer) {
  const fs::path truth = tmp("truth.csv"), out = tmp("out.csv");
  ASSERT_EQ(runCli("simulate random-motion --duration 30 --seed 2 -o " + tmp("raw.csv").string() +
                   " --truth " + truth.string())
                .code,
            0);
  // ENU, the truth's frame: at rest the accelerometer reads +g along up.
  ASSERT_EQ(
      runCli("fuse " + truth.string() +
             " --frame enu --outputs quaternion,gravity,lin_acc,lin_acc_n,sigma -o " + out.string())
          .code,
      0);
  auto t = table(truth), o = table(out);
  ASSERT_EQ(t["t_s"].size(), o["t_s"].size());
  double worst_g = 0, worst_l = 0, worst_identity = 0, worst_rot = 0;
  int covered = 0, n = 0;
  for (std::size_t k = 300; k < t["t_s"].size(); ++k) {
    const auto q_true = quat(t, k), q_est = quat(o, k);
    const V acc = vec(t, "acc_", k), g_b = vec(o, "gravity_", k), lin_b = vec(o, "lin_acc_", k),
            lin_n = vec(o, "lin_acc_n_", k);
    const V g_true = q_true.conjugate().rotate(V(0, 0, 9.80665));
    const V lin_true = q_true.rotate(acc) - V(0, 0, 9.80665);
    worst_g = std::max(worst_g, (g_b - g_true).norm());
    worst_l = std::max(worst_l, (lin_n - lin_true).norm());
    worst_identity = std::max(worst_identity, (lin_b + g_b - acc).norm());
    worst_rot = std::max(worst_rot, (q_est.rotate(lin_b) - lin_n).norm());
    const double tilt_err = std::acos(std::min(
        1.0, q_true.conjugate().rotate(V(0, 0, 1)).dot(q_est.conjugate().rotate(V(0, 0, 1)))));
    covered += tilt_err * 180 / M_PI < 2 * o["tilt_sigma_deg"][k];
    ++n;
  }
  EXPECT_LT(worst_g, 0.05) << "m/s^2";
  EXPECT_LT(worst_l, 0.1) << "m/s^2";
  EXPECT_LT(worst_identity, 1e-5);  // the 7 digits written
  EXPECT_LT(worst_rot, 1e-5);
  EXPECT_GE(static_cast<double>(covered) / n, 0.9);
}

TEST(Outputs, TheDisturbanceFlagFollowsTheMagnetAndTheHardIronOffsetAnAttachedOne) {
  const fs::path truth = tmp("magnet.csv"), out = tmp("out.csv");
  ASSERT_EQ(
      runCli("simulate magnet -o " + tmp("raw.csv").string() + " --truth " + truth.string()).code,
      0);
  ASSERT_EQ(
      runCli("fuse " + truth.string() + " --outputs disturbance,hard_iron -o " + out.string()).code,
      0);
  auto o = table(out);
  double in = 0, out_of = 0;
  int n_in = 0, n_out = 0;
  for (std::size_t k = 0; k < o["t_s"].size(); ++k) {
    const double t = o["t_s"][k];
    if (t > 40 && t < 60) in += o["mag_disturbed"][k], ++n_in;
    if (t < 38 || t > 65) out_of += o["mag_disturbed"][k], ++n_out;
    // Before the magnet comes by, no offset is subtracted. (After it, qkf subtracts 5.5 uT from
    // 75 s on: the hard-iron gate takes the pass for an attached magnet; issue 24.)
    if (t < 40) {
      EXPECT_EQ(vec(o, "hard_iron_", k).norm(), 0.0) << t;
    }
  }
  EXPECT_GT(in / n_in, 0.9);
  EXPECT_LT(out_of / n_out, 0.05);
  // Zoo member 1 has a magnet attached for part of its motion (zoo.csv: magnet_attached 1).
  const fs::path zoo = tmp("zoo");
  ASSERT_EQ(runCli("simulate zoo --count 1 -o " + zoo.string()).code, 0);
  ASSERT_EQ(runCli("fuse " + (zoo / "01_handheld-slow_125hz_G.csv.gz").string() +
                   " --mag-unit G --outputs hard_iron -o " + out.string())
                .code,
            0);
  auto h = table(out);
  double largest = 0;
  for (std::size_t k = 0; k < h["t_s"].size(); ++k)
    largest = std::max(largest, vec(h, "hard_iron_", k).norm());
  EXPECT_GT(largest, 1.0) << "uT";
  EXPECT_LT(largest, 33.0) << "uT: below the member's field";
}
