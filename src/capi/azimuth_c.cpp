// The C API (include/azimuth/azimuth.h) over the heap-free core: the C objects hold the C++
// filters (placement new into the caller's storage); nothing here allocates or throws.
// Compiled with -fno-exceptions -fno-rtti, for the host and for Cortex-M
// (cmake/arm-none-eabi.cmake).
#include "azimuth/azimuth.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <new>
#include <type_traits>

#include "azimuth/core/filters/paper_qkf.hpp"
#include "azimuth/core/filters/qkf.hpp"
#include "azimuth/core/status.hpp"

namespace {

using Real = az_real;
using Qkf = azimuth::Qkf<Real>;
using PaperQkf = azimuth::PaperQkf<Real>;
using V3 = azimuth::Vec3<Real>;

constexpr std::uint32_t kObjectTag = 0x4b515a41u;  // "AZQK": an initialised object
constexpr std::uint32_t kStateTag = 0x53515a41u;   // "AZQS": a saved state
constexpr std::uint8_t kStateFormat = 1;
constexpr std::size_t kStateHeader = 16;
constexpr Real kNaN = std::numeric_limits<Real>::quiet_NaN();

template <typename F>
struct Holder {
  std::uint32_t tag;
  F filter;
};
using QkfHolder = Holder<Qkf>;
using PaperHolder = Holder<PaperQkf>;

static_assert(sizeof(QkfHolder) <= AZ_QKF_SIZE, "AZ_QKF_SIZE is too small for this target");
static_assert(alignof(QkfHolder) <= alignof(az_qkf), "az_qkf is not aligned enough");
static_assert(sizeof(PaperHolder) <= AZ_PAPER_QKF_SIZE, "AZ_PAPER_QKF_SIZE is too small");
static_assert(alignof(PaperHolder) <= alignof(az_paper_qkf), "az_paper_qkf is not aligned enough");
static_assert(std::is_trivially_destructible<Qkf>::value &&
                  std::is_trivially_destructible<PaperQkf>::value,
              "the C objects are never destroyed");
static_assert(kStateHeader + sizeof(Qkf) <= AZ_QKF_STATE_SIZE, "AZ_QKF_STATE_SIZE is too small");

template <typename P, std::size_t N>
constexpr std::size_t tableSize(const azimuth::ParamTable<P, N>*) {
  return N;
}
template <typename P>
constexpr std::size_t kTableSize =
    tableSize(static_cast<std::remove_reference_t<decltype(P::table())>*>(nullptr));
#define AZ_COUNT(field) +1
static_assert(0 AZ_QKF_PARAM_FIELDS(AZ_COUNT) == kTableSize<Qkf::Params>,
              "azimuth_params.h is not the table's: regenerate it (azimuth filters --c-header)");
static_assert(0 AZ_PAPER_QKF_PARAM_FIELDS(AZ_COUNT) == kTableSize<PaperQkf::Params>,
              "azimuth_params.h is not the table's: regenerate it (azimuth filters --c-header)");
#undef AZ_COUNT

template <typename F, typename C>
const F* live(const C* f) {
  const auto* h = f ? reinterpret_cast<const Holder<F>*>(f->opaque.bytes) : nullptr;
  return h && h->tag == kObjectTag ? &h->filter : nullptr;
}
template <typename F, typename C>
F* live(C* f) {
  return const_cast<F*>(live<F>(static_cast<const C*>(f)));
}

az_error toError(azimuth::ParamError e) {
  switch (e) {
    case azimuth::ParamError::kOk:
      return AZ_OK;
    case azimuth::ParamError::kNotFinite:
      return AZ_ERR_PARAM_NOT_FINITE;
    case azimuth::ParamError::kOutOfRange:
      return AZ_ERR_PARAM_RANGE;
    case azimuth::ParamError::kNotASwitch:
      return AZ_ERR_PARAM_SWITCH;
    case azimuth::ParamError::kUnknownName:
      return AZ_ERR_PARAM_UNKNOWN;
  }
  return AZ_ERR_PARAM_RANGE;
}

// The C structs hold the typed values of the table (degrees where the name ends in _deg); the
// table's set() and get() convert, entry by entry in the table's order.
void assign(Real& out, double v) {
  out = static_cast<Real>(v);
}
void assign(bool& out, double v) {
  out = v != 0;
}

Qkf::Params fromC(const az_qkf_params& c) {
  Qkf::Params p;
  const auto& t = Qkf::Params::table();
  std::size_t i = 0;
#define AZ_SET(field) t[i++].set(p, static_cast<double>(c.field));
  AZ_QKF_PARAM_FIELDS(AZ_SET)
  return p;
}
void toC(const Qkf::Params& p, az_qkf_params& c) {
  const auto& t = Qkf::Params::table();
  std::size_t i = 0;
#define AZ_GET(field) assign(c.field, t[i++].get(p));
  AZ_QKF_PARAM_FIELDS(AZ_GET)
}
PaperQkf::Params fromC(const az_paper_qkf_params& c) {
  PaperQkf::Params p;
  const auto& t = PaperQkf::Params::table();
  std::size_t i = 0;
  AZ_PAPER_QKF_PARAM_FIELDS(AZ_SET)
  return p;
}
void toC(const PaperQkf::Params& p, az_paper_qkf_params& c) {
  const auto& t = PaperQkf::Params::table();
  std::size_t i = 0;
  AZ_PAPER_QKF_PARAM_FIELDS(AZ_GET)
#undef AZ_GET
#undef AZ_SET
}

V3 vec(const az_real* v) {
  return v ? V3(v[0], v[1], v[2]) : V3(kNaN, kNaN, kNaN);
}

template <typename F>
void quaternionOf(const F* f, az_real q[4]) {
  const bool ok = f && f->state().initialised;
  const auto& v = f ? f->quaternion() : azimuth::Quaternion<Real>::identity();
  q[0] = ok ? v.w : kNaN;
  q[1] = ok ? v.x : kNaN;
  q[2] = ok ? v.y : kNaN;
  q[3] = ok ? v.z : kNaN;
}
template <typename F>
az_euler eulerOf(const F* f) {
  if (!f || !f->state().initialised) return {kNaN, kNaN, kNaN};
  const auto e = f->euler();
  return {e.roll, e.pitch, e.yaw};
}

/// CRC-32 (IEEE 802.3, reflected), bit by bit: no table in flash.
std::uint32_t crc32(const unsigned char* p, std::size_t n) {
  std::uint32_t c = 0xffffffffu;
  for (std::size_t i = 0; i < n; ++i) {
    c ^= p[i];
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
  }
  return ~c;
}
void put32(unsigned char* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<unsigned char>(v >> (8 * i));
}
std::uint32_t get32(const unsigned char* p) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(p[i]) << (8 * i);
  return v;
}

