// Streaming CSV reading and writing (host side). Files may be gzip-compressed; "-" is standard
// input / output. Rows are read one at a time: memory does not grow with the file's length.
#pragma once

#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace azimuth::io {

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

/// Reads a CSV file with one header line. Fields are separated by ','; surrounding whitespace
/// is trimmed; "#" starts a comment line only before the header. Lines end in LF, CR LF or CR;
/// a UTF-8 byte-order mark is skipped; a line longer than kMaxLineBytes, a NUL byte, duplicate
/// or unnamed columns, corrupt or truncated gzip data and data after the gzip stream are
/// errors (InputError naming the file and line).
class CsvReader {
 public:
  static constexpr std::size_t kMaxLineBytes = 1 << 20;
  explicit CsvReader(const std::string& path);
  ~CsvReader();
  CsvReader(const CsvReader&) = delete;
  CsvReader& operator=(const CsvReader&) = delete;

  const std::string& path() const { return path_; }
  const std::vector<std::string>& header() const { return header_; }
  /// Index of the first header among `names` (case-insensitive), or -1.
  int findColumn(const std::vector<std::string>& names) const;

  /// Reads the next data row into fields(); false at end of file. Blank lines are skipped.
  bool next();
  const std::vector<std::string>& fields() const { return fields_; }
  long lineNumber() const { return line_; }

  /// Field `col` of the current row as a number. "nan", "NaN" and an empty field give NaN;
  /// anything else that is not a number throws InputError naming the line and column.
  double number(int col) const;

 private:
  bool readLine(std::string& out);
  void split(const std::string& line, std::vector<std::string>& out) const;

  std::string path_;
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::vector<std::string> header_;
  std::vector<std::string> fields_;
  std::string buffer_;
  long line_ = 0;
};

/// Writes CSV rows to a file or standard output ("-"); a path ending in ".gz" is gzip-compressed.
/// Rows are formatted into a buffer and written in blocks; flush() pushes what is buffered. A
/// regular file is written under a temporary name beside it and renamed into place by close();
/// a writer destroyed without close() (an error) discards what it wrote and leaves the target
/// as it was.
class CsvWriter {
 public:
  explicit CsvWriter(const std::string& path);
  ~CsvWriter();
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;
  void writeHeader(const std::vector<std::string>& names);
  /// Appends one field; numbers use the shortest round-trip-safe form with `digits` digits.
  void field(double v, int digits = 9);
  void field(long v);
  void field(const std::string& s);
  void endRow();
  /// Writes out what is buffered (after each row when writing to a pipe or terminal).
  void flush();
  void close();

 private:
  void separator();
  void write(const char* data, std::size_t n);
  void commit();
  std::string path_;
  std::string temp_;  ///< the temporary file being written, renamed to path_ by close()
  std::FILE* f_ = nullptr;
  void* gz_ = nullptr;  // gzFile when compressing
  bool owns_ = false;
  bool row_started_ = false;
  std::string buf_;
};

}  // namespace azimuth::io
