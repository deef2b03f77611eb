// libFuzzer target: the stream line path. Bytes arrive through a pipe, as from a device: read
// with the header line or with the columns named in order (--columns t_s,...; the first byte
// picks which and the separator of the names), each malformed line counted and skipped as
// `stream` does (NUL bytes, over-long lines, wrong field counts, text for numbers, stamps that go
// back), and every sample fused by the default filter. Every input ends with its lines read or
// refused; nothing else (a crash, a hang, a leak, undefined behaviour) is allowed.
#include <fcntl.h>
#include <unistd.h>

#include <csignal>
#include <cstdint>
#include <string>
#include <thread>
#include <vector>

#include "azimuth/io/csv.hpp"
#include "azimuth/io/imu_csv.hpp"
#include "azimuth/run/any_filter.hpp"
#include "azimuth/run/fuse.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const bool named = data[0] & 1;
  ++data;
  --size;
  int fds[2];
  if (::pipe(fds) != 0) return 0;
  // The writer: the fuzz input, then the end (as a device that goes away).
  std::thread writer([&] {
    std::size_t done = 0;
    while (done < size) {
      const ssize_t n = ::write(fds[1], data + done, size - done);
      if (n <= 0) break;
      done += static_cast<std::size_t>(n);
    }
    ::close(fds[1]);
  });
  try {
    azimuth::io::ImuCsvOptions o;
    o.rate_hz = 100;  // a file without a time column is read at a stated rate
    const std::vector<std::string> order =
        named ? std::vector<std::string>{"t_s",   "gyr_x", "gyr_y", "gyr_z", "acc_x",
                                         "acc_y", "acc_z", "mag_x", "mag_y", "mag_z"}
              : std::vector<std::string>{};
    azimuth::io::ImuCsvReader in(fds[0], "fuzz", o, order);
    auto filter = azimuth::run::makeFilter("qkf");
    azimuth::run::FuseOptions fo;
    azimuth::run::Fuser fuser(*filter, fo);
    azimuth::io::ImuSample s;
    for (int lines = 0; lines < 200000; ++lines) {
      try {
        if (!in.next(s)) break;
        (void)fuser.next(s);
      } catch (const azimuth::io::ReadError&) {
        break;
      } catch (const azimuth::io::InputError&) {
        // one malformed line: counted and skipped by stream
      }
    }
  } catch (const azimuth::io::InputError&) {
    // no header line, or a header that names no usable columns
  } catch (const std::invalid_argument&) {
  }
  // The reader closed its end; the writer ends on EPIPE (ignored: SIGPIPE below).
  writer.join();
  return 0;
}

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  std::signal(SIGPIPE, SIG_IGN);
  return 0;
}
