// Shared by the live and soak tests: background processes (a shell command's process group)
// and socat pseudo-terminal pairs, started and stopped as a user would.
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>
#include <vector>

namespace livetest {
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

inline std::string findTool(const std::vector<std::string>& candidates) {
  for (const auto& c : candidates)
    if (fs::exists(c)) return c;
  return "";
}

/// A background process group (/bin/sh -c CMD), stdout and stderr to `log`; killed and reaped
/// at the end.
struct Proc {
  pid_t pid = -1;
  Proc(const std::string& cmd, const fs::path& log) {
    pid = ::fork();
    if (pid == 0) {
      ::setpgid(0, 0);
      // A group, so that a pipeline's own redirections stand and the log takes the rest.
      const std::string full = "{ " + cmd + "\n} >" + log.string() + " 2>&1";
      ::execl("/bin/sh", "sh", "-c", full.c_str(), static_cast<char*>(nullptr));
      ::_exit(127);
    }
  }
  /// Waits up to `s` seconds; the exit status, or -1 if it is still running.
  int wait(double s) {
    const auto end = Clock::now() + std::chrono::duration<double>(s);
    int st = 0;
    while (Clock::now() < end) {
      const pid_t r = ::waitpid(pid, &st, WNOHANG);
      if (r == pid) {
        pid = -1;
        return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return -1;
  }
  void signal(int sig) {
    if (pid > 0) ::kill(-pid, sig);  // the whole group (the shell and what it runs)
  }
  ~Proc() {
    if (pid > 0) {
      ::kill(-pid, SIGKILL);
      ::waitpid(pid, nullptr, 0);
    }
  }
};

/// A socat pseudo-terminal pair: `device` (what stream opens) and `feed` (what replay writes).
struct PtyPair {
  fs::path device, feed, log;
  std::unique_ptr<Proc> socat;
  explicit PtyPair(const fs::path& dir)
      : device(dir / "ttyA"), feed(dir / "ttyB"), log(dir / "socat.log") {}
  bool start() {
    fs::remove(device);
    fs::remove(feed);
    socat = std::make_unique<Proc>(findTool({"/usr/bin/socat", "/bin/socat"}) +
                                       " pty,raw,echo=0,link=" + device.string() +
                                       " pty,raw,echo=0,link=" + feed.string(),
                                   log);
    for (int i = 0; i < 100 && !(fs::exists(device) && fs::exists(feed)); ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    return fs::exists(device) && fs::exists(feed);
  }
  void stop() {
    if (!socat) return;
    socat->signal(SIGTERM);  // socat removes its links on the way out
    socat->wait(5);
    socat.reset();
  }
};

/// A TCP connection to 127.0.0.1:port (blocking); -1 when refused.
inline int dial(int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

}  // namespace livetest
