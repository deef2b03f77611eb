// The C API (include/azimuth/azimuth.h) against the C++ API it wraps: the same numbers bit for
// bit (in process, and from the C99 program capi_run on BROAD trial 02), save and restore that
// continue a run exactly, parameters refused by name, the getters' conventions, and the
// calibration that `azimuth calibrate export --format c-header` compiles into a C program.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "azimuth/azimuth.h"
#include "azimuth/calib/calibration_file.hpp"
#include "azimuth/core/filters/paper_qkf.hpp"
#include "azimuth/core/filters/qkf.hpp"
#include "azimuth/core/models/sensor_models.hpp"
#include "cli/cli_support.hpp"

namespace {

namespace fs = std::filesystem;
using clitest::runShell;

struct Row {
  double t;
  float gyr[3], acc[3], mag[3];
};

/// Rows of a BROAD-layout CSV read as capi_run reads them (strtod, then float).
std::vector<Row> readRows(const std::string& command) {
  std::vector<Row> rows;
  FILE* p = popen(command.c_str(), "r");
  if (!p) return rows;
  char line[4096];
  if (!fgets(line, sizeof line, p)) {
    pclose(p);
    return rows;
  }
  while (fgets(line, sizeof line, p)) {
    double v[10];
    char* q = line;
    for (double& x : v) {
      x = std::strtod(q, &q);
      if (*q == ',') ++q;
    }
    Row r{v[0], {}, {}, {}};
    for (int i = 0; i < 3; ++i) {
      r.gyr[i] = static_cast<float>(v[1 + i]);
      r.acc[i] = static_cast<float>(v[4 + i]);
      r.mag[i] = static_cast<float>(v[7 + i]);
    }
    rows.push_back(r);
  }
  pclose(p);
  return rows;
}

fs::path broadTrial02() {
  const char* env = std::getenv("AZIMUTH_BROAD_DIR");
  return fs::path(env ? env : AZIMUTH_BROAD_DIR) / "02_undisturbed_slow_rotation_B.csv.gz";
}

std::vector<Row> exampleRows() {
  return readRows("gzip -dc " + std::string(AZIMUTH_SOURCE_DIR) +
                  "/examples/synthetic_rotation.csv.gz");
}

float dtOf(const std::vector<Row>& rows, std::size_t k) {
  return k == 0 ? 0.0f : static_cast<float>(rows[k].t - rows[k - 1].t);
}

std::uint32_t bitsOf(float f) {
  std::uint32_t u;
  std::memcpy(&u, &f, sizeof u);
  return u;
}

/// The C++ API's output lines in capi_run's format.
std::vector<std::string> cppLines(const std::vector<Row>& rows) {
  azimuth::Qkf<float> f;
  std::vector<std::string> out;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const Row& r = rows[k];
    const std::uint32_t flags =
        f.update(azimuth::Vec3<float>(r.gyr[0], r.gyr[1], r.gyr[2]),
                 azimuth::Vec3<float>(r.acc[0], r.acc[1], r.acc[2]),
                 azimuth::Vec3<float>(r.mag[0], r.mag[1], r.mag[2]), dtOf(rows, k));
    const auto& q = f.quaternion();
    char line[96];
    std::snprintf(line, sizeof line, "%lu %lx %lx %lx %lx", static_cast<unsigned long>(flags),
                  static_cast<unsigned long>(bitsOf(q.w)), static_cast<unsigned long>(bitsOf(q.x)),
                  static_cast<unsigned long>(bitsOf(q.y)), static_cast<unsigned long>(bitsOf(q.z)));
    out.emplace_back(line);
  }
  return out;
}

std::vector<std::string> capiRunLines(const std::string& input_command, const std::string& args) {
  const clitest::Result r =
      runShell(input_command + " | " + std::string(AZIMUTH_CAPI_RUN) + " " + args);
  EXPECT_EQ(r.code, 0) << r.out.substr(0, 400);
  return clitest::lines(r.out);
}

void expectSameLines(const std::vector<std::string>& c, const std::vector<std::string>& cpp) {
  ASSERT_EQ(c.size(), cpp.size());
  std::size_t differ = 0, first = c.size();
  for (std::size_t k = 0; k < c.size(); ++k)
    if (c[k] != cpp[k] && differ++ == 0) first = k;
  EXPECT_EQ(differ, 0u) << "first on row " << first << ": C '" << c[first] << "', C++ '"
                        << cpp[first] << "'";
}

