// RUN/imu.csv[.gz] (contract.md): streamed through a fixed buffer and parsed
// with std::from_chars, one reused vector of field views, no per-field
// allocation; peak memory is the parsed samples (60 bytes each).
#include <algorithm>
#include <array>
#include <cmath>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>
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

// The samples of an imu.csv[.gz] in file order, one line at a time: the
// one parser of ReadImuCsv and StreamImuCsv. Checks field counts, numbers
// and strictly ascending times, naming the file and line.
class ImuCsvParser {
 public:
  ImuCsvParser(const std::string& path, OutputKind kind) : path_(path), names_(ColumnsOf(kind)), lines_(path) {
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
  }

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
  bool Next(double* t, std::array<double, 6>* v, int* line_number) {
    std::string_view line;
    if (!lines_.Next(&line)) return false;
    const int n = lines_.line_number();
    SplitCsvRow(line, num_fields_, path_, n, header_line_, &fields_);
    double row[kNumColumns];
    for (size_t c = 0; c < num_fields_; ++c) {
      const int k = slot_[c];
      if (k < 0) continue;
      const NumberStatus status = ParseNumber(fields_[c], &row[k]);
      if (status != NumberStatus::kOk) {
        throw InputError(path_, n, std::string("column '") + names_[k] + "': " + DescribeNumberError(fields_[c], status));
      }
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

}  // namespace

ImuLog ReadImuCsv(const std::string& path, OutputKind kind) {
  ImuCsvParser parser(path, kind);
  ImuLog log;
  log.kind = kind;
  // The samples are streamed, never the whole text in memory.
  const size_t estimate = parser.EstimatedSamples();
  ReserveLarge(&log.t, estimate);
  ReserveLarge(&log.v, estimate);
  ReserveLarge(&log.line, estimate);
  double t;
  std::array<double, 6> v;
  int line;
  while (parser.Next(&t, &v, &line)) {
    log.t.push_back(t);
    log.v.push_back(v);
    log.line.push_back(line);
  }
  parser.CheckCount();
  CheckTimeUnit(log, path);
  return log;
}

void StreamImuCsv(const std::string& path, OutputKind kind, const ImuBlockSink& sink) {
  ImuCsvParser parser(path, kind);
  ImuBlockBuffer block;
  while (parser.Next(&block.t[block.size], &block.v[block.size], &block.line[block.size])) {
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
    if (std::find(fields.begin(), fields.end(), ColumnsOf(kind)[1]) != fields.end()) return kind;
  }
  throw InputError(path, lines.line_number(),
                   "the header names neither an increment log (" + JoinNames(kIncrementColumns) +
                       ") nor a rate log (" + JoinNames(kRateColumns) + ")" + DelimiterHint(fields));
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

std::string ImuCsvHeader(OutputKind kind) { return JoinNames(ColumnsOf(kind)) + "\n"; }

void AppendImuCsvLine(std::string* out, double t, const std::array<double, 6>& v) {
  AppendFixed(out, t, 6);
  for (double x : v) {
    *out += ',';
    AppendGeneral(out, x, 12);
  }
  *out += '\n';
}

void WriteImuCsv(const ImuLog& log, const std::string& path) {
  CHECK_EQ(log.t.size(), log.v.size());
  std::string out = ImuCsvHeader(log.kind);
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
    AppendImuCsvLine(&out, log.t[i], log.v[i]);
  }
  WriteFileAtomic(path, out);
}

}  // namespace simucal
