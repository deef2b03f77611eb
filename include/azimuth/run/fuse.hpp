// Streaming a recording through a filter (host side): `azimuth fuse` and the evaluation use it.
#pragma once

#include <cmath>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "azimuth/core/math/frames.hpp"
#include "azimuth/core/models/sensor_models.hpp"
#include "azimuth/core/parts/sample_clock.hpp"
#include "azimuth/io/csv.hpp"
#include "azimuth/io/imu_csv.hpp"
#include "azimuth/run/any_filter.hpp"

namespace azimuth::run {

/// The groups of columns fuse and stream write after t_s (--outputs); docs/recordings.md lists
/// each with its frame and unit.
enum OutputGroup : unsigned {
  kOutQuaternion = 1u << 0,   ///< qw, qx, qy, qz: q_nb
  kOutEuler = 1u << 1,        ///< yaw_deg, pitch_deg, roll_deg (ZYX of q_nb)
  kOutHeading = 1u << 2,      ///< heading_deg [, heading_true_deg]
  kOutBias = 1u << 3,         ///< bias_x..z [rad/s], body
  kOutStatus = 1u << 4,       ///< status (StatusFlag bits)
  kOutGravity = 1u << 5,      ///< gravity_x..z [m/s^2], body: what the accelerometer reads at rest
  kOutLinAcc = 1u << 6,       ///< lin_acc_x..z [m/s^2], body: accelerometer less gravity_b
  kOutLinAccN = 1u << 7,      ///< lin_acc_n_x..z [m/s^2], navigation frame (Fusion's "earth")
  kOutSigma = 1u << 8,        ///< tilt_sigma_deg, heading_sigma_deg, bias_sigma_x..z [deg/s]
  kOutDisturbance = 1u << 9,  ///< mag_disturbed, acc_disturbed (0/1)
  kOutHardIron = 1u << 10,    ///< hard_iron_x..z [magnetometer unit], body
};
constexpr unsigned kOutDefault = kOutQuaternion | kOutEuler | kOutHeading | kOutBias | kOutStatus;
constexpr unsigned kOutAll = (kOutHardIron << 1) - 1;
/// "default", "all" or a comma list of quaternion, euler, heading, bias, status, gravity,
/// lin_acc, lin_acc_n, sigma, disturbance, hard_iron, in which default and all may stand too
/// ("default,sigma"); throws std::invalid_argument naming them.
unsigned parseOutputs(const std::string& list);

struct FuseOptions {
  NavFrame frame = NavFrame::kNed;  ///< frame of the output quaternion and Euler angles
  double rate_hz = 0;               ///< > 0: dt = 1 / rate_hz; 0: dt from the time stamps
  bool ignore_mag = false;          ///< 6D: the magnetometer columns are not used
  /// Models applied to the readings first (raw LSB in, SI out); none by default.
  SensorCalibration<double> calibration;
  /// Significant digits of the quaternion in the CSV output (17: every bit of a double).
  int digits = 9;
  /// The column groups written (OutputGroup bits).
  unsigned outputs = kOutDefault;
  /// Groups computed for each FusedRow beyond those written (Python, the live page): the others
  /// stay NaN, and cost nothing per sample.
  unsigned computed = 0;
  /// Clock offsets of the accelerometer and magnetometer against the gyro [s] (true time =
  /// stamp + offset), for inputs merged by time (one file per sensor, one sensor per line).
  double acc_offset_s = 0, mag_offset_s = 0;
  /// And their drift [1e-6 s/s]: true time = stamp + offset + ppm 1e-6 (stamp - the sensor's
  /// first stamp) (run::ClockDrift).
  double acc_drift_ppm = 0, mag_drift_ppm = 0;
  /// Whether any of the four above is set.
  bool clockCorrected() const {
    return acc_offset_s != 0 || mag_offset_s != 0 || acc_drift_ppm != 0 || mag_drift_ppm != 0;
  }
  /// The accelerometer's ('a') or magnetometer's ('m') stamp t [s] on the gyro's clock, `first`
  /// that sensor's first stamp [s].
  double onGyroClock(char sensor, double t, double first) const {
    const bool a = sensor == 'a';
    return t + (a ? acc_offset_s : mag_offset_s) +
           (a ? acc_drift_ppm : mag_drift_ppm) * 1e-6 * (t - first);
  }
  /// --merge: a table with one row per sensor reading (empty cells for the sensors that did not
  /// sample then) is split by sensor and merged by time: one output row per gyro sample.
  bool merge_rows = false;
  /// Magnetometer readings are multiplied by this after calibration. fuseToCsv sets it for a
  /// magnetometer in an arbitrary unit (MagUnit::kAny, or a calibration file in unit "any") so that
  /// the first seconds' median |mag| is kNominalFieldUt: filters whose parameters are in uT then
  /// see a field of Earth-like strength, and only directions and ratios carry information.
  double mag_scale = 1.0;
  /// Magnetic declination [rad, east positive]: heading_true = heading + declination. NaN: none
  /// given (no true heading).
  double declination_rad = std::nan("");
  // ---- fuseToCsv only ----
  io::ImuCsvOptions input;    ///< columns and units of the input file
  bool unit_check = true;     ///< refuse a recording whose first seconds do not fit its units
  double unit_check_s = 2.0;  ///< that window [s] (0.5 s at most when the input is a pipe)
};

/// The field strength a magnetometer in an arbitrary unit is scaled to [uT].
constexpr double kNominalFieldUt = 50.0;

/// The first seconds of a recording do not fit the units it is read in (run::checkUnits).
class UnitMismatch : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One output row. q_nb is in the frame of FuseOptions; euler is ZYX of that q [rad];
/// heading [rad, 0..2pi) is clockwise from north whatever the frame. NaN until initialised.
struct FusedRow {
  const io::ImuSample* in = nullptr;
  Quaternion<double> q_nb;
  EulerZYX<double> euler;
  double heading = 0;
  double heading_true = 0;  ///< heading + declination [rad, 0..2pi), NaN without a declination
  Vec3<double> gyr_bias_b;  ///< the filter's gyro-bias estimate [rad/s], NaN if it has none
  std::uint32_t status = 0;
  /// What the accelerometer reads at rest in this attitude, R_bn (0, 0, -g) in NED [m/s^2, body];
  /// the accelerometer less it (x-io Fusion's convention) in the body and the navigation frame.
  Vec3<double> gravity_b = kNanVec(), lin_acc_b = kNanVec(), lin_acc_n = kNanVec();
  /// 1-sigma uncertainties: tilt, heading [rad]; gyro bias [rad/s]. NaN for filters without.
  double tilt_sigma = std::nan(""), heading_sigma = std::nan("");
  Vec3<double> bias_sigma_b = kNanVec();
  /// The hard-iron offset subtracted [uT as the filter sees the field: the input converted by
  /// its --mag-unit or calibration; for --mag-unit any the input's own unit], zero while none
  /// is, NaN for filters that do not estimate one.
  Vec3<double> hard_iron_b = kNanVec();

