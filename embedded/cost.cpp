// What one filter update costs on a Cortex-M4F (qemu MPS2-AN386): run by
// embedded/cost-cortex-m4f.sh once per filter (COST_FILTER), the same harness and flags for
// Azimuth's C API and for the peers (x-io Fusion, VQF; built from ../shared/tools/peer-bench in the
// test harness only). Prints through semihosting: the object's size, the instructions per update
// (qemu -icount: one instruction per virtual nanosecond, counted by SysTick and calibrated against
// a loop of known length) and the stack high-water mark. The input: the first kReplayRows rows of
// examples/synthetic_rotation.csv.gz (replay_input.h), converted to each filter's units first.
#include <cstdint>
#include <cstring>

#include "replay_input.h"
#include "semihost.hpp"

#define COST_NONE 0
#define COST_AZ_QKF 1
#define COST_AZ_PAPER_QKF 2
#define COST_FUSION 3
#define COST_VQF 4

#if COST_FILTER == COST_AZ_QKF || COST_FILTER == COST_AZ_PAPER_QKF
#include "azimuth/azimuth.h"
#elif COST_FILTER == COST_FUSION
extern "C" {
#include "FusionAhrs.h"
}
#elif COST_FILTER == COST_VQF
#include <new>

#include "vqf.hpp"
#endif

namespace {
using azimuth_embedded::writeText;
void appendUnsigned(char*& p, std::uint32_t v) {
  char b[12];
  int n = 0;
  do {
    b[n++] = static_cast<char>('0' + v % 10);
    v /= 10;
  } while (v);
  while (n) *p++ = b[--n];
}
void appendText(char*& p, const char* s) {
  while (*s) *p++ = *s++;
}

volatile std::uint32_t* const kSystCsr = reinterpret_cast<volatile std::uint32_t*>(0xE000E010u);
volatile std::uint32_t* const kSystRvr = reinterpret_cast<volatile std::uint32_t*>(0xE000E014u);
volatile std::uint32_t* const kSystCvr = reinterpret_cast<volatile std::uint32_t*>(0xE000E018u);
std::uint32_t g_wraps = 0;
// SysTick counts down from 2^24 - 1 on the processor clock; its exception counts the wraps.
std::uint64_t ticks() {
  std::uint32_t w, v;
  do {
    w = g_wraps;
    v = *kSystCvr;
  } while (w != g_wraps);
  return (static_cast<std::uint64_t>(w) << 24) + (0xFFFFFFu - v);
}

float g_in[kReplayRows][9];  // the input in the filter's units

#if COST_FILTER == COST_AZ_QKF
az_qkf g_filter;
constexpr const char* kName = "azimuth qkf (C API)";
constexpr std::uint32_t kObjectSize = sizeof(az_qkf);
void start() {
  az_qkf_init(&g_filter, nullptr, 100.0f);
}
void update(const float* r, float dt) {
  az_qkf_update(&g_filter, r, r + 3, r + 6, dt);
}
#elif COST_FILTER == COST_AZ_PAPER_QKF
az_paper_qkf g_filter;
constexpr const char* kName = "azimuth qkf-paper (C API)";
constexpr std::uint32_t kObjectSize = sizeof(az_paper_qkf);
void start() {
  az_paper_qkf_init(&g_filter, nullptr);
}
void update(const float* r, float dt) {
  az_paper_qkf_update(&g_filter, r, r + 3, r + 6, dt);
}
#elif COST_FILTER == COST_FUSION
FusionAhrs g_filter;
constexpr const char* kName = "x-io Fusion (FusionAhrs, default settings)";
constexpr std::uint32_t kObjectSize = sizeof(FusionAhrs);
void start() {
  FusionAhrsInitialise(&g_filter);
  FusionAhrsSettings s = fusionAhrsDefaultSettings;
  s.sampleRate = 100.0f;
  FusionAhrsSetSettings(&g_filter, &s);
}
FusionVector vec(const float* v) {
  FusionVector r;
  r.axis.x = v[0];
  r.axis.y = v[1];
  r.axis.z = v[2];
  return r;
}
void update(const float* r, float) {
  FusionAhrsUpdate(&g_filter, vec(r), vec(r + 3), vec(r + 6));  // the period: sampleRate
}
void convert(const float* in, float* out) {  // Fusion's units: deg/s, g
  for (int i = 0; i < 3; ++i) {
    out[i] = in[i] * 57.29578f;
    out[3 + i] = in[3 + i] / 9.80665f;
    out[6 + i] = in[6 + i];
  }
}
#elif COST_FILTER == COST_VQF
alignas(VQF) unsigned char g_storage[sizeof(VQF)];
VQF* g_filter = nullptr;
constexpr const char* kName = "VQF (float, default parameters)";
constexpr std::uint32_t kObjectSize = sizeof(VQF);
void start() {
  g_filter = new (g_storage) VQF(0.01f);
}
void update(const float* r, float) {
  g_filter->update(r, r + 3, r + 6);
}
#else
constexpr const char* kName = "none";
constexpr std::uint32_t kObjectSize = 0;
void start() {}
void update(const float*, float) {}
#endif
#if COST_FILTER != COST_FUSION
/// Every filter but Fusion takes the input in SI units as it is.
void convert(const float* in, float* out) {
  std::memcpy(out, in, 9 * sizeof(float));
}
#endif
}  // namespace

