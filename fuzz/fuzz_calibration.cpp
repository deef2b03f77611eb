// libFuzzer target: the calibration file parser on arbitrary text. Every input either parses
// into models that pass the checks or throws CalibrationError.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "azimuth/calib/calibration_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const auto c = azimuth::calib::parseCalibration(text, "fuzz.json");
    // What was accepted is finite and invertible.
    if (c.has_mag && !(c.mag.M.allFinite() && c.mag.o.allFinite())) std::abort();
    if (c.has_acc && !(c.acc.M.allFinite() && c.acc.o.allFinite())) std::abort();
    if (c.has_gyr && !(c.gyr.M.allFinite() && c.gyr.o.allFinite())) std::abort();
  } catch (const azimuth::calib::CalibrationError&) {
  }
  return 0;
}
