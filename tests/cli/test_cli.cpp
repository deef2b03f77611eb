// End-to-end tests of the azimuth command line: output layout, bad-input messages, stdin, gzip.
#include <gtest/gtest.h>

#include <zlib.h>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace fs = std::filesystem;

namespace {
struct Result {
  int code;
  std::string out;  // stdout + stderr
};

Result runCli(const std::string& args) {
  const std::string cmd = std::string(AZIMUTH_CLI) + " " + args + " 2>&1";
  Result r{0, ""};
  FILE* p = popen(cmd.c_str(), "r");
  std::array<char, 4096> buf{};
  while (fgets(buf.data(), buf.size(), p)) r.out += buf.data();
  const int st = pclose(p);
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

fs::path tmp(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / "azimuth_cli_test";
  fs::create_directories(d);
  return d / name;
}

std::string header() {
  return "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z\n";
}
std::string restRow(double t) {
  std::ostringstream s;
  s << t << ",0,0,0,0,0,-9.81,20,0,40\n";
  return s.str();
}
fs::path writeFile(const std::string& name, const std::string& text) {
  const fs::path p = tmp(name);
  std::ofstream(p) << text;
  return p;
}
std::vector<std::string> lines(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream in(s);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}
}  // namespace

TEST(Cli, FuseWritesOneRowPerInputRow) {
  std::string text = header();
  for (int i = 0; i < 50; ++i) text += restRow(0.01 * i);
  const fs::path in = writeFile("rest.csv", text), out = tmp("rest_out.csv");
  const Result r = runCli("fuse " + in.string() + " -o " + out.string());
  ASSERT_EQ(r.code, 0) << r.out;
  std::ifstream f(out);
  std::stringstream ss;
  ss << f.rdbuf();
  const auto l = lines(ss.str());
  ASSERT_EQ(l.size(), 51u);
  EXPECT_EQ(l[0],
            "t_s,qw,qx,qy,qz,yaw_deg,pitch_deg,roll_deg,heading_deg,bias_x,bias_y,bias_z,status");
  EXPECT_NE(l[1].find(",1,0,0,0,"), std::string::npos) << l[1];  // level, heading north
}

TEST(Cli, FuseReadsGzipAndStdinAndWritesEnu) {
  std::string text = header();
  for (int i = 0; i < 20; ++i) text += restRow(0.01 * i);
  const fs::path gz = tmp("rest.csv.gz");
  gzFile g = gzopen(gz.string().c_str(), "wb");
  gzwrite(g, text.data(), static_cast<unsigned>(text.size()));
  gzclose(g);
  Result r = runCli("fuse " + gz.string() + " --frame enu");
  ASSERT_EQ(r.code, 0) << r.out;
  // Level and facing north in ENU: yaw 90 deg (x_b points north = 90 deg from east), but the
  // body z axis points down, so roll is 180 deg.
  const auto l = lines(r.out);
  ASSERT_GE(l.size(), 21u);
  EXPECT_NE(l[5].find(",90,"), std::string::npos) << l[5];
  r = runCli("fuse - < " + gz.string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_GE(lines(r.out).size(), 21u);
}

TEST(Cli, MissingColumnIsNamed) {
  const fs::path in = writeFile("nocol.csv", "t_s,gyr_x,gyr_y,acc_x,acc_y,acc_z\n0,0,0,0,0,-9.8\n");
  const Result r = runCli("fuse " + in.string());
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("nocol.csv:1"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("gyr_z"), std::string::npos) << r.out;
}

TEST(Cli, TextWhereANumberBelongsIsNamedWithLineAndColumn) {
  const fs::path in =
      writeFile("text.csv", header() + restRow(0) + "0.01,0,0,0,0,abc,-9.81,20,0,40\n");
  const Result r = runCli("fuse " + in.string());
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("text.csv:3: column 'acc_y': not a number: 'abc'"), std::string::npos)
      << r.out;
}

TEST(Cli, TimeGoingBackwardsIsAnError) {
  const fs::path in = writeFile("back.csv", header() + restRow(0.02) + restRow(0.01));
  const Result r = runCli("fuse " + in.string());
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("back.csv:3: column 't_s': time goes backwards"), std::string::npos)
      << r.out;
}