extern "C" void SysTick_Handler() {
  ++g_wraps;
}
extern "C" std::uint32_t __stack_bottom, __stack_top;

int main() {
  for (int k = 0; k < kReplayRows; ++k) convert(&kReplayInput[k][1], g_in[k]);
  *kSystRvr = 0xFFFFFFu;
  *kSystCvr = 0;
  *kSystCsr = 7;  // enable, exception on wrap, processor clock
  while (*kSystCvr == 0) {
  }  // the first reload
  // Calibration: a loop of 2 instructions per turn (subs, bne), 2 000 000 turns.
  const std::uint64_t c0 = ticks();
  asm volatile(
      "ldr r0, =1000000\n"
      "1: subs r0, r0, #1\n"
      "bne 1b\n"
      "ldr r0, =1000000\n"
      "2: subs r0, r0, #1\n"
      "bne 2b\n" ::
          : "r0", "cc");
  const std::uint64_t calibration = ticks() - c0;
  start();
  const std::uint64_t t0 = ticks();
  for (int k = 0; k < kReplayRows; ++k) update(g_in[k], k == 0 ? 0.0f : 0.01f);
  const std::uint64_t elapsed = ticks() - t0;
  // Stack high-water mark: the painted words below the stack that were overwritten.
  std::uint32_t* p = &__stack_bottom;
  while (p < &__stack_top && *p == 0xdeadbeefu) ++p;
  const std::uint32_t stack = static_cast<std::uint32_t>(
      reinterpret_cast<std::uintptr_t>(&__stack_top) - reinterpret_cast<std::uintptr_t>(p));
  // instructions per update = elapsed ticks * (4e6 instructions / calibration ticks) / rows
  const std::uint64_t per_update =
      calibration ? (elapsed * 4000000u / calibration + kReplayRows / 2) / kReplayRows : 0;
  char line[200];
  char* q = line;
  appendText(q, "cost name=");
  appendText(q, kName);
  appendText(q, "; object=");
  appendUnsigned(q, kObjectSize);
  appendText(q, "; instructions_per_update=");
  appendUnsigned(q, static_cast<std::uint32_t>(per_update));
  appendText(q, "; stack=");
  appendUnsigned(q, stack);
  appendText(q, "; ticks=");
  appendUnsigned(q, static_cast<std::uint32_t>(elapsed));
  appendText(q, "; calibration_ticks=");
  appendUnsigned(q, static_cast<std::uint32_t>(calibration));
  appendText(q, "; rows=");
  appendUnsigned(q, kReplayRows);
  appendText(q, "\n");
  *q = '\0';
  writeText(line);
  return 0;
}
