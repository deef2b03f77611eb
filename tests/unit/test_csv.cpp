// The CSV reader against what real files and careless users give it: byte-order marks, every line
// ending, duplicate columns, NUL bytes, endless lines, corrupt, truncated and padded gzip, and
// resources released on every error path.
#include <gtest/gtest.h>
#include <zlib.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "azimuth/io/csv.hpp"
#include "support/scratch_dir.hpp"

namespace fs = std::filesystem;
using azimuth::io::CsvReader;
using azimuth::io::InputError;

namespace {
fs::path file(const std::string& name, const std::string& bytes) {
  const fs::path d = testsupport::scratchDir("azimuth_csv_test_");
  std::ofstream(d / name, std::ios::binary) << bytes;
  return d / name;
}
std::string gzipped(const std::string& text) {
  std::string out(compressBound(static_cast<uLong>(text.size())) + 64, '\0');
  z_stream z{};
  deflateInit2(&z, 6, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY);
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(text.data()));
  z.avail_in = static_cast<uInt>(text.size());
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = static_cast<uInt>(out.size());
  deflate(&z, Z_FINISH);
  out.resize(out.size() - z.avail_out);
  deflateEnd(&z);
  return out;
}
int rows(const fs::path& p) {
  CsvReader r(p.string());
  int n = 0;
  while (r.next()) ++n;
  return n;
}
std::string errorOf(const fs::path& p) {
  try {
    rows(p);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
int openFds() {
  int n = 0;
  for (const auto& e : fs::directory_iterator("/proc/self/fd")) {
    (void)e;
    ++n;
  }
  return n;
}
}  // namespace

TEST(CsvReader, EveryLineEndingAndAByteOrderMark) {
  EXPECT_EQ(rows(file("lf.csv", "a,b\n1,2\n3,4\n")), 2);
  EXPECT_EQ(rows(file("crlf.csv", "a,b\r\n1,2\r\n3,4\r\n")), 2);
  EXPECT_EQ(rows(file("cr.csv", "a,b\r1,2\r3,4\r")), 2);  // used to read as one line: 0 rows
  EXPECT_EQ(rows(file("nofinal.csv", "a,b\n1,2\n3,4")), 2);
  CsvReader bom(file("bom.csv", "\xEF\xBB\xBFt_s,b\n1,2\n").string());
  EXPECT_EQ(bom.findColumn({"t_s"}), 0);  // used to give "missing column 't_s'"
}

TEST(CsvReader, DuplicateAndUnnamedColumnsAreRefusedByName) {
  const std::string dup = errorOf(file("dup.csv", "t_s,gyr_x,GYR_X\n1,2,3\n"));
  EXPECT_NE(dup.find("duplicate column"), std::string::npos) << dup;
  EXPECT_NE(dup.find("GYR_X"), std::string::npos) << dup;
  const std::string unnamed = errorOf(file("unnamed.csv", "t_s,,b\n1,2,3\n"));
  EXPECT_NE(unnamed.find("no name"), std::string::npos) << unnamed;
}

TEST(CsvReader, NulBytesAndEndlessLinesAreErrors) {
  const std::string nul =
      errorOf(file("nul.csv", std::string("a,b\n1,2\n3", 9) + '\0' + ",4\n5,6\n"));
  EXPECT_NE(nul.find("NUL byte"), std::string::npos) << nul;
  EXPECT_NE(nul.find(":3"), std::string::npos) << nul;  // the line is named
  const std::string longline =
      errorOf(file("long.csv", "a,b\n" + std::string(CsvReader::kMaxLineBytes + 10, '1') + "\n"));
  EXPECT_NE(longline.find("line longer than"), std::string::npos) << longline;
}

TEST(CsvReader, GzipCorruptTruncatedAndPaddedAreNamed) {
  std::string text = "a,b\n";
  for (int i = 0; i < 5000; ++i) text += std::to_string(i) + "," + std::to_string(i * 3) + "\n";
  const std::string gz = gzipped(text);
  EXPECT_EQ(rows(file("ok.csv.gz", gz)), 5000);
  EXPECT_EQ(rows(file("two.csv.gz", gz + gzipped("7,8\n"))), 5001);  // two members: both read
  std::string corrupt = gz;
  for (std::size_t i = 20; i < 60; ++i) corrupt[i] = static_cast<char>(corrupt[i] ^ 0x5a);
  const std::string c = errorOf(file("corrupt.csv.gz", corrupt));
  EXPECT_NE(c.find("corrupt gzip"), std::string::npos) << c;
  const std::string t = errorOf(file("trunc.csv.gz", gz.substr(0, gz.size() / 2)));
  EXPECT_NE(t.find("truncated gzip"), std::string::npos) << t;
  const std::string p = errorOf(file("padded.csv.gz", gz + "garbage"));
  EXPECT_NE(p.find("after the end of the gzip stream"), std::string::npos) << p;
}

// A constructor that throws (empty file, no header, duplicate columns) releases its file.
TEST(CsvReader, NoDescriptorLeaksOnErrors) {
  const fs::path empty = file("empty.csv", ""), dup = file("dup2.csv", "a,a\n");
  const fs::path gz = file("empty.csv.gz", gzipped(""));
  const int before = openFds();
  for (int i = 0; i < 300; ++i) {
    EXPECT_THROW(CsvReader(empty.string()), InputError);
    EXPECT_THROW(CsvReader(dup.string()), InputError);
    EXPECT_THROW(CsvReader(gz.string()), InputError);
  }
  EXPECT_EQ(openFds(), before);
}

// formatGeneral against printf's %.*g itself: random doubles over many magnitudes, the values a
// filter writes (quaternion components, angles, times), exact ties and the rounding carries.
TEST(FormatGeneral, WritesWhatPrintfWrites) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> mant(-10.0, 10.0);
  std::uniform_int_distribution<int> ex(-30, 30), dig(1, 17);
  std::vector<double> values = {0.5,
                                1.5,
                                2.5,
                                0.125,
                                0.0001,
                                0.00001,
                                99999.5,
                                9.99995,
                                0.99999999995,
                                1e15,
                                123456789012345.0,
                                -0.0078125,
                                1e-300,
                                5e-324,
                                1.7976931348623157e308,
                                186.3365,
                                0.1,
                                1.0 / 3};
  for (int i = 0; i < 200000; ++i) values.push_back(mant(rng) * std::pow(10.0, ex(rng)));
  for (int i = 0; i < 1000; ++i) values.push_back(std::ldexp(std::round(mant(rng) * 1e4), -10));
  // Decimal products (times of a 286 Hz clock scaled): full of near-ties at 8 and 9 digits, where
  // the exact rounding error decides.
  for (int i = 0; i < 20000; ++i) values.push_back(57.3 * (0.0035 * i));
  int checked = 0;
  for (double v : values)
    for (int d : {3, 6, 8, 9, 12, 15, 17, dig(rng)}) {
      char want[64], got[64];
      std::snprintf(want, sizeof(want), "%.*g", d, v);
      const int n = azimuth::io::formatGeneral(got, v, d);
      ASSERT_EQ(std::string(got, static_cast<std::size_t>(n)), std::string(want))
          << "value " << v << " digits " << d;
      ++checked;
    }
  EXPECT_GT(checked, 1000000);
}
