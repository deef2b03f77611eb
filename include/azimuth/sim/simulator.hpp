// Simulator of the sensors and the 3-D rotation platform (host side). Seeded and deterministic.
// Ground truth is analytic: each trajectory gives q_nb(t) (NED), and the body rate is taken as
// the mean over each sample interval, log(q(t_k-1)^-1 q(t_k)) / dt, so that integrating the
// simulated gyro with the exact exponential reproduces the trajectory.
#pragma once

#include <functional>
#include <random>
#include <string>
#include <vector>

#include "azimuth/core/math/quaternion.hpp"
#include "azimuth/core/models/sensor_models.hpp"

namespace azimuth::sim {

/// The Earth field by magnitude, inclination (dip, down positive) and declination (east positive).
struct EarthField {
  double magnitude_uT = 50.0;  ///< mid-latitude default
  double dip_deg = 60.0;
  double declination_deg = 0.0;
  /// The field in NED with x = true north [uT].
  Vec3<double> ned() const;
};

/// Sensor errors and noise. The error models default to identity; the paper's sensors (its
/// calibration results as the truth to recover: Table 1 angles, k_m, b_m; Table 3; eq. 17) are
/// paper::sensors() (azimuth/paper/values.hpp). The noise defaults make the acc + mag heading
/// scatter by about 0.4 deg at rest (docs/simulator.md).
struct SensorConfig {
  double rate_hz = 100.0;
  MagErrorModel<double> mag;          ///< raw = diag(k) C h_b + b, h_b in uT (k in LSB/uT)
  LinearSensorModel<double> acc;      ///< f_b [m/s^2] = M raw + o
  LinearSensorModel<double> gyr;      ///< w_b [rad/s] = M raw + o
  double gyr_noise = deg2rad(0.05);   ///< white noise per sample [rad/s]
  double acc_noise = 0.007;           ///< per sample [m/s^2]
  double mag_noise = 0.035;           ///< per sample [uT]
  double gyr_bias_instability = 0.0;  ///< bias random walk [rad/s/sqrt(s)]
  Vec3<double> gyr_bias = Vec3<double>::Zero();  ///< constant bias beyond the model's [rad/s]
  bool quantise = true;                          ///< round raw readings to LSB
  double saturation_lsb = 32767.0;               ///< raw readings clip at +-this
  unsigned seed = 1;
  bool noise = true;  ///< false: exact model outputs (tests)

  /// Ideal sensors: identity models, no noise, no quantisation (raw = SI values).
  static SensorConfig ideal();
};

/// A point of a trajectory: attitude and the linear acceleration of the sensor.
struct Pose {
  Quaternion<double> q_nb;
  Vec3<double> accel_n = Vec3<double>::Zero();  ///< [m/s^2], NED
};
using Trajectory = std::function<Pose(double t)>;

/// Extra magnetic field [uT, NED] as a function of time (a nearby magnet, a step).
using FieldDisturbance = std::function<Vec3<double>(double t)>;

struct Sample {
  double t = 0;
  Vec3<double> gyr_raw, acc_raw, mag_raw;  ///< [LSB]
  Vec3<double> gyr_b, acc_b, mag_b;        ///< the same readings in SI, without the error models
  Quaternion<double> q_nb;                 ///< truth
  bool saturated = false;
  int movement = 1;
  // Session annotations (NaN / empty when not applicable).
  Vec3<double> platform_deg = Vec3<double>::Constant(std::nan(""));  ///< yaw, pitch, roll
  double rate_dps = std::nan("");
  std::string axis, position;
};

/// Simulates `duration_s` of a trajectory. `annotate` may fill the session columns.
/// Limits of one simulation: refused with std::invalid_argument beyond them.
constexpr double kMaxSimDuration = 86400;  ///< [s]
constexpr double kMaxSimRate = 1e5;        ///< [Hz]
constexpr double kMaxSimSamples = 2e8;
std::vector<Sample> simulate(const Trajectory& traj, double duration_s, const SensorConfig& s,
                             const EarthField& field, const FieldDisturbance& disturbance = {},
                             const std::function<void(Sample&)>& annotate = {});

// ---- Trajectories ----
/// A held attitude.
Trajectory staticPose(const Quaternion<double>& q);
/// Platform sequence: hold each attitude `hold_s`, move between them in `move_s` (a smooth
/// rotation about a fixed axis, cosine velocity profile). Returns the index of the held
/// attitude at t, or -1 while moving, through `which`.
struct Sequence {
  std::vector<Quaternion<double>> attitudes;
  double hold_s = 2.0, move_s = 1.0;
  double duration() const;
  int heldIndex(double t) const;
  Trajectory trajectory() const;
};
/// Rate-table spin about body axis `axis` (0, 1, 2) at `rate` [rad/s] for `spin_s`, with
/// smooth ramps of `ramp_s`, starting from q0.
Trajectory rateTable(const Quaternion<double>& q0, int axis, double rate, double spin_s,
                     double ramp_s);
/// Hand-moved platform (section 5): the angle `which` ("roll" or "pitch") follows a smooth but
/// irregular path of amplitude amp_deg while the other is held at 0 and yaw at yaw_deg; the
/// sensor sits lever_arm_m from the rotation axis (along body z), so it feels the kinematic
/// acceleration of the swing.
Trajectory handMoved(const std::string& which, double amp_deg, double yaw_deg, double lever_arm_m,
                     unsigned seed);
/// A smooth, irregular function of time: a sum of five sinusoids drawn from rng, of amplitude about
/// amp in all, between frequencies f_lo and f_hi [Hz], zero at t = 0.
std::function<double(double)> wander(std::mt19937& rng, double amp, double f_lo, double f_hi);
/// General smooth random motion (sums of sinusoids in all three angles), seeded.
Trajectory smoothRandom(unsigned seed, double amp_deg = 50.0);

// ---- Named scenarios (azimuth simulate) ----
struct Scenario {
  std::string name, description;
  std::vector<Sample> samples;
};
std::vector<std::pair<std::string, std::string>> scenarioList();
/// Runs a named scenario; throws std::invalid_argument for an unknown name.
Scenario runScenario(const std::string& name, const SensorConfig& s, const EarthField& f,
                     double duration_s = 0);

/// Writes raw readings [LSB] and session columns: t_s, gyr_x..z, acc_x..z, mag_x..z,
/// platform_yaw_deg, platform_pitch_deg, platform_roll_deg, rate_dps, axis, position, movement.
void writeRawCsv(const std::string& path, const std::vector<Sample>& samples);
/// Writes the truth in the BROAD layout (readable by fuse and eval): t_s, gyr/acc/mag in SI
/// without calibration errors, qw, qx, qy, qz (sensor to ENU), movement, ref_valid.
void writeTruthCsv(const std::string& path, const std::vector<Sample>& samples);

}  // namespace azimuth::sim
