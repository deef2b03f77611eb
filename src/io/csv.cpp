#include "azimuth/io/csv.hpp"

#include "azimuth/io/output.hpp"

#include <zlib.h>

#include <unistd.h>
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>

namespace azimuth::io {

namespace {
std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}
std::string trim(const std::string& s) {
  size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return s.substr(b, e - b);
}
std::string where(const std::string& file, long line, const std::string& column) {
  std::string w = file;
  if (line > 0) w += ":" + std::to_string(line);
  if (!column.empty()) w += ": column '" + column + "'";
  return w;
}
}  // namespace

InputError::InputError(const std::string& file, long line, const std::string& column,
                       const std::string& message)
    : std::runtime_error(where(file, line, column) + ": " + message), file_(file), line_(line) {}

// The bytes of the input: a plain file or a gzip stream (one or more members), read in blocks.
// Corrupt and truncated gzip data and data after the last member are errors, named as such.
struct CsvReader::Impl {
  std::FILE* f = nullptr;
  bool owns = false;
  bool gzip = false;
  bool z_open = false;
  z_stream z{};
  std::vector<unsigned char> in = std::vector<unsigned char>(1 << 16);
  std::vector<char> out = std::vector<char>(1 << 16);
  std::size_t out_pos = 0, out_len = 0;
  bool eof = false;
  bool member_done = false;  ///< the current gzip member ended; more input may start another

  ~Impl() {
    if (z_open) inflateEnd(&z);
    if (f && owns) std::fclose(f);
  }
  std::size_t readRaw(unsigned char* dst, std::size_t n) { return std::fread(dst, 1, n, f); }

  /// Fills `out`; false at the end of the data. Throws std::runtime_error with the reason.
  bool fill() {
    out_pos = out_len = 0;
    if (eof) return false;
    if (!gzip) {
      out_len = std::fread(out.data(), 1, out.size(), f);
      if (out_len == 0) {
        if (std::ferror(f))
          throw std::runtime_error(std::string("read error: ") + std::strerror(errno));
        eof = true;
        return false;
      }
      return true;
    }
    while (out_len == 0) {
      if (z.avail_in == 0) {
        z.next_in = in.data();
        z.avail_in = static_cast<uInt>(readRaw(in.data(), in.size()));
        if (std::ferror(f))
          throw std::runtime_error(std::string("read error: ") + std::strerror(errno));
        if (z.avail_in == 0) {
          if (!member_done)
            throw std::runtime_error("truncated gzip stream (the file ends inside it)");
          eof = true;
          return false;
        }
      }
      if (member_done) {
        // Another member must start with the gzip magic; anything else is trailing garbage.
        if (z.next_in[0] != 0x1f || (z.avail_in >= 2 && z.next_in[1] != 0x8b))
          throw std::runtime_error("data after the end of the gzip stream");
        inflateReset(&z);
        member_done = false;
      }
      z.next_out = reinterpret_cast<Bytef*>(out.data());
      z.avail_out = static_cast<uInt>(out.size());
      const int rc = inflate(&z, Z_NO_FLUSH);
      out_len = out.size() - z.avail_out;
      if (rc == Z_STREAM_END) {
        member_done = true;
      } else if (rc == Z_DATA_ERROR || rc == Z_NEED_DICT || rc == Z_MEM_ERROR ||
                 rc == Z_STREAM_ERROR) {
        throw std::runtime_error(std::string("corrupt gzip data: ") +
                                 (z.msg ? z.msg : "inflate failed"));
      }
    }
    return true;
  }
  /// The next byte, or -1 at the end.
  int get() {
    if (out_pos == out_len && !fill()) return -1;
    return static_cast<unsigned char>(out[out_pos++]);
  }
  int peek() {
    if (out_pos == out_len && !fill()) return -1;
    return static_cast<unsigned char>(out[out_pos]);
  }
};

