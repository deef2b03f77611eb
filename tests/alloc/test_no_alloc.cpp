// The q-KF update must not touch the heap: Eigen's runtime guard aborts on any Eigen allocation
// and the wrapped allocator functions count every other one made inside the guarded window.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "azimuth/core/filters.hpp"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
void note() {
  if (g_counting.load()) g_allocations.fetch_add(1);
}
}  // namespace

#ifdef AZIMUTH_WRAP_MALLOC
extern "C" {
void* __real_malloc(size_t);
void* __real_calloc(size_t, size_t);
void* __real_realloc(void*, size_t);
void* __wrap_malloc(size_t n) {
  note();
  return __real_malloc(n);
}
void* __wrap_calloc(size_t n, size_t m) {
  note();
  return __real_calloc(n, m);
}
void* __wrap_realloc(void* p, size_t n) {
  note();
  return __real_realloc(p, n);
}
}
#endif

void* operator new(size_t n) {
  note();
  void* p = std::malloc(n);
  if (!p) throw std::bad_alloc();
  return p;
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, size_t) noexcept {
  std::free(p);
}

template <typename F>
long allocationsDuringUpdates() {
  using T = typename F::Scalar;
  using V = azimuth::Vec3<T>;
  F f;
  const V gyr(T(0.1), T(-0.2), T(0.05)), acc(T(0.3), T(-0.2), T(-9.7)), mag(T(20), T(3), T(40));
  const T nan = std::numeric_limits<T>::quiet_NaN();
  f.update(gyr, acc, mag, T(0.01));
  g_allocations = 0;
  g_counting = true;
  Eigen::internal::set_is_malloc_allowed(false);
  for (int i = 0; i < 200; ++i) {
    f.update(gyr, acc, mag, T(0.01));
    f.update(gyr, acc, V(nan, nan, nan), T(0.01));  // tilt-only
    f.update(V(nan, nan, nan), acc, mag, T(0.01));  // gyro missing
    f.update(gyr, acc, mag, T(0.5));                // a gap
  }
  (void)f.euler();
  (void)f.heading();
  f.reset();
  f.update(gyr, acc, mag, T(0.01));
  Eigen::internal::set_is_malloc_allowed(true);
  g_counting = false;
  return g_allocations.load();
}

TEST(NoAlloc, GuardsWork) {
  g_allocations = 0;
  g_counting = true;
  void* p = std::malloc(16);
  int* q = new int(3);
  g_counting = false;
  std::free(p);
  delete q;
#ifdef AZIMUTH_WRAP_MALLOC
  EXPECT_EQ(g_allocations.load(), 2);
#else
  EXPECT_GE(g_allocations.load(), 1);
#endif
}

// Every filter of the core, the default one first, float and double.
template <typename F>
class NoAllocFilter : public ::testing::Test {};
using AllFilters =
    ::testing::Types<azimuth::Qkf<float>, azimuth::Qkf<double>, azimuth::PaperQkf<float>,
                     azimuth::PaperQkf<double>, azimuth::Ekf<float>, azimuth::Ekf<double>,
                     azimuth::Complementary<float>, azimuth::Complementary<double>,
                     azimuth::Madgwick<float>, azimuth::Madgwick<double>, azimuth::Mahony<float>,
                     azimuth::Mahony<double>>;
TYPED_TEST_SUITE(NoAllocFilter, AllFilters, ::testing::internal::DefaultNameGenerator);
TYPED_TEST(NoAllocFilter, UpdatesDoNotAllocate) {
  EXPECT_EQ(allocationsDuringUpdates<TypeParam>(), 0);
}
