// Users' own recordings through `azimuth fuse`: units stated, checked and converted, other column
// names and separators, gaps, true north, the calibration's output unit, and one CLI grammar.
// Every recording is derived from one simulated motion (SI readings, exact truth) by rescaling or
// renaming its columns, so the right answer is known: the SI recording's own output.
#include <cmath>
#include <map>

#include "cli/cli_support.hpp"

namespace {
using namespace clitest;

struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
};

Table readTable(const fs::path& p) {
  Table t;
  const auto ls = lines(readText(p));
  const auto split = [](const std::string& l) {
    std::vector<std::string> f;
    std::stringstream ss(l);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    return f;
  };
  t.header = split(ls.at(0));
  for (std::size_t i = 1; i < ls.size(); ++i) t.rows.push_back(split(ls[i]));
  return t;
}

int col(const Table& t, const std::string& name) {
  for (std::size_t i = 0; i < t.header.size(); ++i)
    if (t.header[i] == name) return static_cast<int>(i);
  ADD_FAILURE() << "no column " << name;
  return 0;
}

/// Writes `t` with the columns whose name starts with a key of `scale` multiplied by its value,
/// headers renamed by `rename`, fields joined by `sep`.
fs::path writeVariant(const Table& t, const std::string& name, std::map<std::string, double> scale,
                      char sep = ',', std::map<std::string, std::string> rename = {}) {
  std::ostringstream o;
  o.precision(17);
  for (std::size_t i = 0; i < t.header.size(); ++i) {
    const auto r = rename.find(t.header[i]);
    o << (i ? std::string(1, sep) : "") << (r == rename.end() ? t.header[i] : r->second);
  }
  o << "\n";
  for (const auto& row : t.rows) {
    for (std::size_t i = 0; i < row.size(); ++i) {
      double k = 1;
      for (const auto& [prefix, v] : scale)
        if (t.header[i].rfind(prefix, 0) == 0) k = v;
      o << (i ? std::string(1, sep) : "");
      if (k == 1 || row[i] == "nan")
        o << row[i];
      else
        o << std::stod(row[i]) * k;
    }
    o << "\n";
  }
  const fs::path p = tmp(name);
  std::ofstream(p) << o.str();
  return p;
}

/// A 30 s random motion at 100 Hz in SI units (the simulator's truth file, BROAD layout).
const Table& motion() {
  static const Table t = [] {
    const fs::path p = tmp("motion.csv");
    const Result r = runCli("simulate random-motion --duration 30 -o " + tmp("raw.csv").string() +
                            " --truth " + p.string());
    EXPECT_EQ(r.code, 0) << r.out;
    return readTable(p);
  }();
  return t;
}

/// Largest angle [deg] between the quaternions of two fuse outputs, row by row.
double maxAngleDeg(const fs::path& a, const fs::path& b) {
  const Table x = readTable(a), y = readTable(b);
  EXPECT_EQ(x.rows.size(), y.rows.size());
  double worst = 0;
  const int w = col(x, "qw");
  for (std::size_t i = 0; i < std::min(x.rows.size(), y.rows.size()); ++i) {
    double dot = 0;
    for (int k = 0; k < 4; ++k) dot += std::stod(x.rows[i][w + k]) * std::stod(y.rows[i][w + k]);
    double d2 = 0;
    for (int k = 0; k < 4; ++k) {
      const double e =
          std::stod(x.rows[i][w + k]) - (dot < 0 ? -1 : 1) * std::stod(y.rows[i][w + k]);
      d2 += e * e;
    }
    worst = std::max(worst, 4 * std::asin(std::min(1.0, std::sqrt(d2) / 2)) * 180 / M_PI);
  }
  return worst;
}

fs::path fuseOk(const fs::path& in, const std::string& flags, const std::string& out_name) {
  const fs::path out = tmp(out_name);
  const Result r = runCli("fuse " + in.string() + " " + flags + " -o " + out.string());
  EXPECT_EQ(r.code, 0) << r.out;
  return out;
}

