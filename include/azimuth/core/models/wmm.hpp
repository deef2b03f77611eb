// The World Magnetic Model 2025 (heap-free, exception-free): the Earth's main field at a place and
// time, for true north (declination) and the field's expected strength and dip. Coefficients in
// wmm2025_coefficients.hpp (data/wmm/, public domain); the equations are those of the model's
// technical report (NOAA NCEI / BGS, "The US/UK World Magnetic Model for 2025-2030"):
//   geodetic (lat, lon, h) -> geocentric spherical (r, lat'), Schmidt semi-normalised associated
//   Legendre functions P_n^m(sin lat') and their derivatives, the field's spherical components
//   X', Y', Z' summed to degree 12, rotated by lat' - lat into the ellipsoidal frame.
// Validity 2025.0-2030.0 and heights from 1 km below to 850 km above the ellipsoid (the model's
// stated range); outside them the field is still computed (secular variation extrapolated, the
// potential continued) and `in_validity` is false.
#pragma once

#include <cmath>

#include "azimuth/core/math/types.hpp"
#include "azimuth/core/models/wmm2025_coefficients.hpp"

namespace azimuth::wmm {

constexpr int kMaxDegree = 12;
constexpr double kModelEpoch = detail::kEpoch;
constexpr double kValidUntil = detail::kEpoch + 5.0;
constexpr double kMinHeightM = -1e3;  ///< the model's stated range of heights [m]
constexpr double kMaxHeightM = 850e3;

/// Where and when: geodetic latitude and longitude [deg] on WGS-84, height above the ellipsoid
/// [m], and the decimal year (2026.5 = the middle of 2026).
struct Location {
  double lat_deg = 0;
  double lon_deg = 0;
  double height_m = 0;
  double decimal_year = kModelEpoch;
};

/// The model's field. x, y, z are north, east and down [nT] (NED); angles in radians.
struct Field {
  double x_nT = 0, y_nT = 0, z_nT = 0;
  double h_nT = 0;             ///< horizontal intensity
  double f_nT = 0;             ///< total intensity
  double declination_rad = 0;  ///< D: magnetic north east of true north
  double inclination_rad = 0;  ///< I: dip, positive when the field points down
  bool in_validity = false;    ///< the date is in 2025.0-2030.0 and the height in -1 .. 850 km
};

/// The field at `where`. Latitudes within 1e-7 deg of a pole are evaluated there, where the
/// declination is defined by the longitude's meridian as in NOAA's own software.
inline Field field(const Location& where) {
  constexpr double kA = 6378137.0;            // WGS-84 semi-major axis [m]
  constexpr double kF = 1.0 / 298.257223563;  // WGS-84 flattening
  constexpr double kE2 = kF * (2.0 - kF);     // first eccentricity squared
  constexpr double kRe = 6371200.0;           // the model's reference radius [m]
  constexpr double kDeg = 3.14159265358979323846 / 180.0;
  constexpr int N = kMaxDegree;
  Field out;
  const double lat_clamped = where.lat_deg > 90.0 - 1e-7    ? 90.0 - 1e-7
                             : where.lat_deg < -90.0 + 1e-7 ? -90.0 + 1e-7
                                                            : where.lat_deg;
  const double lat = lat_clamped * kDeg, lon = where.lon_deg * kDeg;
  // Geodetic to geocentric spherical.
  const double s_lat = std::sin(lat), c_lat = std::cos(lat);
  const double rc = kA / std::sqrt(1.0 - kE2 * s_lat * s_lat);
  const double p = (rc + where.height_m) * c_lat;
  const double z = (rc * (1.0 - kE2) + where.height_m) * s_lat;
  const double r = std::sqrt(p * p + z * z);
  const double lat_c = std::asin(z / r);
  const double sp = std::sin(lat_c), cp = std::cos(lat_c);
  // Schmidt semi-normalised P_n^m(sin lat') and dP_n^m/dlat', by the standard recursions.
  double P[N + 1][N + 1] = {}, dP[N + 1][N + 1] = {};
  P[0][0] = 1.0;
  for (int n = 1; n <= N; ++n) {
    // Sectoral terms: P_1^1 = cos, P_n^n = sqrt((2n-1)/(2n)) cos P_{n-1}^{n-1}.
    const double k = n == 1 ? 1.0 : std::sqrt((2.0 * n - 1.0) / (2.0 * n));
    P[n][n] = k * cp * P[n - 1][n - 1];
    dP[n][n] = k * (cp * dP[n - 1][n - 1] - sp * P[n - 1][n - 1]);
    // P_n^m = ((2n-1) sin P_{n-1}^m - sqrt((n-1)^2 - m^2) P_{n-2}^m) / sqrt(n^2 - m^2).
    for (int m = 0; m < n; ++m) {
      const double a = (2.0 * n - 1.0) / std::sqrt(double(n * n - m * m));
      const double b = std::sqrt(double((n - 1) * (n - 1) - m * m) / double(n * n - m * m));
      const double p2 = n >= 2 ? P[n - 2][m] : 0.0, dp2 = n >= 2 ? dP[n - 2][m] : 0.0;
      P[n][m] = a * sp * P[n - 1][m] - b * p2;
      dP[n][m] = a * (cp * P[n - 1][m] + sp * dP[n - 1][m]) - b * dp2;
    }
  }
  // The field's components in the geocentric frame (north, east, down).
  const double dt = where.decimal_year - detail::kEpoch;
  double xs = 0, ys = 0, zs = 0;
  const double ratio = kRe / r;
  double ratio_n2 = ratio * ratio;  // (a/r)^(n+2) for n = 0
  int idx = 0;
  for (int n = 1; n <= N; ++n) {
    ratio_n2 *= ratio;
    for (int m = 0; m <= n; ++m, ++idx) {
      const detail::Coefficient& c = detail::kCoefficients[idx];
      const double g = c.g + dt * c.g_dot, h = c.h + dt * c.h_dot;
      const double cm = std::cos(m * lon), sm = std::sin(m * lon);
      const double gc = g * cm + h * sm;
      xs -= ratio_n2 * gc * dP[n][m];
      ys += ratio_n2 * m * (g * sm - h * cm) * P[n][m];
      zs -= ratio_n2 * (n + 1) * gc * P[n][m];
    }
  }
  ys /= cp;  // P_n^m with m >= 1 carries cos^m, so this stays finite up to the clamp above
  // Rotate from the geocentric to the ellipsoidal (geodetic) frame.
  const double psi = lat_c - lat;
  out.x_nT = xs * std::cos(psi) - zs * std::sin(psi);
  out.y_nT = ys;
  out.z_nT = xs * std::sin(psi) + zs * std::cos(psi);
  out.h_nT = std::sqrt(out.x_nT * out.x_nT + out.y_nT * out.y_nT);
  out.f_nT = std::sqrt(out.h_nT * out.h_nT + out.z_nT * out.z_nT);
  out.declination_rad = std::atan2(out.y_nT, out.x_nT);
  out.inclination_rad = std::atan2(out.z_nT, out.h_nT);
  out.in_validity = where.decimal_year >= kModelEpoch && where.decimal_year <= kValidUntil &&
                    where.height_m >= kMinHeightM && where.height_m <= kMaxHeightM;
  return out;
}

/// Decimal year of a calendar date and UTC time of day [s], as the model counts it: the fraction
/// of the year's days (365 or 366) elapsed.
inline double decimalYear(int year, int month, int day, double seconds_of_day = 0) {
  const bool leap = (year % 4 == 0 && year % 100 != 0) || year % 400 == 0;
  static constexpr int kBefore[12] = {0, 31, 59, 90, 120, 151, 181, 212, 243, 273, 304, 334};
  const int m = month < 1 ? 1 : month > 12 ? 12 : month;
  const int doy = kBefore[m - 1] + day - 1 + (leap && m > 2 ? 1 : 0);
  return year + (doy + seconds_of_day / 86400.0) / (leap ? 366.0 : 365.0);
}

}  // namespace azimuth::wmm
