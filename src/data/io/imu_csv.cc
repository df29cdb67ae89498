// RUN/imu.csv[.gz] (contract.md): streamed through a fixed buffer and parsed
// with std::from_chars, one reused vector of field views, no per-field
// allocation; peak memory is the parsed samples (60 bytes each).
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <thread>
#include <vector>

#include <fast_float/fast_float.h>
#include <glog/logging.h>

#include "src/base/error.h"
#include "src/data/io/campaign_io.h"
#include "src/data/io/file_util.h"

namespace simucal {

namespace {

constexpr int kNumColumns = 7;  // t and six values
using ColumnNames = ImuCsvColumnNames;
static_assert(std::tuple_size<ColumnNames>::value == kNumColumns);

std::string JoinNames(const ColumnNames& names) {
  std::string out;
  for (const char* n : names) {
    if (!out.empty()) out += ',';
    out += n;
  }
  return out;
}

// A hint when the header is one field holding semicolons, tabs or spaces:
// the file is not comma-separated.
std::string DelimiterHint(const std::vector<std::string_view>& header) {
  if (header.size() != 1) return "";
  const std::string_view h = header[0];
  const char* what = h.find(';') != std::string_view::npos    ? "semicolons"
                     : h.find('\t') != std::string_view::npos ? "tabs"
                     : h.find(' ') != std::string_view::npos  ? "spaces"
                                                              : nullptr;
  if (what == nullptr) return "";
  return std::string("; the header is separated by ") + what +
         ", not commas: simucal reads comma-separated files with a decimal point (replace the separators by "
         "commas, and decimal commas by points)";
}

// What the header holds instead of the column `name` (names: the kind's
// seven): a data line where the header belongs, the name in capitals or
// with its unit attached, another name for the time; else its fields.
std::string NameHint(const std::vector<std::string_view>& header, const char* name, const ColumnNames& names) {
  bool all_numbers = !header.empty();
  for (std::string_view f : header) {
    double x;
    all_numbers = all_numbers && ParseNumber(f, &x) == NumberStatus::kOk;
  }
  if (all_numbers) return "; the first line is data: imu.csv begins with the header line " + JoinNames(names);
  const std::string_view want(name);
  const auto lower = [](std::string_view f) {
    std::string out(f);
    for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return out;
  };
  for (std::string_view f : header) {
    if (lower(f) == want) {
      return "; found '" + std::string(f) + "': column names are lower case, as written";
    }
    if (f.size() > want.size() && f.substr(0, want.size()) == want &&
        std::string_view("[( _").find(f[want.size()]) != std::string_view::npos) {
      return "; found '" + std::string(f) +
             "': a column's name carries no unit (campaign.yaml's imu.gyro_unit and imu.acc_unit give them; t is "
             "in seconds)";
    }
  }
  if (want == "t") {
    for (std::string_view f : header) {
      const std::string l = lower(f);
      if (l == "time" || l == "timestamp" || l == "stamp" || l == "time_s" || l == "t_s" || l == "sec" ||
          l == "seconds") {
        return "; found '" + std::string(f) + "': the time column is named t (seconds)";
      }
    }
  }
  std::string fields;
  for (size_t i = 0; i < header.size() && i < 12; ++i) fields += (i ? "," : "") + std::string(header[i]);
  return "; the header holds " + fields + (header.size() > 12 ? ",..." : "");
}

// Column index in the header of each of the kind's seven columns; throws
// for a missing or repeated one.
std::array<size_t, kNumColumns> FindColumns(const std::vector<std::string_view>& header,
                                            OutputKind kind, const std::string& path, int line) {
  const ColumnNames& names = ImuCsvColumns(kind);
  std::array<size_t, kNumColumns> index;
  for (int k = 0; k < kNumColumns; ++k) {
    const auto it = std::find(header.begin(), header.end(), names[k]);
    if (it == header.end()) {
      std::string msg = std::string("no column '") + names[k] + "' in the header (expected " +
                        JoinNames(names) + ")";
      const std::string delimiter = DelimiterHint(header);
      const OutputKind other =
          kind == OutputKind::kRate ? OutputKind::kIncrement : OutputKind::kRate;
      const ColumnNames& other_names = ImuCsvColumns(other);
      if (std::find(header.begin(), header.end(), other_names[1]) != header.end()) {
        msg += std::string("; this looks like ") + (other == OutputKind::kRate ? "a " : "an ") +
               OutputKindName(other) + " log; campaign.yaml says output: " +
               OutputKindName(kind);
      } else if (delimiter.empty()) {
        msg += NameHint(header, names[k], names);
      }
      throw InputError(path, line, msg + delimiter);
    }
    if (std::find(it + 1, header.end(), names[k]) != header.end()) {
      throw InputError(path, line, std::string("column '") + names[k] + "' appears twice");
    }
    index[k] = static_cast<size_t>(it - header.begin());
  }
  return index;
}

// The samples of an imu.csv[.gz] in file order, one line at a time: the
// one parser of ReadImuCsv and StreamImuCsv. Checks field counts, numbers
// and strictly ascending times, naming the file and line.
class ImuCsvParser {
 public:
  ImuCsvParser(const std::string& path, OutputKind kind) : path_(path), names_(ImuCsvColumns(kind)), lines_(path) {
    std::string_view line;
    if (!lines_.Next(&line)) {
      throw InputError(path, 0, "empty file: no header line (expected " + JoinNames(names_) + ")");
    }
    header_line_ = lines_.line_number();
    SplitCsvLine(line, &fields_);
    num_fields_ = fields_.size();
    // slot_[c]: which of the seven values column c holds, -1 for an extra column.
    slot_.assign(num_fields_, -1);
    const std::array<size_t, kNumColumns> index = FindColumns(fields_, kind, path, header_line_);
    for (int k = 0; k < kNumColumns; ++k) slot_[index[k]] = k;
    FindTemperatureColumns(*std::max_element(index.begin() + 1, index.end()));
  }

