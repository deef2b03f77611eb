// Reading .zip archives (host side), as phone sensor-logging apps export a recording: one CSV
// per sensor in one archive. Stored and deflated members (zlib); what this reader does not take
// (ZIP64, encryption, other methods, a member spanning disks) is refused by name, never guessed.
// Each member is checked as it is extracted: no more bytes than its header declares, its CRC-32.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace azimuth::io {

/// An archive that cannot be read; the message names the archive and, where one is at fault,
/// the member.
struct ZipError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct ZipMember {
  std::string name;  ///< the path inside the archive, as stored ('/' separated)
  std::uint64_t size = 0, compressed = 0;
  std::uint16_t method = 0;  ///< 0 stored, 8 deflated
  std::uint32_t crc = 0;
  std::uint64_t header_offset = 0;  ///< of the member's local header
  bool directory() const { return !name.empty() && name.back() == '/'; }
};

/// Whether `path` starts like a zip archive (a local header, or an empty archive's end record).
bool looksLikeZip(const std::string& path);

/// The members of the archive at `path`, from its central directory. Throws ZipError.
std::vector<ZipMember> zipMembers(const std::string& path);

/// Writes member `m` of the archive at `path` to the file `out` (created or replaced). Throws
/// ZipError for a corrupt member (a bad header, inflate failing, more or fewer bytes than
/// declared, a CRC mismatch) or a file that cannot be written.
void extractZipMember(const std::string& path, const ZipMember& m, const std::string& out);

}  // namespace azimuth::io