CsvReader::CsvReader(const std::string& path) : path_(path), impl_(std::make_unique<Impl>()) {
  // Every resource is owned by impl_, so a throw below releases it.
  if (path == "-") {
    impl_->f = stdin;
    path_ = "<stdin>";
  } else {
    impl_->f = std::fopen(path.c_str(), "rb");
    impl_->owns = true;
  }
  if (!impl_->f)
    throw InputError(path_, 0, "", std::string("cannot open: ") + std::strerror(errno));
  // gzip or plain, by the magic bytes.
  unsigned char magic[2] = {0, 0};
  const std::size_t n = impl_->readRaw(magic, 2);
  if (n == 2 && magic[0] == 0x1f && magic[1] == 0x8b) {
    impl_->gzip = true;
    if (inflateInit2(&impl_->z, 15 + 16) != Z_OK) throw InputError(path_, 0, "", "zlib failed");
    impl_->z_open = true;
    impl_->in[0] = magic[0];
    impl_->in[1] = magic[1];
    impl_->z.next_in = impl_->in.data();
    impl_->z.avail_in = 2;
  } else {
    for (std::size_t i = 0; i < n; ++i) impl_->out[i] = static_cast<char>(magic[i]);
    impl_->out_len = n;
  }
  std::string line;
  while (readLine(line)) {
    if (line_ == 1 && line.size() >= 3 && line.compare(0, 3, "\xEF\xBB\xBF") == 0)
      line.erase(0, 3);  // a UTF-8 byte-order mark
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    split(line, header_);
    for (auto& h : header_) h = trim(h);
    for (std::size_t i = 0; i < header_.size(); ++i) {
      if (header_[i].empty() && header_.size() > 1)
        throw InputError(path_, line_, "", "column " + std::to_string(i + 1) + " has no name");
      for (std::size_t j = 0; j < i; ++j)
        if (lower(header_[i]) == lower(header_[j]))
          throw InputError(path_, line_, header_[i],
                           "duplicate column name (columns " + std::to_string(j + 1) + " and " +
                               std::to_string(i + 1) + ")");
    }
    return;
  }
  throw InputError(path_, line_, "", "empty file: no header line");
}

CsvReader::~CsvReader() = default;

bool CsvReader::readLine(std::string& out) {
  out.clear();
  Impl& im = *impl_;
  int c;
  try {
    c = im.get();
    if (c < 0) return false;
    for (; c >= 0; c = im.get()) {
      if (c == '\n') break;
      if (c == '\r') {  // CR LF or a lone CR (old Mac line endings)
        if (im.peek() == '\n') im.get();
        break;
      }
      if (c == 0)
        throw InputError(path_, line_ + 1, "", "NUL byte in the text (a binary or corrupt file?)");
      if (out.size() >= kMaxLineBytes)
        throw InputError(path_, line_ + 1, "",
                         "line longer than " + std::to_string(kMaxLineBytes) + " bytes");
      out += static_cast<char>(c);
    }
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(path_, line_ + 1, "", e.what());
  }
  ++line_;
  return true;
}

