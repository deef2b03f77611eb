#include "azimuth/io/csv.hpp"

#include <poll.h>

#include "azimuth/io/output.hpp"

#include <fast_float/fast_float.h>
#include <zlib.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <unordered_map>

namespace azimuth::io {

std::string lowerCase(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

namespace {
std::string lower(std::string s) {
  return lowerCase(std::move(s));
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

namespace {
struct ReadFailure : std::runtime_error {
  using std::runtime_error::runtime_error;
};
}  // namespace

// The bytes of the input: a plain file or a gzip stream (one or more members), read with read(2)
// so that a pipe or a terminal delivers what has arrived instead of waiting for a full block.
// Corrupt and truncated gzip data and data after the last member are errors, named as such.
struct CsvReader::Impl {
  int fd = -1;
  bool owns = false;
  bool gzip = false;
  bool z_open = false;
  z_stream z{};
  std::vector<unsigned char> in = std::vector<unsigned char>(1 << 16);
  std::vector<char> out = std::vector<char>(1 << 16);
  std::size_t out_pos = 0, out_len = 0;
  bool eof = false;
  std::function<bool()> stop;         ///< asked on EINTR: true ends the input
  std::function<void()> before_wait;  ///< setBeforeWait()
  std::int64_t fill_ns = 0;           ///< steady-clock time of the last read that returned data
  bool member_done = false;  ///< the current gzip member ended; more input may start another

  ~Impl() {
    if (z_open) inflateEnd(&z);
    if (fd >= 0 && owns) ::close(fd);
  }
  /// Up to n bytes, as many as are available (0 at the end). Throws on a read error.
  std::size_t readRaw(unsigned char* dst, std::size_t n) {
    for (;;) {
      if (stop && stop()) return 0;  // a signal that came before the read
      if (before_wait) {
        pollfd p{fd, POLLIN, 0};
        if (::poll(&p, 1, 0) == 0) before_wait();
      }
      const ssize_t r = ::read(fd, dst, n);
      if (r > 0)
        fill_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                      std::chrono::steady_clock::now().time_since_epoch())
                      .count();
      if (r >= 0) return static_cast<std::size_t>(r);
      if (errno == EINTR && stop && stop()) return 0;
      if (errno != EINTR) throw ReadFailure(std::string("read error: ") + std::strerror(errno));
    }
  }

  /// Fills `out`; false at the end of the data. Throws std::runtime_error with the reason.
  bool fill() {
    out_pos = out_len = 0;
    if (eof) return false;
    if (!gzip) {
      out_len = readRaw(reinterpret_cast<unsigned char*>(out.data()), out.size());
      if (out_len == 0) {
        eof = true;
        return false;
      }
      return true;
    }
    while (out_len == 0) {
      if (z.avail_in == 0) {
        z.next_in = in.data();
        z.avail_in = static_cast<uInt>(readRaw(in.data(), in.size()));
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

namespace {
bool isBlank(char c) {
  return c == ' ' || c == '\t' || c == '\v' || c == '\f';
}

/// The separator of a header line: the most frequent of ',', ';' and tab outside quotes.
char detectDelimiter(const std::string& line) {
  std::size_t comma = 0, semicolon = 0, tab = 0;
  bool quoted = false;
  for (char c : line) {
    if (c == '"') quoted = !quoted;
    if (quoted) continue;
    comma += c == ',';
    semicolon += c == ';';
    tab += c == '\t';
  }
  if (semicolon > comma && semicolon >= tab) return ';';
  if (tab > comma && tab > semicolon) return '\t';
  return ',';
}

std::string delimiterName(char d) {
  return d == '\t' ? "tab" : std::string("'") + d + "'";
}
}  // namespace

CsvReader::CsvReader(const std::string& path, const std::vector<std::string>& header)
    : path_(path), impl_(std::make_unique<Impl>()) {
  // Every resource is owned by impl_, so a throw below releases it.
  if (path == "-") {
    impl_->fd = STDIN_FILENO;
    path_ = "<stdin>";
  } else {
    impl_->fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    impl_->owns = true;
  }
  if (impl_->fd < 0)
    throw InputError(path_, 0, "", std::string("cannot open: ") + std::strerror(errno));
  // gzip or plain, by the magic bytes (a pipe may deliver them one at a time).
  unsigned char magic[2] = {0, 0};
  std::size_t n = 0;
  try {
    while (n < 2) {
      const std::size_t r = impl_->readRaw(magic + n, 2 - n);
      if (r == 0) break;
      n += r;
    }
  } catch (const std::exception& e) {
    throw InputError(path_, 0, "", e.what());
  }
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
  useHeader(header);
}

void CsvReader::useHeader(const std::vector<std::string>& header) {
  if (header.empty()) {
    readHeader();
    return;
  }
  header_ = header;
  delim_known_ = false;
  checkHeader();
}

void CsvReader::readHeader() {
  std::string line;
  while (readLine(line)) {
    if (line_ == 1 && line.size() >= 3 && line.compare(0, 3, "\xEF\xBB\xBF") == 0)
      line.erase(0, 3);  // a UTF-8 byte-order mark
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    delim_ = detectDelimiter(line);
    buffer_ = line;
    header_line_ = t;
    split(buffer_);
    header_ = fields();
    checkHeader();
    spans_.clear();
    return;
  }
  if (impl_->stop && impl_->stop())
    throw InputError(path_, line_, "", "stopped while waiting for the header line");
  throw InputError(path_, line_, "", "empty file: no header line");
}

void CsvReader::checkHeader() {
  // One pass with a hash of the lower-case names: 100 000 columns (a line under the limit) in
  // milliseconds (the pairwise check took over a minute).
  std::unordered_map<std::string, std::size_t> seen;
  seen.reserve(header_.size());
  for (std::size_t i = 0; i < header_.size(); ++i) {
    if (header_[i].empty() && header_.size() > 1)
      throw InputError(path_, line_, "", "column " + std::to_string(i + 1) + " has no name");
    const auto [at, added] = seen.emplace(lower(header_[i]), i);
    if (!added)
      throw InputError(path_, line_, header_[i],
                       "duplicate column name (columns " + std::to_string(at->second + 1) +
                           " and " + std::to_string(i + 1) + ")");
  }
}

CsvReader::CsvReader(int fd, const std::string& name, const std::vector<std::string>& header,
                     std::function<bool()> stop)
    : path_(name), impl_(std::make_unique<Impl>()), fd_mode_(true) {
  impl_->fd = fd;
  impl_->owns = true;
  impl_->stop = std::move(stop);
  useHeader(header);
}

void CsvReader::reattach(int fd) {
  if (impl_->fd >= 0 && impl_->owns) ::close(impl_->fd);
  impl_->fd = fd;
  impl_->owns = true;
  impl_->out_pos = impl_->out_len = 0;
  impl_->eof = false;
}

void CsvReader::setInterrupt(std::function<bool()> stop) {
  impl_->stop = std::move(stop);
}

void CsvReader::setBeforeWait(std::function<void()> hook) {
  impl_->before_wait = std::move(hook);
}

CsvReader::~CsvReader() = default;

namespace {
bool isLiveFd(int fd) {
  struct stat st {};
  if (fd < 0 || ::fstat(fd, &st) != 0) return false;
  return S_ISFIFO(st.st_mode) || S_ISCHR(st.st_mode) || S_ISSOCK(st.st_mode);
}
}  // namespace

bool CsvReader::live() const {
  return !impl_->gzip && isLiveFd(impl_->fd);
}

bool CsvReader::readLine(std::string& out) {
  out.clear();
  Impl& im = *impl_;
  // A line's fault (a NUL byte, too long) is thrown once the whole line is consumed, so that a
  // reader that goes on (a live stream counting malformed lines) goes on from the next line
  // (before, it read the same line again for ever).
  enum class Fault { kNone, kNul, kTooLong } fault = Fault::kNone;
  unterminated_ = false;
  try {
    if (im.out_pos == im.out_len && !im.fill()) return false;
    for (;;) {
      const char* b = im.out.data() + im.out_pos;
      const std::size_t avail = im.out_len - im.out_pos;
      const void* nl = std::memchr(b, '\n', avail);
      std::size_t len = nl ? static_cast<std::size_t>(static_cast<const char*>(nl) - b) : avail;
      if (const void* cr = std::memchr(b, '\r', len))
        len = static_cast<std::size_t>(static_cast<const char*>(cr) - b);
      if (fault == Fault::kNone && std::memchr(b, '\0', len)) fault = Fault::kNul;
      if (fault == Fault::kNone && out.size() + len > kMaxLineBytes) fault = Fault::kTooLong;
      if (fault != Fault::kTooLong) out.append(b, len);
      im.out_pos += len;
      if (len < avail) {  // a line ending
        const char c = im.out[im.out_pos++];
        if (c == '\r' && im.peek() == '\n') im.get();  // CR LF, or a lone CR (old Mac)
        break;
      }
      if (!im.fill()) {  // the last line has no line ending
        unterminated_ = true;
        break;
      }
    }
  } catch (const InputError&) {
    throw;
  } catch (const ReadFailure& e) {
    throw ReadError(path_, line_ + 1, "", e.what());
  } catch (const std::exception& e) {
    throw InputError(path_, line_ + 1, "", e.what());
  }
  ++line_;
  arrival_ns_ = im.fill_ns;
  if (fault != Fault::kNone) {
    if (sink_ && fault == Fault::kNul) sink_(out);  // a recording keeps the line as it came
    out.clear();
    throw InputError(path_, line_, "",
                     fault == Fault::kNul
                         ? std::string("NUL byte in the text (a binary or corrupt file?)")
                         : "line longer than " + std::to_string(kMaxLineBytes) + " bytes");
  }
  if (sink_) sink_(out);
  return true;
}

void CsvReader::split(const std::string& line) {
  spans_.clear();
  unquoted_.clear();
  const char* s = line.data();
  const std::size_t n = line.size();
  const auto u32 = [](std::size_t v) { return static_cast<std::uint32_t>(v); };
  if (std::memchr(s, '"', n) == nullptr) {  // the common case: no quotes
    std::size_t start = 0;
    for (;;) {
      const void* d = std::memchr(s + start, delim_, n - start);
      const std::size_t stop = d ? static_cast<std::size_t>(static_cast<const char*>(d) - s) : n;
      std::size_t b = start, e = stop;
      while (b < e && isBlank(s[b])) ++b;
      while (e > b && isBlank(s[e - 1])) --e;
      spans_.push_back({u32(b), u32(e), 0});
      if (!d) break;
      start = stop + 1;
    }
    return;
  }
  std::size_t i = 0;
  for (;;) {
    while (i < n && isBlank(s[i]) && s[i] != delim_) ++i;
    if (i < n && s[i] == '"') {
      // A quoted field: to the closing quote; "" inside is one quote.
      const std::size_t b = ++i;
      bool escaped = false;
      std::string text;
      for (;; ++i) {
        if (i >= n) throw InputError(path_, line_, "", "a quoted field is not closed");
        if (s[i] == '"') {
          if (i + 1 < n && s[i + 1] == '"') {
            escaped = true;
            text += '"';
            ++i;
            continue;
          }
          break;
        }
        text += s[i];
      }
      const std::size_t e = i++;
      while (i < n && isBlank(s[i]) && s[i] != delim_) ++i;
      if (i < n && s[i] != delim_)
        throw InputError(path_, line_, "", "text after the closing quote of a field");
      if (escaped) {
        const std::size_t at = unquoted_.size();
        unquoted_ += text;
        spans_.push_back({u32(at), u32(unquoted_.size()), 2});
      } else {
        spans_.push_back({u32(b), u32(e), 1});
      }
    } else {
      const std::size_t b = i;
      while (i < n && s[i] != delim_) ++i;
      std::size_t e = i;
      while (e > b && isBlank(s[e - 1])) --e;
      spans_.push_back({u32(b), u32(e), 0});
    }
    if (i >= n) break;
    ++i;  // the separator
  }
}

std::string_view CsvReader::field(int col) const {
  const Span& sp = spans_.at(static_cast<std::size_t>(col));
  const std::string& src = sp.quoted == 2 ? unquoted_ : buffer_;
  return std::string_view(src.data() + sp.begin, sp.end - sp.begin);
}

std::vector<std::string> CsvReader::fields() const {
  std::vector<std::string> out;
  out.reserve(spans_.size());
  for (std::size_t i = 0; i < spans_.size(); ++i) out.emplace_back(field(static_cast<int>(i)));
  return out;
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
    bool blank = true;
    for (std::size_t i = 0; blank && i < buffer_.size(); ++i) blank = isBlank(buffer_[i]);
    if (blank) continue;  // an empty line
    if (fd_mode_ && !header_line_.empty() && trim(buffer_) == header_line_) continue;
    if (!delim_known_) {  // names given, no header line: the first data line tells
      delim_ = detectDelimiter(buffer_);
      delim_known_ = true;
    }
    split(buffer_);
    if (spans_.size() != header_.size()) {
      std::string msg = "expected " + std::to_string(header_.size()) +
                        " fields as in the header, found " + std::to_string(spans_.size());
      if (header_.size() == 1 && spans_.size() == 1)
        msg += " (the header has one column: is the separator " + delimiterName(delim_) + "?)";
      throw InputError(path_, line_, "", msg);
    }
    return true;
  }
  return false;
}

double CsvReader::number(int col) const {
  const Span& sp = spans_.at(static_cast<std::size_t>(col));
  const std::string_view v = field(col);
  if (v.empty()) return std::nan("");
  const std::string& name = header_.at(static_cast<std::size_t>(col));
  if (sp.quoted != 0)
    throw InputError(path_, line_, name,
                     "quoted number \"" + std::string(v) +
                         "\": numbers must not be in quotes (export the file without quoting "
                         "numbers)");
  const char* b = v.data();
  const char* e = b + v.size();
  if (*b == '+' && e - b > 1) ++b;
  double x = 0;
  // fast_float (Debian's libfast-float-dev): correctly rounded like strtod, nan and inf included;
  // beyond double's range it gives +-inf or 0 as strtod does.
  const auto r = fast_float::from_chars(b, e, x);
  if (r.ptr == e && r.ec == std::errc()) return x;
  // A decimal comma ("1,5", "-0,25", "1.234,5"): a locale-formatted file.
  const std::size_t comma = v.find(',');
  if (comma != std::string_view::npos && comma > 0 && comma + 1 < v.size() &&
      std::isdigit(static_cast<unsigned char>(v[comma + 1])) &&
      std::isdigit(static_cast<unsigned char>(v[comma - 1])))
    throw InputError(path_, line_, name,
                     "decimal comma in '" + std::string(v) +
                         "': numbers must use '.' (the file looks locale-formatted; export it "
                         "with '.' as the decimal mark)");
  throw InputError(path_, line_, name, "not a number: '" + std::string(v) + "'");
}

namespace {
bool endsWith(const std::string& s, const char* suffix) {
  const std::size_t n = std::strlen(suffix);
  return s.size() >= n && s.compare(s.size() - n, n, suffix) == 0;
}
constexpr std::size_t kWriteBlock = 1 << 16;
}  // namespace

std::string shortestDecimal(double v, int tolerance_ulps) {
  char b[40];
  const double tolerance = tolerance_ulps * std::numeric_limits<double>::epsilon() * std::fabs(v);
  // From 6 digits up: %g drops trailing zeros, so 0.5 stays 0.5 and 10 stays 10 (not 1e+01).
  for (int digits = 6; digits <= 17; ++digits) {
    std::snprintf(b, sizeof(b), "%.*g", digits, v);
    if (std::fabs(std::strtod(b, nullptr) - v) <= tolerance) break;
  }
  return b;
}

CsvWriter::CsvWriter(const std::string& path, Mode mode) : path_(path) {
  // Standard output by any name is the process's own stream (opening /dev/stdout anew would
  // start a second file position at 0 and truncate what a redirect already holds).
  const bool to_stdout =
      path == "-" || path == "/dev/stdout" || path == "/dev/fd/1" || path == "/proc/self/fd/1";
  // A regular file is written under a temporary name beside it and renamed into place by close()
  // (io::planOutput: links followed, permissions kept, read-only refused).
  if (mode == Mode::kAtomic && !to_stdout) plan_ = planOutput(path);
  temp_ = plan_.target.empty() ? std::string() : plan_.write_to;
  const std::string target = plan_.write_to.empty() ? path : plan_.write_to;
  if (to_stdout) {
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
  if (!temp_.empty()) abandonOutput(plan_);
}
void CsvWriter::commit() {
  if (temp_.empty()) return;
  temp_.clear();
  finishOutput(plan_, path_);  // throws naming the file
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
bool CsvWriter::live() const {
  return f_ && !gz_ && temp_.empty() && isLiveFd(::fileno(f_));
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
namespace {

constexpr double kPow10[23] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                               1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                               1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

// The `digits`-digit integer m and decimal exponent x of |v| = a (a = m 10^(x - digits + 1),
// rounded as printf rounds): a scaled by an exact power of ten, one rounding, at most half an ulp
// of m. Near a tie (m's fraction within 2 ulp of one half) the exact rounding error, from an fma,
// decides. false: printf must decide (an exact tie, or outside the exact powers).
inline bool decimalDigits(double a, int digits, std::uint64_t& m, int& x) {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &a, sizeof bits);
  const int e2 = static_cast<int>((bits >> 52) & 0x7ff) - 1023;  // a = 1.f * 2^e2 (normal)
  // floor(e2 log10 2) (78913 / 2^18 = log10 2 to 6 digits): floor(log10 a) or one less; the loop
  // below moves it up when it is one less.
  x = (e2 * 78913) >> 18;
  const auto lo = static_cast<std::uint64_t>(kPow10[digits - 1]);
  const auto hi = static_cast<std::uint64_t>(kPow10[digits]);
  for (int tries = 0;; ++tries) {
    const int k = digits - 1 - x;
    if (tries > 3 || k > 22 || k < -22) return false;
    const double scaled = k >= 0 ? a * kPow10[k] : a / kPow10[-k];
    const auto whole = static_cast<std::uint64_t>(scaled);  // scaled < 2^53 here: exact floor
    const double d = (scaled - static_cast<double>(whole)) - 0.5;  // exact: the fraction less 1/2
    bool up = d > 0;
    if (std::fabs(d) <= 4.5e-16 * scaled) {
      // Near a tie: the rounding error of `scaled` decides. It is exact with an fma: a * 10^k -
      // scaled for a product, a - scaled * 10^-k (the remainder) for a quotient, and the sign of
      // the exact difference to the tie survives the one rounding of the sum.
      const double side = k >= 0 ? d + std::fma(a, kPow10[k], -scaled)
                                 : std::fma(d, kPow10[-k], std::fma(-scaled, kPow10[-k], a));
      if (side == 0) return false;  // an exact tie: printf's rounding rule decides
      up = side > 0;
    }
    m = whole + (up ? 1 : 0);
    if (m >= hi) {
      ++x;
    } else if (m < lo) {
      --x;
    } else {
      return true;
    }
  }
}

// Writes m (digits digits) with decimal exponent x as %g does: trailing zeros dropped, the
// exponent form below 1e-4 and from 10^digits.
inline int writeGeneral(char* out, bool negative, std::uint64_t m, int x, int digits) {
  char d[16];
  int i = digits;
  for (; i >= 2; i -= 2, m /= 100) {  // two digits at a time
    const auto r = static_cast<unsigned>(m % 100);
    d[i - 1] = static_cast<char>('0' + r % 10);
    d[i - 2] = static_cast<char>('0' + r / 10);
  }
  if (i == 1) d[0] = static_cast<char>('0' + m);
  int n = digits;
  while (n > 1 && d[n - 1] == '0') --n;  // %g drops trailing zeros
  char* o = out;
  if (negative) *o++ = '-';
  if (x < -4 || x >= digits) {
    *o++ = d[0];
    if (n > 1) {
      *o++ = '.';
      for (int k = 1; k < n; ++k) *o++ = d[k];
    }
    *o++ = 'e';
    *o++ = x < 0 ? '-' : '+';
    const int e = x < 0 ? -x : x;
    *o++ = static_cast<char>('0' + e / 10);
    *o++ = static_cast<char>('0' + e % 10);
  } else if (x >= 0) {
    for (int k = 0; k <= x; ++k) *o++ = k < n ? d[k] : '0';
    if (n > x + 1) {
      *o++ = '.';
      for (int k = x + 1; k < n; ++k) *o++ = d[k];
    }
  } else {
    *o++ = '0';
    *o++ = '.';
    for (int k = 0; k < -x - 1; ++k) *o++ = '0';
    for (int k = 0; k < n; ++k) *o++ = d[k];
  }
  return static_cast<int>(o - out);
}

}  // namespace

int formatGeneral(char* out, double v, int digits) {
  // printf's %.*g digits, computed exactly (decimalDigits), printf itself where that cannot.
  const auto printf_g = [&] { return std::snprintf(out, 40, "%.*g", digits, v); };
  if (!std::isfinite(v) || digits < 1 || digits > 15) return printf_g();
  if (v == 0.0) {
    out[0] = '0';
    return 1;
  }
  std::uint64_t m = 0;
  int x = 0;
  if (!decimalDigits(std::fabs(v), digits, m, x)) return printf_g();
  return writeGeneral(out, v < 0, m, x, digits);
}

void CsvWriter::field(double v, int digits) {
  separator();
  if (std::isnan(v)) {
    buf_ += "nan";
    return;
  }
  char tmp[64];
  const int n = formatGeneral(tmp, v == 0.0 ? 0.0 : v, digits);  // no "-0"
  buf_.append(tmp, static_cast<std::size_t>(n));
}
void CsvWriter::fieldTime(double v) {
  separator();
  if (std::isnan(v)) {
    buf_ += "nan";
    return;
  }
  // The fewest digits from 12 to 15 that read back as v: a stamp as the input had it (epoch
  // seconds with milliseconds need 13), never more digits than a double holds.
  char tmp[64];
  int n = 0;
  for (int digits = 12; digits <= 15; ++digits) {
    n = formatGeneral(tmp, v == 0.0 ? 0.0 : v, digits);
    tmp[n] = '\0';
    if (std::strtod(tmp, nullptr) == v) break;
  }
  buf_.append(tmp, static_cast<std::size_t>(n));
}
void CsvWriter::field(long v) {
  separator();
  char tmp[24];
  const auto r = std::to_chars(tmp, tmp + sizeof(tmp), v);
  buf_.append(tmp, static_cast<std::size_t>(r.ptr - tmp));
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
