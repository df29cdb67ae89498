// File helpers shared by the readers and writers of src/io/: whole-file
// reading (mapped, or gunzipped by name), atomic writing, CSV line splitting and fast
// number parsing and formatting (std::from_chars / std::to_chars).
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace simucal {

bool EndsWith(std::string_view s, std::string_view suffix);
bool PathExists(const std::string& path);
bool IsDirectory(const std::string& path);
// dir + "/" + name, without doubling a trailing slash of dir.
std::string JoinPath(const std::string& dir, const std::string& name);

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

// Iterates the lines of a CSV text: a UTF-8 byte-order mark, line ends
// "\n" or "\r\n", blank lines and comment lines (first non-blank '#') are
// skipped.
class CsvLines {
 public:
  explicit CsvLines(std::string_view text);
  // The next non-comment line; false at the end of the text.
  bool Next(std::string_view* line);
  // 1-based line number of the line last returned.
  int line_number() const { return line_number_; }

 private:
  std::string_view text_;
  size_t pos_ = 0;
  int line_number_ = 0;
};

// Appends v in fixed notation with the given number of decimals.
void AppendFixed(std::string* out, double v, int decimals);
// Appends v in general notation (like %.Ng) with N significant digits.
void AppendGeneral(std::string* out, double v, int significant_digits);
// The shortest text that reads back as exactly v.
std::string FormatShortest(double v);

}  // namespace simucal