TEST(UserRecordings, EachUnitMistakeStopsWithTheFlagToUse) {
  const Table& t = motion();
  const double deg = 180 / M_PI;
  struct Case {
    std::string name;
    std::map<std::string, double> scale;
    std::string expect;
  };
  const std::vector<Case> cases = {
      {"acc_in_g", {{"acc_", 1 / 9.80665}}, "--acc-unit g"},
      {"mag_in_gauss", {{"mag_", 0.01}}, "--mag-unit G"},
      {"mag_in_nT", {{"mag_", 1000}}, "--mag-unit nT"},
      {"mag_normalised", {{"mag_", 1 / 50.0}}, "--mag-unit any"},
      {"gyr_in_deg", {{"gyr_", deg}}, "--gyr-unit deg/s"},
      {"time_in_ms", {{"t_s", 1000}}, "--time-unit ms"},
  };
  for (const auto& c : cases) {
    const fs::path in = writeVariant(t, c.name + ".csv", c.scale);
    const Result r = runCli("fuse " + in.string() + " -o " + tmp(c.name + ".out").string());
    EXPECT_NE(r.code, 0) << c.name << ": " << r.out;
    EXPECT_NE(r.out.find(c.expect), std::string::npos) << c.name << ": " << r.out;
    EXPECT_NE(r.out.find("--no-unit-check"), std::string::npos) << r.out;
    EXPECT_FALSE(fs::exists(tmp(c.name + ".out"))) << "no output from a refused run";
    // Asked for explicitly, the same file is fused.
    const Result forced = runCli("fuse " + in.string() + " --no-unit-check -o /dev/null");
    EXPECT_EQ(forced.code, 0) << forced.out;
  }
  // The same recording stated right: fused to the same orientation as in SI units.
  const fs::path si = fuseOk(writeVariant(t, "si.csv", {}), "", "si.out");
  const std::vector<std::pair<Case, std::string>> stated = {
      {cases[0], "--acc-unit g"},   {cases[1], "--mag-unit G"},     {cases[2], "--mag-unit nT"},
      {cases[3], "--mag-unit any"}, {cases[4], "--gyr-unit deg/s"}, {cases[5], "--time-unit ms"}};
  for (const auto& [c, flag] : stated) {
    const fs::path out =
        fuseOk(writeVariant(t, c.name + "_ok.csv", c.scale), flag, c.name + "_ok.out");
    EXPECT_LT(maxAngleDeg(si, out), 0.01) << c.name << " with " << flag;
  }
  // A unit the command line does not know is refused by name.
  const Result bad = runCli("fuse " + tmp("si.csv").string() + " --acc-unit mg -o /dev/null");
  EXPECT_NE(bad.code, 0);
  EXPECT_NE(bad.out.find("--acc-unit"), std::string::npos) << bad.out;
}

TEST(UserRecordings, RawReadingsWithoutACalibrationAndCalibratedOnesWithOne) {
  const fs::path d = tmp("cal");
  const std::string raw = (d.parent_path() / "raw_motion.csv").string(),
                    truth = (d.parent_path() / "truth_motion.csv").string(),
                    cal = (d.parent_path() / "cal.json").string();
  ASSERT_EQ(runCli("simulate random-motion --duration 20 -o " + raw + " --truth " + truth).code, 0);
  for (const auto& [scenario, sensor] :
       std::vector<std::pair<std::string, std::string>>{{"mag-turntable", "mag --field-uT 50"},
                                                        {"accel-six-position", "accel"},
                                                        {"gyro-rates", "gyro"}}) {
    const std::string session = (d.parent_path() / (scenario + ".csv")).string();
    ASSERT_EQ(runCli("simulate " + scenario + " -o " + session).code, 0);
    const Result c = runCli("calibrate " + sensor + " " + session + " -o " + cal);
    ASSERT_EQ(c.code, 0) << c.out;
  }
  const Result no_cal = runCli("fuse " + raw + " -o /dev/null");
  EXPECT_NE(no_cal.code, 0);
  EXPECT_NE(no_cal.out.find("raw counts"), std::string::npos) << no_cal.out;
  EXPECT_NE(no_cal.out.find("--calibration"), std::string::npos) << no_cal.out;
  const Result twice = runCli("fuse " + truth + " --calibration " + cal + " -o /dev/null");
  EXPECT_NE(twice.code, 0);
  EXPECT_NE(twice.out.find("look calibrated already"), std::string::npos) << twice.out;
  EXPECT_EQ(runCli("fuse " + raw + " --calibration " + cal + " -o /dev/null").code, 0);
  // A unit flag for a sensor that the calibration converts cannot apply.
  const Result both =
      runCli("fuse " + raw + " --calibration " + cal + " --acc-unit g -o /dev/null");
  EXPECT_NE(both.code, 0);
  EXPECT_NE(both.out.find("calibrates the accelerometer"), std::string::npos) << both.out;
}

