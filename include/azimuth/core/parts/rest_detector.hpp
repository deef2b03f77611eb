// Rest detection (heap-free). At rest the gyro reads its bias; the filter then measures the bias
// directly. Rest is declared when, for min_time:
//   - the gyro, low-passed over kLowpassTau, is below gyr_threshold (the largest bias expected),
//   - the accelerometer stays within acc_threshold of its low-passed value (no shaking), and
//   - the accelerometer's and magnetometer's directions in the body frame have not turned by more
//     than their tolerances since the candidate interval began. The gyro alone cannot tell rest
//     from a slow steady rotation (0.5 deg/s looks like a bias); the gravity direction turns with
//     any rotation about a horizontal axis and the field direction with any rotation about the
//     vertical, so together they catch it. The tolerances are a few times the noise of the
//     low-passed directions (set by the filter from the sensors' noise densities).
// During rest the gyro is averaged over segments of kSegmentTime; each complete segment is one
// bias measurement: the noise of its mean, plus the rotation the direction tests cannot exclude.
// A rotation by theta turns gravity's direction by theta x g and the field's by theta x m: the
// accelerometer bounds the horizontal components of theta to its tolerance, the field the
// vertical one to sqrt(acc^2 + mag^2 tolerance) / cos(dip) (it sees a vertical rotation through
// its horizontal part only, and the horizontal rotation turns it too); without a field only the
// gyro threshold bounds the vertical rotation. Within the bound b over the rest's length T the
// rate is, for all the tests know, uniform: sigma b / (sqrt(3) T). The segments of one rest are
// fused as independent measurements, although a rotation the tests missed would be common to
// them: on real rests the rotation is zero, and the consistent alternative (each segment adding
// only the information the longer T brings) costs more than it saves (docs/qkf.md).
// The detector runs on the means of the filter's measurement intervals; the shaking test takes
// the largest deviation of single samples from the low-passed accelerometer (acc_lp) over the
// interval.
#pragma once

#include "azimuth/core/math/types.hpp"

namespace azimuth::parts {

template <typename T>
struct RestDetector {
  /// Low-pass of the rest detector's signals [s].
  static constexpr T kLowpassTau = T(0.5);
  /// Length of one bias measurement during rest [s].
  static constexpr T kSegmentTime = T(0.25);
  /// Smallest horizontal fraction of the field (cos dip) credited to the vertical rotation test.
  static constexpr T kMinHorizontalField = T(0.05);
  static constexpr T kSqrt3 = T(1.7320508075688772);

  struct Params {
    T gyr_threshold = deg2rad(T(2));  ///< [rad/s]
    T acc_threshold = T(0.5);         ///< [m/s^2]
    T min_time = T(1.5);              ///< [s]
    T acc_dir_tolerance = T(0.002);   ///< [rad]
    T mag_dir_tolerance = T(0.005);   ///< [rad]
  };
  struct Coefficients {
    T k = T(0);  ///< low-pass gain for the period
  };
  struct State {
    Vec3<T> gyr_lp = Vec3<T>::Zero(), acc_lp = Vec3<T>::Zero(), mag_lp = Vec3<T>::Zero();
    Vec3<T> anchor_acc = Vec3<T>::Zero(), anchor_mag = Vec3<T>::Zero();
    bool primed = false, anchored = false, mag_anchored = false;
    T time = T(0);  ///< length of the current still interval [s]
    Vec3<T> sum = Vec3<T>::Zero();
    T n = T(0), segment = T(0);
  };
  struct Decision {
    bool rest = false;
    bool measurement = false;               ///< a segment completed: mean_gyr is a bias measurement
    Vec3<T> mean_gyr = Vec3<T>::Zero();     ///< [rad/s]
    T samples = T(0);                       ///< in the segment
    T duration = T(0);                      ///< of the segment [s]
    Vec3<T> vertical_b = Vec3<T>::UnitZ();  ///< gravity's direction in the body frame (unit)
    /// Rates the direction tests cannot exclude over the rest so far [rad/s], about the vertical
    /// and about the horizontal axes.
    T vertical_sigma = T(0), horizontal_sigma = T(0);
  };

