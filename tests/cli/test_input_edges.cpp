// The smaller cases of issue 26.9, each as a user meets it: what the command says and does.
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "cli_support.hpp"

namespace {

using namespace clitest;

fs::path write(const std::string& name, const std::string& text) {
  const fs::path p = tmp(name);
  std::ofstream(p, std::ios::binary) << text;
  return p;
}

std::string rows(int n, const std::string& t_expr_prefix, double step) {
  std::string s = "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n";
  for (int i = 0; i < n; ++i)
    s += t_expr_prefix + std::to_string(step * i) + ",0.01,0,0,0,0,9.81\n";
  return s;
}

// Stamps that never advance (all equal, or 1e300 + t) stop with the flag to give (before: exit 0,
// "tilt fused 0", no word); with --no-unit-check a warning says that no step was fused.
TEST(InputEdges, TimeStampsThatDoNotAdvanceAreNamed) {
  const fs::path equal = write("equal.csv", rows(300, "5", 0.0));
  const Result r = runCli("fuse " + equal.string() + " -o " + tmp("o.csv").string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("time: the time stamps do not advance (300 rows, every one at t = 5"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("give --rate HZ"), std::string::npos);
  std::string huge = "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n";
  for (int i = 0; i < 300; ++i) huge += "1e300,0.01,0,0,0,0,9.81\n";
  const Result h =
      runCli("fuse " + write("huge.csv", huge).string() + " -o " + tmp("o.csv").string());
  EXPECT_EQ(h.code, 1);
  EXPECT_NE(h.out.find("do not advance"), std::string::npos) << h.out;
  // Past --no-unit-check (the user's call) the run is said to have fused nothing after its first.
  const Result forced =
      runCli("fuse " + equal.string() + " --no-unit-check -o " + tmp("o.csv").string());
  EXPECT_EQ(forced.code, 0);
  EXPECT_NE(forced.out.find("warning: no sample after the first was fused"), std::string::npos)
      << forced.out;
  EXPECT_EQ(runCli("fuse " + equal.string() + " --rate 100 -o " + tmp("o.csv").string()).code, 0);
}

// A file cut while it was written ends in a partial line: the rows before it are written and the
// line is reported (before: exit 1 and no output at all). A bad line elsewhere still stops.
TEST(InputEdges, ACutLastLineKeepsTheRowsAndIsReported) {
  std::string text = rows(200, "", 0.01);
  text += "2.00,0.01,0";  // the power went off here
  const fs::path in = write("cut.csv", text), out = tmp("cut_out.csv");
  const Result r = runCli("fuse " + in.string() + " -o " + out.string());
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("the input ends in a cut line (no line ending), not fused"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("cut.csv:202"), std::string::npos) << r.out;
  EXPECT_EQ(lines(readText(out)).size(), 201u) << "the header and the 200 whole rows";
  std::string middle = rows(200, "", 0.01);
  middle.insert(middle.find("\n1.000000") + 1, "oops\n");
  const Result bad = runCli("fuse " + write("middle.csv", middle).string() + " -o " + out.string());
  EXPECT_EQ(bad.code, 1) << "a malformed line inside the file is an error";
}

// A header of 100 000 columns (under the line limit) is checked in one pass (before: pairwise,
// over a minute, deaf to Ctrl-C), and the message does not repeat it in full.
TEST(InputEdges, AVeryWideHeaderIsCheckedInOnePassAndListedShort) {
  std::string h, v;
  for (int i = 0; i < 100000; ++i) {
    h += (i ? ",c" : "c") + std::to_string(i);
    v += (i ? ",1" : "1");
  }
  const fs::path wide = write("wide.csv", h + "\n" + v + "\n");
  const Result r = runCli("fuse " + wide.string() + " -o " + tmp("o.csv").string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("... (99960 more)"), std::string::npos) << r.out.substr(0, 300);
  EXPECT_LT(r.out.size(), 2000u);
  const fs::path dup = write("dup.csv", h + ",C5\n" + v + ",1\n");
  const Result d = runCli("fuse " + dup.string() + " -o " + tmp("o.csv").string());
  EXPECT_NE(d.out.find("duplicate column name (columns 6 and 100001)"), std::string::npos)
      << d.out.substr(0, 300);
}

TEST(InputEdges, ColumnsThatIsNotAMappingFileIsRefused) {
  const fs::path in = write("in.csv", rows(100, "", 0.01));
  const Result dir = runCli("fuse " + in.string() + " --columns " + tmp("").string() + " -o " +
                            tmp("o.csv").string());
  EXPECT_EQ(dir.code, 1);
  EXPECT_NE(dir.out.find("nor a mapping file (a directory)"), std::string::npos) << dir.out;
  const Result zero =
      runCli("fuse " + in.string() + " --columns /dev/zero -o " + tmp("o.csv").string());
  EXPECT_EQ(zero.code, 1);
  EXPECT_NE(zero.out.find("not a regular file: a device or a pipe"), std::string::npos) << zero.out;
}

// A calibration file with a key given twice, or a number beyond a double, is refused by name.
TEST(InputEdges, ACalibrationFileWithADuplicateKeyOrAHugeNumberIsRefusedByName) {
  const fs::path in = write("in.csv", rows(100, "", 0.01));
  const std::string ok = R"("gyroscope": {"M": [[1,0,0],[0,1,0],[0,0,1]], "o": [0,0,0]})";
  const fs::path dup =
      write("dup.json", R"({"schema": "azimuth-calibration", "version": 1, )" + ok +
                            R"(, "gyroscope": {"M": [[2,0,0],[0,2,0],[0,0,2]], "o": [0,0,0]}})");
  const Result d = runCli("fuse " + in.string() + " --calibration " + dup.string() + " -o " +
                          tmp("o.csv").string());
  EXPECT_EQ(d.code, 1);
  EXPECT_NE(d.out.find("dup.json: the key 'gyroscope' is given twice in one object"),
            std::string::npos)
      << d.out;
  const fs::path big = write(
      "big.json",
      R"({"schema": "azimuth-calibration", "version": 1, "gyroscope": {"M": [[1e400,0,0],[0,1,0],[0,0,1]], "o": [0,0,0]}})");
  const Result b = runCli("fuse " + in.string() + " --calibration " + big.string() + " -o " +
                          tmp("o.csv").string());
  EXPECT_NE(b.out.find("big.json: not valid JSON: a number beyond the range of a double"),
            std::string::npos)
      << b.out;
}

// eval skips what it cannot examine (a symbolic-link loop) and says so, and runs again over a
// directory that holds its own earlier results.
TEST(InputEdges, EvalSkipsALinkLoopAndRerunsOverItsOwnResults) {
  const fs::path dir = tmp("data");
  fs::create_directories(dir);
  fs::copy_file(std::string(AZIMUTH_SOURCE_DIR) + "/examples/synthetic_rotation.csv.gz",
                dir / "synthetic_rotation.csv.gz", fs::copy_options::overwrite_existing);
  if (!fs::is_symlink(dir / "loop")) fs::create_symlink("loop", dir / "loop");
  const Result r = runCli("eval --data " + dir.string() + " -o " + dir.string());
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("eval: skipped " + (dir / "loop").string() + ": Too many levels"),
            std::string::npos)
      << r.out;
  const Result again = runCli("eval --data " + dir.string() + " -o " + dir.string());
  EXPECT_EQ(again.code, 0) << again.out;
}

// True north where the World Magnetic Model cannot give it: at a pole the declination is relative
// to the --lon meridian (said), and a date decades from the model is refused.
TEST(InputEdges, TrueNorthSaysWhatThePoleAndADistantDateMean) {
  const fs::path in = write("in.csv", rows(100, "", 0.01));
  const Result pole =
      runCli("fuse " + in.string() + " --lat 90 --lon 33 -o " + tmp("o.csv").string());
  EXPECT_EQ(pole.code, 0) << pole.out;
  EXPECT_NE(pole.out.find("at the pole (latitude 90.0000) true north is the direction of the "
                          "meridian of --lon 33.0000"),
            std::string::npos)
      << pole.out;
  const Result old = runCli("fuse " + in.string() + " --lat 48 --lon 11 --date 1990-06-01 -o " +
                            tmp("o.csv").string());
  EXPECT_EQ(old.code, 1);
  EXPECT_NE(old.out.find("is decades from the World Magnetic Model 2025's validity"),
            std::string::npos)
      << old.out;
  const Result soon = runCli("fuse " + in.string() + " --lat 48 --lon 11 --date 2031-06-01 -o " +
                             tmp("o.csv").string());
  EXPECT_EQ(soon.code, 0);
  EXPECT_NE(soon.out.find("warning: 2031.41 is outside"), std::string::npos) << soon.out;
}

}  // namespace