  // The number of thermometer columns (0, 1: temp_c, 2: temp_gyro_c and temp_acc_c).
  int temperature_columns() const { return static_cast<int>(temp_names_.size()); }

  // The storage a whole log will need, from the line density of the first
  // buffer (+10 % for longer numbers later; more grows the vectors); a
  // sample line takes at least 2 bytes a field, so a text of blank lines
  // (a small .gz) reserves no more than real samples of its size would need.
  size_t EstimatedSamples() const {
    const double size = static_cast<double>(lines_.size_hint());
    return static_cast<size_t>(std::min(1.1 * size * lines_.first_lines_per_byte(),
                                        size / (2.0 * static_cast<double>(num_fields_)))) + 2;
  }

  // The next sample; false at the end of the file.
  // temp (may be null) receives the thermometer columns' values, in the
  // order gyro (or the one), accelerometer.
  bool Next(double* t, std::array<double, 6>* v, int* line_number, std::array<double, 2>* temp = nullptr) {
    std::string_view line;
    if (!lines_.Next(&line)) return false;
    const int n = lines_.line_number();
    SplitCsvRow(line, num_fields_, path_, n, header_line_, &fields_);
    double row[kNumColumns + 2];
    for (size_t c = 0; c < num_fields_; ++c) {
      const int k = slot_[c];
      if (k < 0) continue;
      const NumberStatus status = ParseNumber(fields_[c], &row[k]);
      if (status != NumberStatus::kOk) {
        throw InputError(path_, n, "column '" + ColumnName(k) + "': " + DescribeNumberError(fields_[c], status));
      }
      if (k >= kNumColumns) {
        const std::string implausible = ImplausibleTemperature(row[k]);
        if (!implausible.empty()) throw InputError(path_, n, "column '" + ColumnName(k) + "': " + implausible);
      }
    }
    if (temp != nullptr) {
      for (int j = 0; j < temperature_columns(); ++j) (*temp)[j] = row[kNumColumns + j];
    }
    if (count_ > 0 && !(row[0] > last_t_)) {
      const std::string where = " (line " + std::to_string(last_line_) + ")";
      if (row[0] == last_t_) {
        throw InputError(path_, n,
                         "duplicate time " + FormatShortest(row[0]) + ": the previous sample" + where +
                             " has the same time; times must be strictly ascending");
      }
      throw InputError(path_, n,
                       "time goes backwards: " + FormatShortest(row[0]) + " after the previous sample's " +
                           FormatShortest(last_t_) + where + "; times must be strictly ascending");
    }
    *t = last_t_ = row[0];
    *v = {row[1], row[2], row[3], row[4], row[5], row[6]};
    *line_number = last_line_ = n;
    ++count_;
    return true;
  }

