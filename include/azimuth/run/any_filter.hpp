// Filters chosen by name at run time (host side). Each wraps a heap-free core filter in double
// precision behind one virtual interface, so the command line, tests and benchmarks can pick a
// filter by name. Parameters are set as name=value pairs in SI units (documented per filter).
#pragma once

#include <cmath>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "azimuth/core/math/euler.hpp"
#include "azimuth/core/parts/sample_clock.hpp"

namespace azimuth::run {

class AnyFilter {
 public:
  virtual ~AnyFilter() = default;
  /// One sample: gyr_b [rad/s], acc_b [m/s^2], mag_b [uT] (NaN = missing), dt [s].
  /// Returns StatusFlag bits.
  virtual std::uint32_t update(const Vec3<double>& gyr_b, const Vec3<double>& acc_b,
                               const Vec3<double>& mag_b, double dt) = 0;
  /// q_nb, NED navigation frame.
  virtual Quaternion<double> quaternion() const = 0;
  /// Estimated gyro bias b_b [rad/s]; NaN for filters that do not estimate one.
  virtual Vec3<double> gyroBias() const { return Vec3<double>::Constant(std::nan("")); }
  /// The filter's own sample clock (parts/sample_clock.hpp), for a filter that keeps one and
  /// flags its gaps itself (qkf); nullptr for the others, whose gaps the caller detects.
  virtual const parts::SampleClock<double>::State* sampleClock() const { return nullptr; }
  /// Mean normalised innovation squared per degree of freedom of the tilt and heading updates
  /// since the start, and their counts; NaN (count 0) for filters without them.
  struct Innovations {
    double tilt_nis = std::nan(""), heading_nis = std::nan("");
    long tilt_updates = 0, heading_updates = 0;
  };
  virtual Innovations innovations() const { return {}; }
  /// 1-sigma uncertainties: tilt, heading [rad], gyro bias [rad/s]; NaN for filters without.
  struct Uncertainty {
    double tilt = std::nan(""), heading = std::nan("");
    Vec3<double> bias = Vec3<double>::Constant(std::nan(""));
  };
  virtual Uncertainty uncertainty() const { return {}; }
  /// The hard-iron offset subtracted [input unit], zero while none is; NaN for filters without.
  virtual Vec3<double> hardIron() const { return Vec3<double>::Constant(std::nan("")); }
  /// The filter is smoothed over a whole recording (qkf-offline): fuse and eval give it the
  /// recording at once (run::Smoother) rather than a sample at a time.
  virtual bool offline() const { return false; }
  virtual void reset() = 0;
  virtual std::string name() const = 0;
  /// The parameters in effect, as name -> value (SI units).
  virtual std::map<std::string, double> parameters() const = 0;
};

/// One parameter, as the core's table describes it (include/azimuth/core/params.hpp).
struct ParamDescription {
  std::string name;
  std::string unit;  ///< of the value as typed
  double default_value = 0;
  double min = 0, max = 0;  ///< allowed range, inclusive
  bool zero_is_off = false;
  bool is_switch = false;  ///< 0 or 1
  bool advanced = false;   ///< not among the parameters a user would normally touch
  std::string help;        ///< one line
};

struct FilterInfo {
  std::string name;
  std::string description;
  std::vector<ParamDescription> params;
  bool offline = false;  ///< needs the whole recording (AnyFilter::offline)
};

/// The filters available by name.
std::vector<FilterInfo> availableFilters();
/// One filter's description; throws std::invalid_argument naming the filters for an unknown name.
FilterInfo filterInfo(const std::string& name);
/// "parameter 'x' must be in [a, b] unit (got v; help)".
std::string rangeMessage(const ParamDescription& p, double value);

/// Creates a filter by name with parameters overridden by `overrides` (name -> value).
/// Throws std::invalid_argument naming an unknown filter or parameter.
std::unique_ptr<AnyFilter> makeFilter(const std::string& name,
                                      const std::map<std::string, double>& overrides = {});

/// Parses "name=value" strings; throws std::invalid_argument on a malformed one.
std::map<std::string, double> parseParamList(const std::vector<std::string>& items);

}  // namespace azimuth::run
