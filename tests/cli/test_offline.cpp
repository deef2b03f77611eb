// fuse --offline and qkf-offline (issue 25) as a user meets them: the columns, a file, gzip and
// standard input giving the same rows, the errors against the simulator's truth below the online
// filter's (through eval, as a user scores them), the filter listed, and the refusals a user can
// run into said as text.
#include <gtest/gtest.h>

#include <cstdlib>
#include <map>

#include "cli/cli_support.hpp"

using namespace clitest;

namespace {
/// The results.csv of an eval: trial -> filter -> total RMSE [deg].
std::map<std::string, std::map<std::string, double>> totals(const fs::path& results) {
  std::map<std::string, std::map<std::string, double>> out;
  const auto ls = lines(readText(results));
  for (std::size_t k = 1; k < ls.size(); ++k) {
    const std::vector<std::string> f = csvFields(ls[k]);
    if (f.size() > 2) out[f[0]][f[1]] = std::strtod(f[2].c_str(), nullptr);
  }
  return out;
}
}  // namespace

TEST(Offline, FuseOfflineWritesTheFuseColumnsAndTheSmoothedSigmas) {
  const fs::path dir = tmp("data");
  fs::create_directories(dir);
  const std::string truth = (dir / "motion.csv").string();
  ASSERT_EQ(runCli("simulate random-motion --duration 60 -o " + tmp("raw.csv").string() +
                   " --truth " + truth)
                .code,
            0);
  const auto off = runCli("fuse " + truth + " --offline -o " + tmp("off.csv").string());
  ASSERT_EQ(off.code, 0) << off.out;
  EXPECT_NE(off.out.find("filter qkf-offline"), std::string::npos) << off.out;
  const auto rows = lines(readText(tmp("off.csv")));
  EXPECT_EQ(rows[0],
            "t_s,qw,qx,qy,qz,yaw_deg,pitch_deg,roll_deg,heading_deg,bias_x,bias_y,bias_z,status,"
            "tilt_sigma_deg,heading_sigma_deg,bias_sigma_x,bias_sigma_y,bias_sigma_z");
  EXPECT_EQ(rows.size(), lines(readText(truth)).size());
  EXPECT_EQ(rows[1].find("nan"), std::string::npos) << rows[1];  // smoothed from the first row
  // The same rows from --filter qkf-offline, from gzip and from standard input (with a note that
  // it is read whole first).
  ASSERT_EQ(runCli("fuse " + truth + " --filter qkf-offline -o " + tmp("f.csv").string()).code, 0);
  EXPECT_TRUE(sameText(readText(tmp("f.csv")), readText(tmp("off.csv"))));
  ASSERT_EQ(runShell("gzip -c " + truth + " > " + tmp("m.csv.gz").string()).code, 0);
  ASSERT_EQ(
      runCli("fuse " + tmp("m.csv.gz").string() + " --offline -o " + tmp("g.csv").string()).code,
      0);
  EXPECT_TRUE(sameText(readText(tmp("g.csv")), readText(tmp("off.csv"))));
  const auto in = runCli("fuse - --offline -o " + tmp("s.csv").string() + " < " + truth);
  ASSERT_EQ(in.code, 0) << in.out;
  EXPECT_NE(in.out.find("reading all of standard input"), std::string::npos) << in.out;
  EXPECT_TRUE(sameText(readText(tmp("s.csv")), readText(tmp("off.csv"))));
  // Scored as a user scores it: the smoothed error below the online filter's.
  const auto ev = runCli("eval --data " + dir.string() + " --filter qkf --filter qkf-offline -o " +
                         tmp("eval").string());
  ASSERT_EQ(ev.code, 0) << ev.out;
  const auto t = totals(tmp("eval") / "results.csv");
  ASSERT_EQ(t.count("motion"), 1u);
  std::printf("random motion: qkf %.3f, qkf-offline %.3f deg\n", t.at("motion").at("qkf"),
              t.at("motion").at("qkf-offline"));
  EXPECT_LT(t.at("motion").at("qkf-offline"), t.at("motion").at("qkf"));
}

TEST(Offline, TheFilterIsListedAndWhatCannotBeSmoothedIsSaid) {
  const auto list = runCli("filters");
  EXPECT_NE(list.out.find("qkf-offline"), std::string::npos) << list.out;
  const std::string truth = tmp("m.csv").string();
  ASSERT_EQ(runCli("simulate random-motion --duration 5 -o " + tmp("raw.csv").string() +
                   " --truth " + truth)
                .code,
            0);
  const auto ekf = runCli("fuse " + truth + " --filter ekf --offline");
  EXPECT_NE(ekf.code, 0);
  EXPECT_NE(ekf.out.find("--offline smooths qkf"), std::string::npos) << ekf.out;
  const auto live = runCli("stream - --filter qkf-offline < " + truth);
  EXPECT_NE(live.code, 0);
  EXPECT_NE(live.out.find("a live source has no end"), std::string::npos) << live.out;
}

// Edges a user meets: a recording too short for one measurement interval (one row) is written
// with its attitude and NaN sigmas (nothing smoothed, no covariance known); rows before the first
// usable accelerometer reading have no attitude and no sigma; an input without rows is an error.
TEST(Offline, ShortRecordingsAndRowsWithoutAnAttitudeSayNothingTheyDoNotKnow) {
  const std::string one = tmp("one.csv").string();
  ASSERT_EQ(
      runShell("printf 't_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\\n0,0,0,0,0,0,-9.81\\n' > " + one)
          .code,
      0);
  const auto r1 =
      runCli("fuse " + one + " --offline --no-unit-check -o " + tmp("one.out").string());
  ASSERT_EQ(r1.code, 0) << r1.out;
  const auto f1 = csvFields(lines(readText(tmp("one.out")))[1]);
  EXPECT_EQ(f1[1], "1");                  // qw: level, from the accelerometer
  EXPECT_EQ(f1[13], "nan") << f1.size();  // tilt_sigma_deg
  EXPECT_EQ(f1[14], "nan");               // heading_sigma_deg
  const std::string truth = tmp("m.csv").string();
  ASSERT_EQ(runCli("simulate random-motion --duration 20 -o " + tmp("raw.csv").string() +
                   " --truth " + truth)
                .code,
            0);
  // The first 30 rows' accelerometer missing.
  ASSERT_EQ(
      runShell("awk -F, 'BEGIN { OFS = \",\" } NR > 1 && NR <= 31 { $5 = \"nan\" } { print }' " +
               truth + " > " + tmp("late.csv").string())
          .code,
      0);
  const auto r2 =
      runCli("fuse " + tmp("late.csv").string() + " --offline -o " + tmp("late.out").string());
  ASSERT_EQ(r2.code, 0) << r2.out;
  EXPECT_NE(r2.out.find("not initialised 30"), std::string::npos) << r2.out;
  const auto rows = lines(readText(tmp("late.out")));
  const auto before = csvFields(rows[30]), after = csvFields(rows[31]);
  EXPECT_EQ(before[1], "nan");
  EXPECT_EQ(before[13], "nan");
  EXPECT_NE(after[1], "nan");
  EXPECT_NE(after[13], "nan");
  ASSERT_EQ(
      runShell("printf 't_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\\n' > " + tmp("none.csv").string())
          .code,
      0);
  const auto r3 = runCli("fuse " + tmp("none.csv").string() + " --offline --no-unit-check");
  EXPECT_NE(r3.code, 0);
  EXPECT_NE(r3.out.find("no data rows"), std::string::npos) << r3.out;
}