TEST(Cli, WrongFieldCountAndMissingFileAreErrors) {
  const fs::path in = writeFile("short.csv", header() + "0,0,0\n");
  Result r = runCli("fuse " + in.string());
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("short.csv:2"), std::string::npos) << r.out;
  r = runCli("fuse /nonexistent/file.csv");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("cannot open"), std::string::npos) << r.out;
  r = runCli("fuse " + in.string() + " --filter nope");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("unknown filter 'nope'"), std::string::npos) << r.out;
  r = runCli("fuse " + in.string() + " --param bogus=1");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("no parameter 'bogus'"), std::string::npos) << r.out;
}

TEST(Cli, NanSamplesAreFlaggedNotDropped) {
  std::string text = header() + restRow(0) + restRow(0.01);
  text += "0.02,0,0,0,0,0,-9.81,nan,nan,nan\n";  // mag missing: tilt only (16 | 128)
  text += "0.03,0,0,0,,,,20,0,40\n";             // acc missing: prediction only (8)
  text += "0.04,nan,0,0,0,0,-9.81,20,0,40\n";    // gyro missing (4)
  const fs::path in = writeFile("nan.csv", text);
  const Result r = runCli("fuse " + in.string() + " -o " + tmp("nan_out.csv").string());
  ASSERT_EQ(r.code, 0) << r.out;
  std::ifstream f(tmp("nan_out.csv"));
  std::stringstream ss;
  ss << f.rdbuf();
  const auto l = lines(ss.str());
  ASSERT_EQ(l.size(), 6u);
  auto status = [&](size_t i) { return std::stoi(l[i].substr(l[i].rfind(',') + 1)); };
  EXPECT_EQ(status(3) & (16 | 128 | 256), 16 | 128);
  EXPECT_EQ(status(4) & (8 | 128), 8);
  EXPECT_EQ(status(5) & 4, 4);
  EXPECT_NE(r.out.find("missing gyr 1, acc 1, mag 1"), std::string::npos) << r.out;
}

TEST(Cli, RowsBeforeInitialisationAreNanAndFlagged) {
  std::string text = header() + "0,0,0,0,nan,nan,nan,20,0,40\n" + restRow(0.01);
  const fs::path in = writeFile("late.csv", text);
  const Result r = runCli("fuse " + in.string());
  ASSERT_EQ(r.code, 0) << r.out;
  const auto l = lines(r.out);
  ASSERT_GE(l.size(), 3u);
  EXPECT_NE(l[1].find("0,nan,nan,nan,nan"), std::string::npos) << l[1];
}

TEST(Cli, EvalWritesResultsForADirectory) {
  const fs::path dir = tmp("evaldata");
  fs::create_directories(dir);
  std::string text =
      "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z,qw,qx,qy,qz,movement\n";
  for (int i = 0; i < 30; ++i)
    text += std::to_string(0.01 * i) +
            ",0,0,0,0,0,-9.81,20,0,40,0,0.7071067811865476,0.7071067811865476,0,1\n";
  std::ofstream(dir / "t1.csv") << text;
  const fs::path out = tmp("evalout");
  const Result r = runCli("eval --data " + dir.string() +
                          " --filter qkf --filter 'madgwick:beta=0.05' --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(fs::exists(out / "results.csv"));
  EXPECT_TRUE(fs::exists(out / "results.json"));
  EXPECT_NE(r.out.find("madgwick:beta=0.05"), std::string::npos) << r.out;
  const Result bad = runCli("eval --data " + dir.string() + " --filter 'qkf:nope=1'");
  EXPECT_NE(bad.code, 0);
  EXPECT_NE(bad.out.find("no parameter 'nope'"), std::string::npos) << bad.out;
}
