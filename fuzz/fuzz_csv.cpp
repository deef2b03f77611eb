// libFuzzer target: the IMU CSV reader (plain and gzip; any separator, quoted fields) on arbitrary
// bytes, then the unit check on what was read. Every input either reads or throws InputError, and
// the unit check returns; nothing else (a crash, a leak, undefined behaviour) is allowed.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <string>

#include <vector>

#include "azimuth/io/imu_csv.hpp"
#include "azimuth/run/unit_check.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = "/tmp/azimuth_fuzz_csv_" + std::to_string(::getpid());
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return 0;
  std::fwrite(data, 1, size, f);
  std::fclose(f);
  try {
    azimuth::io::ImuCsvReader in(path);
    azimuth::io::ImuSample s;
    std::vector<azimuth::io::ImuSample> first;
    for (int n = 0; n < 100000 && in.next(s); ++n)
      if (first.size() < 2000) first.push_back(s);
    azimuth::run::UnitCheckInput ci;
    ci.samples = &first;
    ci.has_mag = in.hasMag();
    (void)azimuth::run::checkUnits(ci);
  } catch (const azimuth::io::InputError&) {
  }
  return 0;
}
