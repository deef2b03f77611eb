#include "azimuth/run/any_filter.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <stdexcept>

#include "azimuth/core/filters.hpp"

namespace azimuth::run {

namespace {

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof(b), "%g", v);
  return b;
}

// The host-side description of one entry of a filter's parameter table.
template <typename P>
ParamDescription describe(const azimuth::ParamInfo<P>& e) {
  ParamDescription i;
  i.name = e.name;
  i.unit = e.unit;
  i.default_value = e.get(P{});
  i.min = e.min;
  i.max = e.max;
  i.zero_is_off = e.zero_is_off;
  i.is_switch = e.kind == ParamKind::kSwitch;
  i.advanced = e.advanced;
  i.help = e.help;
  return i;
}

template <typename F>
std::vector<ParamDescription> paramInfos() {
  using P = typename F::Params;
  std::vector<ParamDescription> out;
  for (const auto& e : P::table()) out.push_back(describe(e));
  return out;
}

template <typename F>
class Adapter final : public AnyFilter {
 public:
  Adapter(std::string name, const typename F::Params& p, bool offline)
      : name_(std::move(name)), f_(p), offline_(offline) {}
  std::uint32_t update(const Vec3<double>& g, const Vec3<double>& a, const Vec3<double>& m,
                       double dt) override {
    return f_.update(g, a, m, dt);
  }
  Quaternion<double> quaternion() const override { return f_.quaternion(); }
  Vec3<double> gyroBias() const override {
    if constexpr (std::is_same_v<F, Qkf<double>>) return f_.bias();
    if constexpr (std::is_same_v<F, Mahony<double>>) return -f_.state().integral;
    return AnyFilter::gyroBias();
  }
  Innovations innovations() const override {
    Innovations n;
    if constexpr (std::is_same_v<F, Qkf<double>>) {
      const auto& d = f_.diagnostics();
      n.tilt_updates = d.tilt_updates;
      n.heading_updates = d.heading_updates;
      if (d.tilt_updates > 0) n.tilt_nis = d.tilt_nis_mean;
      if (d.heading_updates > 0) n.heading_nis = d.heading_nis_mean;
    }
    return n;
  }
  Uncertainty uncertainty() const override {
    Uncertainty u;
    if constexpr (std::is_same_v<F, Qkf<double>>) {
      u.tilt = f_.tiltSigma();
      u.heading = f_.headingSigma();
      u.bias = f_.biasSigma();
    }
    return u;
  }
  Vec3<double> hardIron() const override {
    if constexpr (std::is_same_v<F, Qkf<double>>)
      return f_.state().hard_iron.in_use ? f_.state().hard_iron.offset_b : Vec3<double>::Zero();
    return AnyFilter::hardIron();
  }
  bool offline() const override { return offline_; }
  const parts::SampleClock<double>::State* sampleClock() const override {
    if constexpr (std::is_same_v<F, Qkf<double>>) return &f_.state().clock;
    return nullptr;
  }
  void reset() override { f_.reset(); }
  std::string name() const override { return name_; }
  std::map<std::string, double> parameters() const override {
    std::map<std::string, double> out;
    for (const auto& e : F::Params::table()) out[e.name] = e.get(f_.params());
    return out;
  }

 private:
  std::string name_;
  F f_;
  bool offline_;
};

struct Entry {
  std::string name, description;
  bool offline;
  std::function<std::vector<ParamDescription>()> infos;
  std::function<std::unique_ptr<AnyFilter>(const std::map<std::string, double>&)> make;
};

template <typename F>
Entry entry(const std::string& name, const std::string& description, bool offline = false) {
  using P = typename F::Params;
  return {name, description, offline, &paramInfos<F>,
          [name,
           offline](const std::map<std::string, double>& overrides) -> std::unique_ptr<AnyFilter> {
            P p;
            for (const auto& [key, value] : overrides) {
              const ParamCheck c = setParam(p, key.c_str(), value);
              if (c.error == ParamError::kUnknownName) {
                std::string known;
                for (const auto& e : P::table())
                  known += (known.empty() ? "" : ", ") + std::string(e.name);
                throw std::invalid_argument("filter '" + name + "' has no parameter '" + key +
                                            "' (parameters: " + known + ")");
              }
              if (!c.ok())
                throw std::invalid_argument(
                    "filter '" + name + "': " +
                    rangeMessage(describe(P::table()[static_cast<std::size_t>(c.index)]), value));
            }
            return std::make_unique<Adapter<F>>(name, p, offline);
          }};
}

const std::vector<Entry>& registry() {
  static const std::vector<Entry> r = {
      entry<Qkf<double>>(
          "qkf",
          "Azimuth's default: error-state quaternion Kalman filter of attitude and gyro bias, with "
          "rest, acceleration, magnetic-disturbance and hard-iron handling"),
      entry<Qkf<double>>("qkf-offline",
                         "qkf smoothed over the whole recording (Rauch-Tung-Striebel on its error "
                         "state, decisions with hindsight): fuse --offline",
                         true),
      entry<PaperQkf<double>>("qkf-paper",
                              "the paper's linear quaternion Kalman filter (eqs. 18-30)"),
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

std::string rangeMessage(const ParamDescription& p, double value) {
  std::string allowed;
  if (!std::isfinite(value))
    allowed = "a finite number";
  else if (p.is_switch)
    allowed = "0 (off) or 1 (on)";
  else
    allowed = "in [" + num(p.min) + ", " + num(p.max) + "] " + p.unit +
              (p.zero_is_off ? ", or 0 (off)" : "");
  return "parameter '" + p.name + "' must be " + allowed + " (got " + num(value) + "; " + p.help +
         ")";
}

std::vector<FilterInfo> availableFilters() {
  std::vector<FilterInfo> out;
  for (const auto& e : registry()) out.push_back({e.name, e.description, e.infos(), e.offline});
  return out;
}

FilterInfo filterInfo(const std::string& name) {
  for (const auto& e : registry())
    if (e.name == name) return {e.name, e.description, e.infos(), e.offline};
  std::string known;
  for (const auto& e : registry()) known += (known.empty() ? "" : ", ") + e.name;
  throw std::invalid_argument("unknown filter '" + name + "' (available: " + known + ")");
}

std::unique_ptr<AnyFilter> makeFilter(const std::string& name,
                                      const std::map<std::string, double>& overrides) {
  for (const auto& e : registry())
    if (e.name == name) return e.make(overrides);
  filterInfo(name);  // throws, naming the filters there are
  return nullptr;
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
    if (out.count(key)) throw std::invalid_argument("parameter '" + key + "' given twice");
    out[key] = v;
  }
  return out;
}

}  // namespace azimuth::run
