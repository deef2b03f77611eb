// The default filter's measurement interval (heap-free). The strapdown integration runs every
// sample; the covariance prediction and the measurements run once per interval of samples, on the
// interval's time-weighted means (for white noise a mean of k samples carries the information of
// the k samples). This part gathers what the samples of one interval give: sum R dt (the attitude
// through which a bias error turns into attitude error), the attitude noise, sum R f dt and
// sum R m dt (the specific force and the field in n with the attitude of each sample), and the
// inputs of the rest detector (body-frame sums, the largest shake).
#pragma once

#include "azimuth/core/math/types.hpp"

namespace azimuth::parts {

template <typename T>
struct MeasurementInterval {
  int samples = 0;
  T dt = T(0);                  ///< [s]
  Mat3<T> G = Mat3<T>::Zero();  ///< sum R dt [s]
  T q_gyro = T(0);  ///< attitude noise of the gyro's errors (white, rotation-proportional) [rad^2]
  T q_unseen = T(0);  ///< attitude noise of what gaps and a blind gyro left unknown [rad^2]
  T q_att = T(0);     ///< the interval's attitude noise as predicted (NoiseLevels' beta applied)
  Vec3<T> acc_n = Vec3<T>::Zero();  ///< sum R f dt
  T acc_dt = T(0);
  Vec3<T> mag_n = Vec3<T>::Zero();  ///< sum R m dt
  Mat3<T> G_mag = Mat3<T>::Zero();  ///< sum R dt over the samples with a field
  T mag_dt = T(0);
  Vec3<T> mag_b = Vec3<T>::Zero();  ///< last field sample (body frame)
  // Rest detector inputs.
  Vec3<T> gyr = Vec3<T>::Zero(), acc = Vec3<T>::Zero(), mag = Vec3<T>::Zero();
  T rest_n = T(0), mag_n_count = T(0);
  T acc_dev2 = T(0);
  bool rest_usable = true;  ///< no sample of the interval was missing a gyro or saturated
  bool gap = false;
  bool blind = false;    ///< the gyro was clipped or missing, or samples were lost
  bool restart = false;  ///< restart the tilt low-pass (the attitude may be off by a lot)

  /// One sample over dt [s]: R = R(q_nb) after its strapdown step, the attitude noise it adds
  /// [rad^2] (the gyro's errors, what is unseen), the readings that are usable (the gyro only
  /// when not clipped; null when not), body frame, acc_lp the rest detector's low-passed
  /// accelerometer (the shake is measured against it).
  AZIMUTH_INLINE void add(const Mat3<T>& R, T dt_s, T q_gyro_s, T q_unseen_s, const Vec3<T>* gyr_s,
                          const Vec3<T>* acc_s, const Vec3<T>* mag_s, const Vec3<T>& acc_lp) {
    samples += 1;
    dt += dt_s;
    G += dt_s * R;
    q_gyro += q_gyro_s;
    q_unseen += q_unseen_s;
    if (acc_s) {
      acc_n += dt_s * (R * *acc_s);
      acc_dt += dt_s;
      acc += *acc_s;
      acc_dev2 = std::max(acc_dev2, (*acc_s - acc_lp).squaredNorm());
    }
    if (gyr_s) {
      gyr += *gyr_s;
    } else {
      rest_usable = false;
    }
    if (mag_s && acc_s) {
      mag_n += dt_s * (R * *mag_s);
      G_mag += dt_s * R;
      mag_dt += dt_s;
      mag_b = *mag_s;
      mag += *mag_s;
      mag_n_count += T(1);
    }
    if (acc_s) rest_n += T(1);
  }
  /// Every sample of the interval had an accelerometer reading.
  bool fullAcc() const { return acc_dt > T(0) && static_cast<int>(rest_n) == samples; }
};

}  // namespace azimuth::parts
