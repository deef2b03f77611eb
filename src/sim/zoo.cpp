#include "azimuth/sim/zoo.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <memory>
#include <random>
#include <stdexcept>

#include "azimuth/core/math/euler.hpp"
#include "azimuth/core/math/frames.hpp"
#include "azimuth/io/csv.hpp"
#include "azimuth/io/imu_csv.hpp"
#include "draw.hpp"

namespace azimuth::sim {

namespace {

using V = Vec3<double>;
using Q = Quaternion<double>;

// 0 before t0, 1 after t0 + ramp, a smooth cosine step between.
double smoothStep(double t, double t0, double ramp) {
  if (t <= t0) return 0;
  if (t >= t0 + ramp) return 1;
  return 0.5 * (1 - std::cos(kPi<double> * (t - t0) / ramp));
}
// Its integral from 0 to t (so that a rate gated by smoothStep integrates to an angle).
double smoothStepIntegral(double t, double t0, double ramp) {
  if (t <= t0) return 0;
  if (t >= t0 + ramp) return ramp / 2 + (t - t0 - ramp);
  const double u = t - t0;
  return 0.5 * (u - ramp / kPi<double> * std::sin(kPi<double> * u / ramp));
}

// s(t) = integral of gate from 0 to t, tabulated at 1 kHz and interpolated.
std::function<double(double)> timeWarp(const std::function<double(double)>& gate, double duration) {
  const double h = 1e-3;
  auto table = std::make_shared<std::vector<double>>();
  table->reserve(static_cast<size_t>(duration / h) + 2);
  double acc = 0;
  table->push_back(0);
  for (double t = 0; t < duration; t += h) {
    acc += h * 0.5 * (gate(t) + gate(t + h));
    table->push_back(acc);
  }
  return [table, h](double t) {
    if (t <= 0) return 0.0;
    const double x = t / h;
    const auto i = static_cast<size_t>(x);
    if (i + 1 >= table->size()) return table->back();
    return (*table)[i] + (x - static_cast<double>(i)) * ((*table)[i + 1] - (*table)[i]);
  };
}

double logUniform(std::mt19937& rng, double lo, double hi) {
  std::uniform_real_distribution<double> u(std::log(lo), std::log(hi));
  return std::exp(u(rng));
}

struct Motion {
  std::function<Q(double)> attitude;     // q_nb(t), NED
  std::function<V(double)> accel_n;      // linear acceleration [m/s^2, NED]
  std::function<V(double)> vibration_b;  // body-frame vibration [m/s^2]
};

// Linear acceleration of a point at `arm` (body frame) from a pivot that moves with `pivot(t)`
// [m, NED]: second central difference of its position.
std::function<V(double)> leverAcceleration(std::function<Q(double)> att, V arm,
                                           std::function<V(double)> pivot) {
  return [att, arm, pivot](double t) {
    const double h = 1e-3;
    auto pos = [&](double tt) -> V { return pivot(tt) + att(tt).rotate(arm); };
    return V((pos(t + h) - 2.0 * pos(t) + pos(t - h)) / (h * h));
  };
}

// Hand-held motion (slow, fast, or with breaks: 8 s moving and 4 s resting in turn): wandering
// Euler angles on a time that advances only while moving, the sensor on a 5-20 cm lever.
Motion handheldMotion(const ZooMember& m, std::mt19937& rng, double rest, double yaw0) {
  std::uniform_real_distribution<double> u(0, 1);
  Motion mo;
  mo.vibration_b = [](double) -> V { return V::Zero(); };
  // Fast rotation (the consumer members): turns of the wrist and arm through a few hundred
  // degrees at up to several hundred deg/s about every axis.
  const bool spin = m.motion == "fast-rotation" || m.motion == "fast-rotation-breaks";
  const bool fast = m.motion == "handheld-fast" || spin;
  const double amp = deg2rad(fast ? 60.0 : 40.0);
  const double f_hi = spin ? 0.8 : fast ? 1.2 : 0.4;
  const auto yaw = wander(rng, deg2rad(spin ? 300.0 : 180.0), 0.02,
                          spin   ? 0.35
                          : fast ? 0.5
                                 : 0.15);
  const auto pitch = wander(rng, amp, 0.05, f_hi);
  const auto roll = wander(rng, amp, 0.05, f_hi);
  // Motion time: advances (smoothly gated) only while moving; with breaks, 8 s moving and 4 s
  // resting in turn.
  const bool breaks = m.motion == "breaks" || m.motion == "fast-rotation-breaks";
  auto gate = [=](double t) {
    const double g = smoothStep(t, rest, 2.0);
    if (!breaks || t < rest) return g;
    const double period = 12, move = 8, ramp = 1.5, r = std::fmod(t - rest, period);
    return g * (smoothStep(r, 0, ramp) - smoothStep(r, move - ramp, ramp));
  };
  const auto motionTime = timeWarp(gate, m.duration_s + 1);
  mo.attitude = [=](double t) {
    const double s = motionTime(t);
    return quatFromEuler(yaw0 + yaw(s), pitch(s), roll(s));
  };
  const double arm_len = 0.05 + 0.15 * u(rng);
  const V arm(0, 0, -arm_len);
  const auto px = wander(rng, 0.05, 0.2, 1.0), py = wander(rng, 0.05, 0.2, 1.0),
             pz = wander(rng, 0.03, 0.2, 1.0);
  auto pivot = [=](double t) {
    const double s = motionTime(t);
    return V(px(s), py(s), pz(s));
  };
  mo.accel_n = leverAcceleration(mo.attitude, arm, pivot);
  return mo;
}

// A slow steady rotation about the vertical (0.5-2 deg/s), slightly tilted: a gyro alone takes
// it for a bias.
Motion slowTurnMotion(std::mt19937& rng, double rest, double yaw0) {
  std::uniform_real_distribution<double> u(0, 1);
  Motion mo;
  mo.vibration_b = [](double) -> V { return V::Zero(); };
  const double speed = deg2rad(0.5 + 1.5 * u(rng));
  const double rate = speed * (u(rng) < 0.5 ? -1 : 1);
  const double pitch = deg2rad(-15 + 30 * u(rng)), roll = deg2rad(-15 + 30 * u(rng));
  mo.attitude = [=](double t) {
    return quatFromEuler(yaw0 + rate * smoothStepIntegral(t, rest, 5.0), pitch, roll);
  };
  mo.accel_n = [](double) { return V::Zero(); };
  return mo;
}

// A drive cycle's schedule: stop (4-8 s, the engine idling), accelerate at a for 3-6 s, cruise
// 10-20 s with turns of 30-120 deg at 5-15 deg/s, brake at a to a stop; repeated past the end.
struct Phase {
  double t0, t1;
  int kind;  // 0 stop, 1 accelerate, 2 cruise, 3 brake
};
struct Turn {
  double t0, dur, angle;
};
struct DriveCycle {
  std::vector<Phase> phases;
  std::vector<Turn> turns;
};
DriveCycle driveCycle(const ZooMember& m, std::mt19937& rng, double rest) {
  std::uniform_real_distribution<double> u(0, 1);
  DriveCycle d;
  auto& phases = d.phases;
  auto& turns = d.turns;
  double t = 0;
  for (int cycle = 0; t < m.duration_s + 30; ++cycle) {
    const double stop = cycle == 0 ? rest + 1 : 4 + 4 * u(rng), acc = 3 + 3 * u(rng),
                 cruise = 10 + 10 * u(rng);
    phases.push_back({t, t + stop, 0});
    phases.push_back({t + stop, t + stop + acc, 1});
    phases.push_back({t + stop + acc, t + stop + acc + cruise, 2});
    phases.push_back({t + stop + acc + cruise, t + stop + 2 * acc + cruise, 3});
    for (double tt = t + stop + acc + 1; tt < t + stop + acc + cruise - 1;) {
      const double size = deg2rad(30 + 90 * u(rng));
      const double angle = size * (u(rng) < 0.5 ? -1 : 1);
      const double dur = std::fabs(angle) / deg2rad(5 + 10 * u(rng));
      if (tt + dur > t + stop + acc + cruise - 0.5) break;
      turns.push_back({tt, dur, angle});
      tt += dur + 2 + 4 * u(rng);
    }
    t += stop + 2 * acc + cruise;
  }
  return d;
}

// A vehicle on a drive cycle (driveCycle): forward and centripetal acceleration (up to about
// 4 m/s^2), small pitch and roll, vibration of the engine and the road growing with speed.
Motion vehicleMotion(const ZooMember& m, std::mt19937& rng, double rest, double yaw0) {
  std::uniform_real_distribution<double> u(0, 1);
  Motion mo;
  mo.vibration_b = [](double) -> V { return V::Zero(); };
  const double a = m.sustained_acceleration ? 1.0 + 2.0 * u(rng) : 0.3;
  const DriveCycle cycle = driveCycle(m, rng, rest);
  const auto& phases = cycle.phases;
  const auto& turns = cycle.turns;
  auto phaseAt = [phases](double tt) {
    for (const auto& p : phases)
      if (tt >= p.t0 && tt < p.t1) return p;
    return phases.back();
  };
  auto accel = [=](double tt) {
    const Phase p = phaseAt(tt);
    return p.kind == 1 ? a : (p.kind == 3 ? -a : 0.0);
  };
  auto speed = [=](double tt) {
    const Phase p = phaseAt(tt);
    const double len = p.kind == 1 || p.kind == 3 ? p.t1 - p.t0 : 0;
    if (p.kind == 0) return 0.0;
    if (p.kind == 1) return a * (tt - p.t0);
    if (p.kind == 2) {
      for (const auto& q : phases)
        if (q.t1 == p.t0) return a * (q.t1 - q.t0);
      return 0.0;
    }
    return a * (len - (tt - p.t0));
  };
  auto yaw = [=](double tt) {
    double y = yaw0;
    for (const auto& k : turns) y += k.angle * smoothStep(tt, k.t0, k.dur);
    return y;
  };
  auto yawRate = [=](double tt) {
    const double h = 1e-3;
    return (yaw(tt + h) - yaw(tt - h)) / (2 * h);
  };
  const auto pw = wander(rng, deg2rad(3), 0.1, 1.0), rw = wander(rng, deg2rad(3), 0.1, 1.0);
  mo.attitude = [=](double tt) {
    const double g = std::min(1.0, speed(tt) / 3.0);  // the body sways only while driving
    return quatFromEuler(yaw(tt), g * pw(tt), g * rw(tt));
  };
  mo.accel_n = [=](double tt) {
    const double y = yaw(tt), v = speed(tt), w = yawRate(tt);
    const V fwd(std::cos(y), std::sin(y), 0), left(-std::sin(y), std::cos(y), 0);
    return V(accel(tt) * fwd + v * w * left);
  };
  if (m.vibration) {
    const double f = 20 + 40 * u(rng), amp = 0.5 + 2.5 * u(rng), v_max = 3 * a * 2;
    mo.vibration_b = [=](double tt) -> V {
      const double k = amp * (0.05 + 0.95 * std::min(1.0, speed(tt) / v_max));
      const double ph = 2 * kPi<double> * f * tt;
      return V(k * std::sin(ph), 0.6 * k * std::sin(ph + 1.0), 0.8 * k * std::sin(ph + 2.0));
    };
  }
  return mo;
}

// A pendulum (0.4-1 m) swinging 30-60 deg at its own frequency, the yaw wandering slowly.
Motion swingMotion(std::mt19937& rng, double rest, double yaw0) {
  std::uniform_real_distribution<double> u(0, 1);
  Motion mo;
  mo.vibration_b = [](double) -> V { return V::Zero(); };
  const double len = 0.4 + 0.6 * u(rng), amp = deg2rad(30 + 30 * u(rng));
  const double f = std::sqrt(kStandardGravity<double> / len) / (2 * kPi<double>);
  const auto yaw = wander(rng, deg2rad(90), 0.02, 0.1);
  mo.attitude = [=](double t) {
    const double g = smoothStep(t, rest, 3.0);
    const double th = g * amp * std::sin(2 * kPi<double> * f * (t - rest));
    return quatFromEuler(yaw0 + g * yaw(t), 0.0, th);
  };
  mo.accel_n = leverAcceleration(mo.attitude, V(0, 0, len), [](double) { return V::Zero(); });
  return mo;
}

// At rest on a table: one attitude, a few degrees off level.
Motion restMotion(std::mt19937& rng, double yaw0) {
  std::uniform_real_distribution<double> u(0, 1);
  Motion mo;
  const double pitch = deg2rad(-3 + 6 * u(rng)), roll = deg2rad(-3 + 6 * u(rng));
  const Q q = quatFromEuler(yaw0, pitch, roll);
  mo.attitude = [q](double) { return q; };
  mo.accel_n = [](double) { return V::Zero(); };
  mo.vibration_b = [](double) -> V { return V::Zero(); };
  return mo;
}

Motion makeMotion(const ZooMember& m, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  const double rest = 2.0 + 3.0 * u(rng);  // every motion starts at rest for 2-5 s
  const double yaw0 = 2 * kPi<double> * u(rng);
  if (m.motion == "handheld-slow" || m.motion == "handheld-fast" || m.motion == "breaks" ||
      m.motion == "fast-rotation" || m.motion == "fast-rotation-breaks")
    return handheldMotion(m, rng, rest, yaw0);
  if (m.motion == "slow-turn") return slowTurnMotion(rng, rest, yaw0);
  if (m.motion == "vehicle") return vehicleMotion(m, rng, rest, yaw0);
  if (m.motion == "swing") return swingMotion(rng, rest, yaw0);
  if (m.motion == "rest") return restMotion(rng, yaw0);
  throw std::invalid_argument("zoo: unknown motion '" + m.motion + "'");
}

const char* kMotions[] = {"handheld-slow", "handheld-fast", "breaks",        "slow-turn",
                          "vehicle",       "swing",         "handheld-slow", "breaks"};
const double kRates[] = {50, 100, 104, 125, 200, 208, 250, 286, 400, 500, 833, 1000};
struct Unit {
  const char* name;
  double per_uT;  // 0: normalised by the field
};
const Unit kUnits[] = {{"uT", 1},  {"nT", 1000}, {"G", 0.01},
                       {"mG", 10}, {"norm", 0},  {"counts", 1 / 0.15}};

}  // namespace

namespace {
// Members kRandomMembers + 1 ... : consumer-grade gyros under fast rotation, each with gyro scale
// errors of 0.5-2 % per axis, axis misalignments of 0.5-1 deg and its magnetometer sampled 1-3 ms
// before or after its gyro: the errors of fast motion that the heading must be corrected for.
ZooMember consumerMember(unsigned seed, int index) {
  ZooMember m;
  m.index = index;
  m.seed = seed * 7919u + static_cast<unsigned>(index) * 104729u + 17u;
  std::mt19937 rng(m.seed);
  std::uniform_real_distribution<double> u(0, 1);
  m.motion = index % 2 ? "fast-rotation" : "fast-rotation-breaks";
  const double rates[] = {100, 200, 286, 400};
  m.rate_hz = rates[static_cast<int>(4 * u(rng)) % 4];
  m.duration_s = 90;
  m.field.magnitude_uT = 25 + 35 * u(rng);
  m.field.dip_deg = 20 + 50 * u(rng);
  m.mag_per_uT = 1;
  m.gyr_noise_dps = logUniform(rng, 0.005, 0.015);
  m.acc_noise = logUniform(rng, 100e-6, 300e-6) * kStandardGravity<double>;
  m.mag_noise_uT = logUniform(rng, 0.03, 0.2);
  for (int k = 0; k < 3; ++k) m.gyr_bias_dps(k) = -0.5 + u(rng);
  m.gyr_scale_error = 0.02;
  m.gyr_scale_floor = 0.005;
  m.gyr_misalignment_deg = 1.0;
  m.gyr_misalignment_floor_deg = 0.5;
  m.mag_skew_s = (1e-3 + 2e-3 * u(rng)) * (u(rng) < 0.5 ? -1 : 1);
  m.acc_scale_error = 0.005 * u(rng);
  m.acc_offset = 0.03 * u(rng);
  m.mag_soft_iron = 0.01 * u(rng);
  m.mag_hard_iron = 0.005 * u(rng);
  m.gyr_range_dps = 2000;
  char name[96];
  std::snprintf(name, sizeof(name), "%02d_%s_%.0fhz_consumer", m.index, m.motion.c_str(),
                m.rate_hz);
  m.name = name;
  return m;
}
}  // namespace

std::vector<ZooMember> zooMembers(unsigned seed, int count) {
  std::vector<ZooMember> out;
  for (int i = kRandomZooMembers; i < count; ++i) out.push_back(consumerMember(seed, i + 1));
  if (count > kRandomZooMembers) count = kRandomZooMembers;
  std::vector<ZooMember> consumer = std::move(out);
  out.clear();
  for (int i = 0; i < count; ++i) {
    ZooMember m;
    m.index = i + 1;
    m.seed = seed * 7919u + static_cast<unsigned>(i) * 104729u;
    std::mt19937 rng(m.seed);
    std::uniform_real_distribution<double> u(0, 1);
    m.motion = kMotions[i % 8];
    m.rate_hz = kRates[static_cast<int>(12 * u(rng)) % 12];
    m.duration_s = 90;
    m.jitter = u(rng) < 0.3 ? 0.1 : 0.0;
    m.gaps = u(rng) < 0.2 ? 3 : 0;
    const Unit& unit = kUnits[static_cast<int>(6 * u(rng)) % 6];
    m.mag_unit = unit.name;
    m.field.magnitude_uT = 20 + 45 * u(rng);
    const double dip = 75 * u(rng);
    m.field.dip_deg = dip * (u(rng) < 0.25 ? -1 : 1);
    m.field.declination_deg = 0;  // the reference's north is magnetic north
    m.mag_per_uT = unit.per_uT > 0 ? unit.per_uT : 1.0 / m.field.magnitude_uT;
    m.gyr_noise_dps = logUniform(rng, 0.003, 0.03);
    m.acc_noise = logUniform(rng, 60e-6, 400e-6) * kStandardGravity<double>;
    m.mag_noise_uT = logUniform(rng, 0.01, 0.3);
    for (int k = 0; k < 3; ++k) m.gyr_bias_dps(k) = -1 + 2 * u(rng);
    m.bias_drift_dps = u(rng) < 0.5 ? logUniform(rng, 1e-4, 3e-3) : 0.0;
    m.bias_transient_dps = u(rng) < 0.3 ? 0.2 + 0.5 * u(rng) : 0.0;
    m.gyr_scale_error = 0.005 * u(rng);
    m.gyr_misalignment_deg = 0.3 * u(rng);
    m.acc_scale_error = 0.01 * u(rng);
    m.acc_offset = 0.05 * u(rng);
    m.mag_soft_iron = 0.01 * u(rng);
    m.mag_hard_iron = 0.005 * u(rng);
    const double ranges[] = {250, 500, 1000, 2000};
    m.gyr_range_dps = ranges[static_cast<int>(4 * u(rng)) % 4];
    const double r = u(rng);
    m.magnet_beside = r < 0.25;
    m.magnet_attached = r >= 0.25 && r < 0.45;
    m.corrupt_start = u(rng) < 0.2;
    m.vibration = m.motion == "vehicle" && u(rng) < 0.7;
    m.sustained_acceleration = m.motion == "vehicle";
    char name[96];
    std::snprintf(name, sizeof(name), "%02d_%s_%.0fhz_%s", m.index, m.motion.c_str(), m.rate_hz,
                  m.mag_unit.c_str());
    m.name = name;
    out.push_back(m);
  }
  out.insert(out.end(), consumer.begin(), consumer.end());
  return out;
}

namespace {

/// A member's fixed sensor errors: gyro scale and misalignment, accelerometer scale and offset,
/// soft and hard iron.
struct SensorErrors {
  Mat3<double> Mg, Ma, soft;
  V oa, hard;
};

SensorErrors drawSensorErrors(const ZooMember& m, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  auto smallMatrix = [&](double scale) {
    Mat3<double> e;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) e(i, j) = scale * (2 * u(rng) - 1);
    return e;
  };
  SensorErrors e;
  e.Mg = Mat3<double>::Identity();
  if (m.gyr_scale_floor > 0) {
    // Errors of a size between the floor and the maximum, of either sign.
    const auto sized = [&](double lo, double hi) {
      const double size = lo + (hi - lo) * u(rng);
      return u(rng) < 0.5 ? -size : size;
    };
    for (int i = 0; i < 3; ++i) e.Mg(i, i) += sized(m.gyr_scale_floor, m.gyr_scale_error);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        if (i != j)
          e.Mg(i, j) +=
              sized(deg2rad(m.gyr_misalignment_floor_deg), deg2rad(m.gyr_misalignment_deg));
  } else {
    for (int i = 0; i < 3; ++i) e.Mg(i, i) += m.gyr_scale_error * (2 * u(rng) - 1);
    e.Mg += smallMatrix(deg2rad(m.gyr_misalignment_deg));
  }
  e.Ma = Mat3<double>::Identity();
  for (int i = 0; i < 3; ++i) e.Ma(i, i) += m.acc_scale_error * (2 * u(rng) - 1);
  e.oa = m.acc_offset * (2 * detail::draw3(u, rng).array() - 1).matrix();
  e.soft = smallMatrix(m.mag_soft_iron);
  e.soft = Mat3<double>::Identity() + 0.5 * (e.soft + e.soft.transpose());
  e.hard =
      m.mag_hard_iron * m.field.magnitude_uT * (2 * detail::draw3(u, rng).array() - 1).matrix();
  return e;
}

/// Disturbance windows. A magnet beside the path is passed several times: each pass a bump of
/// 10-40 uT lasting 0.5-2 s, from its own direction; an attached magnet adds a constant 5-50 uT
/// in the sensor frame for 10-30 s. Gaps: spans of rows dropped, 0.2-1 s each, during the motion.
struct Disturbances {
  struct Pass {
    double t, width;
    V field;
  };
  double magnet_t0 = 0, magnet_len = 0;
  V magnet;
  std::vector<Pass> passes;
  std::vector<std::pair<double, double>> gaps;
  /// The Earth's field h_n [uT, NED] with the magnet beside the path at t.
  V withMagnetBeside(double t, const V& h_n) const {
    V h = h_n;
    for (const auto& p : passes) {
      const double x = (t - p.t) / (0.5 * p.width);
      if (std::fabs(x) < 4) h += std::exp(-0.5 * x * x) * p.field;
    }
    return h;
  }
  /// The attached magnet's share at t, 0..1.
  double attached(double t) const {
    return smoothStep(t, magnet_t0, 0.5) * (1 - smoothStep(t, magnet_t0 + magnet_len, 0.5));
  }
  bool dropped(double t) const {
    bool d = false;
    for (const auto& gp : gaps) d = d || (t >= gp.first && t < gp.second);
    return d;
  }
};

// n01 is the caller's: a normal distribution keeps the second value of each pair it draws.
Disturbances drawDisturbances(const ZooMember& m, std::mt19937& rng,
                              std::normal_distribution<double>& n01) {
  std::uniform_real_distribution<double> u(0, 1);
  Disturbances d;
  d.magnet_t0 = 20 + 30 * u(rng);
  d.magnet_len = 10 + 20 * u(rng);
  const double magnet_uT = 5 + 45 * u(rng);
  d.magnet = detail::draw3(n01, rng).normalized() * magnet_uT;
  for (double t = d.magnet_t0; t < d.magnet_t0 + d.magnet_len; t += 2 + 4 * u(rng)) {
    const double width = 0.5 + 1.5 * u(rng);
    const double bump_uT = 10 + 30 * u(rng);
    d.passes.push_back({t, width, detail::draw3(n01, rng).normalized() * bump_uT});
  }
  for (int k = 0; k < m.gaps; ++k) {
    const double t0 = 15 + (m.duration_s - 25) * u(rng);
    d.gaps.push_back({t0, t0 + 0.2 + 0.8 * u(rng)});
  }
  return d;
}

double quantise(double v, double lsb) {
  return std::round(v / lsb) * lsb;
}

}  // namespace

