#include "support/synthetic.hpp"

#include <cmath>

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

Vec3<double> earthField(const SyntheticConfig& c) {
  const double dip = deg2rad(c.dip_deg), dec = deg2rad(c.declination_deg);
  const double hh = c.field_uT * std::cos(dip);
  return Vec3<double>(hh * std::cos(dec), hh * std::sin(dec), c.field_uT * std::sin(dip));
}

std::vector<SyntheticSample> simulate(const EulerTrajectory& traj, const SyntheticConfig& c) {
  std::mt19937_64 rng(c.seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  auto noise = [&](double s) { return Vec3<double>(s * n01(rng), s * n01(rng), s * n01(rng)); };
  const double dt = 1.0 / c.rate_hz;
  const auto n = static_cast<long>(std::llround(c.duration_s * c.rate_hz));
  const Vec3<double> h_n = earthField(c);
  const Vec3<double> f_n(0, 0, -kStandardGravity<double>);
  std::vector<SyntheticSample> out;
  out.reserve(static_cast<size_t>(n));
  Quaternion<double> q_prev = quatFromEuler(traj(0.0));
  for (long k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * dt;
    SyntheticSample s;
    s.t = t;
    s.q_nb = quatFromEuler(traj(t));
    // Sample 0 has no preceding interval; it gets the mean rate of the next one.
    s.gyr_b = k == 0 ? (s.q_nb.conjugate() * quatFromEuler(traj(dt))).log() / dt
                     : (q_prev.conjugate() * s.q_nb).log() / dt;
    q_prev = s.q_nb;
    const Quaternion<double> q_bn = s.q_nb.conjugate();
    s.gyr_b += c.gyr_bias + noise(c.gyr_noise);
    const bool accel = t >= c.accel_start_s && t < c.accel_end_s;
    const bool disturbed = t >= c.disturbance_start_s && t < c.disturbance_end_s;
    s.acc_b = q_bn.rotate(accel ? Vec3<double>(f_n + c.accel_n) : f_n) + noise(c.acc_noise);
    s.mag_b =
        q_bn.rotate(disturbed ? Vec3<double>(h_n + c.mag_disturbance_n) : h_n) + noise(c.mag_noise);
    out.push_back(s);
  }
  return out;
}

}  // namespace azimuth::synth
