// Rest as a bias measurement (heap-free): the rest detector (rest_detector.hpp) on the means of a
// measurement interval, and the gate between its segments and the filter. Each complete segment
// is three scalar measurements of the bias, along the vertical and two horizontal axes (body
// frame), each with the noise of the segment's mean gyro and the rotation its direction test
// cannot exclude about that axis. A measurement beyond kGateSigmas of what the bias can be is a
// slow rotation the direction tests have not seen yet, not a bias: the rest ends instead.
#pragma once

#include "azimuth/core/parts/measurement_interval.hpp"
#include "azimuth/core/parts/rest_detector.hpp"

namespace azimuth::parts {

template <typename T>
struct RestGate {
  /// A rest measurement beyond this many sigmas of the bias's spread is not one.
  static constexpr T kGateSigmas = T(4);
  using Detector = RestDetector<T>;

  struct Decision {
    bool rest = false;
    int count = 0;                ///< bias measurements to fuse (0 or 3)
    Vec3<T> axis[3];              ///< unit axes u (body frame)
    T z[3] = {T(0), T(0), T(0)};  ///< u . mean gyro [rad/s]
    T r[3] = {T(0), T(0), T(0)};  ///< variance of each [rad^2/s^2]
  };

  /// iv: the interval (its samples all usable, no gap); mag_disturbed: the last field failed the
  /// reference test; gyr_noise [rad/s/sqrt(Hz)]; b and C the bias estimate [rad/s] and covariance.
  AZIMUTH_INLINE static Decision update(const typename Detector::Params& p,
                                        const typename Detector::Coefficients& c,
                                        typename Detector::State& s,
                                        const MeasurementInterval<T>& iv, bool mag_disturbed,
                                        T gyr_noise, const Vec3<T>& b, const Mat3<T>& C) {
    Decision d;
    const T n = static_cast<T>(iv.samples);
    const T di = iv.dt;
    const bool use_mag = iv.mag_n_count == n && !mag_disturbed;
    const auto r =
        Detector::update(p, c, s, iv.gyr / n, iv.acc / n, iv.acc_dev2, iv.mag / n, use_mag, n, di);
    d.rest = r.rest;
    if (!r.measurement) return d;
    // The mean of the segment's gyro readings, white noise of density N over its duration T:
    // variance N^2 / T.
    const T noise = gyr_noise * gyr_noise / r.duration;
    d.axis[0] = r.vertical_b;
    d.axis[1] = r.vertical_b.unitOrthogonal();
    d.axis[2] = d.axis[0].cross(d.axis[1]);
    const T sigma[3] = {r.vertical_sigma, r.horizontal_sigma, r.horizontal_sigma};
    bool plausible = true;
    for (int i = 0; i < 3; ++i) {
      const T y = d.axis[i].dot(r.mean_gyr - b);
      const T spread = d.axis[i].dot(C * d.axis[i]) + noise + sigma[i] * sigma[i];
      plausible = plausible && y * y < kGateSigmas * kGateSigmas * spread;
    }
    if (!plausible) {
      s.time = T(0);
      return d;
    }
    d.count = 3;
    for (int i = 0; i < 3; ++i) {
      d.z[i] = d.axis[i].dot(r.mean_gyr);
      d.r[i] = noise + sigma[i] * sigma[i];
    }
    return d;
  }
};

}  // namespace azimuth::parts