 private:
  static Vec3<double> kNanVec() { return Vec3<double>::Constant(std::nan("")); }
};

struct FuseSummary {
  long rows = 0;
  /// The input's last line, cut (no line ending, not a full row): why it was not read. Empty: none.
  std::string cut_last_line;
  long not_initialised = 0;
  long gyr_missing = 0, acc_missing = 0, mag_missing = 0;
  long tilt_updates = 0, heading_updates = 0;
  long gaps = 0;        ///< rows after a gap in the time stamps (dt > 3x the running period)
  double gap_s = 0;     ///< time lost in those gaps [s]
  long lost_rows = 0;   ///< rows missing in those gaps (each gap's dt / period, less one)
  double period_s = 0;  ///< the running nominal sample period at the end [s]
  bool has_mag = false;
  double mag_scale = 1;         ///< FuseOptions::mag_scale as used
  bool live = false;            ///< rows were flushed as they were computed (input and output live)
  bool merged = false;          ///< one sensor per line, merged by time: one row per gyro sample
  long skipped_lines = 0;       ///< lines of other sensors (a mixed input), not fused
  long unused_before_gyro = 0;  ///< merged: acc and mag samples before the first gyro sample
};

/// The readings as the filter sees them: the calibration applied, the magnetometer scaled by
/// mag_scale, or NaN for 6D (ignore_mag).
void prepareReadings(const FuseOptions& o, Vec3<double>& gyr_b, Vec3<double>& acc_b,
                     Vec3<double>& mag_b);
/// A row's attitude outputs from the filter's q_nb in NED: the quaternion and Euler angles in the
/// output frame, the headings and, for the groups in `wanted`, gravity and the linear acceleration
/// from the calibrated acc_b. NaN when q_ned is not finite (not initialised).
void fillAttitude(FusedRow& row, const Quaternion<double>& q_ned, const Vec3<double>& acc_b,
                  const FuseOptions& o, unsigned wanted);
/// Counts one row and its status bits in `sum`.
void countStatus(FuseSummary& sum, std::uint32_t status);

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
  /// Changes FuseOptions::mag_scale from the next sample on (a live magnetometer in any unit).
  void setMagScale(double k) { options_.mag_scale = k; }