std::vector<ZooRow> simulateZooMember(const ZooMember& m) {
  std::mt19937 rng(m.seed ^ 0x9e3779b9u);
  std::normal_distribution<double> n01(0, 1);
  const Motion mo = makeMotion(m, rng);
  const V g_n(0, 0, kStandardGravity<double>);
  const V h_n = m.field.ned();
  const SensorErrors e = drawSensorErrors(m, rng);
  const double dt = 1.0 / m.rate_hz;
  const double sg = deg2rad(m.gyr_noise_dps) * std::sqrt(m.rate_hz);
  const double sa = m.acc_noise * std::sqrt(m.rate_hz);
  const double sm = m.mag_noise_uT * std::sqrt(m.rate_hz);
  const double range = deg2rad(m.gyr_range_dps);
  const ZooLsb lsb = zooLsb(m);
  const double gyr_lsb = lsb.gyr, acc_lsb = lsb.acc, mag_lsb = lsb.mag_uT;
  const Disturbances d = drawDisturbances(m, rng, n01);
  const long n = static_cast<long>(m.duration_s * m.rate_hz);
  std::vector<ZooRow> out;
  out.reserve(static_cast<size_t>(n));
  V walk = V::Zero();
  double t_prev = -dt;
  Q q_prev = mo.attitude(t_prev);
  for (long k = 0; k < n; ++k) {
    double t = static_cast<double>(k) * dt;
    if (m.jitter > 0 && k > 0) t += m.jitter * dt * std::max(-3.0, std::min(3.0, n01(rng)));
    if (t <= t_prev) t = t_prev + 0.1 * dt;
    const bool dropped = d.dropped(t);
    const Q q = mo.attitude(t);
    const double step = t - t_prev;
    if (m.bias_drift_dps > 0)
      walk += deg2rad(m.bias_drift_dps) * std::sqrt(step) * detail::draw3(n01, rng);
    const V w_true = (q_prev.conjugate() * q).log() / step;
    q_prev = q;
    t_prev = t;
    if (dropped) continue;  // the row is lost (the next one's gyro covers its own period only)
    ZooRow r;
    r.t = t;
    r.q_nb = q;
    r.movement = t >= kZooScoreStart ? 1 : 0;
    const V bias = deg2rad(1.0) * m.gyr_bias_dps +
                   deg2rad(m.bias_transient_dps) * std::exp(-t / 30.0) * V(1, -0.5, 0.7) + walk;
    V gyr = e.Mg * w_true + bias + sg * detail::draw3(n01, rng);
    for (int i = 0; i < 3; ++i)
      gyr(i) = std::max(-range, std::min(range, quantise(gyr(i), gyr_lsb)));
    const Q q_bn = q.conjugate();
    const V f_b = q_bn.rotate(V(mo.accel_n(t) - g_n)) + mo.vibration_b(t);
    V acc = e.Ma * f_b + e.oa + sa * detail::draw3(n01, rng);
    for (int i = 0; i < 3; ++i) acc(i) = quantise(acc(i), acc_lsb);
    const V h = m.magnet_beside ? d.withMagnetBeside(t, h_n) : h_n;
    // A magnetometer sampled mag_skew_s before (positive) or after its gyro sees the attitude of
    // that time.
    const Q q_bn_mag = m.mag_skew_s != 0 ? mo.attitude(t - m.mag_skew_s).conjugate() : q_bn;
    V mb = e.soft * q_bn_mag.rotate(h) + e.hard;
    if (m.magnet_attached) mb += d.attached(t) * d.magnet;
    mb += sm * detail::draw3(n01, rng);
    for (int i = 0; i < 3; ++i) mb(i) = quantise(mb(i), mag_lsb);
    r.gyr = gyr;
    r.acc = acc;
    r.mag = mb * m.mag_per_uT;
    if (m.corrupt_start && out.size() < 2) {
      r.acc = V(30, -20, 5);
      r.gyr = V(0, 0, 0);
    }
    out.push_back(r);
  }
  return out;
}

