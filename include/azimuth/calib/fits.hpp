// Calibration fits (host side, Eigen): the paper's methods (section 3) and those it compares with.
// Every fit throws CalibrationError naming what is missing when a session cannot determine the
// parameters. Session layouts: docs/calibration.md.
#pragma once

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "azimuth/core/models/sensor_models.hpp"

namespace azimuth::calib {

class CalibrationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Least squares of y = M x + o over pairs (eqs. 13-16: Y = P K, K = (P^T P)^-1 P^T Y, with
/// P's rows [x^T 1] and K = [M^T; o^T] in the layout of eq. 14).
struct LinearFit {
  LinearSensorModel<double> model;
  Eigen::Matrix<double, 4, 3> K;      ///< eq. 14 layout: column j = (k_j1, k_j2, k_j3, k_j0)
  Eigen::Matrix<double, 4, 3> K_std;  ///< standard errors of K's entries
  double residual_rms = 0;            ///< in the unit of y
  std::size_t equations = 0;          ///< number of (x, y) pairs
};
LinearFit fitLinear(const std::vector<Vec3<double>>& x, const std::vector<Vec3<double>>& y,
                    const std::string& what);

/// Steady intervals of a signal: windows whose per-axis standard deviation stays below
/// `threshold` (default: 4x the median window deviation), merged, at least `min_len` long.
struct Segment {
  std::size_t begin = 0, end = 0;  ///< [begin, end)
  Vec3<double> mean = Vec3<double>::Zero();
};
std::vector<Segment> findSteadySegments(const std::vector<Vec3<double>>& x, std::size_t window,
                                        std::size_t min_len, double threshold = 0);

// ---- Accelerometer: six positions (Table 2) ----
struct AccelSession {
  std::vector<Vec3<double>> raw;      ///< [LSB]
  std::vector<std::string> position;  ///< per row: z_down, z_up, y_down, y_up, x_down, x_up, or ""
};
struct AccelOptions {
  std::size_t min_samples = 100;  ///< per position (the paper: at least 100)
  double gravity = kStandardGravity<double>;
  double saturation_lsb = 32767;
  /// Order of the positions for automatic segmentation when the session has no labels.
  std::vector<std::string> order = {"z_down", "z_up", "y_down", "y_up", "x_down", "x_up"};
};
struct PositionMean {
  std::string name;
  std::size_t samples = 0;
  Vec3<double> raw_mean, expected;  ///< [LSB], [m/s^2]
};
struct AccelCalibration {
  LinearFit fit;  ///< f_b [m/s^2] = M raw + o
  std::vector<PositionMean> positions;
  double norm_spread = 0;  ///< max - min of |f_b| over the positions after correction [m/s^2]
};
/// Specific force [m/s^2] at rest in a named position (the named axis points down).
Vec3<double> positionSpecificForce(const std::string& name, double g);
AccelCalibration calibrateAccel(const AccelSession& s, const AccelOptions& o = {});

// ---- Gyroscope: three positions x six rates (eqs. 12-17) ----
struct GyroSession {
  std::vector<Vec3<double>> raw;  ///< [LSB]
  std::vector<double> rate_dps;   ///< per row: the table rate [deg/s], NaN when not at speed
  std::vector<std::string> axis;  ///< per row: x, y or z (the body axis on the table's axis)
};
struct GyroOptions {
  std::size_t min_samples = 50;
  double saturation_lsb = 32767;
  /// For sessions without rate_dps / axis labels: the constant-rate runs in recording order,
  /// as (axis, rate [deg/s]); default: x, y, z each at +20, -20, +100, -100, +300, -300.
  std::vector<std::pair<std::string, double>> order = defaultGyroOrder();
  static std::vector<std::pair<std::string, double>> defaultGyroOrder();
};
struct GyroCalibration {
  LinearFit fit;      ///< w_b [rad/s] = M raw + o
  LinearFit fit_dps;  ///< the same in deg/s: the K of eq. 17
  std::size_t runs = 0;
};
GyroCalibration calibrateGyro(const GyroSession& s, const GyroOptions& o = {});

// ---- Magnetometer ----
enum class MagMethod { kErrorSeparation, kEllipsoid, kTraditional };
const char* magMethodName(MagMethod m);
MagMethod magMethodFromName(const std::string& name);

struct MagSession {
  std::vector<Vec3<double>> raw;           ///< [LSB]
  std::vector<Vec3<double>> platform_deg;  ///< encoder yaw, pitch, roll [deg]; NaN while moving
};
struct MagOptions {
  std::optional<double> dip_deg;  ///< the field's inclination if known; else estimated
  double field_uT = 0;            ///< > 0: express the output in uT; 0: in units of H_e
  std::size_t min_attitudes = 8;
  double saturation_lsb = 32767;
};
struct CharacteristicPoint {  ///< Fig. 1: field along a sensing axis vs raw output
  int axis = 0;
  double field = 0, raw = 0, fitted = 0;  ///< [H_e], [LSB], [LSB]
};
struct MagCalibration {
  MagMethod method = MagMethod::kErrorSeparation;
  MagErrorModel<double> model;       ///< error separation: k [LSB per output unit], C, b
  LinearSensorModel<double> linear;  ///< every method: h_b = M raw + o
  double dip_deg = 0;
  double residual_rms_lsb = 0;
  Vec3<double> k_std = Vec3<double>::Zero(), b_std = Vec3<double>::Zero();
  Mat3<double> angle_std_deg = Mat3<double>::Zero();
  double coverage = 0;     ///< fraction of 26 direction bins the corrected field visits
  double norm_spread = 0;  ///< std of |h_b| / mean |h_b| after correction
  std::vector<CharacteristicPoint> curves;
  std::string field_unit = "any";  ///< "uT", or "any" (Earth-field units, |h| = 1)
  /// The fit gave the dip and the standard errors (k_std, b_std, angle_std_deg): error separation
  /// does; the ellipsoid and traditional fits leave them zero, and nothing shows or stores them.
  bool hasStandardErrors() const { return method == MagMethod::kErrorSeparation; }
};
MagCalibration calibrateMag(const MagSession& s, MagMethod method, const MagOptions& o = {});

}  // namespace azimuth::calib
