// A test process's scratch directory under the system's temporary directory: created on first use,
// removed when the process ends with every test passed (kept, and named on stderr, when one failed,
// or when AZIMUTH_KEEP_TEST_FILES is set), so that a test run does not leave files behind.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

namespace testsupport {

namespace detail {
class ScratchCleanup : public ::testing::Environment {
 public:
  void add(const std::filesystem::path& p) { dirs_.push_back(p); }
  void TearDown() override {
    const bool keep = std::getenv("AZIMUTH_KEEP_TEST_FILES") != nullptr ||
                      !::testing::UnitTest::GetInstance()->Passed();
    for (const auto& d : dirs_) {
      if (keep) {
        std::fprintf(stderr, "test files kept in %s\n", d.string().c_str());
        continue;
      }
      std::error_code ec;
      std::filesystem::remove_all(d, ec);
    }
  }

 private:
  std::vector<std::filesystem::path> dirs_;
};

inline ScratchCleanup& cleanup() {
  // gtest owns the environment once added; registered before RUN_ALL_TESTS runs its TearDown.
  static ScratchCleanup* env = [] {
    auto* e = new ScratchCleanup;
    ::testing::AddGlobalTestEnvironment(e);
    return e;
  }();
  return *env;
}
// Registers the environment during static initialisation, before main runs the tests.
inline const bool kRegistered = (cleanup(), true);
}  // namespace detail

/// PREFIX + this process's id, created once; removed when the tests have run, as above.
inline std::filesystem::path scratchDir(const std::string& prefix) {
  const std::filesystem::path d =
      std::filesystem::temp_directory_path() / (prefix + std::to_string(::getpid()));
  if (!std::filesystem::exists(d)) {
    std::filesystem::create_directories(d);
    detail::cleanup().add(d);
  }
  return d;
}

}  // namespace testsupport
