#include "support/synthetic.hpp"

#include <cmath>

#include "azimuth/sim/simulator.hpp"

namespace azimuth::synth {

EulerTrajectory staticAttitude(double yaw_deg, double pitch_deg, double roll_deg) {
  const EulerZYX<double> e{deg2rad(yaw_deg), deg2rad(pitch_deg), deg2rad(roll_deg)};
  return [e](double) { return e; };
}

EulerTrajectory smoothRotation(double pitch_amp_deg, double roll_amp_deg, double yaw_rate_dps) {
  const double pa = deg2rad(pitch_amp_deg), ra = deg2rad(roll_amp_deg), yr = deg2rad(yaw_rate_dps);
  return [pa, ra, yr](double t) {
    return EulerZYX<double>{wrapPi(yr * t + 0.3 * std::sin(0.7 * t)),
                            pa * std::sin(0.5 * t) * std::cos(0.13 * t),
                            ra * std::sin(0.31 * t + 0.4)};
  };
}

namespace {
sim::EarthField fieldOf(const SyntheticConfig& c) {
  sim::EarthField f;
  f.magnitude_uT = c.field_uT;
  f.dip_deg = c.dip_deg;
  f.declination_deg = c.declination_deg;
  return f;
}
}  // namespace

Vec3<double> earthField(const SyntheticConfig& c) {
  return fieldOf(c).ned();
}

std::vector<SyntheticSample> simulate(const EulerTrajectory& traj, const SyntheticConfig& c) {
  // The library simulator with ideal error models: its SI readings are these samples.
  sim::SensorConfig s = sim::SensorConfig::ideal();
  s.noise = true;
  s.rate_hz = c.rate_hz;
  s.gyr_noise = c.gyr_noise;
  s.acc_noise = c.acc_noise;
  s.mag_noise = c.mag_noise;
  s.gyr_bias = c.gyr_bias;
  s.gyr_bias_instability = c.gyr_bias_walk;
  s.seed = c.seed;
  const sim::Trajectory pose = [&traj, &c](double t) {
    const bool accel = t >= c.accel_start_s && t < c.accel_end_s;
    return sim::Pose{quatFromEuler(traj(t)), accel ? c.accel_n : Vec3<double>::Zero()};
  };
  const sim::FieldDisturbance disturbance = [&c](double t) {
    return t >= c.disturbance_start_s && t < c.disturbance_end_s ? c.mag_disturbance_n
                                                                 : Vec3<double>::Zero();
  };
  // The same number of samples as before: round(duration * rate), the first at t = 0.
  const double duration =
      static_cast<double>(std::llround(c.duration_s * c.rate_hz) - 1) / c.rate_hz;
  std::vector<SyntheticSample> out;
  for (const auto& x : sim::simulate(pose, duration, s, fieldOf(c), disturbance)) {
    const bool attached = x.t >= c.disturbance_start_s && x.t < c.disturbance_end_s;
    out.push_back({x.t, x.gyr_b, x.acc_b,
                   attached ? Vec3<double>(x.mag_b + c.mag_offset_b) : x.mag_b, x.q_nb});
  }
  return out;
}

SyntheticConfig typicalMems(double duration, double rate) {
  SyntheticConfig c;
  c.duration_s = duration;
  c.rate_hz = rate;
  c.gyr_noise = deg2rad(0.007) * std::sqrt(rate);
  c.acc_noise = 0.003 * std::sqrt(rate);
  c.mag_noise = 0.05 * std::sqrt(rate);
  c.gyr_bias = Vec3<double>(deg2rad(0.3), deg2rad(-0.2), deg2rad(0.25));
  return c;
}

}  // namespace azimuth::synth
