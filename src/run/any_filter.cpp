#include "azimuth/run/any_filter.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <stdexcept>

#include "azimuth/core/filters.hpp"

namespace azimuth::run {

namespace {

// A parameter of a filter: its documentation, how to read it from and write it into Params.
template <typename P>
struct Binding {
  ParamInfo info;
  std::function<double(const P&)> get;
  std::function<void(P&, double)> set;
};

template <typename P>
Binding<P> bind(const std::string& name, const std::string& help, double P::*field) {
  return {{name, 0.0, help},
          [field](const P& p) { return p.*field; },
          [field](P& p, double v) { p.*field = v; }};
}
template <typename P>
Binding<P> bindDeg(const std::string& name, const std::string& help, double P::*field) {
  return {{name, 0.0, help},
          [field](const P& p) { return rad2deg(p.*field); },
          [field](P& p, double v) { p.*field = deg2rad(v); }};
}
template <typename P>
Binding<P> bindPropagation(Propagation P::*field) {
  return {{"first_order", 0.0, "1: first-order prediction of eq. 24; 0: exact exponential [-]"},
          [field](const P& p) { return p.*field == Propagation::kFirstOrder ? 1.0 : 0.0; },
          [field](P& p, double v) {
            p.*field = v != 0 ? Propagation::kFirstOrder : Propagation::kExponential;
          }};
}

// Values a parameter may take: finite always; a declination or a switch any finite value; a
// time constant or a noise (unless its help says 0 = off) positive; anything else non-negative.
void checkDomain(const std::string& filter, const ParamInfo& info, double v) {
  const std::string& n = info.name;
  const bool off_allowed = info.help.find("0 = off") != std::string::npos;
  const bool any = n == "declination_deg" || n == "first_order" ||
                   info.help.find("(1 on, 0 off)") != std::string::npos;
  const bool positive =
      !off_allowed && (n.find("tau") != std::string::npos || n.find("noise") != std::string::npos);
  std::string why;
  if (!std::isfinite(v))
    why = "a finite number";
  else if (!any && positive && !(v > 0))
    why = "> 0";
  else if (!any && !(v >= 0))
    why = ">= 0";
  if (!why.empty())
    throw std::invalid_argument("filter '" + filter + "': parameter '" + n + "' must be " + why +
                                " (got " + std::to_string(v) + "; " + info.help + ")");
}

// The parameters each filter exposes, in SI units unless the name says otherwise.
template <typename F>
std::vector<Binding<typename F::Params>> bindings();

template <>
std::vector<Binding<QkfParams<double>>> bindings<Qkf<double>>() {
  using P = QkfParams<double>;
  return {
      bind<P>("gyr_noise", "gyro white noise per sample, sigma_g of eq. 26 [rad/s]", &P::gyr_noise),
      bind<P>("acc_noise", "accelerometer noise per sample and axis [m/s^2]", &P::acc_noise),
      bind<P>("mag_noise", "magnetometer noise per sample and axis [uT]", &P::mag_noise),
      bindDeg<P>("declination_deg", "magnetic declination, east positive [deg]", &P::declination),
      bindPropagation<P>(&P::propagation)};
}
template <typename P>
Binding<P> bindFlag(const std::string& name, const std::string& help, bool P::*field) {
  return {{name, 0.0, help + " (1 on, 0 off)"},
          [field](const P& p) { return p.*field ? 1.0 : 0.0; },
          [field](P& p, double v) { p.*field = v != 0; }};
}

template <>
std::vector<Binding<AdaptiveQkfParams<double>>> bindings<AdaptiveQkf<double>>() {
  using P = AdaptiveQkfParams<double>;
  return {
      bindDeg<P>("gyr_noise_density_deg", "gyro noise density [deg/s/sqrt(Hz)]",
                 &P::gyr_noise_density),
      bind<P>("gyr_rate_noise", "growth of the gyro noise density with |w| [1/sqrt(Hz)] (0 = off)",
              &P::gyr_rate_noise),
      bind<P>("tau_acc", "time constant of the tilt correction [s]", &P::tau_acc),
      bind<P>("tau_mag", "time constant of the heading correction [s]", &P::tau_mag),
      bindDeg<P>("declination_deg", "magnetic declination, east positive [deg]", &P::declination),
      bindFlag<P>("estimate_bias", "gyro-bias state", &P::estimate_bias),
      bindDeg<P>("bias_sigma_init_deg", "initial gyro-bias uncertainty [deg/s]",
                 &P::bias_sigma_init),
      bindDeg<P>("bias_random_walk_deg", "gyro-bias random walk [deg/s/sqrt(s)]",
                 &P::bias_random_walk),
      bindFlag<P>("bias_from_tilt", "learn the bias from tilt corrections during motion",
                  &P::bias_from_tilt),
      bind<P>("bias_motion_tau", "integral action of the tilt correction on the bias [s] (0 = off)",
              &P::bias_motion_tau),
      bindFlag<P>("rest_detection", "bias measurement at detected rest", &P::rest_detection),
      bindDeg<P>("rest_gyr_threshold_deg", "rest: low-passed rate below [deg/s]",
                 &P::rest_gyr_threshold),
      bind<P>("rest_acc_threshold", "rest: |acc - low-passed acc| below [m/s^2]",
              &P::rest_acc_threshold),
      bind<P>("rest_min_time", "rest: for at least [s]", &P::rest_min_time),
      bind<P>("acc_lowpass_tau", "low-pass of the navigation-frame specific force [s] (0 = off)",
              &P::acc_lowpass_tau),
      bindFlag<P>("acc_adaptation", "down-weight tilt updates from |acc|-g and the innovation",
                  &P::acc_adaptation),
      bind<P>("acc_norm_scale", "|acc| - g at which R_tilt doubles [m/s^2]", &P::acc_norm_scale),
      bindDeg<P>("tilt_innovation_scale_deg", "tilt innovation at which R_tilt doubles [deg]",
                 &P::tilt_innovation_scale),
      bindFlag<P>("acc_hold", "hold the tilt update during sustained acceleration", &P::acc_hold),
      bind<P>("acc_hold_tau", "low-pass of the tilt correction rate and |w| [s]", &P::acc_hold_tau),
      bindDeg<P>("acc_hold_rate_deg", "tilt correction rate that holds [deg/s] ...",
                 &P::acc_hold_rate),
      bind<P>("acc_hold_rate_fraction", "... plus this fraction of |w| [-]",
              &P::acc_hold_rate_fraction),
      bindDeg<P>("acc_release_deg", "the hold ends when the tilt innovation is below [deg]",
                 &P::acc_release),
      bind<P>("acc_hold_min_time", "shortest hold [s]", &P::acc_hold_min_time),
      bind<P>("acc_hold_max_time", "longest hold [s]", &P::acc_hold_max_time),
      bindFlag<P>("mag_rejection", "reject the magnetometer when the field's norm or dip changes",
                  &P::mag_rejection),
      bind<P>("mag_norm_threshold", "relative departure of |m| that rejects [-]",
              &P::mag_norm_threshold),
      bindDeg<P>("mag_dip_threshold_deg", "departure of the dip that rejects [deg]",
                 &P::mag_dip_threshold),
      bind<P>("mag_new_field_time", "a steady new field is accepted after [s] of turning",
              &P::mag_new_field_time),
      bind<P>("mag_reject_max_time", "longest rejection before re-learning the field [s]",
              &P::mag_reject_max_time),
      bindDeg<P>("mag_innovation_gate_deg",
                 "low-passed heading innovations beyond this reject [deg]",
                 &P::mag_innovation_gate),
      bind<P>("mag_noise",
              "magnetometer noise per sample and axis, robust heading weight [uT] (0 = off)",
              &P::mag_noise),
      bind<P>("mag_clean_time", "after a disturbance the field must be clean this long [s]",
              &P::mag_clean_time),
      bindFlag<P>("hard_iron", "estimate and subtract a magnet attached to the sensor",
                  &P::hard_iron),
      bind<P>("hard_iron_tau", "memory of the hard-iron sphere fit [s]", &P::hard_iron_tau),
      bind<P>("hard_iron_max_sigma", "the fit is used when its offset sigma is below [uT]",
              &P::hard_iron_max_sigma),
      bind<P>("hard_iron_max_residual", "... and its residual below [uT]",
              &P::hard_iron_max_residual),
      bind<P>("mag_current_tau",
              "low-pass of the current norm and dip before the test [s] (0 = off)",
              &P::mag_current_tau),
  };
}

template <>
std::vector<Binding<EkfParams<double>>> bindings<Ekf<double>>() {
  using P = EkfParams<double>;
  return {
      bind<P>("gyr_noise", "gyro white noise per sample [rad/s]", &P::gyr_noise),
      bind<P>("acc_noise", "accelerometer noise per sample and axis [m/s^2]", &P::acc_noise),
      bind<P>("mag_noise", "magnetometer noise per sample and axis [uT]", &P::mag_noise),
      bindDeg<P>("declination_deg", "magnetic declination, east positive [deg]", &P::declination),
      bindPropagation<P>(&P::propagation)};
}
template <>
std::vector<Binding<ComplementaryParams<double>>> bindings<Complementary<double>>() {
  using P = ComplementaryParams<double>;
  return {
      bind<P>("tau_acc", "time constant of the tilt correction [s]", &P::tau_acc),
      bind<P>("tau_mag", "time constant of the heading correction [s]", &P::tau_mag),
      bindDeg<P>("declination_deg", "magnetic declination, east positive [deg]", &P::declination)};
}
template <>
std::vector<Binding<MadgwickParams<double>>> bindings<Madgwick<double>>() {
  using P = MadgwickParams<double>;
  return {
      bind<P>("beta", "gradient step gain [rad/s]", &P::beta),
      bindDeg<P>("declination_deg", "magnetic declination, east positive [deg]", &P::declination)};
}
template <>
std::vector<Binding<MahonyParams<double>>> bindings<Mahony<double>>() {
  using P = MahonyParams<double>;
  return {
      bind<P>("kp", "proportional gain [rad/s]", &P::kp),
      bind<P>("ki", "integral gain [rad/s^2]", &P::ki),
      bindDeg<P>("declination_deg", "magnetic declination, east positive [deg]", &P::declination)};
}

template <typename F>
std::vector<ParamInfo> paramInfos() {
  const typename F::Params defaults;
  std::vector<ParamInfo> out;
  for (const auto& b : bindings<F>()) {
    ParamInfo i = b.info;
    i.default_value = b.get(defaults);
    out.push_back(i);
  }
  return out;
}

template <typename F>
class Adapter final : public AnyFilter {
 public:
  Adapter(std::string name, const typename F::Params& p) : name_(std::move(name)), f_(p) {}
  std::uint32_t update(const Vec3<double>& g, const Vec3<double>& a, const Vec3<double>& m,
                       double dt) override {
    return f_.update(g, a, m, dt);
  }
  Quaternion<double> quaternion() const override { return f_.quaternion(); }
  Vec3<double> gyroBias() const override {
    if constexpr (std::is_same_v<F, AdaptiveQkf<double>>) return f_.bias();
    if constexpr (std::is_same_v<F, Mahony<double>>) return -f_.state().integral;
    return AnyFilter::gyroBias();
  }
  void reset() override { f_.reset(); }
  std::string name() const override { return name_; }
  std::map<std::string, double> parameters() const override {
    std::map<std::string, double> out;
    for (const auto& b : bindings<F>()) out[b.info.name] = b.get(f_.params());
    return out;
  }

