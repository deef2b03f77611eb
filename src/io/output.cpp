#include "azimuth/io/output.hpp"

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

std::string temporaryBeside(const std::string& path) {
  static std::atomic<unsigned> counter{0};
  const fs::path p(path);
  const std::string name = "." + p.filename().string() + ".tmp-" + std::to_string(::getpid()) +
                           "-" + std::to_string(counter++);
  return (p.parent_path() / name).string();
}

void writeFileAtomic(const std::string& path, const std::string& text) {
  const bool atomic = writesAtomically(path);
  const std::string target = atomic ? temporaryBeside(path) : path;
  {
    std::ofstream f(target, std::ios::binary | std::ios::trunc);
    if (!f) throw std::runtime_error(path + ": cannot write: " + std::strerror(errno));
    f << text;
    f.flush();
    if (!f) {
      f.close();
      if (atomic) std::remove(target.c_str());
      throw std::runtime_error(path + ": write failed: " + std::strerror(errno));
    }
  }
  if (atomic && std::rename(target.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(target.c_str());
    throw std::runtime_error(path + ": cannot move the finished file into place: " + why);
  }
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
