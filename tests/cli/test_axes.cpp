// Sensors mounted another way (issue 27.2), as a user meets them: a recording whose magnetometer
// (or accelerometer, or gyroscope) axes are a signed permutation of the others' is refused by the
// unit check with the flag to add, for each of the 24 right-handed orders, on a simulated motion
// and on BROAD trial 02 (which begins with 40 s at rest: the check reads on to where it turns);
// with the flag the output equals the run of the recording as it was.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "cli/cli_support.hpp"

using namespace clitest;

namespace {

/// The 24 right-handed signed permutations as specs, enumerated here (determinant +1).
std::vector<std::string> rightHandedSpecs() {
  std::vector<std::string> out;
  const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  const int parity[6] = {1, -1, -1, 1, 1, -1};
  for (int k = 0; k < 6; ++k)
    for (int signs = 0; signs < 8; ++signs) {
      int det = parity[k];
      std::string s;
      for (int i = 0; i < 3; ++i) {
        const bool neg = (signs >> i) & 1;
        if (neg) det = -det;
        s += std::string(i ? "," : "") + (neg ? "-" : "") + "xyz"[perms[k][i]];
      }
      if (det > 0) out.push_back(s);
    }
  return out;
}

std::string negate(const std::string& v) {
  return v[0] == '-' ? v.substr(1) : "-" + v;
}

/// The recording as a sensor mounted by `spec` writes it: the body readings b of columns
/// `prefix`_x.._z become sensor readings s with b_i = sign s_j for spec[i] = sign j (text moved
/// and signs flipped as text: exact).
void writeMounted(const std::vector<std::string>& lines, const std::string& prefix,
                  const std::string& spec, const fs::path& out) {
  const auto h = csvFields(lines[0]);
  int col[3];
  for (int i = 0; i < 3; ++i)
    col[i] = static_cast<int>(std::find(h.begin(), h.end(), prefix + "_" + "xyz"[i]) - h.begin());
  const auto axes = csvFields(spec);
  std::ofstream f(out);
  f << lines[0] << "\n";
  for (std::size_t k = 1; k < lines.size(); ++k) {
    auto v = csvFields(lines[k]);
    const auto body = v;
    for (int i = 0; i < 3; ++i) {
      const std::string& a = axes[static_cast<std::size_t>(i)];
      const int j = a.back() - 'x';
      const std::string& b = body[static_cast<std::size_t>(col[i])];
      v[static_cast<std::size_t>(col[j])] = a[0] == '-' ? negate(b) : b;
    }
    for (std::size_t c = 0; c < v.size(); ++c) f << (c ? "," : "") << v[c];
    f << "\n";
  }
}

/// Largest difference between two fuse outputs, field by field (NaN equal to NaN).
double maxDifference(const fs::path& a, const fs::path& b) {
  const auto la = lines(readText(a)), lb = lines(readText(b));
  if (la.size() != lb.size() || la.empty()) return INFINITY;
  double worst = 0;
  for (std::size_t k = 1; k < la.size(); ++k) {
    const auto fa = csvFields(la[k]), fb = csvFields(lb[k]);
    if (fa.size() != fb.size()) return INFINITY;
    for (std::size_t c = 0; c < fa.size(); ++c) {
      const double x = std::strtod(fa[c].c_str(), nullptr), y = std::strtod(fb[c].c_str(), nullptr);
      if (std::isnan(x) && std::isnan(y)) continue;
      // Angles in degrees may wrap at +-180 / 0..360.
      double d = std::abs(x - y);
      if (la[0].find("deg") != std::string::npos) d = std::min(d, std::abs(d - 360));
      worst = std::max(worst, d);
    }
  }
  return worst;
}

/// Each of the 24 orders applied to `prefix` alone is named with `flag` (the gyroscope's as the
/// inverse order, `expect` maps the spec to what is named); with it, the output equals `as_read`.
void checkEveryOrder(const std::vector<std::string>& rec, const std::string& prefix,
                     const std::string& flag, const fs::path& as_read, bool compare_all) {
  int named = 0, compared = 0;
  for (const std::string& spec : rightHandedSpecs()) {
    const fs::path in = tmp("mounted.csv"), out = tmp("mounted_out.csv");
    writeMounted(rec, prefix, spec, in);
    const Result r = runCli("fuse " + in.string() + " -o " + out.string());
    if (spec == "x,y,z") {
      EXPECT_EQ(r.code, 0) << r.out;
      continue;
    }
    EXPECT_EQ(r.code, 1) << spec << "\n" << r.out;
    const bool ok = r.out.find("add " + flag + " " + spec + " ") != std::string::npos ||
                    r.out.find("add " + flag + " " + spec + "\n") != std::string::npos;
    EXPECT_TRUE(ok) << spec << "\n" << r.out;
    named += ok;
    if (!compare_all && compared >= 3) continue;
    const Result f =
        runCli("fuse " + in.string() + " " + flag + " " + spec + " -o " + out.string());
    ASSERT_EQ(f.code, 0) << spec << "\n" << f.out;
    EXPECT_LE(maxDifference(out, as_read), 1e-6) << spec;
    ++compared;
  }
  EXPECT_EQ(named, 23);
}

}  // namespace

