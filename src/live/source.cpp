#include "azimuth/live/source.hpp"

#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "azimuth/io/zip.hpp"

namespace azimuth::live {

std::atomic<bool> g_stop{false};

namespace {
void onStop(int) {
  g_stop.store(true);
}

speed_t speedOf(int baud) {
  switch (baud) {
    case 9600:
      return B9600;
    case 19200:
      return B19200;
    case 38400:
      return B38400;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    case 230400:
      return B230400;
    case 460800:
      return B460800;
    case 500000:
      return B500000;
    case 921600:
      return B921600;
    case 1000000:
      return B1000000;
    case 2000000:
      return B2000000;
    case 4000000:
      return B4000000;
    default:
      return B0;
  }
}

// Raw 8N1 at the baud rate; a pseudo-terminal takes the same settings (its speed is nominal).
bool makeRaw(int fd, int baud, std::string* why) {
  termios t{};
  if (::tcgetattr(fd, &t) != 0) {
    if (errno == ENOTTY) return true;  // a FIFO or a plain file given as a device: no termios
    if (why) *why = std::string("tcgetattr: ") + std::strerror(errno);
    return false;
  }
  ::cfmakeraw(&t);
  t.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | PARENB | CSIZE | CRTSCTS);
  t.c_cflag |= CS8 | CLOCAL | CREAD;
  t.c_cc[VMIN] = 1;
  t.c_cc[VTIME] = 0;
  ::cfsetispeed(&t, speedOf(baud));
  ::cfsetospeed(&t, speedOf(baud));
  if (::tcsetattr(fd, TCSANOW, &t) != 0) {
    if (why) *why = std::string("tcsetattr: ") + std::strerror(errno);
    return false;
  }
  return true;
}

int connectTcp(const Source& s, std::string* why) {
  addrinfo hints{}, *res = nullptr;
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  const int rc = ::getaddrinfo(s.host.c_str(), std::to_string(s.port).c_str(), &hints, &res);
  if (rc != 0) {
    if (why) *why = std::string("cannot resolve ") + s.host + ": " + gai_strerror(rc);
    return -1;
  }
  int fd = -1;
  for (addrinfo* a = res; a; a = a->ai_next) {
    fd = ::socket(a->ai_family, a->ai_socktype | SOCK_CLOEXEC, a->ai_protocol);
    if (fd < 0) continue;
    if (::connect(fd, a->ai_addr, a->ai_addrlen) == 0) break;
    if (why) *why = std::string("connect: ") + std::strerror(errno);
    ::close(fd);
    fd = -1;
  }
  ::freeaddrinfo(res);
  if (fd >= 0) {
    const int one = 1;
    ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  }
  return fd;
}
}  // namespace

bool validBaud(int baud) {
  return speedOf(baud) != B0;
}

void installStopHandlers() {
  struct sigaction sa {};
  sa.sa_handler = onStop;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: a blocking read returns EINTR
  ::sigaction(SIGINT, &sa, nullptr);
  ::sigaction(SIGTERM, &sa, nullptr);
  ::signal(SIGPIPE, SIG_IGN);  // a closed consumer is an error on write, not a silent death
}

