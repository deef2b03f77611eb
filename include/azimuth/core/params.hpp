// Filter parameters, one source of truth (heap-free, exception-free). Each filter's Params struct
// has a table of ParamInfo entries: the name a user types, its unit, default (read from a
// default-constructed Params), allowed range and a one-line meaning. The command line, `azimuth
// filters`, the Python package and docs/parameters.md are generated from these tables, and
// validate() refuses a value outside its range by name, on the host and on a microcontroller.
//
// A parameter's value is given in the unit the table names (degrees where the name ends in _deg);
// set() converts it into the Params field (radians, SI).
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>

namespace azimuth {

enum class ParamKind : std::uint8_t {
  kReal,    ///< a real number in [min, max]
  kSwitch,  ///< 0 = off, 1 = on
};

/// Why a value was refused.
enum class ParamError : std::uint8_t {
  kOk = 0,
  kNotFinite,    ///< NaN or infinite
  kOutOfRange,   ///< outside [min, max] (and not 0 where 0 means off)
  kNotASwitch,   ///< a switch given something other than 0 or 1
  kUnknownName,  ///< no parameter of that name
};

template <typename P>
struct ParamInfo {
  const char* name;  ///< as typed: --param name=value
  const char* unit;  ///< unit of the value as typed ("-" for none)
  double min, max;   ///< allowed range of the typed value, inclusive
  bool zero_is_off;  ///< 0 is also allowed and switches the feature off
  ParamKind kind;
  bool advanced;     ///< not listed among the parameters a user would normally touch
  const char* help;  ///< one line: what it means
  double (*get)(const P&);
  void (*set)(P&, double);
  /// Checks the field as stored, in its own type against the range converted at compile time:
  /// what validateParams() runs, without double arithmetic (soft-float on a Cortex-M4F).
  ParamError (*check)(const P&);
};

struct ParamCheck {
  ParamError error = ParamError::kOk;
  int index = -1;  ///< the offending entry of the table, -1 when none
  bool ok() const { return error == ParamError::kOk; }
};

/// Checks one typed value against one entry.
template <typename P>
ParamError checkValue(const ParamInfo<P>& info, double v) {
  if (!std::isfinite(v)) return ParamError::kNotFinite;
  if (info.kind == ParamKind::kSwitch)
    return v == 0.0 || v == 1.0 ? ParamError::kOk : ParamError::kNotASwitch;
  if (info.zero_is_off && v == 0.0) return ParamError::kOk;
  return v >= info.min && v <= info.max ? ParamError::kOk : ParamError::kOutOfRange;
}

namespace param_detail {
/// A stored value against its range (in the stored unit and type).
template <typename S>
ParamError inRange(S v, S lo, S hi, bool zero_is_off) {
  if (!std::isfinite(v)) return ParamError::kNotFinite;
  if (zero_is_off && v == S(0)) return ParamError::kOk;
  return v >= lo && v <= hi ? ParamError::kOk : ParamError::kOutOfRange;
}
}  // namespace param_detail

/// Checks every parameter of p against its table: the first one out of range, or kOk.
template <typename P>
ParamCheck validateParams(const P& p) {
  const auto& t = P::table();
  for (std::size_t i = 0; i < t.size(); ++i) {
    const ParamError e = t[i].check(p);
    if (e != ParamError::kOk) return {e, static_cast<int>(i)};
  }
  return {};
}

/// Index of the entry named `name`, or -1.
template <typename P>
int findParam(const char* name) {
  const auto& t = P::table();
  for (std::size_t i = 0; i < t.size(); ++i) {
    const char* a = t[i].name;
    const char* b = name;
    while (*a && *a == *b) ++a, ++b;
    if (*a == '\0' && *b == '\0') return static_cast<int>(i);
  }
  return -1;
}

/// Sets the parameter named `name` to the typed value, after checking it; p is unchanged on error.
template <typename P>
ParamCheck setParam(P& p, const char* name, double value) {
  const int i = findParam<P>(name);
  if (i < 0) return {ParamError::kUnknownName, -1};
  const auto& info = P::table()[static_cast<std::size_t>(i)];
  const ParamError e = checkValue(info, value);
  if (e != ParamError::kOk) return {e, i};
  info.set(p, value);
  return {ParamError::kOk, i};
}

/// A fixed-size table: a plain array with size(), usable in constexpr context.
template <typename P, std::size_t N>
struct ParamTable {
  ParamInfo<P> entries[N];
  constexpr std::size_t size() const { return N; }
  constexpr const ParamInfo<P>& operator[](std::size_t i) const { return entries[i]; }
  constexpr const ParamInfo<P>* begin() const { return entries; }
  constexpr const ParamInfo<P>* end() const { return entries + N; }
};

namespace param_detail {
constexpr double kDegPerRad = 57.295779513082320876798154814105;
}  // namespace param_detail

}  // namespace azimuth

