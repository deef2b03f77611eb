#include "azimuth/run/any_filter.hpp"

#include <cstdlib>
#include <functional>
#include <stdexcept>

#include "azimuth/core/qkf.hpp"

namespace azimuth::run {

namespace {

using Setter = std::function<void(double)>;

struct Binding {
  ParamInfo info;
  Setter set;
};

void applyOverrides(const std::string& filter, std::vector<Binding>& bindings,
                    const std::map<std::string, double>& overrides) {
  for (const auto& [key, value] : overrides) {
    bool found = false;
    for (auto& b : bindings) {
      if (b.info.name == key) {
        b.set(value);
        found = true;
      }
    }
    if (!found) {
      std::string known;
      for (const auto& b : bindings) known += (known.empty() ? "" : ", ") + b.info.name;
      throw std::invalid_argument("filter '" + filter + "' has no parameter '" + key +
                                  "' (parameters: " + known + ")");
    }
  }
}

// ---- q-KF ----
std::vector<Binding> qkfBindings(QkfParams<double>& p) {
  return {
      {{"gyr_noise", p.gyr_noise, "gyro white noise per sample, sigma_g of eq. 26 [rad/s]"},
       [&p](double v) { p.gyr_noise = v; }},
      {{"acc_noise", p.acc_noise, "accelerometer noise per sample and axis [m/s^2]"},
       [&p](double v) { p.acc_noise = v; }},
      {{"mag_noise", p.mag_noise, "magnetometer noise per sample and axis [uT]"},
       [&p](double v) { p.mag_noise = v; }},
      {{"declination_deg", rad2deg(p.declination), "magnetic declination, east positive [deg]"},
       [&p](double v) { p.declination = deg2rad(v); }},
      {{"first_order", p.propagation == Propagation::kFirstOrder ? 1.0 : 0.0,
        "1: first-order prediction of eq. 24; 0: exact exponential [-]"},
       [&p](double v) {
         p.propagation = v != 0 ? Propagation::kFirstOrder : Propagation::kExponential;
       }},
  };
}

class QkfFilter final : public AnyFilter {
 public:
  explicit QkfFilter(const QkfParams<double>& p) : f_(p) {}
  std::uint32_t update(const Vec3<double>& g, const Vec3<double>& a, const Vec3<double>& m,
                       double dt) override {
    return f_.update(g, a, m, dt);
  }
  Quaternion<double> quaternion() const override { return f_.quaternion(); }
  void reset() override { f_.reset(); }
  std::string name() const override { return "qkf"; }
  std::map<std::string, double> parameters() const override {
    QkfParams<double> p = f_.params();
    std::map<std::string, double> out;
    for (const auto& b : qkfBindings(p)) out[b.info.name] = b.info.default_value;
    return out;
  }

 private:
  Qkf<double> f_;
};

std::vector<ParamInfo> infos(const std::vector<Binding>& b) {
  std::vector<ParamInfo> out;
  for (const auto& x : b) out.push_back(x.info);
  return out;
}

}  // namespace

std::vector<FilterInfo> availableFilters() {
  QkfParams<double> qp;
  return {
      {"qkf", "the paper's linear quaternion Kalman filter (eqs. 18-30)", infos(qkfBindings(qp))},
  };
}

std::unique_ptr<AnyFilter> makeFilter(const std::string& name,
                                      const std::map<std::string, double>& overrides) {
  if (name == "qkf") {
    QkfParams<double> p;
    auto b = qkfBindings(p);
    applyOverrides(name, b, overrides);
    return std::make_unique<QkfFilter>(p);
  }
  std::string known;
  for (const auto& f : availableFilters()) known += (known.empty() ? "" : ", ") + f.name;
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
