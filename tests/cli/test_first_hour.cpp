// A new user's first hour (issue 29): each test does what that user did and checks what they
// saw: the exit status, the message text, the output.
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "cli_support.hpp"

namespace {

using namespace clitest;

std::string example() {
  return std::string(AZIMUTH_SOURCE_DIR) + "/examples/synthetic_rotation.csv.gz";
}

// The bundled recording with the accelerometer in raw counts (about 400 LSB per m/s^2).
fs::path rawCountsRecording() {
  const fs::path p = tmp("raw_counts.csv");
  const Result r = runShell("gzip -dc " + example() +
                            " | awk -F, -v OFS=, 'NR == 1 { print; next } { $5 *= 400; $6 *= 400; "
                            "$7 *= 400; print }' > " +
                            p.string());
  EXPECT_EQ(r.code, 0) << r.out;
  return p;
}

// 29.4: every row NaN is a failed run, and says why.
TEST(FirstHour, AFuseWithNoOrientationInItsOutputFails) {
  const fs::path in = rawCountsRecording(), out = tmp("out.csv");
  const Result r = runCli("fuse " + in.string() + " --no-unit-check -o " + out.string());
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("azimuth: error: fuse: no row has an orientation (not initialised 2000 of "
                       "2000"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("check the units and the columns"), std::string::npos) << r.out;
  // The same file with the unit check on stops before fusing, naming the calibration flag.
  const Result checked = runCli("fuse " + in.string() + " -o " + out.string());
  EXPECT_EQ(checked.code, 1);
  EXPECT_NE(checked.out.find("--calibration"), std::string::npos) << checked.out;
}

TEST(FirstHour, AStreamOfOnlyMalformedLinesFails) {
  std::string text = "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n";
  for (int i = 0; i < 200; ++i) text += std::to_string(i) + ";0;0;0;0;0;9.8\n";  // a ';' device
  const fs::path in = tmp("semicolons.csv");
  std::ofstream(in) << text;
  const Result r = runCli("stream - -o /dev/null < " + in.string());
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("none of the 200 lines could be read as a sample (all malformed)"),
            std::string::npos)
      << r.out;
}

// 29.4: one exit-status scheme, documented in --help: 0 done, 1 the run failed, 2 usage.
TEST(FirstHour, ExitStatusIsZeroOneOrTwoAndHelpSaysSo) {
  const Result help = runCli("--help");
  EXPECT_EQ(help.code, 0);
  EXPECT_NE(help.out.find("exit status: 0 done; 1 the run failed"), std::string::npos) << help.out;
  EXPECT_NE(help.out.find("2 a usage error"), std::string::npos);
  EXPECT_EQ(runCli("fuse " + example() + " --rate abc").code, 2) << "a bad option value";
  EXPECT_EQ(runCli("fuse " + example() + " --rate 0").code, 2) << "a value out of range";
  EXPECT_EQ(runCli("fuse " + example() + " --no-such-option").code, 2);
  EXPECT_EQ(runCli("fuse").code, 2) << "a missing argument";
  EXPECT_EQ(runCli("nosuchcommand").code, 2);
  EXPECT_EQ(runCli("fuse /nonexistent.csv").code, 1) << "a run that failed";
  EXPECT_EQ(runCli("fuse " + example() + " -o " + tmp("ok.csv").string()).code, 0);
  EXPECT_EQ(runCli("--version").code, 0);
}

// 29.5: one attempt names every flag: time in ns, the gyro in deg/s and the accelerometer in g
// (before: the gyro was judged only once the time stamps fitted, a second attempt).
TEST(FirstHour, TheUnitCheckReportsEveryMismatchOfTheFirstWindow) {
  const fs::path in = tmp("ns_deg_g.csv"), out = tmp("out.csv");
  const Result w = runShell("gzip -dc " + example() +
                            " | awk -F, -v OFS=, 'NR == 1 { print; next } { $1 *= 1e9; "
                            "for (i = 2; i <= 4; i++) $i *= 57.29578; "
                            "for (i = 5; i <= 7; i++) $i /= 9.80665; print }' > " +
                            in.string());
  ASSERT_EQ(w.code, 0) << w.out;
  const Result r = runCli("fuse " + in.string() + " -o " + out.string());
  EXPECT_EQ(r.code, 1);
  for (const char* flag : {"add --time-unit ns", "add --acc-unit g", "add --gyr-unit deg/s"})
    EXPECT_NE(r.out.find(flag), std::string::npos) << flag << " missing in:\n" << r.out;
  const Result fixed = runCli("fuse " + in.string() +
                              " --time-unit ns --gyr-unit deg/s --acc-unit g -o " + out.string());
  EXPECT_EQ(fixed.code, 0) << fixed.out;
  EXPECT_NE(fixed.out.find("not initialised 0"), std::string::npos) << fixed.out;
  // The same with milliseconds and the accelerometer right: two flags in one message.
  const fs::path ms = tmp("ms_deg.csv");
  ASSERT_EQ(runShell("gzip -dc " + example() +
                     " | awk -F, -v OFS=, 'NR == 1 { print; next } { $1 *= 1000; "
                     "for (i = 2; i <= 4; i++) $i *= 57.29578; print }' > " +
                     ms.string())
                .code,
            0);
  const Result two = runCli("fuse " + ms.string() + " -o " + out.string());
  EXPECT_NE(two.out.find("add --time-unit ms"), std::string::npos) << two.out;
  EXPECT_NE(two.out.find("add --gyr-unit deg/s"), std::string::npos) << two.out;
}

