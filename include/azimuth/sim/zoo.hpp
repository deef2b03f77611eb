// The sensor zoo (host side): a seeded set of simulated sensors and motions with exact truth, the
// development target beside BROAD. Each member draws, from its own seed, a sample rate (50-1000 Hz,
// with timestamp jitter and gaps for some), a magnetometer unit (uT, nT, G, mG, normalised or
// raw counts) and an earth field (20-65 uT, dip 0-75 deg, either hemisphere), sensor noise
// densities, gyro bias with drift and a start-up transient, scale and misalignment errors of every
// sensor (residual soft and hard iron of a calibrated magnetometer, up to 1 % and 0.5 % of the
// field), a gyro range (250-2000 deg/s) it may clip at, quantisation, and a motion (hand-held slow
// or fast, with breaks, a slow steady turn, a vehicle with sustained accelerations and vibration, a
// swing with large lever-arm accelerations), with magnets beside the path or attached and corrupt
// first samples for some. The definition is this code and its seed, not data: `azimuth simulate
// zoo -o DIR` writes the recordings in the BROAD layout (reference in ENU, magnetic north; movement
// = 1 after the first kScoreStart seconds) and `azimuth eval --data DIR` scores them.
#pragma once

#include <string>
#include <vector>

#include "azimuth/sim/simulator.hpp"

namespace azimuth::sim {

struct ZooMember {
  int index = 0;
  std::string name;    ///< NN_<motion>_<rate>hz_<unit>
  std::string motion;  ///< handheld-slow, handheld-fast, breaks, slow-turn, vehicle, swing
  unsigned seed = 0;
  double rate_hz = 100;
  double duration_s = 90;
  double jitter = 0;  ///< timestamp jitter, standard deviation as a fraction of the period
  int gaps = 0;       ///< number of dropped spans of rows
  std::string mag_unit = "uT";
  double mag_per_uT = 1;  ///< output unit per uT
  EarthField field;
  double gyr_noise_dps = 0.007;  ///< [deg/s/sqrt(Hz)]
  double acc_noise = 0.002;      ///< [m/s^2/sqrt(Hz)]
  double mag_noise_uT = 0.05;    ///< [uT/sqrt(Hz)]
  Vec3<double> gyr_bias_dps = Vec3<double>::Zero();
  double bias_drift_dps = 0;      ///< random walk [deg/s/sqrt(s)]
  double bias_transient_dps = 0;  ///< start-up bias transient, decaying over 30 s [deg/s]
  double gyr_scale_error = 0, gyr_misalignment_deg = 0;  ///< largest per-axis error [-], [deg]
  /// > 0: the errors are at least this large (consumer members), else uniform up to the maximum.
  double gyr_scale_floor = 0, gyr_misalignment_floor_deg = 0;
  double mag_skew_s = 0;  ///< the magnetometer samples this long before the gyro [s]
  double acc_scale_error = 0, acc_offset = 0;
  double mag_soft_iron = 0, mag_hard_iron = 0;  ///< relative to the field
  double gyr_range_dps = 2000;
  bool magnet_beside = false, magnet_attached = false;
  bool corrupt_start = false;
  bool vibration = false;
  bool sustained_acceleration = false;
};

/// Seconds from the start after which a zoo recording is scored.
constexpr double kZooScoreStart = 3.0;

/// Members drawn at random from the seed; those after them are the consumer members (fast
/// rotation with consumer-grade gyro errors and a magnetometer skew).
constexpr int kRandomZooMembers = 36;
constexpr int kZooMembers = 42;

/// The zoo: `count` members drawn from `seed` (the committed definition: seed 1, 42 members).
std::vector<ZooMember> zooMembers(unsigned seed = 1, int count = kZooMembers);

/// One simulated recording of a member: the rows as a sensor of that kind would log them.
struct ZooRow {
  double t = 0;
  Vec3<double> gyr, acc, mag;  ///< [rad/s], [m/s^2], [member's unit]; NaN where missing
  Quaternion<double> q_nb;     ///< truth, NED, magnetic north
  int movement = 1;
};
std::vector<ZooRow> simulateZooMember(const ZooMember& m);

/// A member's quantisation steps: 16-bit gyro over +-range [rad/s], 16-bit accelerometer over
/// +-16 g [m/s^2], magnetometer 0.15 uT. Quantisation adds white noise of variance lsb^2 / 12 per
/// sample, which a noise characterisation measures with the sensor's own.
struct ZooLsb {
  double gyr = 0, acc = 0, mag_uT = 0;
};
ZooLsb zooLsb(const ZooMember& m);

/// The member's sensor lying still for `duration_s` (motion "rest"), warmed up and undisturbed:
/// its noise, bias and drift, quantisation, units and errors, without jitter, gaps, magnets, a
/// corrupt start or the start-up transient. What `calibrate noise` is given.
ZooMember atRest(const ZooMember& m, double duration_s);

/// Writes every member as DIR/<name>.csv.gz (BROAD layout) and DIR/zoo.csv (the members' draws).
/// Returns the number of files written.
int writeZoo(const std::string& dir, unsigned seed = 1, int count = kZooMembers);

}  // namespace azimuth::sim