  static Coefficients setup(T dt) { return {T(1) - fmath::exp(-dt / kLowpassTau)}; }

  /// One interval: the means of gyr_b [rad/s], acc_b [m/s^2] and mag_b (any unit; use_mag false
  /// when absent or disturbed) over its n samples, acc_dev2 [m^2/s^4] the largest squared
  /// deviation of a sample's acc_b from s.acc_lp, dt [s] its length.
  AZIMUTH_INLINE static Decision update(const Params& p, const Coefficients& c, State& s,
                                        const Vec3<T>& gyr_b, const Vec3<T>& acc_b, T acc_dev2,
                                        const Vec3<T>& mag_b, bool use_mag, T n, T dt) {
    Decision d;
    if (!s.primed) {
      s.gyr_lp = gyr_b;
      s.acc_lp = acc_b;
      s.mag_lp = mag_b;
      s.primed = true;
    }
    s.gyr_lp += c.k * (gyr_b - s.gyr_lp);
    s.acc_lp += c.k * (acc_b - s.acc_lp);
    if (use_mag) s.mag_lp += c.k * (mag_b - s.mag_lp);
    const bool still = s.gyr_lp.squaredNorm() < p.gyr_threshold * p.gyr_threshold &&
                       acc_dev2 < p.acc_threshold * p.acc_threshold;
    if (!still) {
      s.time = T(0);
      s.anchored = false;
      restartSegment(s);
      return d;
    }
    if (!s.anchored) {
      s.anchor_acc = s.acc_lp.normalized();
      s.anchored = true;
      s.mag_anchored = false;
    }
    if (use_mag && !s.mag_anchored) {
      s.anchor_mag = s.mag_lp.normalized();
      s.mag_anchored = true;
    }
    // Turned since the interval began? |anchor x v| = |v| sin(angle).
    const bool acc_turned = s.anchor_acc.cross(s.acc_lp).squaredNorm() >
                            p.acc_dir_tolerance * p.acc_dir_tolerance * s.acc_lp.squaredNorm();
    const bool mag_turned =
        use_mag && s.anchor_mag.cross(s.mag_lp).squaredNorm() >
                       p.mag_dir_tolerance * p.mag_dir_tolerance * s.mag_lp.squaredNorm();
    if (acc_turned || mag_turned) {
      s.time = T(0);
      s.anchor_acc = s.acc_lp.normalized();
      if (use_mag) s.anchor_mag = s.mag_lp.normalized();
      restartSegment(s);
      return d;
    }
    s.time += dt;
    if (s.time < p.min_time) return d;
    d.rest = true;
    s.sum += n * gyr_b;
    s.n += n;
    s.segment += dt;
    if (s.segment >= kSegmentTime) {
      d.measurement = true;
      d.mean_gyr = s.sum / s.n;
      d.samples = s.n;
      d.duration = s.segment;
      d.vertical_b = s.anchor_acc;
      // A rotation that stays below a tolerance b over T is, for all the test knows, anywhere
      // within it: uniform, a rate of sigma b / (sqrt(3) T). The vertical one shows in the
      // field's horizontal part only (cos dip), and in the field's turn by the horizontal one.
      const T b_h = p.acc_dir_tolerance;
      T b_v = T(0);  // 0: no field, the vertical rotation is bounded by the gyro threshold only
      if (s.mag_anchored) {
        const T cos_dip = s.anchor_acc.cross(s.anchor_mag).norm();
        b_v = std::sqrt(b_h * b_h + p.mag_dir_tolerance * p.mag_dir_tolerance) /
              std::max(cos_dip, kMinHorizontalField);
      }
      const T k = T(1) / (kSqrt3 * s.time);
      d.horizontal_sigma = std::min(k * b_h, p.gyr_threshold);
      d.vertical_sigma = b_v > T(0) ? std::min(k * b_v, p.gyr_threshold) : p.gyr_threshold;
      restartSegment(s);
    }
    return d;
  }

 private:
  static void restartSegment(State& s) {
    s.sum.setZero();
    s.n = T(0);
    s.segment = T(0);
  }
};

}  // namespace azimuth::parts