TEST(UserRecordings, CalibrateMagStatesItsOutputUnit) {
  const std::string session = tmp("turntable.csv").string();
  ASSERT_EQ(runCli("simulate mag-turntable -o " + session).code, 0);
  const Result none = runCli("calibrate mag " + session + " -o " + tmp("a.json").string());
  EXPECT_NE(none.code, 0);
  for (const char* hint : {"--field-uT", "--lat", "--mag-unit any"})
    EXPECT_NE(none.out.find(hint), std::string::npos) << none.out;
  EXPECT_FALSE(fs::exists(tmp("a.json")));
  ASSERT_EQ(
      runCli("calibrate mag " + session + " --mag-unit any -o " + tmp("any.json").string()).code,
      0);
  EXPECT_NE(readText(tmp("any.json")).find("\"unit\": \"any\""), std::string::npos);
  const Result wmm =
      runCli("calibrate mag " + session + " --lat 48.15 --lon 11.58 --date 2026-06-01 -o " +
             tmp("wmm.json").string());
  ASSERT_EQ(wmm.code, 0) << wmm.out;
  EXPECT_NE(wmm.out.find("World Magnetic Model"), std::string::npos) << wmm.out;
  EXPECT_NE(readText(tmp("wmm.json")).find("\"unit\": \"uT\""), std::string::npos);
  const Result twice = runCli("calibrate mag " + session + " --field-uT 50 --lat 1 --lon 2 -o " +
                              tmp("b.json").string());
  EXPECT_NE(twice.code, 0);
  EXPECT_NE(twice.out.find("use one"), std::string::npos) << twice.out;
}

TEST(UserRecordings, MappedColumnsAndOtherSeparatorsFuseLikeTheStandardLayout) {
  const Table& t = motion();
  const fs::path si = fuseOk(writeVariant(t, "si.csv", {}), "", "si.out");
  const std::map<std::string, std::string> names = {
      {"t_s", "Timestamp"}, {"gyr_x", "GyroX"}, {"gyr_y", "GyroY"}, {"gyr_z", "GyroZ"},
      {"acc_x", "AccX"},    {"acc_y", "AccY"},  {"acc_z", "AccZ"},  {"mag_x", "MagX"},
      {"mag_y", "MagY"},    {"mag_z", "MagZ"}};
  std::string spec;
  for (const auto& [k, v] : names) spec += (spec.empty() ? "" : ",") + k + "=" + v;
  const fs::path renamed = writeVariant(t, "renamed.csv", {}, ',', names);
  const Result missing = runCli("fuse " + renamed.string() + " -o /dev/null");
  EXPECT_NE(missing.code, 0);
  EXPECT_NE(missing.out.find("--columns"), std::string::npos) << missing.out;
  EXPECT_NE(missing.out.find("GyroX"), std::string::npos) << "the header is shown: " << missing.out;
  EXPECT_TRUE(
      sameText(readText(fuseOk(renamed, "--columns " + spec, "renamed.out")), readText(si)));
  // The same mapping from a file.
  std::ofstream(tmp("map.txt")) << "# logger app layout\n"
                                << [&] {
                                     std::string s;
                                     for (const auto& [k, v] : names) s += k + "=" + v + "\n";
                                     return s;
                                   }();
  EXPECT_TRUE(sameText(readText(fuseOk(renamed, "--columns " + tmp("map.txt").string(), "map.out")),
                       readText(si)));
  // ';' and tab separated files.
  EXPECT_TRUE(sameText(readText(fuseOk(writeVariant(t, "semi.csv", {}, ';'), "", "semi.out")),
                       readText(si)));
  EXPECT_TRUE(sameText(readText(fuseOk(writeVariant(t, "tab.tsv", {}, '\t'), "", "tab.out")),
                       readText(si)));
  // An unknown canonical name is refused by name.
  const Result bad = runCli("fuse " + renamed.string() + " --columns gyro_q=GyroX -o /dev/null");
  EXPECT_NE(bad.code, 0);
  EXPECT_NE(bad.out.find("'gyro_q' is not a column"), std::string::npos) << bad.out;
}