// 29.3: a session turned by hand fits without a flag (the method chosen from its columns, and
// said), the turntable method asked for on it names the one that fits, and the ellipsoid fit
// prints no precision it did not compute.
TEST(FirstHour, CalibrateMagChoosesTheMethodTheSessionFits) {
  const fs::path free = tmp("free.csv"), cal = tmp("cal.json"), table = tmp("turntable.csv");
  ASSERT_EQ(runCli("simulate mag-free-rotation -o " + free.string()).code, 0);
  const Result r = runCli("calibrate mag " + free.string() + " --field-uT 50 -o " + cal.string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("method: ellipsoid (auto: no turntable encoder columns"), std::string::npos)
      << r.out;
  EXPECT_EQ(r.out.find("+-"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("direction std"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("quality: residual"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("no standard errors"), std::string::npos) << r.out;
  const Result asked = runCli("calibrate mag " + free.string() +
                              " --field-uT 50 --method error-separation -o " + cal.string());
  EXPECT_EQ(asked.code, 1);
  EXPECT_NE(asked.out.find("needs a turntable"), std::string::npos) << asked.out;
  EXPECT_NE(asked.out.find("--method ellipsoid"), std::string::npos) << asked.out;
  ASSERT_EQ(runCli("simulate mag-turntable -o " + table.string()).code, 0);
  const Result t = runCli("calibrate mag " + table.string() + " --field-uT 50 -o " + cal.string());
  ASSERT_EQ(t.code, 0) << t.out;
  EXPECT_NE(t.out.find("method: error-separation (auto: the session has the turntable's"),
            std::string::npos)
      << t.out;
  EXPECT_NE(t.out.find("+-"), std::string::npos) << "error separation computes its standard errors";
}

// 29.6: a device without a header line, its own column names, ';' between the fields: the order
// form takes any names with a mapping, in fuse and in stream, and gives what the same data with a
// header line gives (before: canonical names only, stream only, commas only: 100 % malformed).
TEST(FirstHour, AHeaderlessInputWithItsOwnNamesAndSemicolonsFusesInFuseAndStream) {
  const fs::path body = tmp("headerless.csv"), with_header = tmp("with_header.csv");
  ASSERT_EQ(runShell("gzip -dc " + example() +
                     " | tail -n +2 | cut -d, -f1-10 | awk -F, -v OFS=';' '{ $1 *= 1000; print }' "
                     "> " +
                     body.string() + " && { echo 't_ms;gx;gy;gz;ax;ay;az;mx;my;mz'; cat " +
                     body.string() + "; } > " + with_header.string())
                .code,
            0);
  const std::string map =
      " --columns t_s=t_ms,gyr_x=gx,gyr_y=gy,gyr_z=gz,acc_x=ax,acc_y=ay,acc_z=az,mag_x=mx,"
      "mag_y=my,mag_z=mz --time-unit ms";
  const std::string order = " --columns t_ms,gx,gy,gz,ax,ay,az,mx,my,mz";
  const fs::path a = tmp("a.csv"), b = tmp("b.csv"), c = tmp("c.csv");
  const Result ref = runCli("fuse " + with_header.string() + map + " -o " + a.string());
  ASSERT_EQ(ref.code, 0) << ref.out;
  const Result f = runCli("fuse " + body.string() + order + map + " -o " + b.string());
  ASSERT_EQ(f.code, 0) << f.out;
  EXPECT_TRUE(sameText(readText(a), readText(b)));
  const Result st = runCli("stream -" + order + map + " -o " + c.string() + " < " + body.string());
  ASSERT_EQ(st.code, 0) << st.out;
  EXPECT_NE(st.out.find("2000 rows fused in"), std::string::npos) << st.out;
  EXPECT_NE(st.out.find(" 0 malformed"), std::string::npos) << st.out;
  EXPECT_TRUE(sameText(readText(a), readText(c)));
  // Names it cannot place are named, with the flag.
  const Result unmapped =
      runCli("fuse " + body.string() + order + " --time-unit ms -o " + b.string());
  EXPECT_EQ(unmapped.code, 1);
  EXPECT_NE(unmapped.out.find("the header has: t_ms, gx"), std::string::npos) << unmapped.out;
  EXPECT_NE(unmapped.out.find("--columns t_s=HEADER"), std::string::npos) << unmapped.out;
  const Result two = runCli("fuse " + body.string() + order + order + " -o " + b.string());
  EXPECT_NE(two.out.find("two column orders given"), std::string::npos) << two.out;
}

}  // namespace
