// One file per sensor (issue 27.1), as a user has them: a simulated motion written as three
// files, each with its own rate and start, epoch-nanosecond stamps and its own column names
// (the gyro's in z, y, x order), fuses as the same motion in one table does.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <functional>
#include <tuple>

#include <zlib.h>

#include "azimuth/core/math/quaternion.hpp"
#include "cli/cli_support.hpp"

using namespace clitest;

namespace {
std::vector<std::vector<std::string>> rows(const fs::path& p) {
  std::vector<std::vector<std::string>> out;
  for (const auto& l : lines(readText(p))) out.push_back(csvFields(l));
  return out;
}
/// The angle [deg] between the quaternions (fields 1-4) of two output rows, well conditioned
/// near 0 (2 atan2(|a - b|, |a + b|), b's sign taken to match a's): 9-digit quaternions of the
/// same rotation give 1e-7 deg, where 2 acos(|a . b|) gives 0.006 deg.
double angleDeg(const std::vector<std::string>& a, const std::vector<std::string>& b) {
  double qa[4], qb[4], na = 0, nb = 0, dot = 0;
  for (int i = 0; i < 4; ++i) {
    qa[i] = std::strtod(a[static_cast<std::size_t>(i + 1)].c_str(), nullptr);
    qb[i] = std::strtod(b[static_cast<std::size_t>(i + 1)].c_str(), nullptr);
    na += qa[i] * qa[i];
    nb += qb[i] * qb[i];
  }
  for (int i = 0; i < 4; ++i) dot += qa[i] * qb[i];
  const double sign = dot < 0 ? -1 : 1;
  double minus = 0, plus = 0;
  for (int i = 0; i < 4; ++i) {
    const double u = qa[i] / std::sqrt(na), v = sign * qb[i] / std::sqrt(nb);
    minus += (u - v) * (u - v);
    plus += (u + v) * (u + v);
  }
  return 2 * std::atan2(std::sqrt(minus), std::sqrt(plus)) * 180 / M_PI;
}
int col(const std::vector<std::string>& header, const std::string& name) {
  return static_cast<int>(std::find(header.begin(), header.end(), name) - header.begin());
}
/// The truth table (SI readings) of `simulate random-motion` with these options, as fields.
std::vector<std::vector<std::string>> simulated(const std::string& options) {
  const fs::path truth = tmp("truth.csv");
  const Result r = runCli("simulate random-motion " + options + " -o " + tmp("raw.csv").string() +
                          " --truth " + truth.string());
  EXPECT_EQ(r.code, 0) << r.out;
  return rows(truth);
}
/// "x,y,z" of sensor `p` (gyr, acc, mag) in row `r` of a table with header `h`.
std::string xyz(const std::vector<std::string>& h, const std::vector<std::string>& r,
                const std::string& p) {
  const auto at = [&](const char* a) { return r[static_cast<std::size_t>(col(h, p + a))]; };
  return at("_x") + "," + at("_y") + "," + at("_z");
}

/// The simulated recording as one file per sensor (g.csv every row, a.csv every 2nd, m.csv every
/// 4th: t,x,y,z) in this test's directory, and each reading handed to `combined` too, as (row,
/// time, sensor "gyr" / "acc" / "mag", "x,y,z"), for a file that holds them all.
void writeSensorFiles(const std::vector<std::vector<std::string>>& rec,
                      const std::function<void(std::size_t, const std::string&, const char*,
                                               const std::string&)>& combined) {
  const auto& h = rec[0];
  std::ofstream g(tmp("g.csv")), a(tmp("a.csv")), m(tmp("m.csv"));
  for (auto* f : {&g, &a, &m}) *f << "t,x,y,z\n";
  for (std::size_t k = 1; k < rec.size(); ++k) {
    const auto& r = rec[k];
    const std::string t = r[static_cast<std::size_t>(col(h, "t_s"))];
    for (const auto& [file, sensor, every] :
         {std::tuple{&g, "gyr", 1u}, std::tuple{&a, "acc", 2u}, std::tuple{&m, "mag", 4u}}) {
      if (k % every) continue;
      *file << t << "," << xyz(h, r, sensor) << "\n";
      combined(k, t, sensor, xyz(h, r, sensor));
    }
  }
}

/// A .zip written to PKWARE's APPNOTE by this test: each member stored or deflated (raw
/// deflate), with local headers, the central directory and the end record; `flags` goes into
/// both headers (bit 0: encrypted). The CRC of the member named `bad_crc` is off by one.
struct ZipEntry {
  std::string name, data;
  bool deflate = true;
};
void writeZip(const fs::path& path, const std::vector<ZipEntry>& entries, std::uint16_t flags = 0,
              const std::string& bad_crc = "") {
  std::string out, cd;
  const auto u16 = [](std::string& s, unsigned v) {
    s += static_cast<char>(v & 0xff);
    s += static_cast<char>((v >> 8) & 0xff);
  };
  const auto u32 = [&](std::string& s, std::uint32_t v) {
    u16(s, v & 0xffff);
    u16(s, v >> 16);
  };
  for (const auto& e : entries) {
    std::string body = e.data;
    if (e.deflate) {
      z_stream z{};
      deflateInit2(&z, 6, Z_DEFLATED, -MAX_WBITS, 8, Z_DEFAULT_STRATEGY);
      body.resize(deflateBound(&z, static_cast<uLong>(e.data.size())));
      z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(e.data.data()));
      z.avail_in = static_cast<uInt>(e.data.size());
      z.next_out = reinterpret_cast<Bytef*>(body.data());
      z.avail_out = static_cast<uInt>(body.size());
      deflate(&z, Z_FINISH);
      body.resize(z.total_out);
      deflateEnd(&z);
    }
    std::uint32_t crc = static_cast<std::uint32_t>(
        crc32(0, reinterpret_cast<const Bytef*>(e.data.data()), static_cast<uInt>(e.data.size())));
    if (e.name == bad_crc) ++crc;
    const auto offset = static_cast<std::uint32_t>(out.size());
    const unsigned method = e.deflate ? 8 : 0;
    u32(out, 0x04034b50);
    for (unsigned v : {20u, unsigned{flags}, method, 0u, 0x21u}) u16(out, v);
    for (std::uint32_t v :
         {crc, static_cast<std::uint32_t>(body.size()), static_cast<std::uint32_t>(e.data.size())})
      u32(out, v);
    u16(out, static_cast<unsigned>(e.name.size()));
    u16(out, 0);
    out += e.name + body;
    u32(cd, 0x02014b50);
    for (unsigned v : {20u, 20u, unsigned{flags}, method, 0u, 0x21u}) u16(cd, v);
    for (std::uint32_t v :
         {crc, static_cast<std::uint32_t>(body.size()), static_cast<std::uint32_t>(e.data.size())})
      u32(cd, v);
    for (unsigned v : {static_cast<unsigned>(e.name.size()), 0u, 0u, 0u, 0u}) u16(cd, v);
    u32(cd, 0);
    u32(cd, offset);
    cd += e.name;
  }
  const auto cd_at = static_cast<std::uint32_t>(out.size());
  out += cd;
  u32(out, 0x06054b50);
  for (unsigned v :
       {0u, 0u, static_cast<unsigned>(entries.size()), static_cast<unsigned>(entries.size())})
    u16(out, v);
  u32(out, static_cast<std::uint32_t>(cd.size()));
  u32(out, cd_at);
  u16(out, 0);
  std::ofstream(path, std::ios::binary) << out;
}
}  // namespace

