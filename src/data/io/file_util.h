// File helpers shared by the readers and writers of src/io/: whole-file
// reading (mapped, or gunzipped by name), atomic writing, CSV line splitting and fast
// number parsing and formatting (std::from_chars / std::to_chars).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "src/base/format.h"
#include "src/base/huge_page_allocator.h"

namespace simucal {

bool EndsWith(std::string_view s, std::string_view suffix);
bool PathExists(const std::string& path);
bool IsDirectory(const std::string& path);
// dir + "/" + name, without doubling a trailing slash of dir.
std::string JoinPath(const std::string& dir, const std::string& name);
// A path as written in a file of folder dir: absolute as it is, otherwise
// relative to dir.
std::string PathFrom(const std::string& dir, const std::string& path);
// True when the two files hold the same bytes (read in pieces, stopping at
// the first difference; files of different sizes are not read). Throws
// InputError when either cannot be read.
bool SameFileBytes(const std::string& a, const std::string& b);

// The bytes of a whole file, read-only: memory-mapped, or gunzipped into
// memory when the name ends in ".gz". Throws InputError when the file
// cannot be read or the gzip stream is corrupt.
class FileContents {
 public:
  explicit FileContents(const std::string& path);
  ~FileContents();
  FileContents(const FileContents&) = delete;
  FileContents& operator=(const FileContents&) = delete;

  std::string_view view() const { return view_; }

 private:
  void* map_ = nullptr;  // the mapping of a plain file, or nullptr
  size_t map_bytes_ = 0;
  std::string data_;  // the decompressed bytes of a .gz file
  std::string_view view_;
};

// Writes content to PATH.tmp.PID and renames it to path (gzip-compressed,
// with a fixed header, when the name ends in ".gz"), so a failure never
// leaves a partial file; throws InputError on failure after removing the
// temporary file.
void WriteFileAtomic(const std::string& path, std::string_view content);

// The same, for content too large to hold: appended in pieces to
// PATH.tmp.PID (gzip when the name ends in ".gz") and renamed to path by
// Commit(); destroyed without Commit() (an exception on the way), the
// temporary file is removed and path is untouched. Throws InputError on a
// write failure.
class AtomicFileWriter {
 public:
  explicit AtomicFileWriter(const std::string& path);
  ~AtomicFileWriter();
  AtomicFileWriter(const AtomicFileWriter&) = delete;
  AtomicFileWriter& operator=(const AtomicFileWriter&) = delete;

  void Append(std::string_view content);
  void Commit();

 private:
  [[noreturn]] void Fail(const std::string& why);

  std::string path_, tmp_;
  void* file_ = nullptr;  // FILE*, or gzFile when gzip_
  bool gzip_ = false;
};

enum class NumberStatus { kOk, kNotANumber, kNotFinite, kOutOfRange };

// Parses the whole of text (no surrounding blanks) as a decimal number;
// a leading '+' is accepted. NaN and infinity give kNotFinite.
NumberStatus ParseNumber(std::string_view text, double* value);

// "'TEXT' is not a number" and the like, for status != kOk; TEXT is cut
// to a readable length.
std::string DescribeNumberError(std::string_view text, NumberStatus status);

// s without leading and trailing spaces and tabs.
std::string_view TrimBlanks(std::string_view s);

// Splits a CSV line at commas into fields without their blanks.
void SplitCsvLine(std::string_view line, std::vector<std::string_view>* fields);

// SplitCsvLine of a data row (line_number of path) that must have the
// header's (header_line's) num_fields fields; throws InputError otherwise.
void SplitCsvRow(std::string_view line, size_t num_fields, const std::string& path, int line_number,
                 int header_line, std::vector<std::string_view>* fields);

// Iterates the lines of a CSV text: a UTF-8 byte-order mark, line ends
// "\n" or "\r\n", blank lines and comment lines (first non-blank '#') are
// skipped.
class CsvLines {
 public:
  // skip_bom: the text is the start of a file (a chunk of StreamedLines
  // after the first is not).
  explicit CsvLines(std::string_view text, bool skip_bom = true);
  // The next non-comment line; false at the end of the text.
  bool Next(std::string_view* line);
  // 1-based line number of the line last returned.
  int line_number() const { return line_number_; }

 private:
  std::string_view text_;
  size_t pos_ = 0;
  int line_number_ = 0;
};

// The lines of a text file (plain, or gzip when the name ends in ".gz"), by
// the rules of CsvLines, streamed through a buffer of a few MiB: the file is
// never whole in memory, so a reader's peak memory is that of what it
// keeps. Throws InputError when the file cannot be read or the gzip stream
// is corrupt or truncated (after the complete lines before the failure,
// naming the last of them).
class StreamedLines {
 public:
  explicit StreamedLines(const std::string& path);
  ~StreamedLines();
  StreamedLines(const StreamedLines&) = delete;
  StreamedLines& operator=(const StreamedLines&) = delete;

  bool Next(std::string_view* line);
  int line_number() const { return base_line_ + lines_.line_number(); }
  // The text's size in bytes (for a .gz, from its trailer: a hint only).
  size_t size_hint() const { return size_hint_; }
  // Line ends per byte in the first buffer of text (for sizing a reader's
  // storage before it has seen the whole file).
  double first_lines_per_byte() const { return first_lines_per_byte_; }

 private:
  bool Refill();  // false at the end of the file

  std::string path_;
  int fd_ = -1;
  void* gz_ = nullptr;  // gzFile when the name ends in ".gz"
  size_t size_hint_ = 0;
  double first_lines_per_byte_ = 0.0;
  std::vector<char, HugePageAllocator<char>> buffer_;  // 4 MiB: two page faults, not 1024
  size_t kept_ = 0;      // bytes of a partial line kept at the front of buffer_
  size_t filled_ = 0;    // bytes of buffer_ holding text
  bool at_end_ = false;  // the file is read to its end
  std::string gzip_error_;  // zlib's error, thrown once the lines before it are consumed
  bool first_ = true;
  int base_line_ = 0;
  CsvLines lines_{std::string_view()};
};

// reserve(n) on the storage of a large log (a SampleVector, whose
// allocator maps huge pages: a page fault per 2 MiB instead of per 4 KiB,
// which dominated reading a log on virtual machines, 1.6 s per 400 MB).
template <class Vector>
void ReserveLarge(Vector* v, size_t n) {
  v->reserve(n);
}

// Appends v in fixed notation with the given number of decimals.
void AppendFixed(std::string* out, double v, int decimals);
// Appends v in general notation (like %.Ng) with N significant digits.
void AppendGeneral(std::string* out, double v, int significant_digits);
// The same as new strings, for messages.
std::string FormatFixed(double v, int decimals);
std::string FormatGeneral(double v, int significant_digits);
// FormatShortest: src/base/format.h.

}  // namespace simucal