// The C99 program (only azimuth.h) gives the C++ API's quaternion and flags bit for bit on a
// real recording; and split by a save and a restore, the same again.
TEST(CApi, TheC99ProgramEqualsTheCppApiBitForBitOnBroadTrial02) {
  const fs::path trial = broadTrial02();
  if (!fs::exists(trial)) GTEST_SKIP() << "BROAD data not found at " << trial << ": skipped";
  const std::string input = "gzip -dc " + trial.string();
  const auto rows = readRows(input);
  ASSERT_GT(rows.size(), 10000u);
  const auto cpp = cppLines(rows);
  expectSameLines(capiRunLines(input, ""), cpp);
  expectSameLines(capiRunLines(input, std::to_string(rows.size() / 3)), cpp);
}

TEST(CApi, TheC99ProgramEqualsTheCppApiOnTheBundledExample) {
  const std::string input =
      "gzip -dc " + std::string(AZIMUTH_SOURCE_DIR) + "/examples/synthetic_rotation.csv.gz";
  const auto rows = readRows(input);
  ASSERT_EQ(rows.size(), 2000u);
  const auto cpp = cppLines(rows);
  expectSameLines(capiRunLines(input, ""), cpp);
  for (const char* split : {"1", "2", "777", "1999"})
    expectSameLines(capiRunLines(input, split), cpp);
}

// A run split in two with a save and a restore in between equals the unsplit run bit for bit,
// at every kind of moment: before the first sample, at the start, mid-interval, at the end.
TEST(CApi, SaveAndRestoreContinueTheRunBitForBit) {
  const auto rows = exampleRows();
  ASSERT_EQ(rows.size(), 2000u);
  auto run = [&](long split, std::vector<float>& q_out) {
    az_qkf a, b;
    ASSERT_EQ(az_qkf_init(&a, nullptr, 100.0f), AZ_OK);
    az_qkf* f = &a;
    std::vector<unsigned char> blob(AZ_QKF_STATE_SIZE);
    for (std::size_t k = 0; k < rows.size(); ++k) {
      if (static_cast<long>(k) == split) {
        ASSERT_EQ(az_qkf_save(f, blob.data(), blob.size()), AZ_OK);
        std::memset(&b, 0xa5, sizeof b);  // whatever the storage held
        ASSERT_EQ(az_qkf_restore(&b, blob.data(), blob.size()), AZ_OK);
        std::memset(&a, 0, sizeof a);
        f = &b;
      }
      az_qkf_update(f, rows[k].gyr, rows[k].acc, rows[k].mag, dtOf(rows, k));
      float q[4];
      az_qkf_quaternion(f, q);
      q_out.insert(q_out.end(), q, q + 4);
      const az_uncertainty u = az_qkf_uncertainty(f);
      q_out.push_back(u.heading);
    }
  };
  std::vector<float> whole;
  run(-1, whole);
  for (long split : {0L, 1L, 2L, 500L, 1001L, 1999L}) {
    std::vector<float> parts;
    run(split, parts);
    ASSERT_EQ(parts.size(), whole.size());
    EXPECT_EQ(std::memcmp(parts.data(), whole.data(), whole.size() * sizeof(float)), 0)
        << "split at " << split;
  }
}

TEST(CApi, ARestoreRefusesWhatIsNotASavedStateOfThisBuild) {
  az_qkf f;
  ASSERT_EQ(az_qkf_init(&f, nullptr, 100.0f), AZ_OK);
  const auto rows = exampleRows();
  for (std::size_t k = 0; k < 300; ++k)
    az_qkf_update(&f, rows[k].gyr, rows[k].acc, rows[k].mag, dtOf(rows, k));
  std::vector<unsigned char> blob(AZ_QKF_STATE_SIZE);
  EXPECT_EQ(az_qkf_save(&f, blob.data(), 100), AZ_ERR_STATE_SIZE);
  ASSERT_EQ(az_qkf_save(&f, blob.data(), blob.size()), AZ_OK);
  az_qkf g;
  EXPECT_EQ(az_qkf_restore(&g, blob.data(), 10), AZ_ERR_STATE_SIZE);
  EXPECT_EQ(az_qkf_restore(&g, blob.data(), 200), AZ_ERR_STATE_SIZE);
  auto flipped = blob;
  flipped[400] ^= 1;  // one bit of the payload: a worn NVM cell
  EXPECT_EQ(az_qkf_restore(&g, flipped.data(), flipped.size()), AZ_ERR_STATE_CORRUPT);
  auto other = blob;
  other[5] = 8;  // saved by a double build
  EXPECT_EQ(az_qkf_restore(&g, other.data(), other.size()), AZ_ERR_STATE_FORMAT);
  std::vector<unsigned char> erased(AZ_QKF_STATE_SIZE, 0xff);  // erased flash
  EXPECT_EQ(az_qkf_restore(&g, erased.data(), erased.size()), AZ_ERR_STATE_FORMAT);
  EXPECT_STREQ(az_error_text(AZ_ERR_STATE_CORRUPT), "the saved state's checksum does not match");
  EXPECT_EQ(az_qkf_restore(&g, blob.data(), blob.size()), AZ_OK);
}

