#include "azimuth/io/output.hpp"

#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <system_error>

namespace azimuth::io {

namespace fs = std::filesystem;

void refuseSameFile(const std::vector<std::string>& inputs, const std::string& output) {
  if (output == "-" || output.empty()) return;
  std::error_code ec;
  for (const auto& in : inputs) {
    if (in == "-" || in.empty()) continue;
    const bool same =
        fs::absolute(in, ec).lexically_normal() == fs::absolute(output, ec).lexically_normal() ||
        (fs::exists(in, ec) && fs::exists(output, ec) && fs::equivalent(in, output, ec));
    if (same)
      throw std::runtime_error(output + ": the output is the input " + in +
                               "; refused before anything was opened (nothing written)");
  }
}

bool writesAtomically(const std::string& path) {
  // /dev/stdout, /dev/fd/N, /proc/self/fd/N and the like are streams even when they lead to a
  // regular file (a redirected descriptor): written to, never renamed over.
  const std::string abs = fs::absolute(path).lexically_normal().string();
  if (abs.rfind("/dev/", 0) == 0 || abs.rfind("/proc/", 0) == 0) return false;
  std::error_code ec;
  const auto st = fs::status(path, ec);
  return ec || st.type() == fs::file_type::not_found || st.type() == fs::file_type::regular;
}

namespace {
// The temporaries of unfinished outputs (and of a zip's members), for the signal handler: fixed
// storage, no allocation in the handler (unlink and rmdir are async-signal-safe).
constexpr int kMaxTemporaries = 16;
char g_temporaries[kMaxTemporaries][4096];
volatile sig_atomic_t g_temporary_used[kMaxTemporaries];

}  // namespace

void registerTemporary(const std::string& path) {
  if (path.size() >= sizeof g_temporaries[0]) return;
  for (int i = 0; i < kMaxTemporaries; ++i)
    if (!g_temporary_used[i]) {
      std::memcpy(g_temporaries[i], path.c_str(), path.size() + 1);
      g_temporary_used[i] = 1;
      return;
    }
}
void unregisterTemporary(const std::string& path) {
  for (int i = 0; i < kMaxTemporaries; ++i)
    if (g_temporary_used[i] && path == g_temporaries[i]) g_temporary_used[i] = 0;
}

namespace {
extern "C" void removeTemporariesAndDie(int sig) {
  for (int i = 0; i < kMaxTemporaries; ++i)  // the files, then the directories they were in
    if (g_temporary_used[i] && ::unlink(g_temporaries[i]) == 0) g_temporary_used[i] = 0;
  for (int i = 0; i < kMaxTemporaries; ++i)
    if (g_temporary_used[i]) ::rmdir(g_temporaries[i]);
  ::signal(sig, SIG_DFL);
  ::raise(sig);
}
}  // namespace

void installTemporaryCleanup() {
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) ::signal(sig, removeTemporariesAndDie);
}

OutputPlan planOutput(const std::string& path) {
  OutputPlan plan;
  plan.write_to = path;
  if (!writesAtomically(path)) return plan;
  std::error_code ec;
  fs::path real(path);
  if (fs::is_symlink(real, ec)) real = fs::weakly_canonical(real, ec);  // the file it points to
  struct stat st {};
  if (::stat(real.c_str(), &st) == 0) {
    if ((st.st_mode & (S_IWUSR | S_IWGRP | S_IWOTH)) == 0)
      throw std::runtime_error(path +
                               ": a read-only file: refused, nothing written (make it "
                               "writable to replace it)");
    plan.mode = static_cast<int>(st.st_mode & 07777);
  }
  const fs::path dir = real.parent_path().empty() ? fs::path(".") : real.parent_path();
  if (::access(dir.c_str(), W_OK) != 0) {  // no temporary possible: in place
    plan.write_to = real.string();
    return plan;
  }
  plan.target = real.string();
  plan.write_to = temporaryBeside(plan.target);
  registerTemporary(plan.write_to);
  return plan;
}

void finishOutput(const OutputPlan& plan, const std::string& path) {
  if (plan.target.empty()) return;
  unregisterTemporary(plan.write_to);
  if (plan.mode >= 0) ::chmod(plan.write_to.c_str(), static_cast<mode_t>(plan.mode));
  if (std::rename(plan.write_to.c_str(), plan.target.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(plan.write_to.c_str());
    throw std::runtime_error(path + ": cannot move the finished file into place: " + why);
  }
}

void abandonOutput(const OutputPlan& plan) {
  if (plan.target.empty()) return;
  unregisterTemporary(plan.write_to);
  std::remove(plan.write_to.c_str());
}

std::string temporaryBeside(const std::string& path) {
  static std::atomic<unsigned> counter{0};
  const fs::path p(path);
  const std::string name = "." + p.filename().string() + ".tmp-" + std::to_string(::getpid()) +
                           "-" + std::to_string(counter++);
  return (p.parent_path() / name).string();
}

void writeFileAtomic(const std::string& path, const std::string& text) {
  const OutputPlan plan = planOutput(path);
  {
    std::ofstream f(plan.write_to, std::ios::binary | std::ios::trunc);
    if (!f) {
      abandonOutput(plan);
      throw std::runtime_error(path + ": cannot write: " + std::strerror(errno));
    }
    f << text;
    f.flush();
    if (!f) {
      f.close();
      abandonOutput(plan);
      throw std::runtime_error(path + ": write failed: " + std::strerror(errno));
    }
  }
  finishOutput(plan, path);
}

std::string readRegularFile(const std::string& path, std::size_t max_bytes) {
  std::error_code ec;
  const auto st = fs::status(path, ec);
  if (ec || st.type() == fs::file_type::not_found) return "";
  if (st.type() != fs::file_type::regular)
    throw std::runtime_error(path + ": not a regular file (a device or a pipe): not read");
  const auto size = fs::file_size(path, ec);
  if (ec) throw std::runtime_error(path + ": cannot read its size: " + ec.message());
  if (size > max_bytes)
    throw std::runtime_error(path + ": " + std::to_string(size) + " bytes, more than the " +
                             std::to_string(max_bytes) + " accepted");
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error(path + ": cannot read: " + std::strerror(errno));
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

}  // namespace azimuth::io
