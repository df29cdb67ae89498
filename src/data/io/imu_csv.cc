// RUN/imu.csv[.gz] (contract.md): streamed through a fixed buffer and parsed
// with std::from_chars, one reused vector of field views, no per-field
// allocation; peak memory is the parsed samples (60 bytes each).
#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <string_view>
#include <vector>

#include <glog/logging.h>

#include "src/base/error.h"
#include "src/data/io/campaign_io.h"
#include "src/data/io/file_util.h"

namespace simucal {

namespace {

constexpr int kNumColumns = 7;  // t and six values
using ColumnNames = std::array<const char*, kNumColumns>;
constexpr ColumnNames kRateColumns = {"t", "gx", "gy", "gz", "ax", "ay", "az"};
constexpr ColumnNames kIncrementColumns = {"t", "dthx", "dthy", "dthz", "dvx", "dvy", "dvz"};

const ColumnNames& ColumnsOf(OutputKind kind) {
  return kind == OutputKind::kRate ? kRateColumns : kIncrementColumns;
}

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

// Column index in the header of each of the kind's seven columns; throws
// for a missing or repeated one.
std::array<size_t, kNumColumns> FindColumns(const std::vector<std::string_view>& header,
                                            OutputKind kind, const std::string& path, int line) {
  const ColumnNames& names = ColumnsOf(kind);
  std::array<size_t, kNumColumns> index;
  for (int k = 0; k < kNumColumns; ++k) {
    const auto it = std::find(header.begin(), header.end(), names[k]);
    if (it == header.end()) {
      std::string msg = std::string("no column '") + names[k] + "' in the header (expected " +
                        JoinNames(names) + ")";
      const OutputKind other =
          kind == OutputKind::kRate ? OutputKind::kIncrement : OutputKind::kRate;
      const ColumnNames& other_names = ColumnsOf(other);
      if (std::find(header.begin(), header.end(), other_names[1]) != header.end()) {
        msg += std::string("; this looks like ") + (other == OutputKind::kRate ? "a " : "an ") +
               OutputKindName(other) + " log; campaign.yaml says output: " +
               OutputKindName(kind);
      }
      throw InputError(path, line, msg + DelimiterHint(header));
    }
    if (std::find(it + 1, header.end(), names[k]) != header.end()) {
      throw InputError(path, line, std::string("column '") + names[k] + "' appears twice");
    }
    index[k] = static_cast<size_t>(it - header.begin());
  }
  return index;
}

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

}  // namespace

ImuLog ReadImuCsv(const std::string& path, OutputKind kind) {
  StreamedLines lines(path);
  const ColumnNames& names = ColumnsOf(kind);
  std::string_view line;
  if (!lines.Next(&line)) {
    throw InputError(path, 0, "empty file: no header line (expected " + JoinNames(names) + ")");
  }
  const int header_line = lines.line_number();
  std::vector<std::string_view> fields;
  SplitCsvLine(line, &fields);
  const size_t num_fields = fields.size();
  // slot[c]: which of the seven values column c holds, -1 for an extra column.
  std::vector<int> slot(num_fields, -1);
  const std::array<size_t, kNumColumns> index = FindColumns(fields, kind, path, header_line);
  for (int k = 0; k < kNumColumns; ++k) slot[index[k]] = k;

  ImuLog log;
  log.kind = kind;
  // The samples are streamed, never the whole text in memory: storage is
  // sized from the line density of the first buffer (+10 % for longer
  // numbers later; more grows the vectors), and a sample line takes at least
  // 2 bytes a field, so a text of blank lines (a small .gz) reserves no more
  // than real samples of its size would need.
  const double size = static_cast<double>(lines.size_hint());
  const size_t estimate =
      static_cast<size_t>(std::min(1.1 * size * lines.first_lines_per_byte(),
                                   size / (2.0 * static_cast<double>(num_fields)))) + 2;
  ReserveLarge(&log.t, estimate);
  ReserveLarge(&log.v, estimate);
  ReserveLarge(&log.line, estimate);
  while (lines.Next(&line)) {
    const int n = lines.line_number();
    SplitCsvRow(line, num_fields, path, n, header_line, &fields);
    double row[kNumColumns];
    for (size_t c = 0; c < num_fields; ++c) {
      const int k = slot[c];
      if (k < 0) continue;
      const NumberStatus status = ParseNumber(fields[c], &row[k]);
      if (status != NumberStatus::kOk) {
        throw InputError(path, n,
                         std::string("column '") + names[k] + "': " +
                             DescribeNumberError(fields[c], status));
      }
    }
    if (!log.t.empty() && !(row[0] > log.t.back())) {
      const std::string where = " (line " + std::to_string(log.line.back()) + ")";
      if (row[0] == log.t.back()) {
        throw InputError(path, n,
                         "duplicate time " + FormatShortest(row[0]) +
                             ": the previous sample" + where +
                             " has the same time; times must be strictly ascending");
      }
      throw InputError(path, n,
                       "time goes backwards: " + FormatShortest(row[0]) +
                           " after the previous sample's " + FormatShortest(log.t.back()) +
                           where + "; times must be strictly ascending");
    }
    log.t.push_back(row[0]);
    log.v.push_back({row[1], row[2], row[3], row[4], row[5], row[6]});
    log.line.push_back(n);
  }
  if (log.size() < 2) {
    throw InputError(path, 0,
                     "only " + std::to_string(log.size()) +
                         " sample(s) after the header; at least 2 are needed");
  }
  CheckTimeUnit(log, path);
  return log;
}

OutputKind ImuCsvKind(const std::string& path) {
  StreamedLines lines(path);
  std::string_view line;
  if (!lines.Next(&line)) throw InputError(path, 0, "empty file: no header line");
  std::vector<std::string_view> fields;
  SplitCsvLine(line, &fields);
  for (OutputKind kind : {OutputKind::kIncrement, OutputKind::kRate}) {
    if (std::find(fields.begin(), fields.end(), ColumnsOf(kind)[1]) != fields.end()) return kind;
  }
  throw InputError(path, lines.line_number(),
                   "the header names neither an increment log (" + JoinNames(kIncrementColumns) +
                       ") nor a rate log (" + JoinNames(kRateColumns) + ")" + DelimiterHint(fields));
}

void WriteImuCsv(const ImuLog& log, const std::string& path) {
  CHECK_EQ(log.t.size(), log.v.size());
  const ColumnNames& names = ColumnsOf(log.kind);
  std::string out = JoinNames(names) + "\n";
  out.reserve(out.size() + log.size() * 128);
  for (size_t i = 0; i < log.size(); ++i) {
    const bool finite = std::isfinite(log.t[i]) &&
                        std::all_of(log.v[i].begin(), log.v[i].end(),
                                    [](double x) { return std::isfinite(x); });
    if (!finite) {
      throw InputError(path, 0, "cannot write sample " + std::to_string(i) + ": not finite");
    }
    if (i > 0 && !(log.t[i] > log.t[i - 1])) {
      throw InputError(path, 0,
                       "cannot write sample " + std::to_string(i) +
                           ": time not after the previous sample's");
    }
    AppendFixed(&out, log.t[i], 6);
    for (double x : log.v[i]) {
      out += ',';
      AppendGeneral(&out, x, 12);
    }
    out += '\n';
  }
  WriteFileAtomic(path, out);
}

}  // namespace simucal
