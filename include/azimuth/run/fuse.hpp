// Streaming a recording through a filter (host side): `azimuth fuse` and the evaluation use it.
#pragma once

#include <functional>
#include <string>

#include "azimuth/core/frames.hpp"
#include "azimuth/core/sensor_models.hpp"
#include "azimuth/io/imu_csv.hpp"
#include "azimuth/run/any_filter.hpp"

namespace azimuth::run {

struct FuseOptions {
  NavFrame frame = NavFrame::kNed;  ///< frame of the output quaternion and Euler angles
  double rate_hz = 0;               ///< > 0: dt = 1 / rate_hz; 0: dt from the time stamps
  bool ignore_mag = false;          ///< 6D: the magnetometer columns are not used
  /// Models applied to the readings first (raw LSB in, SI out); none by default.
  SensorCalibration<double> calibration;
  /// Significant digits of the quaternion in the CSV output (17: every bit of a double).
  int digits = 9;
};

/// One output row. q_nb is in the frame of FuseOptions; euler is ZYX of that q [rad];
/// heading [rad, 0..2pi) is clockwise from north whatever the frame. NaN until initialised.
struct FusedRow {
  const io::ImuSample* in = nullptr;
  Quaternion<double> q_nb;
  EulerZYX<double> euler;
  double heading = 0;
  Vec3<double> gyr_bias_b;  ///< the filter's gyro-bias estimate [rad/s], NaN if it has none
  std::uint32_t status = 0;
};

struct FuseSummary {
  long rows = 0;
  long not_initialised = 0;
  long gyr_missing = 0, acc_missing = 0, mag_missing = 0;
  long tilt_updates = 0, heading_updates = 0;
  bool has_mag = false;
};

/// One recording's samples through a filter, one at a time, as `azimuth fuse` does: calibration
/// applied, the magnetometer dropped for 6D, the output in the chosen frame, NaN before the filter
/// is initialised. The command line, the evaluation and the Python package share it.
class Fuser {
 public:
  /// Resets `filter`; both must outlive the Fuser.
  Fuser(AnyFilter& filter, const FuseOptions& options);
  /// One sample with an explicit dt [s] (0 on the first sample: no prediction).
  FusedRow update(Vec3<double> gyr_b, Vec3<double> acc_b, Vec3<double> mag_b, double dt);
  /// One sample of a recording: dt from the time stamps (or 1 / rate_hz); row.in = &s.
  FusedRow next(const io::ImuSample& s);
  const FuseSummary& summary() const { return sum_; }

 private:
  AnyFilter& filter_;
  FuseOptions options_;
  FuseSummary sum_;
  double t_prev_ = 0;
  bool first_ = true;
};

/// Runs `filter` (reset first) over every sample of `in`, calling `sink` once per input row.
FuseSummary fuseStream(io::ImuCsvReader& in, AnyFilter& filter, const FuseOptions& options,
                       const std::function<void(const FusedRow&)>& sink);

/// Reads `in_path` ("-" = stdin, gzip accepted) and writes one CSV row per input row to
/// `out_path` ("-" = stdout): t_s, qw, qx, qy, qz, yaw_deg, pitch_deg, roll_deg, heading_deg,
/// bias_x, bias_y, bias_z [rad/s] (estimated gyro bias, nan if the filter has none), status
/// (StatusFlag bits).
FuseSummary fuseToCsv(const std::string& in_path, const std::string& out_path, AnyFilter& filter,
                      const FuseOptions& options);

}  // namespace azimuth::run
