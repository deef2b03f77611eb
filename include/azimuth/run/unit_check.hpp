// Plausibility of a recording's first seconds against the units it is said to be in (host side).
// What fusing in the wrong unit would silently get wrong (an accelerometer in g read as m/s^2,
// a magnetometer in gauss or raw counts read as uT, a gyroscope in deg/s read as rad/s, a time
// column in ms read as s, raw readings without a calibration or calibrated ones with one) shows
// in the data: |acc| at rest is g, |mag| is the Earth's 20-65 uT, the gyro integrates to the
// rotation that the acc and mag directions show, and the sample period is between 50 us and 1 s.
// The same turning shows a sensor whose axes are not the gyroscope's (a magnetometer with x and y
// swapped and z inverted): the signed permutation that explains it is named with the flag to add.
#pragma once

#include <string>
#include <vector>

#include "azimuth/core/models/sensor_models.hpp"
#include "azimuth/io/imu_csv.hpp"
#include "azimuth/run/fuse.hpp"

namespace azimuth::run {

struct UnitCheckInput {
  const std::vector<io::ImuSample>* samples = nullptr;  ///< as read (converted by `units`)
  io::InputUnits units;
  const SensorCalibration<double>* calibration = nullptr;  ///< applied before fusing, if any
  bool has_mag = false;
  bool time_used = true;  ///< false when --rate gives dt (the time column is not used)
  /// Only what the turning shows (the axes, the gyro's scale): a later window of a recording
  /// that began at rest, its other checks made on the first one.
  bool motion_only = false;
};

struct UnitCheckResult {
  /// One sentence per mismatch: what the data look like and the option to use. Empty: plausible.
  std::vector<std::string> problems;
  /// Medians over the window, after calibration: |acc| [m/s^2], |mag| [uT or the input unit],
  /// |gyr| [rad/s], the sample period [s]; NaN where not available.
  double acc_norm = 0, mag_norm = 0, gyr_norm = 0, dt = 0;
  /// The gyro scale that best explains the rotation of the acc (and mag) directions, and how many
  /// 0.2 s segments turned enough to judge (0: the window was too still).
  double gyr_scale_fit = 1;
  int rotation_segments = 0;
  /// The window turned about too few axes to tell two axis orders of a sensor apart.
  bool axes_undecided = false;
};

UnitCheckResult checkUnits(const UnitCheckInput& in);
/// The rotation-based checks need this many 0.2 s segments that turned by 3 deg or more.
constexpr int kMinRotationSegments = 5;
/// A file that starts at rest is searched this far [s] for a window that turns.
constexpr double kMotionSearchS = 300.0;
/// How long the window lasts [s], its stamps (read in `stated`) taken in the unit that gives them
/// a plausible rate, as the unit check suggests it: the window is filled to a span in seconds
/// even when the time unit is wrong, so that the gyroscope is judged in the same attempt.
double windowSpan(const std::vector<io::ImuSample>& window, io::TimeUnit stated);
/// checkUnits on the first samples of a recording read and fused with `o` (its units,
/// calibration and rate; the magnetometer only when `has_mag` and not 6D).
UnitCheckResult checkUnits(const std::vector<io::ImuSample>& window, const FuseOptions& o,
                           bool has_mag, bool motion_only = false);
/// The error for a mismatch: "SOURCE: the first N rows do not fit ...", one line per problem.
std::string mismatchMessage(const std::string& source, std::size_t rows, const UnitCheckResult& r);
/// The magnetometer's unit is unknown: MagUnit::kAny, or a calibration written in unit "any".
bool magUnitIsAny(const io::InputUnits& units, const SensorCalibration<double>& cal);

}  // namespace azimuth::run