void CsvReader::split(const std::string& line, std::vector<std::string>& out) const {
  out.clear();
  size_t start = 0;
  while (true) {
    const size_t comma = line.find(',', start);
    out.push_back(
        line.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
}

int CsvReader::findColumn(const std::vector<std::string>& names) const {
  for (const auto& n : names) {
    const std::string ln = lower(n);
    for (size_t i = 0; i < header_.size(); ++i)
      if (lower(header_[i]) == ln) return static_cast<int>(i);
  }
  return -1;
}

bool CsvReader::next() {
  while (readLine(buffer_)) {
    if (trim(buffer_).empty()) continue;
    split(buffer_, fields_);
    if (fields_.size() != header_.size())
      throw InputError(path_, line_, "",
                       "expected " + std::to_string(header_.size()) +
                           " fields as in the header, found " + std::to_string(fields_.size()));
    return true;
  }
  return false;
}

double CsvReader::number(int col) const {
  const std::string s = trim(fields_.at(static_cast<size_t>(col)));
  if (s.empty()) return std::nan("");
  const std::string l = lower(s);
  if (l == "nan" || l == "-nan") return std::nan("");
  const char* b = s.c_str();
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(b, &end);
  if (end == b || *end != '\0')
    throw InputError(path_, line_, header_.at(static_cast<size_t>(col)),
                     "not a number: '" + s + "'");
  return v;
}

namespace {
bool endsWith(const std::string& s, const char* suffix) {
  const std::size_t n = std::strlen(suffix);
  return s.size() >= n && s.compare(s.size() - n, n, suffix) == 0;
}
constexpr std::size_t kWriteBlock = 1 << 16;
}  // namespace

CsvWriter::CsvWriter(const std::string& path) : path_(path) {
  // A regular file is written under a temporary name beside it and renamed into place by close().
  if (path != "-" && writesAtomically(path)) temp_ = temporaryBeside(path);
  const std::string& target = temp_.empty() ? path : temp_;
  if (path == "-") {
    f_ = stdout;
  } else if (endsWith(path, ".gz")) {
    gz_ = gzopen(target.c_str(), "wb6");
    owns_ = true;
    if (!gz_) throw InputError(path, 0, "", std::string("cannot write: ") + std::strerror(errno));
  } else {
    f_ = std::fopen(target.c_str(), "w");
    owns_ = true;
    if (!f_) throw InputError(path, 0, "", std::string("cannot write: ") + std::strerror(errno));
  }
  buf_.reserve(kWriteBlock + 4096);
}
CsvWriter::~CsvWriter() {
  // Not closed: the run failed. What was written is discarded; the target is left as it was.
  if (gz_) gzclose(static_cast<gzFile>(gz_));
  if (f_ && owns_) std::fclose(f_);
  if (!temp_.empty()) std::remove(temp_.c_str());
}
void CsvWriter::commit() {
  if (temp_.empty()) return;
  const std::string temp = temp_;
  temp_.clear();
  if (std::rename(temp.c_str(), path_.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(temp.c_str());
    throw InputError(path_, 0, "", "cannot move the finished file into place: " + why);
  }
}
void CsvWriter::write(const char* data, std::size_t n) {
  if (gz_) {
    if (n > 0 &&
        gzwrite(static_cast<gzFile>(gz_), data, static_cast<unsigned>(n)) != static_cast<int>(n))
      throw InputError(path_, 0, "", "write failed");
  } else if (f_ && n > 0 && std::fwrite(data, 1, n, f_) != n) {
    throw InputError(path_, 0, "", std::string("write failed: ") + std::strerror(errno));
  }
}
void CsvWriter::flush() {
  write(buf_.data(), buf_.size());
  buf_.clear();
  if (f_ && std::fflush(f_) != 0)
    throw InputError(path_, 0, "", std::string("write failed: ") + std::strerror(errno));
}
void CsvWriter::close() {
  if (!f_ && !gz_) return;
  write(buf_.data(), buf_.size());
  buf_.clear();
  if (gz_) {
    const int rc = gzclose(static_cast<gzFile>(gz_));
    gz_ = nullptr;
    if (rc != Z_OK) throw InputError(path_, 0, "", "write failed");
    commit();
    return;
  }
  std::FILE* f = f_;
  f_ = nullptr;
  if (std::fflush(f) != 0) {
    if (owns_) std::fclose(f);
    throw InputError(path_, 0, "", std::string("write failed: ") + std::strerror(errno));
  }
  if (owns_ && std::fclose(f) != 0)
    throw InputError(path_, 0, "", std::string("write failed: ") + std::strerror(errno));
  commit();
}
void CsvWriter::separator() {
  if (row_started_) buf_ += ',';
  row_started_ = true;
}
void CsvWriter::writeHeader(const std::vector<std::string>& names) {
  for (const auto& n : names) field(n);
  endRow();
}
void CsvWriter::field(double v, int digits) {
  separator();
  if (std::isnan(v)) {
    buf_ += "nan";
    return;
  }
  char tmp[64];
  const int n = std::snprintf(tmp, sizeof(tmp), "%.*g", digits, v == 0.0 ? 0.0 : v);  // no "-0"
  buf_.append(tmp, static_cast<std::size_t>(n));
}
void CsvWriter::field(long v) {
  separator();
  buf_ += std::to_string(v);
}
void CsvWriter::field(const std::string& s) {
  separator();
  buf_ += s;
}
void CsvWriter::endRow() {
  buf_ += '\n';
  row_started_ = false;
  if (buf_.size() >= kWriteBlock) {
    write(buf_.data(), buf_.size());
    buf_.clear();
  }
}

}  // namespace azimuth::io
