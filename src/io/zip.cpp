#include "azimuth/io/zip.hpp"

#include <zlib.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <memory>

// The format: PKWARE's APPNOTE.TXT (sections 4.3.7 local header, 4.3.12 central directory header,
// 4.3.16 end of central directory record). All integers little-endian.

namespace azimuth::io {

namespace {
constexpr std::uint32_t kLocalSig = 0x04034b50, kCentralSig = 0x02014b50, kEndSig = 0x06054b50;
constexpr std::size_t kEndSize = 22;        ///< the end record without its comment
constexpr std::size_t kMaxComment = 65535;  ///< the longest archive comment

using File = std::unique_ptr<std::FILE, int (*)(std::FILE*)>;

File openRead(const std::string& path) {
  File f(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!f) throw ZipError(path + ": cannot be opened: " + std::strerror(errno));
  return f;
}

std::uint32_t le(const unsigned char* p, int bytes) {
  std::uint32_t v = 0;
  for (int i = bytes - 1; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}

void readAt(std::FILE* f, std::uint64_t at, unsigned char* dst, std::size_t n,
            const std::string& what) {
  if (std::fseek(f, static_cast<long>(at), SEEK_SET) != 0 || std::fread(dst, 1, n, f) != n)
    throw ZipError(what + ": the archive ends early (cut short?)");
}

/// The end record: its offset, found from the end (it is followed by its comment only).
std::uint64_t findEnd(std::FILE* f, const std::string& path, std::vector<unsigned char>& tail) {
  if (std::fseek(f, 0, SEEK_END) != 0) throw ZipError(path + ": cannot be read");
  const auto size = static_cast<std::uint64_t>(std::ftell(f));
  if (size < kEndSize) throw ZipError(path + ": not a zip archive (too short)");
  const std::uint64_t span = std::min<std::uint64_t>(size, kEndSize + kMaxComment);
  tail.resize(span);
  readAt(f, size - span, tail.data(), span, path);
  for (std::size_t i = span - kEndSize + 1; i-- > 0;)
    if (le(&tail[i], 4) == kEndSig) return size - span + i;
  throw ZipError(path + ": not a zip archive (no end of central directory record)");
}
}  // namespace

bool looksLikeZip(const std::string& path) {
  File f(std::fopen(path.c_str(), "rb"), &std::fclose);
  unsigned char b[4];
  if (!f || std::fread(b, 1, 4, f.get()) != 4) return false;
  const std::uint32_t sig = le(b, 4);
  return sig == kLocalSig || sig == kEndSig;
}

std::vector<ZipMember> zipMembers(const std::string& path) {
  const File f = openRead(path);
  std::vector<unsigned char> tail;
  const std::uint64_t end_at = findEnd(f.get(), path, tail);
  unsigned char e[kEndSize];
  readAt(f.get(), end_at, e, kEndSize, path);
  const std::uint32_t disk = le(e + 4, 2), cd_disk = le(e + 6, 2), count = le(e + 10, 2);
  const std::uint32_t cd_size = le(e + 12, 4), cd_at = le(e + 16, 4);
  if (count == 0xFFFF || cd_size == 0xFFFFFFFF || cd_at == 0xFFFFFFFF)
    throw ZipError(path +
                   ": a ZIP64 archive (over 4 GB or 65 535 members) is not read here; "
                   "unzip it and give the folder");
  if (disk != 0 || cd_disk != 0 || le(e + 8, 2) != count)
    throw ZipError(path + ": an archive split over several files is not read here");
  if (static_cast<std::uint64_t>(cd_at) + cd_size > end_at)
    throw ZipError(path + ": corrupt (the central directory lies beyond its end record)");
  std::vector<unsigned char> cd(cd_size);
  if (cd_size) readAt(f.get(), cd_at, cd.data(), cd_size, path);
  std::vector<ZipMember> out;
  std::size_t p = 0;
  for (std::uint32_t k = 0; k < count; ++k) {
    if (p + 46 > cd.size() || le(&cd[p], 4) != kCentralSig)
      throw ZipError(path + ": corrupt central directory (member " + std::to_string(k + 1) + ")");
    const unsigned char* h = &cd[p];
    const std::size_t n = le(h + 28, 2), extra = le(h + 30, 2), comment = le(h + 32, 2);
    if (p + 46 + n + extra + comment > cd.size())
      throw ZipError(path + ": corrupt central directory (member " + std::to_string(k + 1) + ")");
    ZipMember m;
    m.name.assign(reinterpret_cast<const char*>(h + 46), n);
    m.method = static_cast<std::uint16_t>(le(h + 10, 2));
    m.crc = le(h + 16, 4);
    m.compressed = le(h + 20, 4);
    m.size = le(h + 24, 4);
    m.header_offset = le(h + 42, 4);
    if (le(h + 8, 2) & 1u) throw ZipError(path + ": " + m.name + " is encrypted");
    if (m.size == 0xFFFFFFFF || m.compressed == 0xFFFFFFFF || m.header_offset == 0xFFFFFFFF)
      throw ZipError(path + ": " + m.name + " is a ZIP64 member (over 4 GB); unzip it");
    out.push_back(std::move(m));
    p += 46 + n + extra + comment;
  }
  return out;
}

void extractZipMember(const std::string& path, const ZipMember& m, const std::string& out_path) {
  const std::string what = path + ": " + m.name;
  if (m.method != 0 && m.method != 8)
    throw ZipError(what + ": compression method " + std::to_string(m.method) +
                   " is not read here (stored and deflated are)");
  const File f = openRead(path);
  unsigned char h[30];
  readAt(f.get(), m.header_offset, h, sizeof h, what);
  if (le(h, 4) != kLocalSig)
    throw ZipError(what + ": corrupt (no local header where it should be)");
  const std::uint64_t data_at = m.header_offset + 30 + le(h + 26, 2) + le(h + 28, 2);
  if (std::fseek(f.get(), static_cast<long>(data_at), SEEK_SET) != 0)
    throw ZipError(what + ": the archive ends early (cut short?)");
  File out(std::fopen(out_path.c_str(), "wb"), &std::fclose);
  if (!out) throw ZipError(out_path + ": cannot be written: " + std::strerror(errno));
  z_stream z{};
  if (m.method == 8 && inflateInit2(&z, -MAX_WBITS) != Z_OK)
    throw ZipError(what + ": inflate cannot start");
  std::vector<unsigned char> in(1 << 16), buf(1 << 16);
  std::uint64_t left = m.compressed, written = 0;
  std::uint32_t crc = static_cast<std::uint32_t>(crc32(0L, Z_NULL, 0));
  bool ended = m.method == 0;
  const auto emit = [&](const unsigned char* d, std::size_t n) {
    written += n;
    if (written > m.size) throw ZipError(what + ": more data than its header declares (corrupt)");
    crc = static_cast<std::uint32_t>(crc32(crc, d, static_cast<uInt>(n)));
    if (std::fwrite(d, 1, n, out.get()) != n) throw ZipError(out_path + ": cannot be written");
  };
  try {
    while (left > 0) {
      const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(left, in.size()));
      if (std::fread(in.data(), 1, n, f.get()) != n)
        throw ZipError(what + ": the archive ends early (cut short?)");
      left -= n;
      if (m.method == 0) {
        emit(in.data(), n);
        continue;
      }
      z.next_in = in.data();
      z.avail_in = static_cast<uInt>(n);
      do {  // until this input is used, and what it gives is out
        z.next_out = buf.data();
        z.avail_out = static_cast<uInt>(buf.size());
        const int rc = inflate(&z, Z_NO_FLUSH);
        if (rc == Z_BUF_ERROR) break;  // no progress: the next input is needed
        if (rc != Z_OK && rc != Z_STREAM_END)
          throw ZipError(what + ": corrupt deflate data (" + (z.msg ? z.msg : "inflate") + ")");
        emit(buf.data(), buf.size() - z.avail_out);
        ended = rc == Z_STREAM_END;
      } while (!ended && (z.avail_in > 0 || z.avail_out == 0));
    }
  } catch (...) {
    if (m.method == 8) inflateEnd(&z);
    throw;
  }
  if (m.method == 8) inflateEnd(&z);
  if (!ended || written != m.size)
    throw ZipError(what + ": " + std::to_string(written) + " bytes where its header declares " +
                   std::to_string(m.size) + " (corrupt)");
  if (crc != m.crc) throw ZipError(what + ": CRC-32 mismatch (corrupt)");
  if (std::fflush(out.get()) != 0) throw ZipError(out_path + ": cannot be written");
}

}  // namespace azimuth::io