TEST(Axes, EachOrderOfTheMagnetometerIsNamedOnASimulatedMotionAndTheFlagUndoesIt) {
  const std::string raw = tmp("raw.csv").string(), truth = tmp("truth.csv").string();
  ASSERT_EQ(
      runCli("simulate random-motion --duration 20 --seed 4 -o " + raw + " --truth " + truth).code,
      0);
  const fs::path as_read = tmp("as_read.csv");
  ASSERT_EQ(runCli("fuse " + truth + " -o " + as_read.string()).code, 0);
  const auto rec = lines(readText(truth));
  checkEveryOrder(rec, "mag", "--mag-axes", as_read, true);
}

TEST(Axes, TheMessageSaysWhatTurnedHowAndTheAccelerometerAndGyroscopeAreNamedToo) {
  const std::string raw = tmp("raw.csv").string(), truth = tmp("truth.csv").string();
  ASSERT_EQ(
      runCli("simulate random-motion --duration 20 --seed 5 -o " + raw + " --truth " + truth).code,
      0);
  const auto rec = lines(readText(truth));
  const fs::path in = tmp("in.csv");
  writeMounted(rec, "mag", "y,x,-z", in);
  Result r = runCli("fuse " + in.string() + " -o " + tmp("o.csv").string());
  EXPECT_NE(r.out.find("the first "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("  magnetometer: it turns as if its axes were y,x,-z of the gyroscope's "
                       "(its direction off by "),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("as read): add --mag-axes y,x,-z"), std::string::npos) << r.out;
  // The accelerometer alone.
  writeMounted(rec, "acc", "z,x,y", in);
  r = runCli("fuse " + in.string() + " -o " + tmp("o.csv").string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("accelerometer: it turns as if its axes were z,x,y of the gyroscope's"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("add --acc-axes z,x,y"), std::string::npos) << r.out;
  // The gyroscope's axes another way: the accelerometer and the magnetometer both turn wrong,
  // and the gyroscope is named (body x = gyro y, ...: the order it was written in).
  writeMounted(rec, "gyr", "y,z,x", in);
  r = runCli("fuse " + in.string() + " -o " + tmp("o.csv").string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("gyroscope: the accelerometer and the magnetometer both turn as if"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("add --gyr-axes y,z,x"), std::string::npos) << r.out;
  EXPECT_EQ(runCli("fuse " + in.string() + " --gyr-axes y,z,x -o " + tmp("o.csv").string()).code,
            0);
  // A mirror image is refused before anything is read, with a right-handed suggestion.
  r = runCli("fuse " + in.string() + " --mag-axes y,x,z -o " + tmp("o.csv").string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("--mag-axes: 'y,x,z' is a mirror image (left-handed axes)"),
            std::string::npos)
      << r.out;
}

TEST(Axes, EachOrderOfTheMagnetometerIsNamedOnBroadTrial02) {
  const fs::path gz = fs::path(AZIMUTH_BROAD_DIR) / "02_undisturbed_slow_rotation_B.csv.gz";
  if (!fs::exists(gz)) GTEST_SKIP() << "BROAD trial 02 not found at " << gz << ": skipped";
  const fs::path csv = tmp("02.csv");
  ASSERT_EQ(runShell("gzip -dc " + gz.string() + " > " + csv.string()).code, 0);
  const fs::path as_read = tmp("as_read.csv");
  ASSERT_EQ(runCli("fuse " + csv.string() + " -o " + as_read.string()).code, 0);
  checkEveryOrder(lines(readText(csv)), "mag", "--mag-axes", as_read, false);
}

TEST(Axes, TheCalibrationFileCarriesTheMountingAndExportFoldsItIntoTheModels) {
  const std::string raw = tmp("raw.csv").string(), truth = tmp("truth.csv").string();
  ASSERT_EQ(
      runCli("simulate random-motion --duration 10 --seed 6 -o " + raw + " --truth " + truth).code,
      0);
  const fs::path in = tmp("in.csv"), cal = tmp("cal.json");
  writeMounted(lines(readText(truth)), "mag", "-z,y,x", in);
  Result r = runCli("calibrate mount --mag-axes -z,y,x -o " + cal.string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("magnetometer -z,y,x"), std::string::npos) << r.out;
  const fs::path a = tmp("a.csv"), b = tmp("b.csv");
  ASSERT_EQ(
      runCli("fuse " + in.string() + " --calibration " + cal.string() + " -o " + a.string()).code,
      0);
  ASSERT_EQ(runCli("fuse " + in.string() + " --mag-axes -z,y,x -o " + b.string()).code, 0);
  EXPECT_TRUE(sameText(readText(a), readText(b)));
  // The file and the options for one run: refused, not composed silently.
  r = runCli("fuse " + in.string() + " --calibration " + cal.string() + " --axes y,x,-z -o " +
             b.string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("gives the mounting already"), std::string::npos) << r.out;
  // Export: out = R (M raw + o), here M = R, o = 0 for a sensor without a model.
  r = runCli("calibrate export " + cal.string() + " --format matlab");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("M_mag = [0, 0, -1; 0, 1, 0; 1, 0, 0];"), std::string::npos) << r.out;
  // A bad mounting in a file is named.
  std::ofstream(tmp("bad.json")) << R"({"schema": "azimuth-calibration", "version": 1,
    "mounting": {"magnetometer": "y,x,z"}})";
  r = runCli("fuse " + in.string() + " --calibration " + tmp("bad.json").string() + " -o " +
             b.string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("mounting.magnetometer: 'y,x,z' is a mirror image"), std::string::npos)
      << r.out;
  // A fit with axes options: they belong to calibrate mount.
  r = runCli("calibrate mag " + raw + " --mag-axes y,x,-z -o " + tmp("c2.json").string());
  EXPECT_NE(r.out.find("are for calibrate mount"), std::string::npos) << r.out;
}

