// Streaming CSV reading and writing (host side). Files may be gzip-compressed; "-" is standard
// input / output. Rows are read one at a time: memory does not grow with the file's length.
#pragma once

#include <cstdint>
#include <cstdio>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "azimuth/io/output.hpp"

namespace azimuth::io {

/// `s` in ASCII lower case (column names, file names and the like are matched without case).
std::string lowerCase(std::string s);

/// An input error that names the file, line (1-based) and, where known, the column.
class InputError : public std::runtime_error {
 public:
  InputError(const std::string& file, long line, const std::string& column,
             const std::string& message);
  const std::string& file() const { return file_; }
  long line() const { return line_; }

 private:
  std::string file_;
  long line_;
};

/// The input itself failed (a read error: a device unplugged, a connection reset), as opposed
/// to what it holds being malformed.
class ReadError : public InputError {
 public:
  using InputError::InputError;
};

/// Reads a CSV file with one header line. Fields are separated by ',', ';' or a tab: the one that
/// occurs most often in the header line (',' on a tie); surrounding whitespace is trimmed; a field
/// in double quotes may hold the separator ("" is a quote). "#" starts a comment line only before
/// the header. Lines end in LF, CR LF or CR; a UTF-8 byte-order mark is skipped; a line longer
/// than kMaxLineBytes, a NUL byte, duplicate or unnamed columns, corrupt or truncated gzip data
/// and data after the gzip stream are errors (InputError naming the file and line). Input is read
/// as it arrives: a row is returned as soon as its line is complete (a pipe or a terminal is not
/// read ahead).
class CsvReader {
 public:
  static constexpr std::size_t kMaxLineBytes = 1 << 20;
  /// `header` empty: the first line is the header; otherwise these are the column names, every
  /// line is data and the separator is the one of the first line.
  explicit CsvReader(const std::string& path, const std::vector<std::string>& header = {});
  /// Reads from an open descriptor (a serial port, a socket, a pipe; not gzip), which it closes.
  /// `header` empty: the first line is the header; otherwise these are the column names and every
  /// line is data. A line equal to the header line is skipped (a device that restarts prints it
  /// again).
  /// `stop`, when given, is asked when a read is interrupted by a signal, from the header on
  /// (setInterrupt): a device that never sends a header can still be stopped.
  CsvReader(int fd, const std::string& name, const std::vector<std::string>& header = {},
            std::function<bool()> stop = {});
  ~CsvReader();
  CsvReader(const CsvReader&) = delete;
  CsvReader& operator=(const CsvReader&) = delete;

  const std::string& path() const { return path_; }
  const std::vector<std::string>& header() const { return header_; }
  /// The input is a pipe, a terminal, a socket or a device (data arrive as they are produced).
  bool live() const;
  /// Continues on a new descriptor (the device came back); what was buffered of the old one is
  /// dropped (a partial line included).
  void reattach(int fd);
  /// Called with every line read from now on, as read, before it is parsed (the header was read
  /// by the constructor: headerLine()).
  void setLineSink(std::function<void(const std::string&)> sink) { sink_ = std::move(sink); }
  /// Asked when a read is interrupted by a signal: true ends the input as if it had ended.
  void setInterrupt(std::function<bool()> stop);
  /// Called before a read that will wait (nothing has arrived yet): the moment to show what
  /// was read so far (the live page's last row when a device pauses).
  void setBeforeWait(std::function<void()> hook);
  /// Steady-clock time [ns] at which the last bytes of the current row were read.
  std::int64_t arrivalNs() const { return arrival_ns_; }
  /// The header line as read (empty when the names were given).
  const std::string& headerLine() const { return header_line_; }
  /// The line just read was the input's last and had no line ending (a file cut while written).
  bool lastLineCut() const { return unterminated_; }
  /// The field separator found in the header line (or, with the names given, the first line).
  char delimiter() const { return delim_; }
  /// Index of the first header among `names` (case-insensitive), or -1.
  int findColumn(const std::vector<std::string>& names) const;