ZooLsb zooLsb(const ZooMember& m) {
  ZooLsb l;
  l.gyr = deg2rad(m.gyr_range_dps) / 32768.0;
  l.acc = 32 * kStandardGravity<double> / 65536.0;
  l.mag_uT = 0.15;
  return l;
}

ZooMember atRest(const ZooMember& m, double duration_s) {
  ZooMember r = m;
  r.name = m.name + "_rest";
  r.motion = "rest";
  r.duration_s = duration_s;
  r.jitter = 0;
  r.gaps = 0;
  r.magnet_beside = r.magnet_attached = false;
  r.corrupt_start = false;
  r.vibration = r.sustained_acceleration = false;
  r.bias_transient_dps = 0;
  r.mag_skew_s = 0;
  return r;
}

int writeZoo(const std::string& dir, unsigned seed, int count) {
  namespace fs = std::filesystem;
  fs::create_directories(dir);
  const auto members = zooMembers(seed, count);
  {
    io::CsvWriter w((fs::path(dir) / "zoo.csv").string());
    w.writeHeader({"trial",
                   "motion",
                   "rate_hz",
                   "jitter",
                   "gaps",
                   "mag_unit",
                   "field_uT",
                   "dip_deg",
                   "gyr_noise_dps",
                   "acc_noise",
                   "mag_noise_uT",
                   "bias_drift_dps",
                   "bias_transient_dps",
                   "gyr_range_dps",
                   "magnet_beside",
                   "magnet_attached",
                   "corrupt_start",
                   "vibration",
                   "sustained_acceleration",
                   "groups"});
    for (const auto& m : members) {
      w.field(m.name);
      w.field(m.motion);
      w.field(m.rate_hz, 6);
      w.field(m.jitter, 3);
      w.field(static_cast<long>(m.gaps));
      w.field(m.mag_unit);
      w.field(m.field.magnitude_uT, 4);
      w.field(m.field.dip_deg, 4);
      w.field(m.gyr_noise_dps, 4);
      w.field(m.acc_noise, 4);
      w.field(m.mag_noise_uT, 4);
      w.field(m.bias_drift_dps, 4);
      w.field(m.bias_transient_dps, 4);
      w.field(m.gyr_range_dps, 6);
      w.field(static_cast<long>(m.magnet_beside));
      w.field(static_cast<long>(m.magnet_attached));
      w.field(static_cast<long>(m.corrupt_start));
      w.field(static_cast<long>(m.vibration));
      w.field(static_cast<long>(m.sustained_acceleration));
      std::string groups = m.motion;
      if (m.magnet_beside || m.magnet_attached) groups += "|magnet";
      if (m.gaps || m.jitter > 0) groups += "|timing";
      if (m.corrupt_start) groups += "|corrupt_start";
      w.field(groups);
      w.endRow();
    }
    w.close();
  }
  for (const auto& m : members) {
    const auto rows = simulateZooMember(m);
    io::ReferenceCsvWriter w((fs::path(dir) / (m.name + ".csv.gz")).string(), {9, 10});
    for (const auto& r : rows) w.row(r.t, r.gyr, r.acc, r.mag, r.q_nb, r.movement);
    w.close();
  }
  return static_cast<int>(members.size());
}

}  // namespace azimuth::sim