TEST(UserRecordings, QuotedAndLocaleFormattedNumbersAreNamed) {
  const std::string head = "t_s;gyr_x;gyr_y;gyr_z;acc_x;acc_y;acc_z\n";
  std::ofstream(tmp("comma.csv")) << head << "0;0;0;0;0;0;9,81\n0,01;0;0;0;0;0;9,81\n";
  const Result comma = runCli("fuse " + tmp("comma.csv").string() + " -o /dev/null");
  EXPECT_NE(comma.code, 0);
  EXPECT_NE(comma.out.find("decimal comma"), std::string::npos) << comma.out;
  std::ofstream(tmp("quoted.csv")) << "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n"
                                   << "\"0\",\"0\",\"0\",\"0\",\"0\",\"0\",\"9.81\"\n";
  const Result quoted = runCli("fuse " + tmp("quoted.csv").string() + " -o /dev/null");
  EXPECT_NE(quoted.code, 0);
  EXPECT_NE(quoted.out.find("quoted number"), std::string::npos) << quoted.out;
  EXPECT_NE(quoted.out.find(":2:"), std::string::npos) << "names the line: " << quoted.out;
}

TEST(UserRecordings, GapsAreFlaggedInStatusAndCountedInTheSummary) {
  Table t = motion();
  // 0.6 s of rows lost at 10 s, and 1.5 s at 20 s (100 Hz).
  const int tc = col(t, "t_s");
  std::vector<std::vector<std::string>> kept;
  for (const auto& r : t.rows) {
    const double s = std::stod(r[static_cast<std::size_t>(tc)]);
    if ((s > 10.0 && s < 10.6) || (s > 20.0 && s < 21.5)) continue;
    kept.push_back(r);
  }
  t.rows = kept;
  const fs::path in = writeVariant(t, "gaps.csv", {}), out = tmp("gaps.out");
  for (const std::string filter : {"qkf", "madgwick", "ekf"}) {
    const Result r = runCli("fuse " + in.string() + " --filter " + filter + " -o " + out.string());
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_NE(r.out.find("gaps 2"), std::string::npos) << filter << ": " << r.out;
    const Table o = readTable(out);
    const int sc = col(o, "status"), oc = col(o, "t_s");
    int flagged = 0;
    for (const auto& row : o.rows)
      if (std::stol(row[static_cast<std::size_t>(sc)]) & 131072) {
        ++flagged;
        const double s = std::stod(row[static_cast<std::size_t>(oc)]);
        EXPECT_TRUE(std::fabs(s - 10.6) < 0.02 || std::fabs(s - 21.5) < 0.02) << s;
      }
    EXPECT_EQ(flagged, 2) << filter;
  }
}

TEST(UserRecordings, AFileWithoutTimeStampsNeedsARate) {
  const Table& t = motion();
  Table no_t;
  const int tc = col(t, "t_s");
  for (std::size_t i = 0; i < t.header.size(); ++i)
    if (static_cast<int>(i) != tc) no_t.header.push_back(t.header[i]);
  for (const auto& r : t.rows) {
    std::vector<std::string> row;
    for (std::size_t i = 0; i < r.size(); ++i)
      if (static_cast<int>(i) != tc) row.push_back(r[i]);
    no_t.rows.push_back(row);
  }
  const fs::path in = writeVariant(no_t, "no_t.csv", {});
  const Result missing = runCli("fuse " + in.string() + " -o /dev/null");
  EXPECT_NE(missing.code, 0);
  EXPECT_NE(missing.out.find("--rate"), std::string::npos) << missing.out;
  // At the simulator's 100 Hz, the same orientation as with its time stamps.
  const fs::path a = fuseOk(in, "--rate 100", "rate.out");
  const fs::path b = fuseOk(writeVariant(t, "si.csv", {}), "--rate 100", "si_rate.out");
  EXPECT_TRUE(sameText(readText(a), readText(b)));
}

TEST(UserRecordings, TrueNorthFromADeclinationOrTheWorldMagneticModel) {
  const fs::path in = writeVariant(motion(), "si.csv", {});
  const Table a = readTable(fuseOk(in, "--declination 10.5", "decl.out"));
  const int h = col(a, "heading_deg"), ht = col(a, "heading_true_deg");
  for (std::size_t i = 0; i < a.rows.size(); i += 97) {
    const double d = std::fmod(std::stod(a.rows[i][static_cast<std::size_t>(ht)]) -
                                   std::stod(a.rows[i][static_cast<std::size_t>(h)]) + 720.0,
                               360.0);
    EXPECT_NEAR(d, 10.5, 1e-5) << i;
  }
  // Munich, mid-2026: WMM2025 gives about +4 deg (east).
  const fs::path out = tmp("wmm.out");
  const Result r = runCli("fuse " + in.string() + " --lat 48.15 --lon 11.58 --date 2026-07-01 -o " +
                          out.string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("declination"), std::string::npos) << r.out;
  const Table b = readTable(out);
  const double d =
      std::fmod(std::stod(b.rows[500][static_cast<std::size_t>(col(b, "heading_true_deg"))]) -
                    std::stod(b.rows[500][static_cast<std::size_t>(col(b, "heading_deg"))]) + 720.0,
                360.0);
  EXPECT_GT(d, 3.0);
  EXPECT_LT(d, 6.0);
  const Result both =
      runCli("fuse " + in.string() + " --declination 3 --lat 1 --lon 2 -o /dev/null");
  EXPECT_NE(both.code, 0);
  // Without either, no true-north column.
  EXPECT_EQ(readText(fuseOk(in, "", "plain.out")).find("heading_true_deg"), std::string::npos);
}