/// The texts of the table (unit, help): compiled out with AZIMUTH_NO_PARAM_TEXT, as firmware
/// needs only the names and ranges to validate (the embedded build sets it: 5 kB of flash).
#ifdef AZIMUTH_NO_PARAM_TEXT
#define AZ_PARAM_TEXT(s) ""
#else
#define AZ_PARAM_TEXT(s) s
#endif

/// Table entries. AZ_PARAM: a real field in the typed unit; AZ_PARAM_DEG: a field in rad typed in
/// degrees; AZ_SWITCH: a bool field. Each expands to one ParamInfo initialiser.
#define AZ_PARAM(P, field, unit, lo, hi, off, adv, help)                                                                 \
  ::azimuth::ParamInfo<P> {                                                                                              \
#field, AZ_PARAM_TEXT(unit), lo, hi, off, ::azimuth::ParamKind::kReal, adv, AZ_PARAM_TEXT(help),                       \
        [](const P& p) { return static_cast<double>(p.field); },                             \
        [](P& p, double v) { p.field = static_cast<decltype(p.field)>(v); },                 \
        [](const P& p) {                                                                     \
          using S = decltype(p.field);                                                       \
          constexpr S kLo = static_cast<S>(lo), kHi = static_cast<S>(hi);                    \
          return ::azimuth::param_detail::inRange<S>(p.field, kLo, kHi, off);                \
        } \
  }
#define AZ_PARAM_DEG(P, field, name, unit, lo, hi, off, adv, help)                                 \
  ::azimuth::ParamInfo<P> {                                                                        \
    name, AZ_PARAM_TEXT(unit), lo, hi, off, ::azimuth::ParamKind::kReal, adv, AZ_PARAM_TEXT(help), \
        [](const P& p) {                                                                           \
          using S = decltype(p.field); /* in the field's type: no double arithmetic in float */    \
          return static_cast<double>(p.field * static_cast<S>(param_detail::kDegPerRad));          \
        },                                                                                         \
        [](P& p, double v) {                                                                       \
          using S = decltype(p.field);                                                             \
          p.field = static_cast<S>(v) / static_cast<S>(param_detail::kDegPerRad);                  \
        },                                                                                         \
        [](const P& p) {                                                                           \
          using S = decltype(p.field);                                                             \
          constexpr S kLo = static_cast<S>(lo / param_detail::kDegPerRad);                         \
          constexpr S kHi = static_cast<S>(hi / param_detail::kDegPerRad);                         \
          return ::azimuth::param_detail::inRange<S>(p.field, kLo, kHi, off);                      \
        }                                                                                          \
  }
/// The magnetic declination, a parameter of every filter.
#define AZ_DECLINATION(P)                                                         \
  AZ_PARAM_DEG(P, declination, "declination_deg", "deg", -180, 180, false, false, \
               "magnetic declination, east positive")
/// The prediction of eqs. 18-24: first-order or exact exponential (a Propagation field).
#define AZ_PROPAGATION(P, field)                                                                   \
  ::azimuth::ParamInfo<P> {                                                                        \
    "first_order", "-", 0, 1, false, ::azimuth::ParamKind::kSwitch, false,                         \
        AZ_PARAM_TEXT("1: the first-order prediction of eq. 24; 0: the exact exponential"),        \
        [](const P& p) { return p.field == ::azimuth::Propagation::kFirstOrder ? 1.0 : 0.0; },     \
        [](P& p, double v) {                                                                       \
          p.field =                                                                                \
              v != 0 ? ::azimuth::Propagation::kFirstOrder : ::azimuth::Propagation::kExponential; \
        },                                                                                         \
        [](const P&) { return ::azimuth::ParamError::kOk; }                                        \
  }
/// The entries of VectorFilterParams (filters/filter_base.hpp).
#define AZ_VECTOR_FILTER_PARAMS(P)                                                  \
  AZ_PARAM(P, gyr_noise, "rad/s", 1e-7, 10, false, false,                           \
           "gyro white noise per sample, sigma_g of eq. 26"),                       \
      AZ_PARAM(P, acc_noise, "m/s^2", 1e-6, 100, false, false,                      \
               "accelerometer noise per sample and axis"),                          \
      AZ_PARAM(P, mag_noise, "mag unit", 1e-9, 1e9, false, false,                   \
               "magnetometer noise per sample and axis, in the unit of the input"), \
      AZ_DECLINATION(P), AZ_PROPAGATION(P, propagation)
#define AZ_SWITCH(P, field, adv, help)                                                                     \
  ::azimuth::ParamInfo<P> {                                                                                \
#field, "-", 0.0, 1.0, false, ::azimuth::ParamKind::kSwitch, adv, AZ_PARAM_TEXT(help),                   \
        [](const P& p) { return p.field ? 1.0 : 0.0; }, [](P& p, double v) { p.field = v != 0; }, \
        [](const P&) { return ::azimuth::ParamError::kOk; } \
  }
