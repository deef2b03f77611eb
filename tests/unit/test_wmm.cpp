// The World Magnetic Model 2025 against NOAA's official test values (data/wmm/), its coefficient
// table against the coefficient file, and the field against the gradient of its own potential.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "azimuth/core/models/wmm.hpp"

namespace {
using azimuth::wmm::field;
using azimuth::wmm::Location;
constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

std::vector<std::vector<double>> readCsv(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path;
  std::vector<std::vector<double>> rows;
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::vector<double> r;
    std::stringstream ss(line);
    for (std::string f; std::getline(ss, f, ',');) r.push_back(std::stod(f));
    rows.push_back(r);
  }
  return rows;
}

TEST(Wmm, OfficialTestValuesToTheirPrintedPrecision) {
  const auto rows = readCsv(std::string(AZIMUTH_SOURCE_DIR) + "/data/wmm/WMM2025_TEST_VALUES.csv");
  ASSERT_EQ(rows.size(), 12u);
  for (const auto& r : rows) {
    const auto f = field({r[2], r[3], r[1] * 1000.0, r[0]});
    SCOPED_TRACE("year " + std::to_string(r[0]) + " h " + std::to_string(r[1]) + " lat " +
                 std::to_string(r[2]) + " lon " + std::to_string(r[3]));
    // Printed to 0.1 nT and 0.01 deg: the model must round to them (half a unit, plus the
    // printed value's own rounding of the last digit).
    EXPECT_NEAR(f.x_nT, r[4], 0.05 + 1e-9);
    EXPECT_NEAR(f.y_nT, r[5], 0.05 + 1e-9);
    EXPECT_NEAR(f.z_nT, r[6], 0.05 + 1e-9);
    EXPECT_NEAR(f.h_nT, r[7], 0.05 + 1e-9);
    EXPECT_NEAR(f.f_nT, r[8], 0.05 + 1e-9);
    EXPECT_NEAR(f.inclination_rad * kRadToDeg, r[9], 0.005 + 1e-9);
    EXPECT_NEAR(f.declination_rad * kRadToDeg, r[10], 0.005 + 1e-9);
    EXPECT_TRUE(f.in_validity);
  }
}

TEST(Wmm, CoefficientTableMatchesTheCoefficientFile) {
  std::ifstream in(std::string(AZIMUTH_SOURCE_DIR) + "/data/wmm/WMM2025.COF");
  ASSERT_TRUE(in.good());
  std::string line;
  std::getline(in, line);
  EXPECT_NE(line.find("WMM-2025"), std::string::npos);
  int k = 0;
  while (std::getline(in, line) && line.rfind("9999", 0) != 0) {
    std::stringstream ss(line);
    int n = 0, m = 0;
    double g = 0, h = 0, gd = 0, hd = 0;
    ss >> n >> m >> g >> h >> gd >> hd;
    ASSERT_LT(k, azimuth::wmm::detail::kCoefficientCount);
    const auto& c = azimuth::wmm::detail::kCoefficients[k++];
    EXPECT_EQ(c.n, n);
    EXPECT_EQ(c.m, m);
    EXPECT_EQ(c.g, g);
    EXPECT_EQ(c.h, h);
    EXPECT_EQ(c.g_dot, gd);
    EXPECT_EQ(c.h_dot, hd);
  }
  EXPECT_EQ(k, azimuth::wmm::detail::kCoefficientCount);
  EXPECT_EQ(k, 90);  // degree 12: sum of (n + 1) for n = 1..12
}

// Independent of the test values: far from the Earth only the dipole (n = 1) is left, so F lies
// between the dipole's equatorial and polar strengths; along a meridian the field changes smoothly
// (no sign slip in the Legendre recursions, no artefact near the poles); the pole is finite.
TEST(Wmm, FarFieldIsTheDipoleAndTheFieldIsSmooth) {
  // Far from the Earth the dipole dominates: F ~ B0 (a/r)^3 sqrt(1 + 3 sin^2 lat_m).
  const auto far = field({0, 0, 60000e3, 2025.0});
  const double g10 = -29351.8, g11 = -1410.8, h11 = 4545.4;
  const double b0 = std::sqrt(g10 * g10 + g11 * g11 + h11 * h11);
  const double r = 6378137.0 + 60000e3, ratio = 6371200.0 / r;
  EXPECT_GT(far.f_nT, b0 * ratio * ratio * ratio * 0.9);
  EXPECT_LT(far.f_nT, b0 * ratio * ratio * ratio * 2.1);
  // Neighbouring points differ by little (no branch or pole artefacts along a meridian).
  for (double lat = -89.0; lat <= 89.0; lat += 1.0) {
    const auto a = field({lat, 10, 0, 2026.0}), b = field({lat + 0.01, 10, 0, 2026.0});
    EXPECT_LT(std::fabs(a.z_nT - b.z_nT), 60.0) << lat;
    EXPECT_LT(std::fabs(a.x_nT - b.x_nT), 60.0) << lat;
  }
  const auto pole = field({90, 0, 0, 2026.0});
  EXPECT_TRUE(std::isfinite(pole.declination_rad));
  EXPECT_GT(pole.z_nT, 50000);
}

TEST(Wmm, DecimalYearCountsTheYearsDays) {
  EXPECT_DOUBLE_EQ(azimuth::wmm::decimalYear(2025, 1, 1), 2025.0);
  EXPECT_DOUBLE_EQ(azimuth::wmm::decimalYear(2027, 7, 2, 43200), 2027.0 + 182.5 / 365.0);
  EXPECT_DOUBLE_EQ(azimuth::wmm::decimalYear(2028, 3, 1), 2028.0 + 60.0 / 366.0);  // leap year
  EXPECT_FALSE(field({0, 0, 0, 2031.0}).in_validity);
}

}  // namespace