 private:
  std::string name_;
  F f_;
};

struct Entry {
  std::string name, description;
  std::function<std::vector<ParamInfo>()> infos;
  std::function<std::unique_ptr<AnyFilter>(const std::map<std::string, double>&)> make;
};

template <typename F>
Entry entry(const std::string& name, const std::string& description) {
  return {name, description, &paramInfos<F>,
          [name](const std::map<std::string, double>& overrides) -> std::unique_ptr<AnyFilter> {
            typename F::Params p;
            auto b = bindings<F>();
            for (const auto& [key, value] : overrides) {
              auto it = std::find_if(b.begin(), b.end(),
                                     [&](const auto& x) { return x.info.name == key; });
              if (it == b.end()) {
                std::string known;
                for (const auto& x : b) known += (known.empty() ? "" : ", ") + x.info.name;
                throw std::invalid_argument("filter '" + name + "' has no parameter '" + key +
                                            "' (parameters: " + known + ")");
              }
              checkDomain(name, it->info, value);
              it->set(p, value);
            }
            return std::make_unique<Adapter<F>>(name, p);
          }};
}

const std::vector<Entry>& registry() {
  static const std::vector<Entry> r = {
      entry<AdaptiveQkf<double>>("qkf",
                                 "Azimuth's adaptive q-KF: gyro bias, rest, acceleration and "
                                 "magnetic disturbance handling (recommended)"),
      entry<Qkf<double>>("qkf-paper",
                         "the paper's plain linear quaternion Kalman filter (eqs. 18-30)"),
      entry<Ekf<double>>("ekf",
                         "quaternion EKF with acc + mag vector measurements (Sabatini 2006)"),
      entry<Complementary<double>>("cf",
                                   "complementary filter: gyro blended with acc + mag attitude"),
      entry<Madgwick<double>>("madgwick", "Madgwick gradient descent (field reference done right)"),
      entry<Mahony<double>>("mahony",
                            "Mahony nonlinear complementary filter (PI on vector errors)"),
  };
  return r;
}

}  // namespace

std::vector<FilterInfo> availableFilters() {
  std::vector<FilterInfo> out;
  for (const auto& e : registry()) out.push_back({e.name, e.description, e.infos()});
  return out;
}

std::unique_ptr<AnyFilter> makeFilter(const std::string& name,
                                      const std::map<std::string, double>& overrides) {
  for (const auto& e : registry())
    if (e.name == name) return e.make(overrides);
  std::string known;
  for (const auto& e : registry()) known += (known.empty() ? "" : ", ") + e.name;
  throw std::invalid_argument("unknown filter '" + name + "' (available: " + known + ")");
}

std::map<std::string, double> parseParamList(const std::vector<std::string>& items) {
  std::map<std::string, double> out;
  for (const auto& it : items) {
    const size_t eq = it.find('=');
    if (eq == std::string::npos || eq == 0)
      throw std::invalid_argument("parameter '" + it + "' is not of the form name=value");
    const std::string key = it.substr(0, eq), val = it.substr(eq + 1);
    char* end = nullptr;
    const double v = std::strtod(val.c_str(), &end);
    if (val.empty() || *end != '\0')
      throw std::invalid_argument("parameter '" + key + "': '" + val + "' is not a number");
    out[key] = v;
  }
  return out;
}

}  // namespace azimuth::run
