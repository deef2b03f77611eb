#include "azimuth/sim/simulator.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "azimuth/core/math/euler.hpp"
#include "azimuth/core/math/frames.hpp"
#include "azimuth/io/csv.hpp"
#include "azimuth/io/imu_csv.hpp"
#include "draw.hpp"

namespace azimuth::sim {

Vec3<double> EarthField::ned() const {
  const double dip = deg2rad(dip_deg), dec = deg2rad(declination_deg);
  return magnitude_uT *
         Vec3<double>(std::cos(dip) * std::cos(dec), std::cos(dip) * std::sin(dec), std::sin(dip));
}

SensorConfig SensorConfig::ideal() {
  SensorConfig s;
  s.noise = false;
  s.quantise = false;
  s.saturation_lsb = 1e300;
  return s;
}

std::vector<Sample> simulate(const Trajectory& traj, double duration_s, const SensorConfig& s,
                             const EarthField& field, const FieldDisturbance& disturbance,
                             const std::function<void(Sample&)>& annotate) {
  std::mt19937_64 rng(s.seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  auto noise = [&](double sigma) {
    return s.noise ? Vec3<double>(sigma * detail::draw3(n01, rng)) : Vec3<double>::Zero();
  };
  // A duration or rate that cannot be simulated is refused before it is converted to a count
  // (a float-to-integer overflow is undefined behaviour).
  if (!(std::isfinite(duration_s) && duration_s >= 0 && duration_s <= kMaxSimDuration))
    throw std::invalid_argument("simulate: duration " + std::to_string(duration_s) +
                                " s outside [0, " + std::to_string(kMaxSimDuration) + "]");
  if (!(std::isfinite(s.rate_hz) && s.rate_hz > 0 && s.rate_hz <= kMaxSimRate))
    throw std::invalid_argument("simulate: rate " + std::to_string(s.rate_hz) + " Hz outside (0, " +
                                std::to_string(kMaxSimRate) + "]");
  if (duration_s * s.rate_hz > kMaxSimSamples)
    throw std::invalid_argument("simulate: " + std::to_string(duration_s * s.rate_hz) +
                                " samples, more than " + std::to_string(kMaxSimSamples));
  const double dt = 1.0 / s.rate_hz;
  const auto n = static_cast<long>(std::floor(duration_s * s.rate_hz + 1e-9)) + 1;
  const Vec3<double> h_n = field.ned(), g_n(0, 0, kStandardGravity<double>);
  std::vector<Sample> out;
  out.reserve(static_cast<size_t>(n));
  Vec3<double> bias_walk = Vec3<double>::Zero();
  Quaternion<double> q_prev = traj(-dt).q_nb;
  auto finish = [&](const Vec3<double>& v, bool& sat) {
    Vec3<double> r = v;
    for (int i = 0; i < 3; ++i) {
      if (s.quantise) r(i) = std::round(r(i));
      if (std::fabs(r(i)) > s.saturation_lsb) {
        r(i) = std::copysign(s.saturation_lsb, r(i));
        sat = true;
      }
    }
    return r;
  };
  for (long k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * dt;
    const Pose p = traj(t);
    Sample x;
    x.t = t;
    x.q_nb = p.q_nb;
    const Quaternion<double> q_bn = p.q_nb.conjugate();
    if (s.noise && s.gyr_bias_instability > 0)
      bias_walk += noise(s.gyr_bias_instability * std::sqrt(dt));
    x.gyr_b =
        (q_prev.conjugate() * p.q_nb).log() / dt + s.gyr_bias + bias_walk + noise(s.gyr_noise);
    q_prev = p.q_nb;
    x.acc_b = q_bn.rotate(p.accel_n - g_n) + noise(s.acc_noise);  // specific force
    Vec3<double> h = h_n;
    if (disturbance) h += disturbance(t);
    x.mag_b = q_bn.rotate(h) + noise(s.mag_noise);
    x.gyr_raw = finish(s.gyr.raw(x.gyr_b), x.saturated);
    x.acc_raw = finish(s.acc.raw(x.acc_b), x.saturated);
    x.mag_raw = finish(s.mag.raw(x.mag_b), x.saturated);
    if (annotate) annotate(x);
    out.push_back(x);
  }
  return out;
}

Trajectory staticPose(const Quaternion<double>& q) {
  return [q](double) { return Pose{q, Vec3<double>::Zero()}; };
}

double Sequence::duration() const {
  return static_cast<double>(attitudes.size()) * hold_s +
         static_cast<double>(attitudes.empty() ? 0 : attitudes.size() - 1) * move_s;
}

int Sequence::heldIndex(double t) const {
  if (attitudes.empty()) return -1;
  const double period = hold_s + move_s;
  const auto i = static_cast<long>(std::floor(std::max(0.0, t) / period));
  if (i >= static_cast<long>(attitudes.size())) return static_cast<int>(attitudes.size()) - 1;
  return (t - static_cast<double>(i) * period) <= hold_s ? static_cast<int>(i) : -1;
}

Trajectory Sequence::trajectory() const {
  const Sequence seq = *this;
  return [seq](double t) {
    if (seq.attitudes.empty()) return Pose{};
    const double period = seq.hold_s + seq.move_s;
    const double tc = std::max(0.0, t);
    const auto i = static_cast<size_t>(std::floor(tc / period));
    if (i + 1 >= seq.attitudes.size()) return Pose{seq.attitudes.back(), Vec3<double>::Zero()};
    const double tau = tc - static_cast<double>(i) * period;
    if (tau <= seq.hold_s) return Pose{seq.attitudes[i], Vec3<double>::Zero()};
    const double u = (tau - seq.hold_s) / seq.move_s;
    const double sfrac = 0.5 * (1.0 - std::cos(kPi<double> * u));
    const Quaternion<double>& a = seq.attitudes[i];
    const Vec3<double> r = (a.conjugate() * seq.attitudes[i + 1]).log();  // body-fixed axis
    return Pose{a * Quaternion<double>::exp(r * sfrac), Vec3<double>::Zero()};
  };
}

Trajectory rateTable(const Quaternion<double>& q0, int axis, double rate, double spin_s,
                     double ramp_s) {
  return [=](double t) {
    // Angle: ramp up (cosine), constant rate, ramp down.
    auto angle = [&](double tt) {
      if (tt <= 0) return 0.0;
      if (tt < ramp_s)
        return rate * (tt - ramp_s / kPi<double> * std::sin(kPi<double> * tt / ramp_s)) / 2.0;
      const double a_ramp = rate * ramp_s / 2.0;
      if (tt < ramp_s + spin_s) return a_ramp + rate * (tt - ramp_s);
      const double t3 = tt - ramp_s - spin_s;
      if (t3 < ramp_s)
        return a_ramp + rate * spin_s +
               rate * (t3 + ramp_s / kPi<double> * std::sin(kPi<double> * t3 / ramp_s)) / 2.0;
      return 2.0 * a_ramp + rate * spin_s;
    };
    Vec3<double> e = Vec3<double>::Zero();
    e(axis) = angle(t);
    return Pose{q0 * Quaternion<double>::exp(e), Vec3<double>::Zero()};
  };
}

std::function<double(double)> wander(std::mt19937& rng, double amp, double f_lo, double f_hi) {
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<std::array<double, 3>> terms;
  for (int i = 0; i < 5; ++i)
    terms.push_back({amp * (0.3 + 0.7 * u(rng)) / 2.2,
                     2 * kPi<double> * (f_lo + (f_hi - f_lo) * u(rng)), 2 * kPi<double> * u(rng)});
  return [terms](double t) {
    double v = 0;
    for (const auto& c : terms) v += c[0] * (std::sin(c[1] * t + c[2]) - std::sin(c[2]));
    return v;
  };
}

namespace {
std::function<double(double)> wander(unsigned seed, double amp, double f_lo, double f_hi) {
  std::mt19937 rng(seed);
  return sim::wander(rng, amp, f_lo, f_hi);
}
}  // namespace

Trajectory handMoved(const std::string& which, double amp_deg, double yaw_deg, double lever_arm_m,
                     unsigned seed) {
  if (which != "roll" && which != "pitch") throw std::invalid_argument("handMoved: roll or pitch");
  const auto f = wander(seed, deg2rad(amp_deg), 0.1, 1.0);
  const bool roll = which == "roll";
  const double yaw = deg2rad(yaw_deg), r = lever_arm_m;
  auto attitude = [=](double t) {
    // Held for the first second, then the hand's motion fades in smoothly over 2 s (no kink:
    // the lever-arm acceleration stays bounded).
    const double w =
        t < 1.0 ? 0.0 : (t < 3.0 ? 0.5 * (1.0 - std::cos(kPi<double> * (t - 1.0) / 2.0)) : 1.0);
    const double a = w * f(t);
    return roll ? quatFromEuler(yaw, 0.0, a) : quatFromEuler(yaw, a, 0.0);
  };
  return [=](double t) {
    Pose p;
    p.q_nb = attitude(t);
    // Position of the sensor: lever arm along body z from the platform's rotation centre;
    // acceleration by central differences of the position (h = 1 ms, analytic attitude).
    const double h = 1e-3;
    auto pos = [&](double tt) { return attitude(tt).rotate(Vec3<double>(0, 0, -r)); };
    p.accel_n = (pos(t + h) - 2.0 * pos(t) + pos(t - h)) / (h * h);
    return p;
  };
}

Trajectory smoothRandom(unsigned seed, double amp_deg) {
  const auto y = wander(seed * 3 + 1, deg2rad(180.0), 0.02, 0.15);
  const auto p = wander(seed * 3 + 2, deg2rad(amp_deg), 0.05, 0.5);
  const auto r = wander(seed * 3 + 3, deg2rad(amp_deg), 0.05, 0.5);
  return [=](double t) { return Pose{quatFromEuler(y(t), p(t), r(t)), Vec3<double>::Zero()}; };
}

// ---- scenarios ----

std::vector<std::pair<std::string, std::string>> scenarioList() {
  return {
      {"mag-turntable",
       "magnetometer session on the three-axis non-magnetic turntable: 12 headings x 9 tilts "
       "(level; pitch = +-30, +-60 with roll = +-pitch), held 1 s each, with encoder readings"},
      {"mag-free-rotation",
       "magnetometer session without a platform: 60 s of free rotation through 150 random "
       "attitudes"},
      {"accel-six-position", "accelerometer session: the six positions of Table 2, 2 s each"},
      {"gyro-rates",
       "gyroscope session: three axes x six rates (+-20, +-100, +-300 deg/s) on a rate table"},
      {"mode1-static", "Mode 1: static and level, 60 s"},
      {"mode2a-roll", "Mode 2(a): roll moved by hand, pitch held at 0, 60 s, lever arm 10 cm"},
      {"mode2b-pitch", "Mode 2(b): pitch moved by hand, roll held at 0, 60 s, lever arm 10 cm"},
      {"random-motion", "general smooth random motion, 120 s"},
      {"magnet", "random motion with a nearby magnet (20 uT) between 40 s and 60 s"},
  };
}

namespace {
Sequence turntableSequence() {
  Sequence s;
  s.hold_s = 1.0;
  s.move_s = 0.5;
  for (double tilt : {0.0, 30.0, -30.0, 60.0, -60.0})
    for (int h = 0; h < 12; ++h) {
      const double y = 30.0 * h;
      if (tilt == 0.0) {
        s.attitudes.push_back(quatFromEuler(deg2rad(y), 0.0, 0.0));
      } else {
        s.attitudes.push_back(quatFromEuler(deg2rad(y), deg2rad(tilt), deg2rad(tilt)));
        s.attitudes.push_back(quatFromEuler(deg2rad(y), deg2rad(tilt), deg2rad(-tilt)));
      }
    }
  return s;
}
}  // namespace

namespace {

// The magnetometer session on the three-axis turntable, with the encoder angles of each held
// attitude.
std::vector<Sample> magTurntable(const SensorConfig& s, const EarthField& f) {
  const Sequence seq = turntableSequence();
  return simulate(seq.trajectory(), seq.duration(), s, f, {}, [&seq](Sample& x) {
    const int i = seq.heldIndex(x.t);
    x.movement = i < 0 ? 1 : 0;
    if (i >= 0) {
      const auto e = eulerFromQuat(seq.attitudes[static_cast<size_t>(i)]);
      x.platform_deg = Vec3<double>(rad2deg(wrapTwoPi(e.yaw)), rad2deg(e.pitch), rad2deg(e.roll));
    }
  });
}

// The magnetometer session without a platform: 150 random attitudes.
std::vector<Sample> magFreeRotation(const SensorConfig& s, const EarthField& f) {
  std::mt19937 rng(s.seed + 17);
  std::normal_distribution<double> n01(0, 1);
  Sequence seq;
  seq.hold_s = 0.1;
  seq.move_s = 0.3;
  for (int i = 0; i < 150; ++i) {
    const double z = n01(rng), y = n01(rng), x = n01(rng), w = n01(rng);  // drawn in GCC's order
    seq.attitudes.push_back(Quaternion<double>(w, x, y, z).normalized());
  }
  return simulate(seq.trajectory(), seq.duration(), s, f);
}

// Table 2's positions, the named body axis down, each labelled.
std::vector<Sample> accelSixPosition(const SensorConfig& s, const EarthField& f) {
  const std::vector<std::pair<std::string, Quaternion<double>>> pos = {
      {"z_down", quatFromEuler(0.0, 0.0, 0.0)},
      {"z_up", quatFromEuler(0.0, 0.0, kPi<double>)},
      {"y_down", quatFromEuler(0.0, 0.0, kPi<double> / 2)},
      {"y_up", quatFromEuler(0.0, 0.0, -kPi<double> / 2)},
      {"x_down", quatFromEuler(0.0, -kPi<double> / 2 + 1e-9, 0.0)},
      {"x_up", quatFromEuler(0.0, kPi<double> / 2 - 1e-9, 0.0)}};
  Sequence seq;
  seq.hold_s = 2.0;
  seq.move_s = 1.5;
  for (const auto& p : pos) seq.attitudes.push_back(p.second);
  return simulate(seq.trajectory(), seq.duration(), s, f, {}, [&](Sample& x) {
    const int i = seq.heldIndex(x.t);
    x.movement = i < 0 ? 1 : 0;
    if (i >= 0) x.position = pos[static_cast<size_t>(i)].first;
  });
}

// Three positions (spin about x, y, z) x six rates, 3 s at speed, 1 s ramps, 1 s rest.
std::vector<Sample> gyroRates(const SensorConfig& s, const EarthField& f) {
  std::vector<std::tuple<int, double>> runs;
  for (int axis = 0; axis < 3; ++axis)
    for (double r : {20.0, -20.0, 100.0, -100.0, 300.0, -300.0}) runs.emplace_back(axis, r);
  const double spin = 3.0, ramp = 1.0, rest = 1.0, block = spin + 2 * ramp + rest;
  auto traj = [=](double t) {
    const auto i =
        static_cast<size_t>(std::clamp(std::floor(t / block), 0.0, double(runs.size() - 1)));
    Quaternion<double> q0 = Quaternion<double>::identity();
    for (size_t j = 0; j < i; ++j) {  // where the previous spins left the body
      Vec3<double> e = Vec3<double>::Zero();
      e(std::get<0>(runs[j])) = deg2rad(std::get<1>(runs[j])) * (spin + ramp);
      q0 = q0 * Quaternion<double>::exp(e);
    }
    return rateTable(q0, std::get<0>(runs[i]), deg2rad(std::get<1>(runs[i])), spin,
                     ramp)(t - static_cast<double>(i) * block);
  };
  return simulate(traj, block * static_cast<double>(runs.size()) - 1e-9, s, f, {}, [&](Sample& x) {
    const auto i =
        static_cast<size_t>(std::clamp(std::floor(x.t / block), 0.0, double(runs.size() - 1)));
    const double tau = x.t - static_cast<double>(i) * block;
    const bool at_speed = tau > ramp + 0.1 && tau < ramp + spin - 0.1;
    x.movement = 1;
    if (at_speed) {
      x.rate_dps = std::get<1>(runs[i]);
      x.axis = std::string(1, "xyz"[std::get<0>(runs[i])]);
    }
  });
}

}  // namespace

Scenario runScenario(const std::string& name, const SensorConfig& s, const EarthField& f,
                     double duration_s) {
  Scenario sc;
  sc.name = name;
  for (const auto& [n, d] : scenarioList())
    if (n == name) sc.description = d;
  if (sc.description.empty()) {
    std::string known;
    for (const auto& [n, d] : scenarioList()) known += (known.empty() ? "" : ", ") + n;
    throw std::invalid_argument("unknown scenario '" + name + "' (scenarios: " + known + ")");
  }
  auto dur = [&](double d) { return duration_s > 0 ? duration_s : d; };
  // The calibration sessions follow the paper's procedure: their length is the procedure's.
  if (duration_s != 0 && (name == "mag-turntable" || name == "mag-free-rotation" ||
                          name == "accel-six-position" || name == "gyro-rates"))
    throw std::invalid_argument("--duration does not apply to the session scenario '" + name +
                                "' (its length is the calibration procedure's)");
  if (name == "mag-turntable") {
    sc.samples = magTurntable(s, f);
  } else if (name == "mag-free-rotation") {
    sc.samples = magFreeRotation(s, f);
  } else if (name == "accel-six-position") {
    sc.samples = accelSixPosition(s, f);
  } else if (name == "gyro-rates") {
    sc.samples = gyroRates(s, f);
  } else if (name == "mode1-static") {
    sc.samples = simulate(staticPose(quatFromEuler(deg2rad(30.0), 0.0, 0.0)), dur(60), s, f);
  } else if (name == "mode2a-roll") {
    sc.samples = simulate(handMoved("roll", 40, 30, 0.10, s.seed), dur(60), s, f);
  } else if (name == "mode2b-pitch") {
    sc.samples = simulate(handMoved("pitch", 40, 30, 0.10, s.seed), dur(60), s, f);
  } else if (name == "random-motion") {
    sc.samples = simulate(smoothRandom(s.seed), dur(120), s, f);
  } else if (name == "magnet") {
    sc.samples = simulate(smoothRandom(s.seed), dur(120), s, f, [](double t) {
      return t >= 40 && t < 60 ? Vec3<double>(12, -12, 10) : Vec3<double>::Zero();
    });
  }
  return sc;
}

void writeRawCsv(const std::string& path, const std::vector<Sample>& samples) {
  io::CsvWriter w(path);
  w.writeHeader({"t_s", "gyr_x", "gyr_y", "gyr_z", "acc_x", "acc_y", "acc_z", "mag_x", "mag_y",
                 "mag_z", "platform_yaw_deg", "platform_pitch_deg", "platform_roll_deg", "rate_dps",
                 "axis", "position", "movement"});
  for (const auto& x : samples) {
    w.field(x.t, 10);
    for (const auto* v : {&x.gyr_raw, &x.acc_raw, &x.mag_raw})
      for (int i = 0; i < 3; ++i) w.field((*v)(i), 10);
    for (int i = 0; i < 3; ++i) w.field(x.platform_deg(i), 8);
    w.field(x.rate_dps, 8);
    w.field(x.axis);
    w.field(x.position);
    w.field(static_cast<long>(x.movement));
    w.endRow();
  }
  w.close();
}

void writeTruthCsv(const std::string& path, const std::vector<Sample>& samples) {
  io::ReferenceCsvWriter w(path, {10, 12});
  for (const auto& x : samples) w.row(x.t, x.gyr_b, x.acc_b, x.mag_b, x.q_nb, x.movement);
  w.close();
}

}  // namespace azimuth::sim
