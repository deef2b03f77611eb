#include "azimuth/io/csv.hpp"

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

struct CsvReader::Impl {
  gzFile gz = nullptr;
};

CsvReader::CsvReader(const std::string& path) : path_(path), impl_(std::make_unique<Impl>()) {
  if (path == "-") {
    const int fd = dup(STDIN_FILENO);
    impl_->gz = fd >= 0 ? gzdopen(fd, "rb") : nullptr;
    path_ = "<stdin>";
  } else {
    impl_->gz = gzopen(path.c_str(), "rb");  // reads plain files transparently
  }
  if (!impl_->gz)
    throw InputError(path_, 0, "", std::string("cannot open: ") + std::strerror(errno));
  gzbuffer(impl_->gz, 1 << 16);
  std::string line;
  while (readLine(line)) {
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    split(line, header_);
    for (auto& h : header_) h = trim(h);
    return;
  }
  throw InputError(path_, line_, "", "empty file: no header line");
}

CsvReader::~CsvReader() {
  if (impl_ && impl_->gz) gzclose(impl_->gz);
}

bool CsvReader::readLine(std::string& out) {
  out.clear();
  char chunk[4096];
  bool any = false;
  while (gzgets(impl_->gz, chunk, sizeof(chunk))) {
    any = true;
    out += chunk;
    if (!out.empty() && out.back() == '\n') break;
  }
  if (!any) {
    int err = 0;
    const char* msg = gzerror(impl_->gz, &err);
    if (err != Z_OK && err != Z_STREAM_END)
      throw InputError(path_, line_ + 1, "", std::string("read error: ") + msg);
    return false;
  }
  ++line_;
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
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
  if (path == "-") {
    f_ = stdout;
  } else if (endsWith(path, ".gz")) {
    gz_ = gzopen(path.c_str(), "wb6");
    owns_ = true;
    if (!gz_) throw InputError(path, 0, "", std::string("cannot write: ") + std::strerror(errno));
  } else {
    f_ = std::fopen(path.c_str(), "w");
    owns_ = true;
    if (!f_) throw InputError(path, 0, "", std::string("cannot write: ") + std::strerror(errno));
  }
  buf_.reserve(kWriteBlock + 4096);
}
CsvWriter::~CsvWriter() {
  try {
    if (f_ || gz_) close();
  } catch (...) {
    // A destructor must not throw; close() reports errors to callers that call it.
  }
}
void CsvWriter::write(const char* data, std::size_t n) {
  if (gz_) {
    if (n > 0 && gzwrite(static_cast<gzFile>(gz_), data, static_cast<unsigned>(n)) != static_cast<int>(n))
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