const azimuth::StatusBitInfo* lowestBit(std::uint32_t flags) {
  const std::uint32_t bit = flags & (~flags + 1u);
  for (const auto& b : azimuth::kStatusBits)
    if (b.bit == bit) return &b;
  return nullptr;
}

void applyModel(const az_sensor_model& m, az_real* v) {
  if (!v) return;
  const Real x = v[0], y = v[1], z = v[2];
  for (int i = 0; i < 3; ++i)
    v[i] = m.M[3 * i] * x + m.M[3 * i + 1] * y + m.M[3 * i + 2] * z + m.o[i];
}

}  // namespace

extern "C" {

const char* az_error_text(az_error e) {
  switch (e) {
    case AZ_OK:
      return "ok";
    case AZ_ERR_NULL:
      return "a required pointer is NULL";
    case AZ_ERR_NOT_INITIALISED:
      return "the filter object was not initialised";
    case AZ_ERR_PARAM_NOT_FINITE:
      return "a parameter is not finite";
    case AZ_ERR_PARAM_RANGE:
      return "a parameter is outside its range";
    case AZ_ERR_PARAM_SWITCH:
      return "a switch parameter is neither 0 nor 1";
    case AZ_ERR_PARAM_UNKNOWN:
      return "no parameter of that name";
    case AZ_ERR_RATE:
      return "the rate is negative or not finite";
    case AZ_ERR_STATE_SIZE:
      return "the state buffer is too small";
    case AZ_ERR_STATE_FORMAT:
      return "not a saved state of this library build";
    case AZ_ERR_STATE_CORRUPT:
      return "the saved state's checksum does not match";
  }
  return "unknown error";
}

void az_qkf_params_default(az_qkf_params* p) {
  if (p) toC(Qkf::Params(), *p);
}

az_error az_qkf_param_set(az_qkf_params* p, const char* name, double value) {
  if (!p || !name) return AZ_ERR_NULL;
  Qkf::Params cpp = fromC(*p);
  const azimuth::ParamCheck c = azimuth::setParam(cpp, name, value);
  if (c.ok()) toC(cpp, *p);
  return toError(c.error);
}

size_t az_qkf_param_count(void) {
  return kTableSize<Qkf::Params>;
}

const char* az_qkf_param_name(size_t index) {
  return index < kTableSize<Qkf::Params> ? Qkf::Params::table()[index].name : nullptr;
}

az_error az_qkf_init(az_qkf* f, const az_qkf_params* params, az_real rate_hz) {
  if (!f) return AZ_ERR_NULL;
  if (!(rate_hz >= Real(0)) || !std::isfinite(rate_hz)) return AZ_ERR_RATE;
  QkfHolder* h = new (f->opaque.bytes) QkfHolder{kObjectTag, Qkf()};
  const az_error e = params ? toError(h->filter.setParams(fromC(*params)).error) : AZ_OK;
  h->filter.setRate(rate_hz);
  return e;
}

az_error az_qkf_set_params(az_qkf* f, const az_qkf_params* params) {
  Qkf* q = live<Qkf>(f);
  if (!f || !params) return AZ_ERR_NULL;
  if (!q) return AZ_ERR_NOT_INITIALISED;
  return toError(q->setParams(fromC(*params)).error);
}

az_error az_qkf_get_params(const az_qkf* f, az_qkf_params* params) {
  const Qkf* q = live<Qkf>(f);
  if (!f || !params) return AZ_ERR_NULL;
  if (!q) return AZ_ERR_NOT_INITIALISED;
  toC(q->params(), *params);
  return AZ_OK;
}

const char* az_qkf_refused_param(const az_qkf* f) {
  const Qkf* q = live<Qkf>(f);
  if (!q || q->paramCheck().index < 0) return nullptr;
  return Qkf::Params::table()[static_cast<std::size_t>(q->paramCheck().index)].name;
}

void az_qkf_reset(az_qkf* f) {
  if (Qkf* q = live<Qkf>(f)) q->reset();
}

uint32_t az_qkf_update(az_qkf* f, const az_real gyr_b[3], const az_real acc_b[3],
                       const az_real mag_b[3], az_real dt) {
  Qkf* q = live<Qkf>(f);
  if (!q) return AZ_STATUS_NOT_INITIALISED;
  return q->update(vec(gyr_b), vec(acc_b), vec(mag_b), dt);
}

void az_qkf_quaternion(const az_qkf* f, az_real q_wxyz[4]) {
  if (q_wxyz) quaternionOf(live<Qkf>(f), q_wxyz);
}

az_euler az_qkf_euler(const az_qkf* f) {
  return eulerOf(live<Qkf>(f));
}

az_real az_qkf_heading(const az_qkf* f) {
  const Qkf* q = live<Qkf>(f);
  if (!q || !q->state().initialised) return kNaN;
  return q->heading();
}

az_real az_qkf_true_heading(const az_qkf* f, az_real declination) {
  const Qkf* q = live<Qkf>(f);
  if (!q || !q->state().initialised) return kNaN;
  return azimuth::wrapTwoPi(q->heading() - q->params().declination + declination);
}

void az_qkf_bias(const az_qkf* f, az_real bias_b[3]) {
  if (!bias_b) return;
  const Qkf* q = live<Qkf>(f);
  for (int i = 0; i < 3; ++i) bias_b[i] = q ? q->bias()[i] : kNaN;
}

az_uncertainty az_qkf_uncertainty(const az_qkf* f) {
  const Qkf* q = live<Qkf>(f);
  if (!q || !q->state().initialised) return {kNaN, kNaN, {kNaN, kNaN, kNaN}};
  const V3 b = q->biasSigma();
  return {q->tiltSigma(), q->headingSigma(), {b.x(), b.y(), b.z()}};
}

az_error az_qkf_save(const az_qkf* f, void* blob, size_t size) {
  const Qkf* q = live<Qkf>(f);
  if (!f || !blob) return AZ_ERR_NULL;
  if (!q) return AZ_ERR_NOT_INITIALISED;
  if (size < kStateHeader + sizeof(Qkf)) return AZ_ERR_STATE_SIZE;
  auto* out = static_cast<unsigned char*>(blob);
  std::memcpy(out + kStateHeader, static_cast<const void*>(q), sizeof(Qkf));
  put32(out, kStateTag);
  out[4] = kStateFormat;
  out[5] = static_cast<unsigned char>(sizeof(Real));
  out[6] = AZ_VERSION_MAJOR;
  out[7] = AZ_VERSION_MINOR;
  put32(out + 8, static_cast<std::uint32_t>(sizeof(Qkf)));
  put32(out + 12, crc32(out + kStateHeader, sizeof(Qkf)));
  return AZ_OK;
}

az_error az_qkf_restore(az_qkf* f, const void* blob, size_t size) {
  if (!f || !blob) return AZ_ERR_NULL;
  if (size < kStateHeader) return AZ_ERR_STATE_SIZE;
  const auto* in = static_cast<const unsigned char*>(blob);
  if (get32(in) != kStateTag || in[4] != kStateFormat || in[5] != sizeof(Real) ||
      in[6] != AZ_VERSION_MAJOR || in[7] != AZ_VERSION_MINOR || get32(in + 8) != sizeof(Qkf))
    return AZ_ERR_STATE_FORMAT;
  if (size < kStateHeader + sizeof(Qkf)) return AZ_ERR_STATE_SIZE;
  if (get32(in + 12) != crc32(in + kStateHeader, sizeof(Qkf))) return AZ_ERR_STATE_CORRUPT;
  QkfHolder* h = new (f->opaque.bytes) QkfHolder{kObjectTag, Qkf()};
  // The filter is plain data (fixed-size arrays, no pointers): its bytes are its value.
  std::memcpy(static_cast<void*>(&h->filter), in + kStateHeader, sizeof(Qkf));
  return AZ_OK;
}

void az_paper_qkf_params_default(az_paper_qkf_params* p) {
  if (p) toC(PaperQkf::Params(), *p);
}

az_error az_paper_qkf_init(az_paper_qkf* f, const az_paper_qkf_params* params) {
  if (!f) return AZ_ERR_NULL;
  PaperHolder* h = new (f->opaque.bytes) PaperHolder{kObjectTag, PaperQkf()};
  return params ? toError(h->filter.setParams(fromC(*params)).error) : AZ_OK;
}

uint32_t az_paper_qkf_update(az_paper_qkf* f, const az_real gyr_b[3], const az_real acc_b[3],
                             const az_real mag_b[3], az_real dt) {
  PaperQkf* q = live<PaperQkf>(f);
  if (!q) return AZ_STATUS_NOT_INITIALISED;
  return q->update(vec(gyr_b), vec(acc_b), vec(mag_b), dt);
}

void az_paper_qkf_quaternion(const az_paper_qkf* f, az_real q_wxyz[4]) {
  if (q_wxyz) quaternionOf(live<PaperQkf>(f), q_wxyz);
}

az_euler az_paper_qkf_euler(const az_paper_qkf* f) {
  return eulerOf(live<PaperQkf>(f));
}

const char* az_status_name(uint32_t flags) {
  const auto* b = lowestBit(flags);
  return b ? b->name : nullptr;
}

const char* az_status_text(uint32_t flags) {
  const auto* b = lowestBit(flags);
  return b ? b->text : nullptr;
}

void az_calibration_apply(const az_calibration* c, az_real gyr[3], az_real acc[3], az_real mag[3]) {
  if (!c) return;
  if (c->has_gyr) applyModel(c->gyr, gyr);
  if (c->has_acc) applyModel(c->acc, acc);
  if (c->has_mag) applyModel(c->mag, mag);
}

}  // extern "C"