TEST(UserRecordings, OneGrammarForEveryCommand) {
  const fs::path in = writeVariant(motion(), "si.csv", {});
  // --param before the input does not swallow it; NAME:k=v means the same.
  const fs::path a = tmp("a.out"), b = tmp("b.out");
  ASSERT_EQ(
      runCli("fuse --param beta=0.05 --filter madgwick " + in.string() + " -o " + a.string()).code,
      0);
  ASSERT_EQ(runCli("fuse " + in.string() + " --filter madgwick:beta=0.05 -o " + b.string()).code,
            0);
  EXPECT_TRUE(sameText(readText(a), readText(b)));
  const Result v = runCli("--version");
  EXPECT_EQ(v.code, 0);
  EXPECT_EQ(v.out.rfind("azimuth ", 0), 0u) << v.out;
  const Result help = runCli("fuse --help");
  EXPECT_LT(lines(help.out).size(), 50u) << help.out;
  EXPECT_NE(help.out.find("azimuth filters NAME"), std::string::npos);
  const Result one = runCli("filters qkf");
  EXPECT_EQ(one.code, 0);
  EXPECT_NE(one.out.find("acc_lowpass_tau"), std::string::npos) << one.out;
  EXPECT_EQ(one.out.find("madgwick"), std::string::npos) << "only the filter asked for";
  // eval takes --param for every filter and -o; a parameter one of them lacks is named.
  const fs::path data = tmp("data");
  fs::create_directories(data);
  fs::copy_file(in, data / "si.csv", fs::copy_options::overwrite_existing);
  const Result e = runCli("eval --data " + data.string() +
                          " --filter madgwick --param beta=0.05 -o " + tmp("ev").string());
  EXPECT_EQ(e.code, 0) << e.out;
  EXPECT_TRUE(fs::exists(tmp("ev") / "results.json"));
  EXPECT_NE(readText(tmp("ev") / "results.csv").find("madgwick:beta=0.05"), std::string::npos);
  const Result lacks =
      runCli("eval --data " + data.string() +
             " --filter madgwick --filter mahony --param beta=0.05 -o " + tmp("ev2").string());
  EXPECT_NE(lacks.code, 0);
  EXPECT_NE(lacks.out.find("mahony has no parameter 'beta'"), std::string::npos) << lacks.out;
}

TEST(UserRecordings, FuseWritesEachRowAsItIsComputedFromAPipe) {
  // 300 rows at 100 Hz fed over 3 s; the first output row must arrive long before the input ends
  // (the unit check holds back at most 0.5 s of data from a pipe).
  const fs::path in = writeVariant(motion(), "si.csv", {});
  const std::string script =
      "start=$(date +%s%N); (head -1 " + in.string() + "; tail -n +2 " + in.string() +
      " | head -300 | while IFS= read -r l; do echo \"$l\"; sleep 0.01; done; "
      "echo end $(( ($(date +%s%N) - start) / 1000000 )) >&2) | " +
      std::string(AZIMUTH_CLI) +
      " fuse - | { read -r header; read -r first; echo first $(( ($(date +%s%N) - start) / "
      "1000000 )); cat >/dev/null; }";
  FILE* p = popen(("bash -c '" + script + "' 2>&1").c_str(), "r");
  std::string out;
  std::array<char, 512> buf{};
  while (fgets(buf.data(), buf.size(), p)) out += buf.data();
  ASSERT_EQ(pclose(p), 0) << out;
  long first_ms = -1, end_ms = -1;
  for (const auto& l : lines(out)) {
    if (l.rfind("first ", 0) == 0) first_ms = std::stol(l.substr(6));
    if (l.rfind("end ", 0) == 0) end_ms = std::stol(l.substr(4));
  }
  ASSERT_GT(first_ms, 0) << out;
  ASSERT_GT(end_ms, 0) << out;
  EXPECT_LT(first_ms, end_ms - 1000) << out;
}

}  // namespace