TEST(SensorFiles, ThreeFilesAtTheirOwnRatesFuseAsTheOneTable) {
  const fs::path truth = tmp("truth.csv"), one = tmp("one.csv"), multi = tmp("multi.csv");
  // The rates: gyro 200 Hz, accelerometer 100 Hz, magnetometer 50 Hz.
  ASSERT_EQ(runCli("simulate random-motion --duration 20 --seed 3 --rate 200 -o " +
                   tmp("raw.csv").string() + " --truth " + truth.string())
                .code,
            0);
  const auto rec = rows(truth);
  const auto& h = rec[0];
  const std::int64_t t0 = 1735689600123456789;  // epoch ns: beyond a double's integers
  const auto ns = [&](const std::string& t) {
    return t0 + static_cast<std::int64_t>(std::llround(std::strtod(t.c_str(), nullptr) * 1e9));
  };
  const auto c = [&](const char* n) { return static_cast<std::size_t>(col(h, n)); };
  std::ofstream g(tmp("Gyroscope.csv")), a(tmp("Accelerometer.csv")), m(tmp("Magnetometer.csv"));
  g << "time,seconds_elapsed,z,y,x\n";
  a << "time,x,y,z\n";
  m << "timestamp,X (uT),Y (uT),Z (uT)\n";
  for (std::size_t k = 1; k < rec.size(); ++k) {
    const auto& r = rec[k];
    g << ns(r[c("t_s")]) << "," << r[c("t_s")] << "," << r[c("gyr_z")] << "," << r[c("gyr_y")]
      << "," << r[c("gyr_x")] << "\n";
    // The accelerometer at half the rate from 0.1 s, the magnetometer at a quarter from 0.2 s.
    if (k % 2 == 0 && k > 20)
      a << ns(r[c("t_s")]) << "," << r[c("acc_x")] << "," << r[c("acc_y")] << "," << r[c("acc_z")]
        << "\n";
    if (k % 4 == 0 && k > 40)
      m << ns(r[c("t_s")]) << "," << r[c("mag_x")] << "," << r[c("mag_y")] << "," << r[c("mag_z")]
        << "\n";
  }
  g.close();
  a.close();
  m.close();
  ASSERT_EQ(runCli("fuse " + truth.string() + " -o " + one.string()).code, 0);
  const Result r =
      runCli("fuse --gyr " + tmp("Gyroscope.csv").string() + " --acc " +
             tmp("Accelerometer.csv").string() + " --mag " + tmp("Magnetometer.csv").string() +
             " --time-unit ns -o " + multi.string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("merged by time from 1735689600123456789 ns; one row per gyro sample"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("Gyroscope.csv: 4001 samples at 200 Hz (time, x, y, z)"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("Accelerometer.csv: 1990 samples at 100 Hz"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("Magnetometer.csv: 990 samples at 50 Hz (timestamp, X (uT), Y (uT), Z "
                       "(uT))"),
            std::string::npos)
      << r.out;
  const auto x = rows(one), y = rows(multi);
  ASSERT_EQ(x.size(), y.size());
  ASSERT_EQ(x[0], y[0]);
  double worst = 0, sum2 = 0, n = 0;
  for (std::size_t k = 1; k < x.size(); ++k) {
    // The stamps: the integer nanoseconds less the first, exactly the one table's seconds.
    EXPECT_NEAR(std::strtod(y[k][0].c_str(), nullptr), std::strtod(x[k][0].c_str(), nullptr), 1e-9);
    if (std::strtod(x[k][0].c_str(), nullptr) < 3) continue;
    const double e = angleDeg(x[k], y[k]);
    worst = std::max(worst, e);
    sum2 += e * e;
    ++n;
  }
  std::printf("three files against the one table after 3 s: %.3f deg RMS, %.3f deg at most\n",
              std::sqrt(sum2 / std::max(n, 1.0)), worst);
  EXPECT_LT(worst, 0.1) << "deg";
  // The same three files as a folder (the names phone loggers give them).
  const fs::path folder = tmp("recording"), out = tmp("folder.csv");
  fs::create_directories(folder);
  for (const char* f : {"Gyroscope.csv", "Accelerometer.csv", "Magnetometer.csv"})
    fs::copy_file(tmp(f), folder / f, fs::copy_options::overwrite_existing);
  ASSERT_EQ(runCli("fuse " + folder.string() + " --time-unit ns -o " + out.string()).code, 0);
  EXPECT_TRUE(sameText(readText(out), readText(multi)));
}

// The three files as phone apps export them: one .zip, the files in a folder inside it, with
// other files beside them. Written here to the format's specification, and by Python's zipfile
// when Debian's python3 is there.
TEST(SensorFiles, AZipOfTheFilesFusesAsTheFiles) {
  std::string g = "t,x,y,z\n", a = g, m = g;
  for (int k = 0; k < 400; ++k) {
    const double t = 0.005 * k, w = 0.5 * std::sin(t);
    g += std::to_string(t) + ",0.01," + std::to_string(w) + ",0.02\n";
    if (k % 2 == 0) a += std::to_string(t) + ",0.1,0.2,9.8\n";
    if (k % 4 == 0) m += std::to_string(t) + ",20,3," + std::to_string(40 + w) + "\n";
  }
  std::ofstream(tmp("g.csv")) << g;
  std::ofstream(tmp("a.csv")) << a;
  std::ofstream(tmp("m.csv")) << m;
  const fs::path files = tmp("zfiles.csv"), zip = tmp("rec.zip"), from_zip = tmp("zip.csv");
  ASSERT_EQ(runCli("fuse --gyr " + tmp("g.csv").string() + " --acc " + tmp("a.csv").string() +
                   " --mag " + tmp("m.csv").string() + " -o " + files.string())
                .code,
            0);
  const std::string in = "Recording 2026-12-25/";
  writeZip(zip, {{in, "", false},
                 {in + "Gyroscope.csv", g, true},
                 {in + "Accelerometer.csv", a, false},
                 {in + "Magnetometer.csv", m, true},
                 {in + "Metadata.csv", "version,1\n", true}});
  Result r = runCli("fuse " + zip.string() + " -o " + from_zip.string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("rec.zip:Recording 2026-12-25/Gyroscope.csv: 400 samples at 200 Hz"),
            std::string::npos)
      << r.out;
  EXPECT_TRUE(sameText(readText(from_zip), readText(files)));
  for (const auto& e : fs::directory_iterator(fs::temp_directory_path()))
    EXPECT_EQ(e.path().filename().string().rfind("azimuth-zip-", 0), std::string::npos)
        << "the members' temporary directory is removed: " << e.path();
  if (fs::exists("/usr/bin/python3")) {
    const fs::path py = tmp("py.zip");
    const std::string script =
        "import zipfile\nwith zipfile.ZipFile('" + py.string() +
        "', 'w', zipfile.ZIP_DEFLATED) as z:\n    for n, f in (('Gyroscope.csv', '" +
        tmp("g.csv").string() + "'), ('Accelerometer.csv', '" + tmp("a.csv").string() +
        "'), ('Magnetometer.csv', '" + tmp("m.csv").string() +
        "')):\n        z.write(f, 'phone/' + n)\n";
    std::ofstream(tmp("mkzip.py")) << script;
    ASSERT_EQ(std::system(("/usr/bin/python3 " + tmp("mkzip.py").string()).c_str()), 0);
    r = runCli("fuse " + py.string() + " -o " + tmp("py.csv").string());
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_TRUE(sameText(readText(tmp("py.csv")), readText(files)))
        << "a zip written by Python's zipfile";
  }
  // What is wrong with an archive is said, naming it and the member.
  writeZip(tmp("nogyro.zip"), {{"Accelerometer.csv", a, true}, {"notes.txt", "x", false}});
  r = runCli("fuse " + tmp("nogyro.zip").string() + " -o " + tmp("x.csv").string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("is a zip archive without Gyroscope.csv and Accelerometer.csv (or "
                       "gyro.csv, acc.csv; Magnetometer.csv optional); it holds: "
                       "Accelerometer.csv, notes.txt"),
            std::string::npos)
      << r.out;
  writeZip(tmp("crc.zip"), {{"gyr.csv", g, true}, {"acc.csv", a, true}}, 0, "acc.csv");
  r = runCli("fuse " + tmp("crc.zip").string() + " -o " + tmp("x.csv").string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("crc.zip: acc.csv: CRC-32 mismatch (corrupt)"), std::string::npos) << r.out;
  writeZip(tmp("locked.zip"), {{"gyr.csv", g, true}, {"acc.csv", a, true}}, 1);
  r = runCli("fuse " + tmp("locked.zip").string() + " -o " + tmp("x.csv").string());
  EXPECT_NE(r.out.find("locked.zip: gyr.csv is encrypted"), std::string::npos) << r.out;
  const std::string whole = readText(zip);
  std::ofstream(tmp("cut.zip"), std::ios::binary) << whole.substr(0, whole.size() / 2);
  r = runCli("fuse " + tmp("cut.zip").string() + " -o " + tmp("x.csv").string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("cut.zip: not a zip archive (no end of central directory record)"),
            std::string::npos)
      << r.out;
  r = runCli("stream " + zip.string() + " -o " + tmp("x.csv").string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("is a zip archive: stream reads lines as a device sends them; fuse reads "
                       "a recording's zip"),
            std::string::npos)
      << r.out;
}

// One file, one sensor per line (t, sensor, x, y, z; lines of other sensors among them): fuse
// merges it as it merges the files, and stream, reading it as a live device's lines, writes the
// same rows.
TEST(SensorFiles, MixedSensorLinesFuseAndStreamAsTheFilesDo) {
  const fs::path mixed = tmp("mixed.csv");
  const auto rec = simulated("--duration 10 --seed 5");
  std::ofstream mx(mixed);
  mx << "t,sensor,x,y,z\n";
  writeSensorFiles(
      rec, [&](std::size_t k, const std::string& t, const char* sensor, const std::string& v) {
        const std::string name = sensor == std::string("gyr")   ? "gyroscope"
                                 : sensor == std::string("acc") ? "accelerometer"
                                                                : "magnetic_field";
        mx << t << "," << name << "," << v << "\n";
        // Every 10th row ends with a light reading, after its last sensor's line.
        const bool last = name == "magnetic_field" || (name == "accelerometer" && k % 4 != 0);
        if (k % 10 == 0 && last) mx << t << ",light,120,0,0\n";
      });
  mx.close();
  const fs::path from_files = tmp("files.csv"), from_mixed = tmp("mixed_out.csv"),
                 streamed = tmp("streamed.csv");
  ASSERT_EQ(runCli("fuse --gyr " + tmp("g.csv").string() + " --acc " + tmp("a.csv").string() +
                   " --mag " + tmp("m.csv").string() + " -o " + from_files.string())
                .code,
            0);
  Result r = runCli("fuse " + mixed.string() + " -o " + from_mixed.string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("one sensor per line, merged by time: one row per gyro sample; 100 lines "
                       "of other sensors skipped"),
            std::string::npos)
      << r.out;
  EXPECT_TRUE(sameText(readText(from_mixed), readText(from_files)));
  r = runCli("stream - -o " + streamed.string() + " < " + mixed.string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(sameText(readText(streamed), readText(from_mixed)));
}

// A table with one row per sensor reading, empty cells for the others: the unit check says what
// it looks like and names --merge; with it, fuse and stream give the rows the files give.
TEST(SensorFiles, ATableWithOneRowPerReadingIsMergedWithMerge) {
  const fs::path sparse = tmp("sparse.csv");
  const auto rec = simulated("--duration 10 --seed 8");
  std::ofstream t(sparse);
  t << "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z\n";
  writeSensorFiles(
      rec, [&](std::size_t, const std::string& ts, const char* sensor, const std::string& v) {
        const std::string s(sensor);
        t << ts
          << (s == "gyr"   ? ","
              : s == "acc" ? ",,,,"
                           : ",,,,,,,")
          << v
          << (s == "gyr"   ? ",,,,,,"
              : s == "acc" ? ",,,"
                           : "")
          << "\n";
      });
  t.close();
  Result r = runCli("fuse " + sparse.string() + " -o " + tmp("x.csv").string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("rows have an accelerometer or magnetometer reading and no gyro reading: "
                       "one row per sensor reading? add --merge"),
            std::string::npos)
      << r.out;
  ASSERT_EQ(runCli("fuse --gyr " + tmp("g.csv").string() + " --acc " + tmp("a.csv").string() +
                   " --mag " + tmp("m.csv").string() + " -o " + tmp("files.csv").string())
                .code,
            0);
  r = runCli("fuse " + sparse.string() + " --merge -o " + tmp("merged.csv").string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(sameText(readText(tmp("merged.csv")), readText(tmp("files.csv"))));
  r = runCli("stream - --merge -o " + tmp("streamed.csv").string() + " < " + sparse.string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(sameText(readText(tmp("streamed.csv")), readText(tmp("files.csv"))));
}

// A magnetometer whose clock runs 50 ms late against the gyro's: the unit check finds the offset
// from the turning and names the option; with it, the result is the aligned files' one.
TEST(SensorFiles, AClockOffsetIsFoundNamedAndUndone) {
  const fs::path truth = tmp("truth.csv");
  // The rates: gyro 200 Hz, accelerometer 100 Hz, magnetometer 50 Hz.
  ASSERT_EQ(runCli("simulate random-motion --duration 20 --seed 3 --rate 200 -o " +
                   tmp("raw.csv").string() + " --truth " + truth.string())
                .code,
            0);
  const auto rec = rows(truth);
  const auto& h = rec[0];
  const auto c = [&](const char* n) { return static_cast<std::size_t>(col(h, n)); };
  std::ofstream g(tmp("g.csv")), a(tmp("a.csv")), m(tmp("m.csv")), late(tmp("late.csv"));
  for (auto* f : {&g, &a, &m, &late}) *f << "time,x,y,z\n";
  for (std::size_t k = 1; k < rec.size(); ++k) {
    const auto& r = rec[k];
    const long long ns = std::llround(std::strtod(r[c("t_s")].c_str(), nullptr) * 1e9);
    g << ns << "," << r[c("gyr_x")] << "," << r[c("gyr_y")] << "," << r[c("gyr_z")] << "\n";
    if (k % 2 == 0)
      a << ns << "," << r[c("acc_x")] << "," << r[c("acc_y")] << "," << r[c("acc_z")] << "\n";
    if (k % 4 == 0) {
      m << ns << "," << r[c("mag_x")] << "," << r[c("mag_y")] << "," << r[c("mag_z")] << "\n";
      late << ns + 50000000 << "," << r[c("mag_x")] << "," << r[c("mag_y")] << "," << r[c("mag_z")]
           << "\n";
    }
  }
  for (auto* f : {&g, &a, &m, &late}) f->close();
  const std::string files = "fuse --gyr " + tmp("g.csv").string() + " --acc " +
                            tmp("a.csv").string() + " --time-unit ns ";
  ASSERT_EQ(
      runCli(files + "--mag " + tmp("m.csv").string() + " -o " + tmp("aligned.csv").string()).code,
      0);
  Result r = runCli(files + "--mag " + tmp("late.csv").string() + " -o " + tmp("x.csv").string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("the sensors' clocks do not agree:\n  magnetometer: its stamps are 50 ms "
                       "late against the gyroscope's"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("add --offset-s mag=-0.050"), std::string::npos) << r.out;
  r = runCli(files + "--mag " + tmp("late.csv").string() + " --offset-s mag=-0.050 -o " +
             tmp("fixed.csv").string());
  ASSERT_EQ(r.code, 0) << r.out;
  const auto x = rows(tmp("aligned.csv")), y = rows(tmp("fixed.csv"));
  ASSERT_EQ(x.size(), y.size());
  double worst = 0;
  for (std::size_t k = 1; k < x.size(); ++k)
    for (int i = 1; i <= 4; ++i) {
      const double u = std::strtod(x[k][static_cast<std::size_t>(i)].c_str(), nullptr),
                   v = std::strtod(y[k][static_cast<std::size_t>(i)].c_str(), nullptr);
      if (std::isfinite(u) && std::isfinite(v)) worst = std::max(worst, std::abs(u - v));
    }
  EXPECT_LT(worst, 1e-6);  // the offset added to the stamps as seconds: rounding only
  // On a table (one clock) the option is refused; a bad one is a usage error.
  r = runCli("fuse " + truth.string() + " --offset-s mag=0.1 -o " + tmp("x.csv").string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("has every sensor on each row (one clock)"), std::string::npos) << r.out;
  r = runCli("fuse " + truth.string() + " --offset-s gyr=0.1 -o " + tmp("x.csv").string());
  EXPECT_NE(r.out.find("'gyr=0.1' is not acc=SECONDS or mag=SECONDS"), std::string::npos) << r.out;
}

TEST(SensorFiles, WhatIsMissingOrMixedUpIsSaid) {
  std::ofstream(tmp("g.csv")) << "t,x,y,z\n0,0,0,0\n0.01,0,0,0\n";
  std::ofstream(tmp("a.csv")) << "when,x,y,z\n0,0,0,9.8\n";
  Result r = runCli("fuse --gyr " + tmp("g.csv").string() + " -o " + tmp("o.csv").string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("one file per sensor needs --gyr FILE and --acc FILE"), std::string::npos)
      << r.out;
  r = runCli("fuse " + tmp("g.csv").string() + " --gyr " + tmp("g.csv").string() + " --acc " +
             tmp("a.csv").string() + " -o " + tmp("o.csv").string());
  EXPECT_NE(r.out.find("give INPUT (one table) or --gyr/--acc/--mag"), std::string::npos) << r.out;
  r = runCli("fuse --gyr " + tmp("g.csv").string() + " --acc " + tmp("a.csv").string() + " -o " +
             tmp("o.csv").string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("no time column"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("--columns acc:TIME,X,Y,Z"), std::string::npos) << r.out;
  r = runCli("fuse --gyr " + tmp("g.csv").string() + " --acc " + tmp("a.csv").string() +
             " --columns acc:when,x,y,z --no-unit-check -o " + tmp("o.csv").string());
  EXPECT_EQ(r.code, 0) << r.out;
  const fs::path empty = tmp("empty");
  fs::create_directories(empty);
  std::ofstream(empty / "notes.txt") << "x";
  r = runCli("fuse " + empty.string() + " -o " + tmp("o.csv").string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("is a folder without Gyroscope.csv and Accelerometer.csv"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("it holds: notes.txt"), std::string::npos) << r.out;
}

namespace {
/// A simulated motion as phone apps log it: for each row, the stamp (epoch ns), the gyro, the
/// specific force f (what an accelerometer reads), a low-passed f as the OS's gravity estimate
/// g, and the magnetometer, as text with all their digits.
struct PhoneRow {
  std::int64_t ns;
  std::string t_s;
  azimuth::Vec3<double> gyr, f, g, mag;
};
std::vector<PhoneRow> phoneRows() {
  const auto rec = simulated("--duration 20 --seed 6");
  const auto& h = rec[0];
  const auto v = [&](const std::vector<std::string>& r, const std::string& p) {
    const auto at = [&](const char* a) {
      return std::strtod(r[static_cast<std::size_t>(col(h, p + a))].c_str(), nullptr);
    };
    return azimuth::Vec3<double>(at("_x"), at("_y"), at("_z"));
  };
  std::vector<PhoneRow> out;
  for (std::size_t k = 1; k < rec.size(); ++k) {
    const auto& r = rec[k];
    PhoneRow p;
    p.t_s = r[static_cast<std::size_t>(col(h, "t_s"))];
    p.ns = 1735689600000000000 + std::llround(std::strtod(p.t_s.c_str(), nullptr) * 1e9);
    p.gyr = v(r, "gyr");
    p.f = v(r, "acc");
    p.mag = v(r, "mag");
    p.g = out.empty() ? p.f : out.back().g + 0.05 * (p.f - out.back().g);
    out.push_back(p);
  }
  return out;
}
std::string num(double x) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", x);
  return b;
}
/// Sensor Logger's layout: time (epoch ns), seconds_elapsed, then z, y, x.
std::string sensorLoggerCsv(const std::vector<PhoneRow>& rows,
                            const std::function<azimuth::Vec3<double>(const PhoneRow&)>& value) {
  std::string s = "time,seconds_elapsed,z,y,x\n";
  for (const auto& r : rows) {
    const auto x = value(r);
    s += std::to_string(r.ns) + "," + r.t_s + "," + num(x.z()) + "," + num(x.y()) + "," +
         num(x.x()) + "\n";
  }
  return s;
}
std::string metadataCsv(const char* platform, bool standardised) {
  return std::string(
             "version,device name,recording epoch time,recording time,recording timezone,"
             "platform,appVersion,device id,sensors,sampleRateMs,standardisation\n3,Phone,"
             "1735689600000,2025-01-01_00-00-00,UTC,") +
         platform + ",1.40,id,Accelerometer|Gravity|Gyroscope|Magnetometer,10|10|10|10," +
         (standardised ? "true" : "false") + "\n";
}
/// The largest angle between the quaternions of two fuse outputs [deg].
double largestAngleDeg(const fs::path& a, const fs::path& b) {
  const auto x = rows(a), y = rows(b);
  if (x.size() != y.size()) return 180;
  double worst = 0;
  for (std::size_t k = 1; k < x.size(); ++k) worst = std::max(worst, angleDeg(x[k], y[k]));
  return worst;
}

/// The motion as plain files (time in epoch ns, x, y, z), fused: the reference.
fs::path plainReference(const std::vector<PhoneRow>& rows_) {
  std::string g = "time,x,y,z\n", a = g, m = g;
  for (const auto& r : rows_) {
    const auto line = [&](const azimuth::Vec3<double>& x) {
      return std::to_string(r.ns) + "," + num(x.x()) + "," + num(x.y()) + "," + num(x.z()) + "\n";
    };
    g += line(r.gyr);
    a += line(r.f);
    m += line(r.mag);
  }
  std::ofstream(tmp("g.csv")) << g;
  std::ofstream(tmp("a.csv")) << a;
  std::ofstream(tmp("m.csv")) << m;
  const fs::path plain = tmp("plain.csv");
  const Result r =
      runCli("fuse --gyr " + tmp("g.csv").string() + " --acc " + tmp("a.csv").string() + " --mag " +
             tmp("m.csv").string() + " --time-unit ns -o " + plain.string());
  EXPECT_EQ(r.code, 0) << r.out;
  return plain;
}
}  // namespace

// Issue 27.1: the layouts of the common phone apps, written to their published formats; each
// fuses as the motion's plain files do. Sensor Logger (github.com/tszheichoi/awesome-sensor-logger
// UNITS.md, COORDINATES.md): Accelerometer.csv is the acceleration WITHOUT gravity; on Android
// TotalAcceleration.csv is the reading, on iOS it is Accelerometer + Gravity with the sign of all
// three axes flipped (unless "Standardise Units & Frames"), as Metadata.csv says.
TEST(SensorFiles, SensorLoggerLayoutsAsPublishedFuseAsThePlainFiles) {
  const auto rows_ = phoneRows();
  const fs::path plain = plainReference(rows_);
  const auto gyr = sensorLoggerCsv(rows_, [](const PhoneRow& r) { return r.gyr; });
  const auto mag = sensorLoggerCsv(rows_, [](const PhoneRow& r) { return r.mag; });
  // Android, as a zip: TotalAcceleration.csv is the reading; Accelerometer.csv is not used.
  writeZip(
      tmp("android.zip"),
      {{"Gyroscope.csv", gyr},
       {"Magnetometer.csv", mag},
       {"Accelerometer.csv",
        sensorLoggerCsv(rows_, [](const PhoneRow& r) { return azimuth::Vec3<double>(r.f - r.g); })},
       {"TotalAcceleration.csv", sensorLoggerCsv(rows_, [](const PhoneRow& r) { return r.f; })},
       {"Gravity.csv", sensorLoggerCsv(rows_, [](const PhoneRow& r) { return r.g; })},
       {"Metadata.csv", metadataCsv("android", false)}});
  Result r = runCli("fuse " + tmp("android.zip").string() + " -o " + tmp("android.csv").string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("Sensor Logger (android): TotalAcceleration.csv is the accelerometer"),
            std::string::npos)
      << r.out;
  EXPECT_TRUE(sameText(readText(tmp("android.csv")), readText(plain)));
  // iOS, as a folder: Accelerometer + Gravity, negated; and with the units standardised.
  for (const bool standardised : {false, true}) {
    const double s = standardised ? 1 : -1;
    const fs::path dir = tmp(standardised ? "ios_std" : "ios");
    fs::create_directories(dir);
    std::ofstream(dir / "Gyroscope.csv") << gyr;
    std::ofstream(dir / "Magnetometer.csv") << mag;
    std::ofstream(dir / "Accelerometer.csv") << sensorLoggerCsv(
        rows_, [s](const PhoneRow& p) { return azimuth::Vec3<double>(s * (p.f - p.g)); });
    std::ofstream(dir / "Gravity.csv") << sensorLoggerCsv(
        rows_, [s](const PhoneRow& p) { return azimuth::Vec3<double>(s * p.g); });
    std::ofstream(dir / "Metadata.csv") << metadataCsv("ios", standardised);
    const fs::path out = dir / "out.csv";
    r = runCli("fuse " + dir.string() + " -o " + out.string());
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_NE(r.out.find("the accelerometer is Accelerometer.csv + Gravity.csv"), std::string::npos)
        << r.out;
    EXPECT_EQ(r.out.find("negated") != std::string::npos, !standardised) << r.out;
    EXPECT_LT(largestAngleDeg(out, plain), 1e-6) << "deg, standardised " << standardised;
  }
  // Without gravity the acceleration is no accelerometer reading: refused, saying why.
  writeZip(tmp("nogravity.zip"), {{"Gyroscope.csv", gyr},
                                  {"Accelerometer.csv", gyr},
                                  {"Metadata.csv", metadataCsv("ios", false)}});
  r = runCli("fuse " + tmp("nogravity.zip").string() + " -o " + tmp("x.csv").string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("Accelerometer.csv is the acceleration without gravity, and with neither "
                       "TotalAcceleration.csv nor Gravity.csv"),
            std::string::npos)
      << r.out;
}

// phyphox (its experiments' export sets): "Time (s)", "Gyroscope x (rad/s)", "Acceleration x
// (m/s^2)", "Magnetic Field x (µT)", ';' between quoted fields, seconds from the start.
TEST(SensorFiles, PhyphoxLayoutsAsPublishedFuseAsThePlainFiles) {
  const auto rows_ = phoneRows();
  const fs::path plain = plainReference(rows_);
  const auto phyphox = [&](const char* name, const char* what, const char* unit, auto value) {
    std::string t = std::string("\"Time (s)\"");
    for (const char* ax : {"x", "y", "z"})
      t += std::string(";\"") + what + " " + ax + " (" + unit + ")\"";
    t += std::string(";\"Absolute (") + unit + ")\"\n";
    for (const auto& p : rows_) {
      const auto x = value(p);
      t += p.t_s + ";" + num(x.x()) + ";" + num(x.y()) + ";" + num(x.z()) + ";" + num(x.norm()) +
           "\n";
    }
    std::ofstream(tmp(name)) << t;
    return tmp(name).string();
  };
  const std::string pg =
      phyphox("Gyroscope.csv", "Gyroscope", "rad/s", [](const PhoneRow& p) { return p.gyr; });
  const std::string pa =
      phyphox("Accelerometer.csv", "Acceleration", "m/s^2", [](const PhoneRow& p) { return p.f; });
  const std::string pm =
      phyphox("Magnetometer.csv", "Magnetic Field", "µT", [](const PhoneRow& p) { return p.mag; });
  const Result r = runCli("fuse --gyr " + pg + " --acc " + pa + " --mag " + pm + " -o " +
                          tmp("phyphox.csv").string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("(Time (s), Gyroscope x (rad/s), Gyroscope y (rad/s), Gyroscope z "
                       "(rad/s))"),
            std::string::npos)
      << r.out;
  EXPECT_LT(largestAngleDeg(tmp("phyphox.csv"), plain), 1e-6) << "deg";
}

// Lines of one sensor per line, out of time order across sensors as devices deliver them in
// batches (each sensor's own lines in order): before, "time goes backwards" for each; now fuse
// merges them by time as if they had come in order, and stream, which cannot wait, carries a
// late sample by the gyro from its own stamp into the next row. A sensor's own stamp going back
// is still refused, naming the sensor.
TEST(SensorFiles, MixedLinesOutOfOrderAcrossSensorsAreMergedByTime) {
  const auto rec = simulated("--duration 10 --seed 9");
  std::string ordered = "t,sensor,x,y,z\n", batched = ordered, held;
  int in_batch = 0;
  writeSensorFiles(
      rec, [&](std::size_t, const std::string& t, const char* sensor, const std::string& v) {
        const std::string line = t + "," + sensor + "," + v + "\n";
        ordered += line;
        if (std::string(sensor) == "gyr") {
          batched += line;
          return;
        }
        held += line;  // the accelerometer's and magnetometer's lines, 8 at a time, late
        if (++in_batch == 8) {
          batched += held;
          held.clear();
          in_batch = 0;
        }
      });
  batched += held;
  std::ofstream(tmp("ordered.csv")) << ordered;
  std::ofstream(tmp("batched.csv")) << batched;
  ASSERT_EQ(runCli("fuse " + tmp("ordered.csv").string() + " -o " + tmp("o.csv").string()).code, 0);
  Result r = runCli("fuse " + tmp("batched.csv").string() + " -o " + tmp("b.csv").string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(sameText(readText(tmp("b.csv")), readText(tmp("o.csv"))));
  r = runCli("stream - -o " + tmp("s.csv").string() + " < " + tmp("batched.csv").string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find(" 0 malformed"), std::string::npos) << r.out;
  const auto x = rows(tmp("o.csv")), y = rows(tmp("s.csv"));
  ASSERT_EQ(x.size(), y.size());
  double worst = 0;
  for (std::size_t k = 1; k < x.size(); ++k)
    if (std::strtod(x[k][0].c_str(), nullptr) >= 3) worst = std::max(worst, angleDeg(x[k], y[k]));
  std::printf("stream on lines up to 8 samples late: %.3f deg at most from fuse after 3 s\n",
              worst);
  EXPECT_LT(worst, 0.5);
  std::ofstream(tmp("back.csv")) << "t,sensor,x,y,z\n0,gyr,0,0,0\n0,acc,0,0,9.8\n0.02,gyr,0,0,0\n"
                                    "0.01,gyr,0,0,0\n";
  r = runCli("fuse " + tmp("back.csv").string() + " -o " + tmp("x.csv").string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("time goes backwards (0.010000 s after 0.020000 s of the same sensor)"),
            std::string::npos)
      << r.out;
}

/// The files (time in integer units, x, y, z: this test's) as one sensor per line, in stamp order.
std::string mixedLines(const std::vector<std::pair<const char*, const char*>>& files) {
  std::vector<std::pair<long long, std::string>> all;
  for (const auto& [file, kind] : files) {
    const auto ls = lines(readText(tmp(file)));
    for (std::size_t i = 1; i < ls.size(); ++i) {
      const auto f = csvFields(ls[i]);
      all.emplace_back(std::stoll(f[0]), f[0] + "," + kind + "," + f[1] + "," + f[2] + "," + f[3]);
    }
  }
  std::stable_sort(all.begin(), all.end(),
                   [](const auto& p, const auto& q) { return p.first < q.first; });
  std::string mixed = "t,sensor,x,y,z\n";
  for (const auto& [t, l] : all) mixed += l + "\n";
  return mixed;
}

// A magnetometer whose clock runs 200 ppm fast against the gyro's (its stamps 120 ms late after
// 10 minutes): the unit check finds the drift from the offsets at the start and at the end and
// names the option that undoes it; with it the orientation is the aligned files' to within the
// estimate's 5 ms steps.
TEST(SensorFiles, AClockThatDriftsIsFoundNamedAndUndone) {
  const auto rec = simulated("--duration 600 --seed 11");
  const auto& h = rec[0];
  std::ofstream g(tmp("g.csv")), a(tmp("a.csv")), m(tmp("m.csv")), fast(tmp("fast.csv"));
  for (auto* f : {&g, &a, &m, &fast}) *f << "time,x,y,z\n";
  for (std::size_t k = 1; k < rec.size(); ++k) {
    const auto& r = rec[k];
    const double t = std::strtod(r[static_cast<std::size_t>(col(h, "t_s"))].c_str(), nullptr);
    const long long ns = std::llround(t * 1e9), late = std::llround(t * (1 + 200e-6) * 1e9);
    g << ns << "," << xyz(h, r, "gyr") << "\n";
    if (k % 2 == 0) a << ns << "," << xyz(h, r, "acc") << "\n";
    if (k % 4 == 0) {
      m << ns << "," << xyz(h, r, "mag") << "\n";
      fast << late << "," << xyz(h, r, "mag") << "\n";
    }
  }
  for (auto* f : {&g, &a, &m, &fast}) f->close();
  const std::string files = "fuse --gyr " + tmp("g.csv").string() + " --acc " +
                            tmp("a.csv").string() + " --time-unit ns ";
  ASSERT_EQ(
      runCli(files + "--mag " + tmp("m.csv").string() + " -o " + tmp("aligned.csv").string()).code,
      0);
  Result r = runCli(files + "--mag " + tmp("fast.csv").string() + " -o " + tmp("x.csv").string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("magnetometer: its clock drifts against the gyroscope's"), std::string::npos)
      << r.out;
  const auto at = r.out.find("add --offset-s mag=");
  ASSERT_NE(at, std::string::npos) << r.out;
  const std::string flag = r.out.substr(at + 4, r.out.find_first_of(" \n", at + 19) - at - 4);
  ASSERT_NE(flag.find("ppm"), std::string::npos) << flag;
  const double ppm = std::strtod(flag.c_str() + flag.find_last_of("+-"), nullptr);
  EXPECT_NEAR(ppm, -200, 20) << flag;
  ASSERT_EQ(runCli(files + "--mag " + tmp("fast.csv").string() + " --no-unit-check -o " +
                   tmp("uncorrected.csv").string())
                .code,
            0);
  r = runCli(files + "--mag " + tmp("fast.csv").string() + " " + flag + " -o " +
             tmp("fixed.csv").string());
  ASSERT_EQ(r.code, 0) << flag << ": " << r.out;
  const auto x = rows(tmp("aligned.csv")), u = rows(tmp("uncorrected.csv")),
             y = rows(tmp("fixed.csv"));
  ASSERT_EQ(x.size(), y.size());
  ASSERT_EQ(x.size(), u.size());
  double fixed2 = 0, raw2 = 0, n = 0;
  for (std::size_t k = 1; k < x.size(); ++k) {
    if (std::strtod(x[k][0].c_str(), nullptr) < 3) continue;
    fixed2 += std::pow(angleDeg(x[k], y[k]), 2);
    raw2 += std::pow(angleDeg(x[k], u[k]), 2);
    ++n;
  }
  std::printf("%s: against the aligned files, RMS %.3f deg uncorrected, %.3f deg with it\n",
              flag.c_str(), std::sqrt(raw2 / n), std::sqrt(fixed2 / n));
  EXPECT_LT(std::sqrt(fixed2 / n), 0.25 * std::sqrt(raw2 / n));
  // The same lines as one sensor per line: fuse and stream apply the drift too.
  const std::string mixed = mixedLines({{"g.csv", "gyr"}, {"a.csv", "acc"}, {"fast.csv", "mag"}});
  std::ofstream(tmp("mixed.csv")) << mixed;
  r = runCli("fuse " + tmp("mixed.csv").string() + " --time-unit ns " + flag + " -o " +
             tmp("mf.csv").string());
  ASSERT_EQ(r.code, 0) << r.out;
  r = runCli("stream - --time-unit ns " + flag + " -o " + tmp("ms.csv").string() + " < " +
             tmp("mixed.csv").string());
  ASSERT_EQ(r.code, 0) << r.out;
  // The corrected magnetometer lines come up to 120 ms after the gyro lines of their time:
  // stream carries them into the next row (above), fuse merges them by time.
  const double streamed = largestAngleDeg(tmp("ms.csv"), tmp("mf.csv"));
  std::printf("one sensor per line with the drift: stream within %.3f deg of fuse\n", streamed);
  EXPECT_LT(streamed, 0.5);
  r = runCli(files + "--mag " + tmp("m.csv").string() + " --offset-s mag=0.1+ppm -o " +
             tmp("x.csv").string());
  EXPECT_NE(r.out.find("with a drift SECONDS+PPMppm"), std::string::npos) << r.out;
}