 private:
  AnyFilter& filter_;
  FuseOptions options_;
  FuseSummary sum_;
  unsigned wanted_;  ///< outputs | computed
  parts::SampleClock<double>::State clock_;
  double t_prev_ = 0;
  bool first_ = true;
};

/// Runs `filter` (reset first) over every sample of `in`, calling `sink` once per input row.
FuseSummary fuseStream(io::ImuCsvReader& in, AnyFilter& filter, const FuseOptions& options,
                       const std::function<void(const FusedRow&)>& sink);

/// fuse's output columns for `outputs` (heading_true_deg only with a declination).
std::vector<std::string> fusedHeader(bool true_north, unsigned outputs = kOutDefault);
/// One output row in those columns; t_s is `t` [s].
void writeFusedRow(io::CsvWriter& out, double t, const FusedRow& r, int digits, bool true_north,
                   unsigned outputs = kOutDefault);

/// Reads `in_path` ("-" = stdin, gzip accepted) and writes one CSV row per input row to
/// `out_path` ("-" = stdout): t_s, qw, qx, qy, qz, yaw_deg, pitch_deg, roll_deg, heading_deg,
/// [heading_true_deg when a declination is given,] bias_x, bias_y, bias_z [rad/s] (estimated gyro
/// bias, nan if the filter has none), status (StatusFlag bits). The first seconds are checked
/// against the units first (UnitMismatch, unless options.unit_check is false). When the input is
/// a pipe or a terminal and so is the output, each row is written as soon as it is computed.
FuseSummary fuseToCsv(const std::string& in_path, const std::string& out_path, AnyFilter& filter,
                      const FuseOptions& options);
struct SensorSeries;
/// The series (t in s from one origin) with FuseOptions' clock offsets added, checked (unless
/// unit_check is off) for a clock offset against the gyro (run::clockOffsetProblem: UnitMismatch
/// naming the --offset-s to add), and merged (run::mergeSensors). `mag` may be null;
/// `unused_before_gyro` receives the accelerometer and magnetometer samples before the first gyro
/// sample (not used).
std::vector<io::ImuSample> mergeChecked(SensorSeries& gyr, SensorSeries& acc, SensorSeries* mag,
                                        const FuseOptions& options, const std::string& source,
                                        long* unused_before_gyro = nullptr);
/// The same for samples already read (the rows of run::mergeSensors): the first seconds checked
/// against the units (`source` names them in a mismatch), then every row written to `out_path`.
FuseSummary fuseSamplesToCsv(const std::vector<io::ImuSample>& samples, bool has_mag,
                             const std::string& source, const std::string& out_path,
                             AnyFilter& filter, const FuseOptions& options);

}  // namespace azimuth::run
