// Helpers of the command-line tests: run the azimuth executable, a temporary directory per test.
#pragma once

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "support/scratch_dir.hpp"

namespace clitest {

namespace fs = std::filesystem;

struct Result {
  int code;
  std::string out;  // stdout + stderr
};

/// Runs a shell command line, stdout and stderr together.
inline Result runShell(const std::string& command) {
  const std::string cmd = command + " 2>&1";
  Result r{0, ""};
  FILE* p = popen(cmd.c_str(), "r");
  std::array<char, 4096> buf{};
  while (fgets(buf.data(), buf.size(), p)) r.out += buf.data();
  const int st = pclose(p);
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

/// Runs `azimuth ARGS` through the shell, stdout and stderr together.
inline Result runCli(const std::string& args) {
  return runShell(std::string(AZIMUTH_CLI) + " " + args);
}

/// A path in this test's own temporary directory (created; one per test and process, removed
/// when the process's tests all passed: testsupport::scratchDir).
inline fs::path tmp(const std::string& name) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::string test =
      info ? std::string(info->test_suite_name()) + "." + info->name() : "none";
  const fs::path d = testsupport::scratchDir("azimuth_cli_") / test;
  fs::create_directories(d);
  return d / name;
}

inline std::vector<std::string> lines(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream in(s);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

/// The fields of one CSV line (',' only; no quoting).
inline std::vector<std::string> csvFields(const std::string& line) {
  std::vector<std::string> f(1);
  for (char c : line) {
    if (c == ',')
      f.emplace_back();
    else
      f.back().push_back(c);
  }
  return f;
}

inline std::string readText(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

/// Whether two texts (outputs of whole runs) are the same; if not, where they first differ. For
/// EXPECT_TRUE: gtest's own diff of two large strings takes memory quadratic in their lines (a
/// failing comparison of two 60 000-row outputs was killed for it).
inline ::testing::AssertionResult sameText(const std::string& a, const std::string& b) {
  if (a == b) return ::testing::AssertionSuccess();
  const auto la = lines(a), lb = lines(b);
  std::size_t i = 0;
  while (i < la.size() && i < lb.size() && la[i] == lb[i]) ++i;
  return ::testing::AssertionFailure()
         << "the texts differ (" << la.size() << " and " << lb.size() << " lines); first at line "
         << i + 1 << ":\n  " << (i < la.size() ? la[i] : "(end)") << "\n  "
         << (i < lb.size() ? lb[i] : "(end)");
}

}  // namespace clitest