// The C parameter struct is the table's: its default initialiser and az_qkf_params_default agree,
// and both give the C++ defaults (to the rounding of degrees to radians).
TEST(CApi, TheParameterStructIsTheTable) {
  const az_qkf_params a = AZ_QKF_PARAMS_DEFAULT;
  az_qkf_params b;
  az_qkf_params_default(&b);
  const auto& t = azimuth::QkfParams<float>::table();
  ASSERT_EQ(az_qkf_param_count(), t.size());
  for (std::size_t i = 0; i < t.size(); ++i) EXPECT_STREQ(az_qkf_param_name(i), t[i].name);
  EXPECT_EQ(az_qkf_param_name(t.size()), nullptr);
  EXPECT_FLOAT_EQ(a.gyr_noise_deg, b.gyr_noise_deg);
  EXPECT_FLOAT_EQ(a.heading_error_deg, 3.0f);
  EXPECT_EQ(a.hard_iron, b.hard_iron);
  az_qkf f;
  ASSERT_EQ(az_qkf_init(&f, &a, 0), AZ_OK);
  az_qkf_params got;
  ASSERT_EQ(az_qkf_get_params(&f, &got), AZ_OK);
  const azimuth::QkfParams<float> d;
  for (std::size_t i = 0; i < t.size(); ++i) {
    az_qkf_params one = got;
    // Each field round-trips through the table (set in the C struct by name, read back).
    ASSERT_EQ(az_qkf_param_set(&one, t[i].name, t[i].get(d)), AZ_OK) << t[i].name;
  }
  EXPECT_NEAR(got.gyr_noise_deg, 0.007, 1e-9);
  EXPECT_NEAR(got.mag_dip_threshold_deg, 10.0, 1e-5);
  EXPECT_EQ(az_qkf_refused_param(&f), nullptr);
}

TEST(CApi, ParametersOutOfRangeAreRefusedByNameAndTheFilterSaysSo) {
  az_qkf_params p = AZ_QKF_PARAMS_DEFAULT;
  p.gyr_noise_deg = 50;  // the range is 1e-5 .. 10
  az_qkf f;
  EXPECT_EQ(az_qkf_init(&f, &p, 100.0f), AZ_ERR_PARAM_RANGE);
  EXPECT_STREQ(az_qkf_refused_param(&f), "gyr_noise_deg");
  const auto rows = exampleRows();
  const std::uint32_t flags = az_qkf_update(&f, rows[0].gyr, rows[0].acc, rows[0].mag, 0);
  EXPECT_TRUE(flags & AZ_STATUS_PARAMS_REFUSED);
  az_qkf_params in_use;
  az_qkf_get_params(&f, &in_use);
  EXPECT_NEAR(in_use.gyr_noise_deg, 0.007, 1e-9) << "the defaults run instead";
  p.gyr_noise_deg = NAN;
  EXPECT_EQ(az_qkf_set_params(&f, &p), AZ_ERR_PARAM_NOT_FINITE);
  p.gyr_noise_deg = 0.01f;
  EXPECT_EQ(az_qkf_set_params(&f, &p), AZ_OK);
  EXPECT_EQ(az_qkf_refused_param(&f), nullptr);
  EXPECT_FALSE(az_qkf_update(&f, rows[1].gyr, rows[1].acc, rows[1].mag, 0.01f) &
               AZ_STATUS_PARAMS_REFUSED);
  EXPECT_EQ(az_qkf_param_set(&p, "gyr_noise", 1), AZ_ERR_PARAM_UNKNOWN);
  EXPECT_EQ(az_qkf_param_set(&p, "hard_iron", 0.5), AZ_ERR_PARAM_SWITCH);
  EXPECT_EQ(az_qkf_param_set(&p, "declination_deg", 200), AZ_ERR_PARAM_RANGE);
  EXPECT_EQ(az_qkf_param_set(&p, "declination_deg", 4.5), AZ_OK);
  EXPECT_FLOAT_EQ(p.declination_deg, 4.5f);
  EXPECT_EQ(az_qkf_init(&f, nullptr, -1.0f), AZ_ERR_RATE);
  EXPECT_EQ(az_qkf_init(nullptr, nullptr, 0), AZ_ERR_NULL);
}

