// Recordings written one file per sensor, each at its own rate and clock (host side): `fuse --gyr
// G.csv --acc A.csv --mag M.csv`. Each file holds a time column and three values; the files are
// merged by time with the gyroscope driving: one fused row per gyro sample, and the accelerometer
// and magnetometer samples, each at its own time, carried to the gyro's times by the gyro's own
// rotation (a vector fixed in the navigation frame, v_b(t) = dq^* v_b(t_s) dq, dq the rotation
// from t_s to t): no value is interpolated or invented, and qkf's measurement intervals average
// what each sample says at its own time. Integer time stamps (epoch ns, us, ms) are kept as
// 64-bit integers and the common first stamp subtracted before they become doubles.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "azimuth/io/imu_csv.hpp"

namespace azimuth::run {

/// One sensor's samples as read: stamps in the file's unit, values in SI (the unit flags).
struct SensorSeries {
  std::string path, kind;               ///< kind: gyr, acc, mag
  std::vector<std::int64_t> stamp_int;  ///< the stamps, when every one is an integer
  std::vector<double> stamp;            ///< the stamps as read (file unit)
  bool integer_stamps = true;
  std::vector<Vec3<double>> v;  ///< [rad/s], [m/s^2], [uT or the input's unit for any]
  std::vector<double> t;        ///< [s] from the common origin (alignSeries)
  double period = 0;            ///< median sample period [s] (alignSeries)
  std::string columns;          ///< the columns used, as said to the user
};

/// Reads `path` for sensor `kind`: the time column (t_s, t, time, timestamp, time_ns, ...: the
/// first found) and the values (kind_x.. (gyr_x), x, y, z, headers that begin with "x (", or
/// phyphox's "Gyroscope x (rad/s)"; case-insensitive), converted to SI by `units`; `columns`
/// ("T,X,Y,Z" header names, from --columns gyr:T,X,Y,Z) overrides the search. Throws
/// io::InputError for a missing column or a bad number.
SensorSeries readSensorFile(const std::string& path, const std::string& kind,
                            const io::InputUnits& units, const std::string& columns = "");

/// The accelerometer's reading (the specific force) from an acceleration without gravity and
/// the gravity vector logged apart (as Sensor Logger logs them on iOS): sign * (user + gravity)
/// at each of `user`'s samples, with the gravity sample of the nearest stamp (sign -1 for iOS's
/// inertial-force convention). A user sample with no gravity sample within half the gravity's
/// period is left out, and counted in `left_out`. Throws std::invalid_argument when none pairs.
SensorSeries addGravity(const SensorSeries& user, const SensorSeries& gravity, double sign,
                        long& left_out);

/// The median interval of time stamps `t` [s]; 0 for fewer than two.
double medianPeriod(const std::vector<double>& t);
/// Sets every series' t [s] from the earliest first stamp of them all (integer stamps subtracted
/// as integers) and its period. Returns the origin as text ("1735689600000000000 ns").
std::string alignSeries(std::vector<SensorSeries*> series, io::TimeUnit unit);

struct MergeSummary {
  long rows = 0;  ///< gyro samples, one row each
  long acc_used = 0, mag_used = 0;
  long acc_before = 0, mag_before = 0;  ///< samples before the first gyro sample (not used)
  long acc_stale = 0, mag_stale = 0;    ///< rows with no sample within 3 periods: NaN
};

/// The merge, one sample at a time (a live stream of mixed sensor lines, or the files' samples in
/// time order): a gyro row is complete once a sample later than it arrives (or at finish()), so
/// that a sample with the gyro's own stamp is in its row whichever came first. A sensor is stale
/// (NaN) on a row when its last sample is more than 3 of its periods old, the period the mean of
/// its last 16 intervals.
class SensorMerger {
 public:
  /// A sample of `sensor` ('g', 'a' or 'm') at t [s]; complete rows are appended to `out`.
  void push(char sensor, double t, const Vec3<double>& v, long line,
            std::vector<io::ImuSample>& out);
  /// The last gyro row.
  void finish(std::vector<io::ImuSample>& out);
  const MergeSummary& summary() const { return sum_; }

 private:
  struct Slot {
    std::vector<std::pair<double, Vec3<double>>> queue;  ///< samples not yet in a row
    Vec3<double> v_b = Vec3<double>::Constant(std::nan(""));
    double t_at = 0, t_sample = 0, last = std::nan("");
    double intervals[16] = {};
    int n_intervals = 0;
    bool any = false;
    double period() const;
  };
  Vec3<double> carry(Slot& s, double t, const Vec3<double>& w, long& used, long& stale,
                     long& before);
  void emit(std::vector<io::ImuSample>& out);
  Slot acc_, mag_;
  io::ImuSample pending_;
  bool has_pending_ = false, started_ = false;
  MergeSummary sum_;
};

/// A sensor's clock against the gyro's: the constant offset d [s] (true time = stamp + d) that
/// best explains how its direction turned with the gyro's rotation, tried from -0.5 to 0.5 s in
/// 5 ms steps over segments of 0.2 s in which it turned by 3 deg or more (the first 60 s that turn,
/// at most 400 segments).
struct ClockOffset {
  double offset_s = 0;    ///< the best offset [s]
  double error_best = 0;  ///< mean direction error there [rad]
  double error_zero = 0;  ///< and at 0 [rad]
  int segments = 0;       ///< 0: too still to tell
  double t_mean = 0;      ///< the mean time of the segments [s]
  /// Clearly not 0: at least 1.5 of the sensor's periods (and 10 ms) away, and under 70 % of the
  /// error at 0.
  bool significant(double period) const;
};
/// Over the segments that start at `from_t` [s] or later (the first 60 s that turn from there).
ClockOffset estimateClockOffset(const SensorSeries& gyr, const SensorSeries& s,
                                double from_t = -1e300);

/// A sensor's clock that drifts against the gyro's: the offset estimated over the first 60 s
/// that turn and over the last ones (from 90 s before the end), at least 60 s apart, gives the
/// drift as a straight line, d(t) = offset_s + ppm 1e-6 (t - t_first), t_first the sensor's first
/// stamp. Significant when the two offsets differ by a quarter of the sensor's period (and 10 ms)
/// and each fits the turning better than no offset there.
struct ClockDrift {
  ClockOffset start, end;
  double t_start = 0, t_end = 0;  ///< the mean time of each window's segments [s]
  double offset_s = 0;            ///< d at the sensor's first stamp [s]
  double ppm = 0;                 ///< its rate [1e-6 s/s]: + the stamps fall behind
  bool significant(double period) const;
};
ClockDrift estimateClockDrift(const SensorSeries& gyr, const SensorSeries& s);

/// The message for a significant drift or offset of `s` ("magnetometer: its stamps are ...: add
/// --offset-s mag=..."), empty otherwise.
std::string clockOffsetProblem(const SensorSeries& gyr, const SensorSeries& s);

/// The rows `fuse` runs on: one per gyro sample (t, gyr), with the latest accelerometer and
/// magnetometer samples carried to its time by the gyro (SensorMerger: NaN before a sensor's
/// first sample and when it is stale). `acc` and `mag` may be null.
std::vector<io::ImuSample> mergeSensors(const SensorSeries& gyr, const SensorSeries* acc,
                                        const SensorSeries* mag, MergeSummary* summary = nullptr);

}  // namespace azimuth::run
