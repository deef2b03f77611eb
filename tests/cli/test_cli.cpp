// End-to-end tests of the azimuth command line: output layout, bad-input messages, stdin, gzip.
#include <gtest/gtest.h>

#include <zlib.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "azimuth/core/status.hpp"
#include "cli_support.hpp"

namespace fs = std::filesystem;
using namespace clitest;

namespace {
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

// docs/NAME is the output of `azimuth ARGS`, byte for byte: the docs cannot drift from the code.
Result expectGeneratedDoc(const std::string& name, const std::string& args,
                          const std::string& dir = "docs") {
  const Result md = runCli(args);
  EXPECT_EQ(md.code, 0) << md.out;
  std::ifstream f(fs::path(AZIMUTH_SOURCE_DIR) / dir / name);
  EXPECT_TRUE(f.good()) << name;
  std::stringstream doc;
  doc << f.rdbuf();
  EXPECT_EQ(doc.str(), md.out) << dir << "/" << name << " is stale: regenerate it with azimuth "
                               << args << " > " << dir << "/" << name;
  return md;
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
  // Values outside a parameter's domain are refused, naming it (a time constant must be > 0, a
  // threshold >= 0; 0 where the help says "0 = off").
  r = runCli("fuse " + in.string() + " --param acc_lowpass_tau=-1");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("parameter 'acc_lowpass_tau' must be in [0.05, 30] s, or 0 (off)"),
            std::string::npos)
      << r.out;
  r = runCli("fuse " + in.string() + " --param mag_noise=-0.1");
  EXPECT_NE(r.out.find("parameter 'mag_noise' must be in [1e-06, 1] 1/sqrt(Hz)"), std::string::npos)
      << r.out;
  r = runCli("fuse " + in.string() + " --filter madgwick --param beta=nan");
  EXPECT_NE(r.out.find("must be a finite number"), std::string::npos) << r.out;
  r = runCli("fuse " + in.string() + " --param acc_lowpass_tau=0 --param declination_deg=-5");
  EXPECT_EQ(r.out.find("must be"), std::string::npos) << r.out;  // both allowed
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

namespace {
// 0.3 s of a sensor at rest with its reference (ENU): the smallest recording eval scores.
std::string staticRecording() {
  std::string text =
      "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z,qw,qx,qy,qz,movement\n";
  for (int i = 0; i < 30; ++i)
    text += std::to_string(0.01 * i) +
            ",0,0,0,0,0,-9.81,20,0,40,0,0.7071067811865476,0.7071067811865476,0,1\n";
  return text;
}
}  // namespace

TEST(Cli, EvalWritesResultsForADirectory) {
  const fs::path dir = tmp("evaldata");
  fs::create_directories(dir);
  std::ofstream(dir / "t1.csv") << staticRecording();
  const fs::path out = tmp("evalout");
  const Result r = runCli("eval --data " + dir.string() +
                          " --filter qkf --filter 'madgwick:beta=0.05' --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(fs::exists(out / "results.csv"));
  EXPECT_TRUE(fs::exists(out / "results.json"));
  EXPECT_NE(r.out.find("madgwick:beta=0.05"), std::string::npos) << r.out;
  // The reference itself, one row late: a static reference, so no error.
  const Result late = runCli("eval --data " + dir.string() +
                             " --filter qkf --late-reference 1 --out " + out.string());
  ASSERT_EQ(late.code, 0) << late.out;
  EXPECT_NE(late.out.find("reference, 1 row late                       0.00    0.00    0.00"),
            std::string::npos)
      << late.out;
  const Result bad = runCli("eval --data " + dir.string() + " --filter 'qkf:nope=1'");
  EXPECT_NE(bad.code, 0);
  EXPECT_NE(bad.out.find("no parameter 'nope'"), std::string::npos) << bad.out;
}

// --split FILE (trial, half): each half is a group of the tables; a file without the half
// column is refused, naming it.
TEST(Cli, EvalSplitMakesAGroupOfEachHalf) {
  const fs::path dir = tmp("splitdata");
  fs::create_directories(dir);
  for (const char* t : {"a.csv", "b.csv", "c.csv"}) std::ofstream(dir / t) << staticRecording();
  std::ofstream(dir / "split.txt") << "trial,half\na,1\nb,2\nc,2\n";
  std::ofstream(dir / "nohalf.txt") << "trial,group\na,1\n";
  const fs::path out = tmp("splitout");
  const Result r = runCli("eval --data " + dir.string() + " --filter qkf --split " +
                          (dir / "split.txt").string() + " --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("\nhalf 1\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("(1 trials)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\nhalf 2\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("(2 trials)"), std::string::npos) << r.out;
  const Result bad = runCli("eval --data " + dir.string() + " --filter qkf --split " +
                            (dir / "nohalf.txt").string() + " --out " + out.string());
  EXPECT_NE(bad.code, 0);
  EXPECT_NE(bad.out.find("half"), std::string::npos) << bad.out;
  EXPECT_NE(bad.out.find("missing column"), std::string::npos) << bad.out;
}

TEST(Cli, SimulateCalibrateAndFuseRawReadingsEndToEnd) {
  const fs::path d = tmp("e2e");
  fs::create_directories(d);
  const std::string cal = (d / "cal.json").string();
  fs::remove(cal);
  for (const auto& [scenario, sensor] : std::vector<std::pair<std::string, std::string>>{
           {"mag-turntable", "mag"}, {"accel-six-position", "accel"}, {"gyro-rates", "gyro"}}) {
    const std::string raw = (d / (scenario + ".csv")).string();
    Result r = runCli("simulate " + scenario + " -o " + raw);
    ASSERT_EQ(r.code, 0) << r.out;
    // The simulator's field is 50 uT; the magnetometer's output unit must be stated.
    r = runCli("calibrate " + sensor + " " + raw + " -o " + cal +
               (sensor == "mag" ? " --field-uT 50" : ""));
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_NE(r.out.find("wrote " + cal), std::string::npos) << r.out;
    if (sensor == "mag") {
      EXPECT_NE(r.out.find("Table 1"), std::string::npos) << r.out;
    }
  }
  std::ifstream f(cal);
  std::stringstream ss;
  ss << f.rdbuf();
  for (const char* s : {"\"magnetometer\"", "\"accelerometer\"", "\"gyroscope\"", "\"schema\""})
    EXPECT_NE(ss.str().find(s), std::string::npos) << s;
  // Raw readings of a motion scenario, fused through the calibration, against the truth.
  const std::string raw = (d / "random.csv").string(), truth = (d / "random_truth.csv").string();
  ASSERT_EQ(runCli("simulate random-motion --duration 30 -o " + raw + " --truth " + truth).code, 0);
  const Result fused = runCli("fuse " + raw + " --calibration " + cal + " --frame enu -o " +
                              (d / "fused.csv").string());
  ASSERT_EQ(fused.code, 0) << fused.out;
  // The raw readings fused through the fitted calibration follow the truth (reference in ENU).
  auto quatAt = [](const fs::path& p, int row, int first_col) {
    std::ifstream file(p);
    std::string l;
    for (int i = 0; i <= row; ++i) std::getline(file, l);
    std::vector<double> v;
    std::stringstream fields(l);
    for (std::string c; std::getline(fields, c, ',');) v.push_back(std::atof(c.c_str()));
    return std::array<double, 4>{v[first_col], v[first_col + 1], v[first_col + 2],
                                 v[first_col + 3]};
  };
  for (int row : {500, 1500, 2900}) {
    const auto a = quatAt(d / "fused.csv", row, 1), b = quatAt(truth, row, 10);
    const double dot = std::fabs(a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]);
    EXPECT_LT(2 * std::acos(std::min(1.0, dot)) * 180 / 3.141592653589793, 1.0) << "row " << row;
  }
  // A bad calibration file names the field.
  std::ofstream(d / "bad.json")
      << R"({"schema":"azimuth-calibration","version":1,"gyroscope":{"M":1}})";
  const Result bad = runCli("fuse " + raw + " --calibration " + (d / "bad.json").string());
  EXPECT_NE(bad.code, 0);
  EXPECT_NE(bad.out.find("gyroscope.M"), std::string::npos) << bad.out;
  // A degenerate session: the accelerometer session cut to four positions.
  std::ifstream in(d / "accel-six-position.csv");
  std::ofstream cut(d / "accel_cut.csv");
  for (std::string l; std::getline(in, l);)
    if (l.find("x_up") == std::string::npos && l.find("x_down") == std::string::npos)
      cut << l << "\n";
  cut.close();
  const Result deg = runCli("calibrate accel " + (d / "accel_cut.csv").string() + " -o " +
                            (d / "x.json").string());
  EXPECT_NE(deg.code, 0);
  EXPECT_NE(deg.out.find("missing"), std::string::npos) << deg.out;
}

TEST(Cli, SimulateIsDeterministicAndListsItsScenarios) {
  const fs::path a = tmp("sim_a.csv"), b = tmp("sim_b.csv");
  ASSERT_EQ(runCli("simulate mode2a-roll --duration 5 --seed 3 -o " + a.string()).code, 0);
  ASSERT_EQ(runCli("simulate mode2a-roll --duration 5 --seed 3 -o " + b.string()).code, 0);
  std::ifstream fa(a), fb(b);
  std::stringstream sa, sb;
  sa << fa.rdbuf();
  sb << fb.rdbuf();
  EXPECT_EQ(sa.str(), sb.str());
  EXPECT_GT(sa.str().size(), 1000u);
  const Result help = runCli("simulate --help");
  for (const char* s : {"mag-turntable", "accel-six-position", "gyro-rates", "mode1-static",
                        "mode2a-roll", "mode2b-pitch", "random-motion", "magnet"})
    EXPECT_NE(help.out.find(s), std::string::npos) << s;
  EXPECT_NE(runCli("simulate nope").code, 0);
}

// `azimuth paper` writes its page and data, and the numbers are the paper's where the simulator
// carries the paper's values as its truth (the fits recover them), and hold the paper's claims
// where it measured its own sensor: error separation beats the printed Table 4 figures, the
// q-KF reduces the measured attitude's heading error several-fold in every mode of Table 5. The
// page shows the figures summary.json holds.
TEST(Cli, PaperWritesItsReport) {
  const fs::path out = tmp("paper");
  const Result r = runCli("paper --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.out;
  for (const char* s : {"Table 1", "Table 3", "Eq. 17", "Table 4", "Table 5", "Mode 2(a)"})
    EXPECT_NE(r.out.find(s), std::string::npos) << s;
  for (const char* f :
       {"index.html", "plots/fig1.svg", "plots/fig2.svg", "plots/fig3_yaw.svg",
        "plots/fig4_yaw.svg", "plots/fig5_roll.svg", "fig1_characteristic_curves.csv"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  std::ifstream js(out / "summary.json");
  ASSERT_TRUE(js.good());
  const auto j = nlohmann::json::parse(js);
  const auto& shown = j.at("shown");
  const auto num = [&](const char* k) { return std::stod(shown.at(k).get<std::string>()); };
  EXPECT_NEAR(num("table1_k_x"), 1751.15, 1.0);          // Table 1's k_x [LSB per H_e]
  EXPECT_NEAR(num("table3_A10"), -0.0155254, 5e-4);      // Table 3's A10 [g]
  EXPECT_NEAR(num("eq17_K0_x"), -2.3843363, 0.02);       // eq. 17's bias of x [deg/s]
  EXPECT_LT(num("table4_error_separation_level"), 0.2);  // printed: 0.2 deg when level
  for (const char* mode : {"mode1-static", "mode2b-pitch", "mode2a-roll"}) {
    const auto& t5 = j.at("table5").at(mode);
    const double measured = t5.at("measured").get<double>();
    for (const char* f : {"qkf-paper", "ekf", "cf", "qkf"}) {
      const double e = t5.at(f).get<double>();
      EXPECT_TRUE(std::isfinite(e) && e > 0) << mode << " " << f;
      EXPECT_LT(2 * e, measured) << mode << " " << f << ": not better than acc + mag alone";
    }
  }
  // Issue 24's bar in the dynamic modes: the default filter (told the calibrated gyro's bias
  // uncertainty) at or below the q-KF and the EKF of the same run, and within 0.05 deg of the CF.
  // The static mode's maximum is qkf's first 0.3 s (docs/qkf.md, known limits): not asserted.
  for (const char* mode : {"mode2b-pitch", "mode2a-roll"}) {
    const auto& t5 = j.at("table5").at(mode);
    const double q = t5.at("qkf").get<double>();
    EXPECT_LE(q, t5.at("qkf-paper").get<double>()) << mode;
    EXPECT_LE(q, t5.at("ekf").get<double>()) << mode;
    EXPECT_LE(q, t5.at("cf").get<double>() + 0.05) << mode;
  }
  std::ifstream page(out / "index.html");
  std::stringstream html;
  html << page.rdbuf();
  for (const auto& [k, v] : shown.items()) {
    const std::string cell = ">" + v.get<std::string>();  // a cell's text, maybe with its mark
    const bool found = html.str().find(cell + "<") != std::string::npos ||
                       html.str().find(cell + " <span class='mark'") != std::string::npos;
    EXPECT_TRUE(found) << k << " = " << v << " is not on the page";
  }
}

// docs/parameters.md is the output of `azimuth filters --markdown`: the docs cannot drift from
// the parameter tables of the core. Every filter and every parameter of `azimuth filters` is in it.
TEST(Cli, ParameterDocsAreGeneratedFromTheCoreTables) {
  const Result md = expectGeneratedDoc("parameters.md", "filters --markdown");
  const Result plain = runCli("filters");
  for (const auto& l : lines(plain.out)) {
    if (l.rfind("    ", 0) != 0) continue;  // parameter lines: "    name = default unit  help"
    const std::string name = l.substr(4, l.find(' ', 4) - 4);
    EXPECT_NE(md.out.find("| `" + name + "`"), std::string::npos) << name;
  }
}

// The C API's parameter structs and status bits are generated from the same tables: every
// parameter of `qkf` is a field of az_qkf_params, every status bit an AZ_STATUS_ macro.
TEST(Cli, TheCApiParameterHeaderIsGeneratedFromTheCoreTables) {
  const Result h = expectGeneratedDoc("azimuth_params.h", "filters --c-header", "include/azimuth");
  const Result plain = runCli("filters qkf");
  int fields = 0;
  for (const auto& l : lines(plain.out)) {
    if (l.rfind("    ", 0) != 0) continue;
    const std::string name = l.substr(4, l.find(' ', 4) - 4);
    EXPECT_NE(h.out.find(" " + name + ";"), std::string::npos) << name;
    ++fields;
  }
  EXPECT_GE(fields, 21);
  EXPECT_NE(h.out.find("#define AZ_STATUS_PARAMS_REFUSED 0x400000u"), std::string::npos);
}

// `calibrate export` writes the file's models for firmware, MATLAB and other tools: the same
// numbers, the offset form h = -M^-1 o where the format holds it, clear refusals.
TEST(Cli, CalibrateExportWritesTheModelsInEachFormat) {
  const std::string cal = std::string(AZIMUTH_SOURCE_DIR) + "/embedded/firmware_calibration.json";
  const Result c = runCli("calibrate export " + cal);
  ASSERT_EQ(c.code, 0) << c.out;
  EXPECT_NE(c.out.find("#define AZ_CALIBRATION_INIT"), std::string::npos);
  EXPECT_NE(c.out.find("/* mag */ {{(az_real)0.15, (az_real)0.002, (az_real)-0.001,"),
            std::string::npos)
      << c.out;
  const Result m = runCli("calibrate export " + cal + " --format matlab");
  ASSERT_EQ(m.code, 0) << m.out;
  EXPECT_NE(m.out.find("o_mag = [12; -8; 5];"), std::string::npos) << m.out;
  const Result j = runCli("calibrate export " + cal + " --format json");
  ASSERT_EQ(j.code, 0) << j.out;
  const auto doc = nlohmann::json::parse(j.out);
  const auto& mag = doc.at("magnetometer");
  EXPECT_EQ(mag.at("unit"), "uT");
  // h = -M^-1 o: M h + o = 0.
  for (int i = 0; i < 3; ++i) {
    double r = mag.at("o")[static_cast<std::size_t>(i)].get<double>();
    for (int k = 0; k < 3; ++k)
      r += mag.at("M")[static_cast<std::size_t>(i)][static_cast<std::size_t>(k)].get<double>() *
           mag.at("h")[static_cast<std::size_t>(k)].get<double>();
    EXPECT_NEAR(r, 0.0, 1e-12) << i;
  }
  const Result bad = runCli("calibrate export " + cal + " --format xml");
  EXPECT_NE(bad.code, 0);
  EXPECT_NE(bad.out.find("xml not in {c-header,matlab,json}"), std::string::npos) << bad.out;
  const Result none = runCli("calibrate export");
  EXPECT_NE(none.code, 0);
  EXPECT_NE(none.out.find("give the calibration JSON to export"), std::string::npos) << none.out;
  const Result missing = runCli("calibrate export /nonexistent/cal.json");
  EXPECT_NE(missing.code, 0);
  EXPECT_NE(missing.out.find("/nonexistent/cal.json"), std::string::npos) << missing.out;
}

// docs/status.md is `azimuth filters --status --markdown`, and the plain help lists every bit of
// the core's table with its name and text: the bits are described in one place.
TEST(Cli, StatusDocsAndHelpAreTheCoreTable) {
  expectGeneratedDoc("status.md", "filters --status --markdown");
  const Result plain = runCli("filters --status");
  ASSERT_EQ(plain.code, 0);
  std::uint32_t all = 0;
  for (const auto& b : azimuth::kStatusBits) {
    EXPECT_EQ(all & b.bit, 0u) << b.name << " shares a bit";
    all |= b.bit;
    EXPECT_NE(plain.out.find(std::to_string(b.bit) + " " + b.name), std::string::npos) << b.name;
    EXPECT_NE(plain.out.find(b.text), std::string::npos) << b.name;
  }
  EXPECT_EQ(all, (1u << (sizeof(azimuth::kStatusBits) / sizeof(azimuth::kStatusBits[0]))) - 1)
      << "the table skips a bit";
}

// An output that is the input is refused before anything is opened: the recording survives.
TEST(Cli, OutputEqualToTheInputIsRefusedAndTheInputSurvives) {
  std::string text = header();
  for (int i = 0; i < 20; ++i) text += restRow(0.01 * i);
  const fs::path in = writeFile("rec.csv", text);
  for (const std::string& out : {in.string(), (in.parent_path() / "." / "rec.csv").string()}) {
    const Result r = runCli("fuse " + in.string() + " -o " + out);
    EXPECT_NE(r.code, 0) << out;
    EXPECT_NE(r.out.find("the output is the input"), std::string::npos) << r.out;
    EXPECT_EQ(readText(in), text) << "the input was changed";
  }
  const Result c = runCli("calibrate mag " + in.string() + " -o " + in.string());
  EXPECT_NE(c.code, 0);
  EXPECT_EQ(readText(in), text);
}

// A failed run leaves the existing output as it was (written beside it, renamed when complete),
// and leaves no temporary file behind.
TEST(Cli, AFailedRunLeavesTheExistingOutputUntouched) {
  std::string text = header();
  for (int i = 0; i < 20; ++i) text += restRow(0.01 * i);
  text += "0.5,0,0,0,0,0,-9.81,20,0\n";  // a short row: the run fails at its end
  const fs::path in = writeFile("bad.csv", text);
  const fs::path out = writeFile("out.csv", "precious\n");
  const Result r = runCli("fuse " + in.string() + " -o " + out.string());
  EXPECT_NE(r.code, 0);
  EXPECT_EQ(readText(out), "precious\n");
  for (const auto& e : fs::directory_iterator(out.parent_path()))
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
}

// -o /dev/stdout with standard output redirected to a file writes into the redirect target and
// leaves /dev/stdout the link it is (before, run as root, the link was renamed over: the redirect
// target stayed empty and /dev/stdout became a regular file).
TEST(Cli, OutputToDevStdoutRedirectedToAFileIsAStream) {
  std::string text = header();
  for (int i = 0; i < 20; ++i) text += restRow(0.01 * i);
  const fs::path in = writeFile("in.csv", text);
  const fs::path target = tmp("redirected.csv");
  const Result r = runShell("{ " + std::string(AZIMUTH_CLI) + " fuse " + in.string() +
                            " -o /dev/stdout > " + target.string() + "; }");
  EXPECT_EQ(r.code, 0) << r.out;
  const auto rows = lines(readText(target));
  ASSERT_EQ(rows.size(), 21u) << readText(target);
  EXPECT_EQ(rows[0].rfind("t_s,", 0), 0u) << rows[0];
  EXPECT_TRUE(fs::is_symlink("/dev/stdout"));
}

// An output is replaced the way a user expects: through a symbolic link the file it points to
// (the link stays a link), with its permission bits; a read-only file is refused, untouched; an
// interrupted run leaves no temporary behind (before: a regular file replaced the link, 644
// replaced 444 and 640, and each Ctrl-C left a .OUT.tmp-PID-N of tens of MB).
TEST(Cli, OutputsKeepLinksAndModesRefuseReadOnlyAndLeaveNoTemporary) {
  std::string text = header();
  for (int i = 0; i < 20; ++i) text += restRow(0.01 * i);
  const fs::path in = writeFile("in.csv", text);
  const fs::path real = writeFile("real.csv", "old\n"), link = tmp("link.csv");
  fs::permissions(real, fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read);
  fs::create_symlink(real, link);
  Result r = runCli("fuse " + in.string() + " -o " + link.string());
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(fs::is_symlink(link));
  EXPECT_EQ(lines(readText(real)).size(), 21u);
  EXPECT_EQ(fs::status(real).permissions(),
            fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read);
  const fs::path ro = writeFile("ro.csv", "keep\n");
  fs::permissions(ro, fs::perms::owner_read | fs::perms::group_read | fs::perms::others_read);
  r = runCli("fuse " + in.string() + " -o " + ro.string());
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("read-only"), std::string::npos) << r.out;
  EXPECT_EQ(readText(ro), "keep\n");
  // Interrupted while it waits for more input: the temporary it was writing is removed.
  std::string longer = header();
  for (int i = 0; i < 3000; ++i) longer += restRow(0.01 * i);
  const fs::path in2 = writeFile("in2.csv", longer);
  const fs::path out = tmp("interrupted.csv");
  const std::string dir = out.parent_path().string();
  // (up to 4 s for the temporary to appear, under load; the input stays open 5 s)
  r = runShell("{ cat " + in2.string() + "; sleep 5; } | { exec 3<&0; " + AZIMUTH_CLI +
               " fuse - -o " + out.string() + " <&3 & pid=$!; for i in $(seq 40); do ls -a " + dir +
               " | grep -q tmp- && break; sleep 0.1; done; echo temporaries $(ls -a " + dir +
               " | grep -c tmp-); kill -INT $pid; wait $pid; }");
  EXPECT_NE(r.out.find("temporaries 1"), std::string::npos) << "it was writing: " << r.out;
  EXPECT_FALSE(fs::exists(out));
  for (const auto& e : fs::directory_iterator(out.parent_path()))
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
}

// Output time stamps keep what the input had: epoch seconds with milliseconds are not rounded to
// 12 significant digits (before, 2100 of 6000 epoch rows shared a t_s).
TEST(Cli, EpochTimeStampsKeepTheirMilliseconds) {
  std::string text = "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n";
  for (int i = 0; i < 100; ++i)
    text += "1735000000." + std::to_string(100 + 4 * i) + ",0,0,0,0,0,9.81\n";
  const fs::path in = writeFile("epoch.csv", text);
  const Result r = runCli("fuse " + in.string() + " -o " + tmp("epoch_out.csv").string());
  ASSERT_EQ(r.code, 0) << r.out;
  const auto rows = lines(readText(tmp("epoch_out.csv")));
  ASSERT_EQ(rows.size(), 101u);
  EXPECT_EQ(rows[1].substr(0, rows[1].find(',')), "1735000000.1");
  EXPECT_EQ(rows[2].substr(0, rows[2].find(',')), "1735000000.104");
  EXPECT_EQ(rows[100].substr(0, rows[100].find(',')), "1735000000.496");
}

// calibrate -o to a device writes without reading it first (it used to block on /dev/stdout) and a
// full device is an error.
TEST(Cli, CalibrateWritesToDevicesWithoutReadingThem) {
  const fs::path d = tmp("sess");
  ASSERT_EQ(runCli("simulate mag-turntable -o " + (d.string() + ".csv")).code, 0);
  const Result r =
      runCli("calibrate mag " + d.string() + ".csv --dip-deg 60 --field-uT 50 -o /dev/stdout");
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("\"magnetometer\""), std::string::npos);
  if (fs::exists("/dev/full")) {
    const Result full =
        runCli("calibrate mag " + d.string() + ".csv --dip-deg 60 --field-uT 50 -o /dev/full");
    EXPECT_NE(full.code, 0);
  }
}

// eval scores every file it can: one broken file and one without a reference among good ones are
// reported by name and reason, the rest is written, the exit status says that something failed.
TEST(Cli, EvalScoresWhatItCanAndReportsEveryFailure) {
  const fs::path dir = tmp("mixed");
  fs::create_directories(dir);
  const std::string head =
      "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z,qw,qx,qy,qz\n";
  std::string good = head;
  for (int i = 0; i < 30; ++i)
    good += std::to_string(0.01 * i) +
            ",0,0,0,0,0,-9.81,20,0,40,0,0.7071067811865476,0.7071067811865476,0\n";
  std::ofstream(dir / "a_good.csv") << good;
  std::ofstream(dir / "b_broken.csv") << head << "0,0,0\n";
  std::ofstream(dir / "c_noref.csv") << header() << restRow(0) << restRow(0.01);
  const fs::path out = tmp("out");
  const Result r = runCli("eval --data " + dir.string() + " --filter qkf --out " + out.string());
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("2 of 3 runs failed"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("b_broken"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("c_noref"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("no reference columns"), std::string::npos) << r.out;
  const std::string results = readText(out / "results.csv");
  EXPECT_NE(results.find("a_good,qkf"), std::string::npos) << results;
  const std::string json = readText(out / "results.json");
  EXPECT_NE(json.find("\"failures\""), std::string::npos);
  EXPECT_NE(json.find("b_broken"), std::string::npos);
}

// Numeric options are range-checked (NaN and infinity too), options that do not apply are
// refused: each used to be accepted silently or to end in undefined behaviour.
TEST(Cli, NumericOptionsAreRangeCheckedAndInapplicableOnesRefused) {
  const std::string x = tmp("x.csv").string();
  const std::string ex = std::string(AZIMUTH_SOURCE_DIR) + "/examples/synthetic_rotation.csv.gz";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"simulate mode1-static --duration 1e300 -o " + x, "--duration"},
      {"simulate mode1-static --duration inf -o " + x, "--duration"},
      {"simulate mode1-static --duration nan -o " + x, "--duration"},
      {"simulate mode1-static --duration -1 -o " + x, "--duration"},
      {"simulate mag-turntable --duration 5 -o " + x, "does not apply to the session scenario"},
      {"simulate zoo --count 0 -o " + x, "--count"},
      {"fuse " + ex + " --rate 1e-300 -o " + x, "--rate"},
      {"fuse " + ex + " --rate nan -o " + x, "--rate"},
      {"fuse " + ex + " --param declination_deg=1e308 -o " + x, "declination_deg"},
      {"calibrate mag " + ex + " --dip-deg 200 -o " + x, "--dip-deg"},
  };
  for (const auto& [args, needle] : cases) {
    const Result r = runCli(args);
    EXPECT_NE(r.code, 0) << args;
    EXPECT_NE(r.out.find(needle), std::string::npos) << args << "\n" << r.out;
  }
  // --positions on a session that labels its positions.
  const fs::path sess = tmp("acc.csv");
  ASSERT_EQ(runCli("simulate accel-six-position -o " + sess.string()).code, 0);
  const Result p = runCli("calibrate accel " + sess.string() + " --positions z_up,z_down -o " + x);
  EXPECT_NE(p.code, 0);
  EXPECT_NE(p.out.find("drop --positions"), std::string::npos) << p.out;
}