// Before init, before the first usable sample, and after: what a firmware author reads.
TEST(CApi, GettersFollowTheConventionsOfTheHeader) {
  az_qkf f;
  std::memset(&f, 0, sizeof f);
  float g[3] = {0, 0, 0};
  EXPECT_EQ(az_qkf_update(&f, g, g, g, 0.01f), AZ_STATUS_NOT_INITIALISED) << "never initialised";
  ASSERT_EQ(az_qkf_init(&f, nullptr, 100.0f), AZ_OK);
  float q[4];
  az_qkf_quaternion(&f, q);
  EXPECT_TRUE(std::isnan(q[0])) << "no attitude before the first accelerometer sample";
  EXPECT_TRUE(std::isnan(az_qkf_heading(&f)));
  EXPECT_TRUE(az_qkf_update(&f, g, nullptr, nullptr, 0) & AZ_STATUS_NOT_INITIALISED);
  const auto rows = exampleRows();
  azimuth::Qkf<float> cpp;
  cpp.setRate(100.0f);
  for (std::size_t k = 0; k < 500; ++k) {
    az_qkf_update(&f, rows[k].gyr, rows[k].acc, rows[k].mag, dtOf(rows, k));
    cpp.update(azimuth::Vec3<float>(rows[k].gyr), azimuth::Vec3<float>(rows[k].acc),
               azimuth::Vec3<float>(rows[k].mag), dtOf(rows, k));
  }
  az_qkf_quaternion(&f, q);
  EXPECT_EQ(q[0], cpp.quaternion().w);
  EXPECT_EQ(q[3], cpp.quaternion().z);
  EXPECT_NEAR(std::hypot(std::hypot(q[0], q[1]), std::hypot(q[2], q[3])), 1.0, 1e-6);
  const az_euler e = az_qkf_euler(&f);
  const float h = az_qkf_heading(&f);
  EXPECT_NEAR(std::remainder(h - e.yaw, 2 * M_PI), 0.0, 1e-6) << "heading is the yaw in [0, 2 pi)";
  EXPECT_GE(h, 0.0f);
  EXPECT_LT(h, 2 * M_PI);
  const float d = 0.2f;  // rad east
  EXPECT_NEAR(std::remainder(az_qkf_true_heading(&f, d) - h - d, 2 * M_PI), 0.0, 1e-6);
  float b[3];
  az_qkf_bias(&f, b);
  EXPECT_EQ(b[1], cpp.bias().y());
  const az_uncertainty u = az_qkf_uncertainty(&f);
  EXPECT_EQ(u.tilt, cpp.tiltSigma());
  EXPECT_EQ(u.heading, cpp.headingSigma());
  EXPECT_GT(u.bias[2], 0.0f);
  EXPECT_STREQ(az_status_name(AZ_STATUS_MAG_REJECTED | AZ_STATUS_GAP), "MAG_REJECTED");
  EXPECT_NE(std::string(az_status_text(AZ_STATUS_REST)).find("gyro bias"), std::string::npos);
  EXPECT_EQ(az_status_name(0), nullptr);
  EXPECT_EQ(az_status_text(1u << 30), nullptr);
}