  /// Reads the next data row; false at end of file. Blank lines are skipped.
  bool next();
  /// Field `col` of the current row, trimmed and unquoted (valid until the next call to next()).
  std::string_view field(int col) const;
  /// Every field of the current row as strings.
  std::vector<std::string> fields() const;
  std::size_t fieldCount() const { return spans_.size(); }
  long lineNumber() const { return line_; }
  /// The current row's line as read (without its line ending).
  const std::string& lineText() const { return buffer_; }

  /// Field `col` of the current row as a number. "nan", "NaN" and an empty field give NaN;
  /// anything else that is not a number throws InputError naming the line and column (a quoted
  /// number and a decimal comma are named as such).
  double number(int col) const;

 private:
  bool readLine(std::string& out);
  void split(const std::string& line);
  void readHeader();
  void useHeader(const std::vector<std::string>& header);
  void checkHeader();

  std::string path_;
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::vector<std::string> header_;
  struct Span {
    std::uint32_t begin, end;
    std::uint8_t quoted;  ///< 0 plain, 1 quoted (in buffer_), 2 quoted with "" (in unquoted_)
  };
  std::vector<Span> spans_;
  std::string unquoted_;  ///< fields that held "" escapes, unescaped (spans point into it)
  std::string buffer_;
  char delim_ = ',';
  bool delim_known_ = true;
  bool unterminated_ = false;  ///< the last line read ended without a line ending  ///< false while
                               ///< names were given and no line has been read
  long line_ = 0;
  std::string header_line_;  ///< the header as read (fd mode: a repeat of it is skipped)
  bool fd_mode_ = false;
  std::function<void(const std::string&)> sink_;
  std::int64_t arrival_ns_ = 0;
};

/// Writes v as printf's "%.*g" does (C locale) into out (at least 40 bytes) and returns the length,
/// without printf's cost: up to 15 digits and for |v| within 1e-22..1e22, v scaled by an exact
/// power of ten is rounded to an integer (near one half the exact rounding error, from an fma,
/// decides; an exact tie goes to printf); everything else goes to printf.
int formatGeneral(char* out, double v, int digits);

/// The shortest decimal (printf %g) that reads back within `tolerance_ulps` ulps of v (0: as v
/// exactly): numbers written for people and for other programs' source (generated headers).
std::string shortestDecimal(double v, int tolerance_ulps = 0);

/// Writes CSV rows to a file or standard output ("-"); a path ending in ".gz" is gzip-compressed.
/// Rows are formatted into a buffer and written in blocks; flush() pushes what is buffered. A
/// regular file is written under a temporary name beside it and renamed into place by close();
/// a writer destroyed without close() (an error) discards what it wrote and leaves the target
/// as it was.
class CsvWriter {
 public:
  /// kAtomic: a regular file is written under a temporary name and renamed into place by close()
  /// (a failed run leaves the old file as it was). kDirect: the named file itself, truncated,
  /// written as flushed (a live output: `tail -f` sees each row; a crash keeps the rows so far).
  enum class Mode { kAtomic, kDirect };
  explicit CsvWriter(const std::string& path, Mode mode = Mode::kAtomic);
  ~CsvWriter();
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;
  void writeHeader(const std::vector<std::string>& names);
  /// Appends one field; numbers use the shortest round-trip-safe form with `digits` digits.
  void field(double v, int digits = 9);
  /// A time stamp [s]: the fewest digits (12 to 15) that read back as the same double.
  void fieldTime(double v);
  void field(long v);
  void field(const std::string& s);
  void endRow();
  /// Writes out what is buffered.
  void flush();
  /// The output is a pipe, a terminal, a socket or a device (a reader sees rows as flushed).
  bool live() const;
  void close();

 private:
  void separator();
  void write(const char* data, std::size_t n);
  void commit();
  std::string path_;
  OutputPlan plan_;   ///< how the file is written (io/output.hpp)
  std::string temp_;  ///< the temporary file being written, renamed into place by close()
  std::FILE* f_ = nullptr;
  void* gz_ = nullptr;  // gzFile when compressing
  bool owns_ = false;
  bool row_started_ = false;
  std::string buf_;
};

}  // namespace azimuth::io