  // Throws unless the file held at least two samples (call at its end).
  // The name of value slot k (the seven columns, then the thermometers).
  std::string ColumnName(int k) const { return k < kNumColumns ? names_[k] : temp_names_[k - kNumColumns]; }

  // The thermometer columns (contract "Extensions"): temp_c, or both of
  // temp_gyro_c and temp_acc_c, each after the six sensor columns (the
  // last of which is column last_sensor).
  void FindTemperatureColumns(size_t last_sensor) {
    auto find = [&](const char* name) -> std::optional<size_t> {
      const auto it = std::find(fields_.begin(), fields_.end(), name);
      if (it == fields_.end()) return std::nullopt;
      if (std::find(it + 1, fields_.end(), name) != fields_.end()) {
        throw InputError(path_, header_line_, std::string("column '") + name + "' appears twice");
      }
      return static_cast<size_t>(it - fields_.begin());
    };
    const std::optional<size_t> one = find("temp_c"), gyro = find("temp_gyro_c"), acc = find("temp_acc_c");
    if (one && (gyro || acc)) {
      throw InputError(path_, header_line_,
                       std::string("columns 'temp_c' and '") + (gyro ? "temp_gyro_c" : "temp_acc_c") +
                           "' both: give temp_c (one thermometer) or temp_gyro_c and temp_acc_c (one a triad)");
    }
    if (gyro.has_value() != acc.has_value()) {
      throw InputError(path_, header_line_,
                       std::string("column '") + (gyro ? "temp_gyro_c" : "temp_acc_c") + "' without '" +
                           (gyro ? "temp_acc_c" : "temp_gyro_c") +
                           "': a unit with one thermometer a triad gives both, one thermometer is temp_c");
    }
    std::vector<std::pair<std::string, size_t>> columns;
    if (one) columns.push_back({"temp_c", *one});
    if (gyro) columns = {{"temp_gyro_c", *gyro}, {"temp_acc_c", *acc}};
    for (const auto& [name, index] : columns) {
      if (index < last_sensor) {
        throw InputError(path_, header_line_,
                         "column '" + name + "' is column " + std::to_string(index + 1) + ", before the sensor column '" +
                             std::string(fields_[last_sensor]) + "' (column " + std::to_string(last_sensor + 1) +
                             "): the temperature columns come after the six sensor columns");
      }
      slot_[index] = kNumColumns + static_cast<int>(temp_names_.size());
      temp_names_.push_back(name);
    }
  }

  void CheckCount() const {
    if (count_ < 2) {
      throw InputError(path_, 0,
                       "only " + std::to_string(count_) + " sample(s) after the header; at least 2 are needed");
    }
  }

