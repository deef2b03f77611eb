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

#include "azimuth/core/euler.hpp"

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
  virtual void reset() = 0;
  virtual std::string name() const = 0;
  /// The parameters in effect, as name -> value (SI units).
  virtual std::map<std::string, double> parameters() const = 0;
};

struct ParamInfo {
  std::string name;
  double default_value;
  std::string help;  ///< meaning and unit
};

struct FilterInfo {
  std::string name;
  std::string description;
  std::vector<ParamInfo> params;
};

/// The filters available by name.
std::vector<FilterInfo> availableFilters();

/// Creates a filter by name with parameters overridden by `overrides` (name -> value).
/// Throws std::invalid_argument naming an unknown filter or parameter.
std::unique_ptr<AnyFilter> makeFilter(const std::string& name,
                                      const std::map<std::string, double>& overrides = {});

/// Parses "name=value" strings; throws std::invalid_argument on a malformed one.
std::map<std::string, double> parseParamList(const std::vector<std::string>& items);

}  // namespace azimuth::run