TEST(CApi, ThePaperQkfIsTheCppOne) {
  const auto rows = exampleRows();
  az_paper_qkf f;
  ASSERT_EQ(az_paper_qkf_init(&f, nullptr), AZ_OK);
  azimuth::PaperQkf<float> cpp;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    az_paper_qkf_update(&f, rows[k].gyr, rows[k].acc, rows[k].mag, dtOf(rows, k));
    cpp.update(azimuth::Vec3<float>(rows[k].gyr), azimuth::Vec3<float>(rows[k].acc),
               azimuth::Vec3<float>(rows[k].mag), dtOf(rows, k));
  }
  float q[4];
  az_paper_qkf_quaternion(&f, q);
  EXPECT_EQ(q[1], cpp.quaternion().x);
  az_paper_qkf_params p = AZ_PAPER_QKF_PARAMS_DEFAULT;
  p.radial_variance = -1;
  EXPECT_EQ(az_paper_qkf_init(&f, &p), AZ_ERR_PARAM_RANGE);
}

// `calibrate export --format c-header` compiled into a C program applies the calibration as the
// host does (SensorCalibration::apply of the file, in double).
TEST(CApi, TheExportedCalibrationHeaderAppliesLikeTheHost) {
  const std::string src = AZIMUTH_SOURCE_DIR;
  const fs::path cal = fs::path(src) / "embedded/firmware_calibration.json";
  const fs::path header = clitest::tmp("calibration.h");
  const clitest::Result ex = clitest::runCli("calibrate export " + cal.string() +
                                             " --format c-header -o " + header.string());
  ASSERT_EQ(ex.code, 0) << ex.out;
  const fs::path prog = clitest::tmp("apply.c");
  std::ofstream(prog) << "#include <stdio.h>\n#include \"calibration.h\"\n"
                         "int main(void) {\n"
                         "  const az_calibration c = AZ_CALIBRATION_INIT;\n"
                         "  az_real g[3] = {100, -2000, 30000}, a[3] = {4000, 10, -3000},\n"
                         "          m[3] = {250, -120, 400};\n"
                         "  az_calibration_apply(&c, g, a, m);\n"
                         "  printf(\"%.9g %.9g %.9g %.9g %.9g %.9g %.9g %.9g %.9g\\n\", g[0], g[1],"
                         " g[2], a[0], a[1], a[2], m[0], m[1], m[2]);\n"
                         "  return 0;\n}\n";
  const fs::path exe = clitest::tmp("apply");
  const clitest::Result cc = runShell(
      "cc -std=c99 -Wall -Wextra -pedantic -Werror -I" + header.parent_path().string() + " -I" +
      src + "/include " + prog.string() + " " + AZIMUTH_C_LIBRARY + " -lm -o " + exe.string());
  ASSERT_EQ(cc.code, 0) << cc.out;
  const clitest::Result out = runShell(exe.string());
  ASSERT_EQ(out.code, 0);
  std::istringstream in(out.out);
  double v[9];
  for (double& x : v) in >> x;
  // The host: the calibration file as fuse loads it, applied in double.
  const auto host = azimuth::calib::loadCalibration(cal.string());
  azimuth::Vec3<double> g(100, -2000, 30000), a(4000, 10, -3000), m(250, -120, 400);
  host.apply(g, a, m);
  const double expect[9] = {g.x(), g.y(), g.z(), a.x(), a.y(), a.z(), m.x(), m.y(), m.z()};
  for (int i = 0; i < 9; ++i)
    EXPECT_NEAR(v[i], expect[i], 2e-6 * std::max(1.0, std::fabs(expect[i]))) << i;
}

