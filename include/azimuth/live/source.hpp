// Live sources of IMU lines (host side, POSIX): a serial device (termios, raw 8N1), a TCP
// connection (tcp://HOST:PORT), standard input ("-") or a regular file (read to its end, once),
// and the same targets for writing (replay).
#pragma once

#include <atomic>
#include <string>

namespace azimuth::live {

struct Source {
  enum class Kind { kStdin, kDevice, kTcp, kFile };
  Kind kind = Kind::kStdin;
  std::string path;   ///< the device (kDevice) or the file (kFile)
  std::string host;   ///< kTcp
  int port = 0;       ///< kTcp
  int baud = 115200;  ///< kDevice
  /// "-", "tcp://HOST:PORT", or a device path; std::invalid_argument for a malformed spec.
  static Source parse(const std::string& spec, int baud = 115200);
  std::string describe() const;
  /// A device or a connection can go away and come back; standard input and a file end.
  bool reconnectable() const { return kind == Kind::kDevice || kind == Kind::kTcp; }
  /// The path whose inode the source reads ("/dev/stdin" for standard input; empty for TCP): an
  /// output or recording that is this file is refused.
  std::string inputPath() const;
};

/// Opens the source for reading (a device read-write, as a serial port must be); -1 when it is
/// not available now, with the reason in *why. A device is set raw, 8N1 at its baud rate.
int openForReading(const Source& s, std::string* why);

/// Opens a device (raw, 8N1) for writing, or listens on tcp://HOST:PORT and waits for one client
/// (until *stop); -1 with the reason in *why.
int openForWriting(const Source& s, std::string* why, const std::atomic<bool>* stop);

/// Whether `baud` is a rate termios knows (9600 ... 4000000).
bool validBaud(int baud);

/// Set by SIGINT and SIGTERM once installStopHandlers() has run; blocking reads return.
extern std::atomic<bool> g_stop;
void installStopHandlers();

}  // namespace azimuth::live