 private:
  std::string path_;
  const ColumnNames& names_;
  StreamedLines lines_;
  int header_line_ = 0;
  size_t num_fields_ = 0;
  std::vector<int> slot_;
  std::vector<std::string> temp_names_;  // the thermometer columns, in ImuLog's order (gyro, acc)
  std::vector<std::string_view> fields_;  // reused: no allocation per line
  size_t count_ = 0;
  double last_t_ = 0.0;
  int last_line_ = 0;
};

// Time stamps in milliseconds (or micro-, nanoseconds) instead of seconds:
// a median dt of half a second or more over many samples is no IMU's.
// The median of the first intervals is enough (and costs nothing).
void CheckTimeUnit(const ImuLog& log, const std::string& path) {
  constexpr size_t kMinSamples = 200, kIntervals = 10000;
  if (log.size() < kMinSamples) return;
  const size_t n = std::min(log.size() - 1, kIntervals);
  std::vector<double> dt(n);
  for (size_t i = 0; i < n; ++i) dt[i] = log.t[i + 1] - log.t[i];
  std::nth_element(dt.begin(), dt.begin() + n / 2, dt.end());
  const double median = dt[n / 2];
  if (median < 0.5) return;
  const char* unit = median < 200.0 ? "milliseconds" : median < 2e5 ? "microseconds" : "nanoseconds";
  const double factor = median < 200.0 ? 1e3 : median < 2e5 ? 1e6 : 1e9;
  throw InputError(path, log.line[1],
                   std::string("time stamps look like ") + unit + ": the median interval of the first " +
                       std::to_string(n + 1) + " samples is " + FormatShortest(median) +
                       ", no IMU's sample interval in seconds; column 't' must be in seconds (divide it by " +
                       FormatShortest(factor) + ")");
}

// ---------------------------------------------------------------------------
// The parallel reader of a plain imu.csv (issue 18): the text after the
// header is cut into chunks of a few MiB, each read with pread and parsed by
// one of `threads` threads into its own arrays, which are appended to the
// log in file order. A line belongs to the chunk its first byte lies in.
// Only the common case is parsed here: data lines of numbers separated by
// single commas, comment and blank lines. Anything else (blanks inside a
// line, a field that is not a plain finite number, a wrong field count,
// times not ascending, a file that changes while read) gives up, and the
// sequential parser above reads the whole file again: it gives the same
// samples for a clean file and the one message for a faulty one.

constexpr size_t kHeaderProbeBytes = size_t{64} << 10;
constexpr size_t kMaxChunkBytes = size_t{4} << 20;
constexpr size_t kMinChunkBytes = size_t{256} << 10;
constexpr size_t kChunkOverhangBytes = size_t{64} << 10;  // read past the chunk for its last line

// What ReadImuCsvParallel needs of the header.
struct CsvLayout {
  int header_line = 0;      // its line number
  uint64_t data_begin = 0;  // offset of the first byte after the header line
  std::vector<int> slot;    // per field, which of the seven values (-1: an extra column)
  double lines_per_byte = 0.0;  // in the probe, for reserving
};

// Reads exactly bytes at offset; false on a short read or an error.
bool PreadExactly(int fd, char* p, size_t bytes, uint64_t offset) {
  while (bytes > 0) {
    const ssize_t n = ::pread(fd, p, bytes, static_cast<off_t>(offset));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    p += n;
    offset += static_cast<uint64_t>(n);
    bytes -= static_cast<size_t>(n);
  }
  return true;
}

// The header of the file open as fd, of file_bytes: false when the
// sequential parser should read the file (it gives the message of an empty
// file, a header without data, a header too long for the probe). Throws
// the sequential parser's error for a header without the kind's columns.
bool ReadLayout(int fd, uint64_t file_bytes, const std::string& path, OutputKind kind, CsvLayout* layout) {
  std::vector<char> probe(static_cast<size_t>(std::min<uint64_t>(file_bytes, kHeaderProbeBytes)));
  if (probe.empty() || !PreadExactly(fd, probe.data(), probe.size(), 0)) return false;
  const std::string_view text(probe.data(), probe.size());
  CsvLines lines(text);
  std::string_view header;
  if (!lines.Next(&header)) return false;
  const size_t header_end = static_cast<size_t>(header.data() - probe.data()) + header.size();
  const size_t nl = text.find('\n', header_end);
  if (nl == std::string_view::npos || nl + 1 >= text.size()) return false;
  layout->header_line = lines.line_number();
  layout->data_begin = nl + 1;
  std::vector<std::string_view> fields;
  SplitCsvLine(header, &fields);
  layout->slot.assign(fields.size(), -1);
  const std::array<size_t, kNumColumns> index = FindColumns(fields, kind, path, layout->header_line);
  for (int k = 0; k < kNumColumns; ++k) layout->slot[index[k]] = k;
  // A log with thermometer columns is left to the sequential parser, which
  // reads and checks them (the chunks carry the seven columns only).
  for (const char* name : {"temp_c", "temp_gyro_c", "temp_acc_c"}) {
    if (std::find(fields.begin(), fields.end(), name) != fields.end()) return false;
  }
  layout->lines_per_byte = static_cast<double>(std::count(text.begin(), text.end(), '\n')) / text.size();
  return true;
}

// The samples of one chunk; line numbers counted from the chunk's first
// line (1-based) plus line_base: made absolute when the chunk is appended,
// or at once when the chunk is parsed straight into the log's arrays (one
// thread: every chunk is the next in order).
struct ChunkSamples {
  SampleVector<double> t;
  SampleVector<std::array<double, 6>> v;
  SampleVector<int> line;
  int line_base = 0;   // added to each line number
  int lines = 0;       // lines starting in the chunk (data, comments, blanks)
  bool clean = false;  // parsed in full; false: the sequential parser decides
  bool done = false;   // parsed (clean or not)
};

inline bool IsNumberStart(char c) { return (c >= '0' && c <= '9') || c == '-' || c == '.'; }

// One field's number at p (text up to end): false unless it is a plain
// finite number ParseNumber reads as the same value. fast_float and
// std::from_chars round alike (both exactly); they differ on text beyond a
// double's range (fast_float gives 0 or inf), so a zero is read again by
// ParseNumber, and a non-finite value is left to the sequential parser.
inline bool ParseField(const char** p, const char* end, double* value) {
  const char* begin = *p;
  if (begin == end || !IsNumberStart(*begin)) return false;
  const fast_float::from_chars_result r = fast_float::from_chars(begin, end, *value);
  if (r.ec != std::errc() || !std::isfinite(*value)) return false;
  if (*value == 0.0 && ParseNumber(std::string_view(begin, static_cast<size_t>(r.ptr - begin)), value) != NumberStatus::kOk) {
    return false;
  }
  *p = r.ptr;
  return true;
}

// Parses the lines starting in [begin, stop) of text (which holds each such
// line whole, up to end) into out. *out stays unclean on anything the fast
// path does not handle.
void ParseChunk(const char* begin, const char* stop, const char* end, const std::vector<int>& slot,
                ChunkSamples* out) {
  const size_t num_fields = slot.size();
  const char* p = begin;
  double row[kNumColumns] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  while (p < stop) {
    ++out->lines;
    const char c = *p;
    if (c == '#' || c == ' ' || c == '\t' || c == '\r' || c == '\n') {
      // A comment or blank line is skipped (CsvLines' rules); a data line
      // with blanks before it is not the fast path's.
      const char* nl = static_cast<const char*>(std::memchr(p, '\n', static_cast<size_t>(end - p)));
      const char* line_end = nl != nullptr ? nl : end;
      const char* content_end = line_end > p && line_end[-1] == '\r' ? line_end - 1 : line_end;
      const char* q = p;
      while (q < content_end && (*q == ' ' || *q == '\t')) ++q;
      if (q != content_end && *q != '#') return;
      p = nl != nullptr ? nl + 1 : end;
      continue;
    }
    for (size_t f = 0; f < num_fields; ++f) {
      const int k = slot[f];
      if (k >= 0) {
        if (!ParseField(&p, end, &row[k])) return;
      } else {
        while (p < end && *p != ',' && *p != '\n' && *p != '\r') ++p;  // an extra column, not read
      }
      if (f + 1 < num_fields) {
        if (p == end || *p != ',') return;
        ++p;
      }
    }
    if (p < end && *p == '\r') ++p;
    if (p < end) {
      if (*p != '\n') return;
      ++p;
    }
    if (!out->t.empty() && !(row[0] > out->t.back())) return;
    out->t.push_back(row[0]);
    out->v.push_back({row[1], row[2], row[3], row[4], row[5], row[6]});
    out->line.push_back(out->line_base + out->lines);
  }
  out->clean = true;
}

// The samples of the file open as fd, or false for the sequential parser.
bool ReadImuCsvParallel(int fd, uint64_t file_bytes, const CsvLayout& layout, int threads, ImuLog* log) {
  const uint64_t data_bytes = file_bytes - layout.data_begin;
  const uint64_t chunk_bytes =
      std::clamp<uint64_t>(data_bytes / (4 * static_cast<uint64_t>(threads)), kMinChunkBytes, kMaxChunkBytes);
  const size_t chunks = static_cast<size_t>((data_bytes + chunk_bytes - 1) / chunk_bytes);
  const auto estimate = static_cast<size_t>(1.1 * static_cast<double>(data_bytes) * layout.lines_per_byte) + 2;
  ReserveLarge(&log->t, estimate);
  ReserveLarge(&log->v, estimate);
  ReserveLarge(&log->line, estimate);

  std::vector<ChunkSamples> parsed(chunks);
  std::mutex m;
  size_t next = 0;       // the next chunk to parse
  size_t appended = 0;   // chunks appended to the log, in order
  int line_base = layout.header_line;  // lines before the next chunk to append
  bool failed = false;
  // On one thread each chunk is parsed onto the end of the log's own arrays
  // (ParseChunk's time check then spans the chunks): no copy of 60 bytes a
  // sample, and no second set of arrays to fault in.
  const bool direct = threads == 1 || chunks == 1;
  // Appends the parsed chunks from `appended` on while they are clean and
  // in time order (under m).
  const auto append_ready = [&] {
    while (!failed && appended < chunks && parsed[appended].done) {
      ChunkSamples& c = parsed[appended];
      if (direct) {
        log->t = std::move(c.t);
        log->v = std::move(c.v);
        log->line = std::move(c.line);
        line_base += c.lines;
        c = ChunkSamples();
        ++appended;
        continue;
      }
      if (!c.t.empty() && !log->t.empty() && !(c.t.front() > log->t.back())) {
        failed = true;
        break;
      }
      log->t.insert(log->t.end(), c.t.begin(), c.t.end());
      log->v.insert(log->v.end(), c.v.begin(), c.v.end());
      for (int l : c.line) log->line.push_back(line_base + l);
      line_base += c.lines;
      c = ChunkSamples();
      ++appended;
    }
  };
  const auto work = [&] {
    std::vector<char, HugePageAllocator<char>> text;
    for (;;) {
      size_t k;
      {
        std::lock_guard<std::mutex> lock(m);
        if (failed || next == chunks) return;
        k = next++;
      }
      ChunkSamples c;
      if (direct) {
        c.t = std::move(log->t);
        c.v = std::move(log->v);
        c.line = std::move(log->line);
        c.line_base = line_base;
      }
      try {
        // The chunk's line starts lie in [a, b); its text is read from a - 1
        // (to see whether a line starts at a) to the end of the line that
        // starts last before b.
        const uint64_t a = layout.data_begin + k * chunk_bytes;
        const uint64_t b = std::min(file_bytes, a + chunk_bytes);
        const uint64_t from = k == 0 ? a : a - 1;
        uint64_t to = std::min(file_bytes, b + kChunkOverhangBytes);
        bool ok = true;
        for (;;) {
          text.resize(static_cast<size_t>(to - from));
          if (!PreadExactly(fd, text.data(), text.size(), from)) {
            ok = false;
            break;
          }
          const char* last = text.data() + (b - 1 - from);  // the line starting last before b ends at a '\n' from here
          if (to == file_bytes ||
              std::memchr(last, '\n', static_cast<size_t>(text.data() + text.size() - last)) != nullptr) {
            break;
          }
          to = std::min(file_bytes, to + (to - from));  // a long line: read more
        }
        if (ok) {
          const char* base = text.data();
          const char* begin = base;
          if (k > 0) {
            const void* nl = std::memchr(base, '\n', static_cast<size_t>(b - from));
            begin = nl == nullptr ? base + (b - from) : static_cast<const char*>(nl) + 1;
          }
          const char* stop = base + (b - from);
          const char* end = base + text.size();
          if (begin < stop) {
            const char* nl_end = static_cast<const char*>(std::memchr(stop - 1, '\n', static_cast<size_t>(end - (stop - 1))));
            if (nl_end != nullptr) end = nl_end + 1;
            const size_t expect = static_cast<size_t>(static_cast<double>(end - begin) * layout.lines_per_byte * 1.1) + 16;
            // Room for the chunk; the log's own arrays (one thread) grow
            // geometrically when the header's probe underestimated the
            // lines, never chunk by chunk.
            const auto room = [expect](auto* v) {
              if (v->capacity() < v->size() + expect) v->reserve(std::max(2 * v->capacity(), v->size() + expect));
            };
            room(&c.t);
            room(&c.v);
            room(&c.line);
            ParseChunk(begin, stop, end, layout.slot, &c);
          } else {
            c.clean = true;  // no line starts in this chunk
          }
        }
      } catch (...) {
        c.clean = false;  // out of memory, say: the sequential parser decides
      }
      c.done = true;
      std::lock_guard<std::mutex> lock(m);
      if (!c.clean) failed = true;
      parsed[k] = std::move(c);
      append_ready();
    }
  };
  std::vector<std::thread> helpers;
  for (int i = 1; i < threads && static_cast<size_t>(i) < chunks; ++i) {
    try {
      helpers.emplace_back(work);
    } catch (const std::system_error&) {
      break;  // no thread to be had: fewer helpers
    }
  }
  work();
  for (std::thread& h : helpers) h.join();
  return !failed && appended == chunks;
}

// ReadImuCsv's parallel route for a plain file: false when the sequential
// parser must read it (a .gz, a small file, anything the fast path leaves).
bool TryReadImuCsvParallel(const std::string& path, OutputKind kind, int threads, ImuLog* log) {
  if (EndsWith(path, ".gz")) return false;
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  struct stat st;
  CsvLayout layout;
  bool ok = ::fstat(fd, &st) == 0 && S_ISREG(st.st_mode);
  try {
    ok = ok && ReadLayout(fd, static_cast<uint64_t>(st.st_size), path, kind, &layout);
  } catch (...) {
    ::close(fd);
    throw;  // the header's error, as the sequential parser gives it
  }
  if (ok) {
    ::posix_fadvise(fd, 0, 0, POSIX_FADV_SEQUENTIAL);
    log->kind = kind;
    ok = ReadImuCsvParallel(fd, static_cast<uint64_t>(st.st_size), layout, threads, log);
  }
  ::close(fd);
  if (!ok) *log = ImuLog();
  return ok && log->size() >= 2;
}

}  // namespace

ImuLog ReadImuCsv(const std::string& path, OutputKind kind, int threads) {
  {
    ImuLog log;
    if (TryReadImuCsvParallel(path, kind, std::max(1, threads), &log)) {
      CheckTimeUnit(log, path);
      return log;
    }
  }
  ImuCsvParser parser(path, kind);
  ImuLog log;
  log.kind = kind;
  // The samples are streamed, never the whole text in memory.
  const size_t estimate = parser.EstimatedSamples();
  ReserveLarge(&log.t, estimate);
  ReserveLarge(&log.v, estimate);
  ReserveLarge(&log.line, estimate);
  const int thermometers = parser.temperature_columns();
  if (thermometers > 0) ReserveLarge(&log.temp_gyro_c, estimate);
  if (thermometers > 1) ReserveLarge(&log.temp_acc_c, estimate);
  double t;
  std::array<double, 6> v;
  std::array<double, 2> temp;
  int line;
  while (parser.Next(&t, &v, &line, &temp)) {
    log.t.push_back(t);
    log.v.push_back(v);
    log.line.push_back(line);
    if (thermometers > 0) log.temp_gyro_c.push_back(temp[0]);
    if (thermometers > 1) log.temp_acc_c.push_back(temp[1]);
  }
  parser.CheckCount();
  CheckTimeUnit(log, path);
  return log;
}

void StreamImuCsv(const std::string& path, OutputKind kind, const ImuBlockSink& sink) {
  ImuCsvParser parser(path, kind);
  ImuBlockBuffer block;
  const int thermometers = parser.temperature_columns();
  if (thermometers > 0) block.temp_gyro_c.resize(ImuBlockBuffer::kCapacity);
  if (thermometers > 1) block.temp_acc_c.resize(ImuBlockBuffer::kCapacity);
  std::array<double, 2> temp;
  while (parser.Next(&block.t[block.size], &block.v[block.size], &block.line[block.size],
                     thermometers > 0 ? &temp : nullptr)) {
    if (thermometers > 0) block.temp_gyro_c[block.size] = temp[0];
    if (thermometers > 1) block.temp_acc_c[block.size] = temp[1];
    if (++block.size == ImuBlockBuffer::kCapacity) {
      if (!sink(block.View())) return;
      block.size = 0;
    }
  }
  parser.CheckCount();
  if (block.size > 0) sink(block.View());
}

OutputKind ImuCsvKind(const std::string& path) {
  StreamedLines lines(path);
  std::string_view line;
  if (!lines.Next(&line)) throw InputError(path, 0, "empty file: no header line");
  std::vector<std::string_view> fields;
  SplitCsvLine(line, &fields);
  for (OutputKind kind : {OutputKind::kIncrement, OutputKind::kRate}) {
    if (std::find(fields.begin(), fields.end(), ImuCsvColumns(kind)[1]) != fields.end()) return kind;
  }
  throw InputError(path, lines.line_number(),
                   "the header names neither an increment log (" + JoinNames(ImuCsvColumns(OutputKind::kIncrement)) +
                       ") nor a rate log (" + JoinNames(ImuCsvColumns(OutputKind::kRate)) + ")" + DelimiterHint(fields));
}

void StreamReadAhead(const std::function<void(const ImuBlockSink&)>& stream, const ImuBlockSink& sink,
                     size_t depth) {
  CHECK_GE(depth, 1u);
  std::vector<ImuBlockBuffer> ring(depth);
  size_t head = 0, tail = 0, count = 0;  // next slot to fill, next to hand over, full slots
  bool done = false, stop = false;
  std::exception_ptr failure;
  std::mutex m;
  std::condition_variable not_full, not_empty;
  std::thread reader([&] {
    try {
      stream([&](const ImuBlock& b) {
        std::unique_lock<std::mutex> lock(m);
        not_full.wait(lock, [&] { return count < depth || stop; });
        if (stop) return false;
        ImuBlockBuffer& slot = ring[head];
        lock.unlock();  // the slot is free: the sink is on another one
        std::copy(b.t, b.t + b.size, slot.t.begin());
        std::copy(b.v, b.v + b.size, slot.v.begin());
        std::copy(b.line, b.line + b.size, slot.line.begin());
        auto copy_temps = [&](const double* from, std::vector<double>* to) {
          if (from == nullptr) return to->clear();
          to->resize(ImuBlockBuffer::kCapacity);
          std::copy(from, from + b.size, to->begin());
        };
        copy_temps(b.temp_gyro_c, &slot.temp_gyro_c);
        copy_temps(b.temp_acc_c, &slot.temp_acc_c);
        slot.size = b.size;
        lock.lock();
        head = (head + 1) % depth;
        ++count;
        not_empty.notify_one();
        return !stop;
      });
    } catch (...) {
      std::lock_guard<std::mutex> lock(m);
      failure = std::current_exception();
    }
    std::lock_guard<std::mutex> lock(m);
    done = true;
    not_empty.notify_one();
  });
  auto finish = [&] {
    {
      std::lock_guard<std::mutex> lock(m);
      stop = true;
    }
    not_full.notify_one();
    reader.join();
  };
  for (;;) {
    std::unique_lock<std::mutex> lock(m);
    not_empty.wait(lock, [&] { return count > 0 || done; });
    if (count == 0) break;
    const ImuBlockBuffer& slot = ring[tail];
    lock.unlock();
    bool more = false;
    try {
      more = sink(slot.View());
    } catch (...) {
      finish();
      throw;
    }
    lock.lock();
    tail = (tail + 1) % depth;
    --count;
    not_full.notify_one();
    if (!more) {
      lock.unlock();
      finish();
      return;
    }
  }
  reader.join();
  if (failure) std::rethrow_exception(failure);
}

std::string ImuCsvHeader(OutputKind kind, int thermometers) {
  CHECK(thermometers >= 0 && thermometers <= 2);
  const char* temps[] = {"", ",temp_c", ",temp_gyro_c,temp_acc_c"};
  return JoinNames(ImuCsvColumns(kind)) + temps[thermometers] + "\n";
}

void AppendImuCsvLine(std::string* out, double t, const std::array<double, 6>& v, const double* temp_gyro_c,
                      const double* temp_acc_c) {
  AppendFixed(out, t, 6);
  for (double x : v) {
    *out += ',';
    AppendGeneral(out, x, 12);
  }
  for (const double* temp : {temp_gyro_c, temp_acc_c}) {
    if (temp == nullptr) continue;
    *out += ',';
    AppendFixed(out, *temp, 4);
  }
  *out += '\n';
}

void WriteImuCsv(const ImuLog& log, const std::string& path) {
  CHECK_EQ(log.t.size(), log.v.size());
  const int thermometers = log.temp_acc_c.empty() ? (log.temp_gyro_c.empty() ? 0 : 1) : 2;
  CHECK(thermometers == 0 || log.temp_gyro_c.size() == log.size());
  CHECK(thermometers < 2 || log.temp_acc_c.size() == log.size());
  std::string out = ImuCsvHeader(log.kind, thermometers);
  out.reserve(out.size() + log.size() * 128);
  for (size_t i = 0; i < log.size(); ++i) {
    const bool finite = std::isfinite(log.t[i]) &&
                        std::all_of(log.v[i].begin(), log.v[i].end(),
                                    [](double x) { return std::isfinite(x); }) &&
                        (thermometers < 1 || std::isfinite(log.temp_gyro_c[i])) &&
                        (thermometers < 2 || std::isfinite(log.temp_acc_c[i]));
    if (!finite) {
      throw InputError(path, 0, "cannot write sample " + std::to_string(i) + ": not finite");
    }
    if (i > 0 && !(log.t[i] > log.t[i - 1])) {
      throw InputError(path, 0,
                       "cannot write sample " + std::to_string(i) +
                           ": time not after the previous sample's");
    }
    AppendImuCsvLine(&out, log.t[i], log.v[i], thermometers > 0 ? &log.temp_gyro_c[i] : nullptr,
                     thermometers > 1 ? &log.temp_acc_c[i] : nullptr);
  }
  WriteFileAtomic(path, out);
}

}  // namespace simucal
