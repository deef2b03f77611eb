// Runs the core's float filters on a short recorded input and prints their quaternions, on the
// host and on a Cortex-M4F under qemu (MPS2-AN386, semihosting). The same source both ways: the
// output lines are compared by run-cortex-m4f-qemu.sh. Values are printed as the bits of the
// float (hex), so that nothing is lost in formatting and no printf is needed on the target.
// The input (replay_input.h, generated from examples/synthetic_rotation.csv.gz) holds
// kReplayRows rows of t, gyr [rad/s], acc [m/s^2], mag [uT].
#include <cstdint>
#include <cstring>

#include "azimuth/core/filters.hpp"
#include "replay_input.h"

#if defined(__arm__)
#include "semihost.hpp"
namespace {
using azimuth_embedded::exitWith;
using azimuth_embedded::writeText;
}  // namespace
#else
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>
namespace {
std::FILE* g_out = stdout;
void writeText(const char* s) {
  std::fputs(s, g_out);
}
[[noreturn]] void exitWith(int code) {
  std::exit(code);
}
}  // namespace
#endif

namespace {
void appendHex(char*& p, std::uint32_t v) {
  const char* digits = "0123456789abcdef";
  for (int i = 7; i >= 0; --i) *p++ = digits[(v >> (4 * i)) & 0xf];
}
void appendText(char*& p, const char* s) {
  while (*s) *p++ = *s++;
}
std::uint32_t bits(float f) {
  std::uint32_t u;
  std::memcpy(&u, &f, sizeof u);
  return u;
}

template <typename F>
void replay(const char* name) {
  F f;
  for (int k = 0; k < kReplayRows; ++k) {
    const float* r = kReplayInput[k];
    const float dt = k == 0 ? 0.0f : r[0] - kReplayInput[k - 1][0];
    f.update(azimuth::Vec3<float>(r[1], r[2], r[3]), azimuth::Vec3<float>(r[4], r[5], r[6]),
             azimuth::Vec3<float>(r[7], r[8], r[9]), dt);
    if ((k + 1) % kReplayEvery == 0 || k + 1 == kReplayRows) {
      const auto& q = f.quaternion();
      char line[96];
      char* p = line;
      appendText(p, name);
      appendText(p, " ");
      appendHex(p, static_cast<std::uint32_t>(k + 1));
      for (float v : {q.w, q.x, q.y, q.z}) {
        appendText(p, " ");
        appendHex(p, bits(v));
      }
      appendText(p, "\n");
      *p = '\0';
      writeText(line);
    }
  }
}
}  // namespace

#if defined(__arm__)
extern "C" std::uint32_t __stack_bottom, __stack_top;
constexpr std::uint32_t kStackPaint = 0xdeadbeefu;
#endif

#ifndef AZIMUTH_REPLAY_FILTER
#define AZIMUTH_REPLAY_FILTER 0  // 0: both, 1: the default filter only, 2: the paper's q-KF only
#endif

#if !defined(__arm__)
// Host: `replay --compare FILE` compares FILE (the target's output) with this build's own:
// every line present, each quaternion component within the tolerance; prints the largest
// difference. Exit 1 when a line is missing or beyond the tolerance.
namespace {
int compare(const char* path, double tolerance) {
  struct Row {
    char name[16];
    unsigned k;
    float q[4];
  };
  auto parse = [](const char* line, Row& r) {
    unsigned b[4];
    if (std::sscanf(line, "%15s %x %x %x %x %x", r.name, &r.k, &b[0], &b[1], &b[2], &b[3]) != 6)
      return false;
    for (int i = 0; i < 4; ++i) std::memcpy(&r.q[i], &b[i], sizeof(float));
    return true;
  };
  std::FILE* f = std::fopen(path, "r");
  if (!f) {
    std::fprintf(stderr, "replay: cannot read %s\n", path);
    return 1;
  }
  std::vector<Row> target;
  char line[256];
  while (std::fgets(line, sizeof line, f)) {
    Row r{};
    if (parse(line, r)) target.push_back(r);
  }
  std::fclose(f);
  // This build's own rows, through a temporary file.
  std::FILE* own = std::tmpfile();
  g_out = own;
  replay<azimuth::Qkf<float>>("qkf");
  replay<azimuth::PaperQkf<float>>("qkf-paper");
  std::rewind(own);
  double worst = 0;
  std::size_t matched = 0, expected = 0;
  while (std::fgets(line, sizeof line, own)) {
    Row h{};
    if (!parse(line, h)) continue;
    ++expected;
    for (const Row& t : target)
      if (std::strcmp(t.name, h.name) == 0 && t.k == h.k) {
        ++matched;
        for (int i = 0; i < 4; ++i)
          worst = std::max(worst, std::fabs(double(t.q[i]) - double(h.q[i])));
      }
  }
  std::fclose(own);
  std::printf(
      "replay: %zu of %zu host rows on the target; largest quaternion difference %.3g "
      "(tolerance %.3g)\n",
      matched, expected, worst, tolerance);
  return matched == expected && worst <= tolerance ? 0 : 1;
}
}  // namespace
#endif

int main(int argc, char** argv) {
#if !defined(__arm__)
  if (argc == 4 && std::strcmp(argv[1], "--compare") == 0)
    return compare(argv[2], std::atof(argv[3]));
#else
  (void)argc;
  (void)argv;
#endif
  if (AZIMUTH_REPLAY_FILTER != 2) replay<azimuth::Qkf<float>>("qkf");
  if (AZIMUTH_REPLAY_FILTER != 1) replay<azimuth::PaperQkf<float>>("qkf-paper");
#if defined(__arm__)
  // Stack high-water mark: the lowest word no longer holding the paint of the reset handler.
  const std::uint32_t* w = &__stack_bottom;
  while (w < &__stack_top && *w == kStackPaint) ++w;
  char line[64];
  char* p = line;
  appendText(p, "stack ");
  appendHex(p, static_cast<std::uint32_t>(reinterpret_cast<std::uintptr_t>(&__stack_top) -
                                          reinterpret_cast<std::uintptr_t>(w)));
  appendText(p, "\n");
  *p = '\0';
  writeText(line);
#endif
  exitWith(0);
}