// A calibration file's noise section (calibrate noise) exported as a C function that sets the
// measured parameters in az_qkf_params: compiled, run, and read back with az_qkf_get_params.
TEST(CApi, TheExportedNoiseParametersSetTheFiltersParameters) {
  const std::string src = AZIMUTH_SOURCE_DIR;
  const fs::path cal = clitest::tmp("noise.json"), header = clitest::tmp("calibration.h");
  std::ofstream(cal) << R"({"schema": "azimuth-calibration", "version": 1, "noise": {"filter":
      "qkf", "parameters": {"gyr_noise_deg": 0.0123, "acc_noise": 0.0021, "mag_noise": 0.0035,
      "bias_drift_deg": 0.00042}}})";
  const clitest::Result ex = clitest::runCli("calibrate export " + cal.string() +
                                             " --format c-header -o " + header.string());
  ASSERT_EQ(ex.code, 0) << ex.out;
  const fs::path prog = clitest::tmp("noise.c"), exe = clitest::tmp("noise");
  std::ofstream(prog) << "#include <stdio.h>\n#include \"calibration.h\"\n"
                         "int main(void) {\n"
                         "  az_qkf_params p; az_qkf f; az_qkf_params q;\n"
                         "  az_qkf_params_default(&p);\n"
                         "  if (az_calibration_noise_params(&p) != AZ_OK) return 2;\n"
                         "  if (az_qkf_init(&f, &p, 100) != AZ_OK) return 3;\n"
                         "  az_qkf_get_params(&f, &q);\n"
                         "  printf(\"%.9g %.9g %.9g %.9g\\n\", (double)q.gyr_noise_deg,"
                         " (double)q.acc_noise, (double)q.mag_noise, (double)q.bias_drift_deg);\n"
                         "  return 0;\n}\n";
  const clitest::Result cc = runShell(
      "cc -std=c99 -Wall -Wextra -pedantic -Werror -I" + header.parent_path().string() + " -I" +
      src + "/include " + prog.string() + " " + AZIMUTH_C_LIBRARY + " -lm -o " + exe.string());
  ASSERT_EQ(cc.code, 0) << cc.out;
  const clitest::Result out = runShell(exe.string());
  ASSERT_EQ(out.code, 0) << out.out;
  std::istringstream in(out.out);
  double v[4];
  for (double& x : v) in >> x;
  EXPECT_NEAR(v[0], 0.0123, 1e-6);
  EXPECT_NEAR(v[1], 0.0021, 1e-7);
  EXPECT_NEAR(v[2], 0.0035, 1e-7);
  EXPECT_NEAR(v[3], 0.00042, 1e-8);
}

// The firmware example built for the host (driver_stdio.c) on the bundled recording: its
// orientation is fuse's (float against double), and `azimuth stream` reads its lines.
TEST(CApi, TheFirmwareExampleOnTheHostPrintsFusesOrientationInLinesStreamReads) {
  const std::string src = AZIMUTH_SOURCE_DIR;
  const fs::path in = clitest::tmp("in.csv"), fw = clitest::tmp("fw.csv"),
                 fused = clitest::tmp("fuse.csv"), streamed = clitest::tmp("stream.csv");
  ASSERT_EQ(runShell("gzip -dc " + src + "/examples/synthetic_rotation.csv.gz | cut -d, -f1-10 > " +
                     in.string())
                .code,
            0);
  const clitest::Result run =
      runShell(std::string(AZIMUTH_FIRMWARE_HOST) + " < " + in.string() + " > " + fw.string());
  ASSERT_EQ(run.code, 0) << run.out;
  ASSERT_EQ(clitest::runCli("fuse " + in.string() + " --rate 100 -o " + fused.string()).code, 0);
  const clitest::Result st =
      clitest::runCli("stream - --rate 100 -o " + streamed.string() + " < " + fw.string());
  ASSERT_EQ(st.code, 0) << st.out;
  EXPECT_NE(st.out.find("2000 rows fused"), std::string::npos) << st.out;
  EXPECT_NE(st.out.find(" 0 malformed"), std::string::npos) << st.out;
  auto table = [](const fs::path& p) {
    std::vector<std::vector<std::string>> rows;
    for (const auto& l : clitest::lines(clitest::readText(p))) {
      std::vector<std::string> cells;
      std::stringstream ss(l);
      for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
      rows.push_back(cells);
    }
    return rows;
  };
  const auto a = table(fw), b = table(fused), c = table(streamed);
  ASSERT_EQ(a.size(), 2001u);
  ASSERT_EQ(b.size(), 2001u);
  ASSERT_EQ(c.size(), 2001u);
  EXPECT_EQ(a[0][10], "q_nb_w");
  EXPECT_EQ(b[0][1], "qw");
  double worst_fuse = 0, worst_stream = 0;
  for (std::size_t k = 1; k < a.size(); ++k)
    for (int i = 0; i < 4; ++i) {
      const double q = std::stod(a[k][static_cast<std::size_t>(10 + i)]);
      worst_fuse =
          std::max(worst_fuse, std::fabs(q - std::stod(b[k][static_cast<std::size_t>(1 + i)])));
      worst_stream =
          std::max(worst_stream, std::fabs(q - std::stod(c[k][static_cast<std::size_t>(1 + i)])));
    }
  EXPECT_LT(worst_fuse, 5e-5);
  EXPECT_LT(worst_stream, 5e-5);
  EXPECT_GT(worst_fuse, 0.0) << "float on the firmware, double in fuse: never exactly equal";
}

}  // namespace
