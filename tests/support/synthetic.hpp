// Test support: Euler-angle trajectories and ideal-plus-noise IMU samples in SI with exact ground
// truth (NED, q_nb), a thin layer over azimuth::sim with identity error models.
#pragma once

#include <functional>
#include <vector>

#include "azimuth/core/math/euler.hpp"

namespace azimuth::synth {

struct SyntheticConfig {
  double rate_hz = 100;
  double duration_s = 60;
  double gyr_noise = 0.002;  ///< rad/s per sample
  double acc_noise = 0.05;   ///< m/s^2 per sample
  double mag_noise = 0.5;    ///< uT per sample
  double field_uT = 50;
  double dip_deg = 60;
  double declination_deg = 0;
  Vec3<double> gyr_bias = Vec3<double>::Zero();  ///< rad/s
  double gyr_bias_walk = 0;                      ///< bias random walk [rad/s/sqrt(s)]
  unsigned seed = 1;
  /// Extra field [uT, NED] added between disturbance_start_s and disturbance_end_s.
  Vec3<double> mag_disturbance_n = Vec3<double>::Zero();
  /// Extra field [uT, body frame] in the same interval: a magnet attached to the sensor.
  Vec3<double> mag_offset_b = Vec3<double>::Zero();
  double disturbance_start_s = 0, disturbance_end_s = 0;
  /// Linear acceleration [m/s^2, NED] of the body between accel_start_s and accel_end_s.
  Vec3<double> accel_n = Vec3<double>::Zero();
  double accel_start_s = 0, accel_end_s = 0;
};

struct SyntheticSample {
  double t = 0;
  Vec3<double> gyr_b, acc_b, mag_b;
  Quaternion<double> q_nb;  ///< truth, NED
};

/// Attitude as a function of time [s] -> ZYX Euler angles [rad].
using EulerTrajectory = std::function<EulerZYX<double>(double)>;

EulerTrajectory staticAttitude(double yaw_deg, double pitch_deg, double roll_deg);
/// Smooth rotation: sinusoids in yaw (full turns), pitch and roll (+-amp).
EulerTrajectory smoothRotation(double pitch_amp_deg = 40, double roll_amp_deg = 50,
                               double yaw_rate_dps = 20);

/// Earth field in NED [uT].
Vec3<double> earthField(const SyntheticConfig& c);
/// A typical MEMS sensor at `rate` [Hz] for `duration` [s]: white-noise densities 0.007 deg/s,
/// 0.003 m/s^2 and 0.05 uT per sqrt(Hz), a gyro bias of (0.3, -0.2, 0.25) deg/s.
SyntheticConfig typicalMems(double duration, double rate = 100);

/// Samples of the trajectory (sim::simulate): the gyro sample k is the mean rate over
/// [t_{k-1}, t_k], so exact integration reproduces the trajectory; acc = specific force (plus the
/// configured linear acceleration); mag = earth field (plus the configured disturbance).
std::vector<SyntheticSample> simulate(const EulerTrajectory& traj, const SyntheticConfig& c);

}  // namespace azimuth::synth