TEST(CalibrateApply, RawReadingsBecomeTheSiReadingsFuseWouldSeeWithTheCalibration) {
  const std::string raw = tmp("raw.csv").string(), truth = tmp("truth.csv").string();
  const std::string gyro = tmp("gyro.csv").string(), accel = tmp("accel.csv").string();
  const std::string cal = tmp("cal.json").string(), si = tmp("si.csv").string();
  ASSERT_EQ(
      runCli("simulate random-motion --duration 10 --seed 7 -o " + raw + " --truth " + truth).code,
      0);
  ASSERT_EQ(runCli("simulate gyro-rates -o " + gyro).code, 0);
  ASSERT_EQ(runCli("simulate accel-six-position -o " + accel).code, 0);
  ASSERT_EQ(runCli("calibrate gyro " + gyro + " -o " + cal).code, 0);
  ASSERT_EQ(runCli("calibrate accel " + accel + " -o " + cal).code, 0);
  Result r = runCli("calibrate apply " + raw + " --calibration " + cal + " -o " + si);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("calibrate apply: 1001 rows, gyroscope calibrated to rad/s, accelerometer "
                       "calibrated to m/s^2, magnetometer as read -> "),
            std::string::npos)
      << r.out;
  // Against the simulator's true SI readings: within the sensors' noise.
  const auto got = lines(readText(si)), want = lines(readText(truth));
  ASSERT_EQ(got.size(), want.size());
  EXPECT_EQ(got[0], "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z");
  double gyr_worst = 0, acc_worst = 0;
  for (std::size_t k = 1; k < got.size(); ++k) {
    const auto g = csvFields(got[k]), w = csvFields(want[k]);
    for (int c = 1; c <= 6; ++c) {
      const double d = std::abs(std::strtod(g[static_cast<std::size_t>(c)].c_str(), nullptr) -
                                std::strtod(w[static_cast<std::size_t>(c)].c_str(), nullptr));
      (c <= 3 ? gyr_worst : acc_worst) = std::max(c <= 3 ? gyr_worst : acc_worst, d);
    }
  }
  EXPECT_LT(gyr_worst, 0.02) << "rad/s";
  EXPECT_LT(acc_worst, 0.1) << "m/s^2";
  // Fusing the applied readings equals fusing the raw ones with the calibration (to the 10
  // digits written).
  const fs::path a = tmp("a.csv"), b = tmp("b.csv");
  ASSERT_EQ(runCli("fuse " + si + " --6d -o " + a.string()).code, 0);
  ASSERT_EQ(runCli("fuse " + raw + " --6d --calibration " + cal + " -o " + b.string()).code, 0);
  EXPECT_LT(maxDifference(a, b), 1e-4);
  // Without the calibration: said, exit 1.
  r = runCli("calibrate apply " + raw);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("calibrate apply: give --calibration CAL.json"), std::string::npos) << r.out;
}
