// Noise characterisation from a recording at rest (host side): the overlapping Allan deviation of
// each axis and the fit of the three noise terms that shape it (IEEE Std 952-1997, Annex C):
//   sigma^2(tau) = N^2 / tau + (2 ln 2 / pi) B^2 + K^2 tau / 3
// N the white-noise density (angle / velocity random walk) [unit/sqrt(Hz) = unit sqrt(s)],
// B the bias instability [unit] (the flicker floor, sigma = 0.664 B there), K the rate random walk
// [unit/sqrt(s)] (the bias wandering). The fit is a weighted least-squares fit of the three
// non-negative coefficients, each point weighted by the number of independent clusters it rests
// on over sigma^4; a term the data do not support is dropped (set to 0).
#pragma once

#include <string>
#include <vector>

#include "azimuth/io/imu_csv.hpp"

namespace azimuth::calib {

struct AllanPoint {
  double tau = 0;     ///< cluster time [s]
  double adev = 0;    ///< Allan deviation [unit of the signal]
  long clusters = 0;  ///< samples per cluster m (tau = m tau0)
};

/// Overlapping Allan deviation of `x` (samples every tau0 [s]) at about `per_decade` cluster
/// sizes per decade, from one sample to a quarter of the record. Empty for fewer than 8 samples.
std::vector<AllanPoint> allanDeviation(const std::vector<double>& x, double tau0,
                                       int per_decade = 10);

struct AllanFit {
  double white = 0;             ///< N [unit sqrt(s)] = density [unit/sqrt(Hz)]
  double instability = 0;       ///< B [unit]
  double rate_random_walk = 0;  ///< K [unit/sqrt(s)]
  /// The model's Allan deviation at tau.
  double model(double tau) const;
};
/// The fit of the three terms to `points` recorded over `n` samples.
AllanFit fitAllan(const std::vector<AllanPoint>& points, long n);

/// One axis of one sensor.
struct AxisNoise {
  std::string sensor;  ///< gyr, acc, mag
  int axis = 0;        ///< 0 x, 1 y, 2 z
  std::vector<AllanPoint> points;
  AllanFit fit;
};

struct NoiseCalibration {
  double rate_hz = 0, duration_s = 0;
  long samples = 0;
  std::vector<AxisNoise> axes;  ///< gyr x y z, acc x y z, then mag x y z when present
  double mag_norm = 0;          ///< median |mag| [its unit], for the relative density
  bool has_mag = false;
  /// The default filter's parameters for this sensor (the RMS over the axes): gyr_noise_deg
  /// [deg/s/sqrt(Hz)], acc_noise [m/s^2/sqrt(Hz)], mag_noise [1/sqrt(Hz), relative to |mag|],
  /// bias_drift_deg [deg/s/sqrt(s)] (absent when no axis shows a rate random walk).
  std::vector<std::pair<std::string, double>> filter_params;
};

/// The noise of a recording at rest: samples after the calibration, in SI (gyro rad/s, acc m/s^2,
/// mag its unit). Throws std::invalid_argument when it is too short (under 60 s or 1000 samples),
/// not at rest (the acc direction wandering by more than 2 deg or |gyr| above 0.1 rad/s on
/// average), or not evenly sampled (gaps beyond 3 periods).
NoiseCalibration calibrateNoise(const std::vector<io::ImuSample>& samples, bool has_mag);

}  // namespace azimuth::calib