Source Source::parse(const std::string& spec, int baud) {
  Source s;
  s.baud = baud;
  if (spec == "-") return s;
  if (spec.rfind("tcp://", 0) == 0) {
    const std::string hp = spec.substr(6);
    const std::size_t colon = hp.rfind(':');
    if (colon == std::string::npos || colon == 0 || colon + 1 >= hp.size())
      throw std::invalid_argument("source '" + spec + "': expected tcp://HOST:PORT");
    s.kind = Kind::kTcp;
    s.host = hp.substr(0, colon);
    std::size_t used = 0;
    try {
      s.port = std::stoi(hp.substr(colon + 1), &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != hp.size() - colon - 1 || s.port < 1 || s.port > 65535)
      throw std::invalid_argument("source '" + spec + "': the port must be 1-65535");
    return s;
  }
  if (spec.empty()) throw std::invalid_argument("empty source");
  if (!validBaud(baud))
    throw std::invalid_argument("--baud " + std::to_string(baud) +
                                " is not a standard rate (9600, 19200, 38400, 57600, 115200, "
                                "230400, 460800, 500000, 921600, 1000000, 2000000, 4000000)");
  s.path = spec;
  struct stat st {};
  s.kind = ::stat(spec.c_str(), &st) == 0 && S_ISREG(st.st_mode) ? Kind::kFile : Kind::kDevice;
  if (s.kind == Kind::kFile && io::looksLikeZip(spec))
    throw std::invalid_argument("source '" + spec +
                                "' is a zip archive: stream reads lines as a device sends them; "
                                "fuse reads a recording's zip (azimuth fuse " +
                                spec + ")");
  return s;
}

std::string Source::inputPath() const {
  if (kind == Kind::kStdin) return "/dev/stdin";
  return kind == Kind::kTcp ? std::string() : path;
}

std::string Source::describe() const {
  switch (kind) {
    case Kind::kStdin:
      return "standard input";
    case Kind::kTcp:
      return "tcp://" + host + ":" + std::to_string(port);
    case Kind::kFile:
      return path;
    default:
      return path + " at " + std::to_string(baud) + " baud";
  }
}

namespace {
// A device read-write (as a serial port must be opened), raw 8N1 at its baud rate.
int openDevice(const Source& s, std::string* why) {
  const int fd = ::open(s.path.c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (fd < 0) {
    if (why) *why = s.path + ": " + std::strerror(errno);
    return -1;
  }
  if (!makeRaw(fd, s.baud, why)) {
    ::close(fd);
    return -1;
  }
  return fd;
}
}  // namespace

int openForReading(const Source& s, std::string* why) {
  if (s.kind == Source::Kind::kStdin) return ::dup(STDIN_FILENO);
  if (s.kind == Source::Kind::kTcp) return connectTcp(s, why);
  if (s.kind == Source::Kind::kFile) {
    const int fd = ::open(s.path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0 && why) *why = s.path + ": " + std::strerror(errno);
    return fd;
  }
  return openDevice(s, why);
}

int openForWriting(const Source& s, std::string* why, const std::atomic<bool>* stop) {
  if (s.kind == Source::Kind::kStdin) return ::dup(STDOUT_FILENO);
  if (s.kind == Source::Kind::kDevice || s.kind == Source::Kind::kFile) return openDevice(s, why);
  // TCP: listen on HOST:PORT, accept one client.
  addrinfo hints{}, *res = nullptr;
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE;
  if (::getaddrinfo(s.host.c_str(), std::to_string(s.port).c_str(), &hints, &res) != 0 || !res) {
    if (why) *why = "cannot resolve " + s.host;
    return -1;
  }
  const int lfd = ::socket(res->ai_family, res->ai_socktype | SOCK_CLOEXEC, res->ai_protocol);
  const int one = 1;
  if (lfd >= 0) ::setsockopt(lfd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  if (lfd < 0 || ::bind(lfd, res->ai_addr, res->ai_addrlen) != 0 || ::listen(lfd, 1) != 0) {
    if (why) *why = "listen on " + s.describe() + ": " + std::strerror(errno);
    if (lfd >= 0) ::close(lfd);
    ::freeaddrinfo(res);
    return -1;
  }
  ::freeaddrinfo(res);
  int fd = -1;
  while (fd < 0 && !(stop && stop->load())) {
    pollfd p{lfd, POLLIN, 0};
    if (::poll(&p, 1, 200) > 0) fd = ::accept4(lfd, nullptr, nullptr, SOCK_CLOEXEC);
  }
  ::close(lfd);
  if (fd >= 0) ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  if (fd < 0 && why) *why = "stopped while waiting for a client on " + s.describe();
  return fd;
}

}  // namespace azimuth::live
