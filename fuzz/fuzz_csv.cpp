// libFuzzer target: the IMU CSV reader (plain and gzip) on arbitrary bytes. Every input either
// reads or throws InputError; nothing else (a crash, a leak, undefined behaviour) is allowed.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <string>

#include "azimuth/io/imu_csv.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = "/tmp/azimuth_fuzz_csv_" + std::to_string(::getpid());
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return 0;
  std::fwrite(data, 1, size, f);
  std::fclose(f);
  try {
    azimuth::io::ImuCsvReader in(path);
    azimuth::io::ImuSample s;
    for (int n = 0; n < 100000 && in.next(s); ++n) {
    }
  } catch (const azimuth::io::InputError&) {
  }
  return 0;
}
