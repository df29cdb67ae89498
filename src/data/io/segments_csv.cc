// RUN/segments.csv (contract.md): step,t_start,t_end; a sample belongs to a
// step when t_start < t <= t_end.
#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "src/base/error.h"
#include "src/data/io/campaign_io.h"
#include "src/data/io/file_util.h"

namespace simucal {

namespace {

constexpr const char* kHeader = "step,t_start,t_end";

}  // namespace

Segments ReadSegmentsCsv(const std::string& path) {
  const FileContents file(path);
  const std::string_view text = file.view();
  CsvLines lines(text);
  std::string_view line;
  if (!lines.Next(&line)) {
    throw InputError(path, 0, std::string("empty file: no header line (expected ") + kHeader + ")");
  }
  std::vector<std::string_view> fields;
  SplitCsvLine(line, &fields);
  const int header_line = lines.line_number();
  const size_t num_fields = fields.size();
  const char* names[3] = {"step", "t_start", "t_end"};
  size_t index[3];
  for (int k = 0; k < 3; ++k) {
    const auto it = std::find(fields.begin(), fields.end(), names[k]);
    if (it == fields.end()) {
      throw InputError(path, header_line,
                       std::string("no column '") + names[k] + "' in the header (expected " +
                           kHeader + ")");
    }
    index[k] = static_cast<size_t>(it - fields.begin());
  }

  Segments segments;
  segments.path = path;
  std::map<std::string, int> first_line;  // step -> line of its row
  while (lines.Next(&line)) {
    const int n = lines.line_number();
    SplitCsvRow(line, num_fields, path, n, header_line, &fields);
    Segment s;
    s.step = std::string(fields[index[0]]);
    s.line = n;
    if (s.step.empty()) throw InputError(path, n, "empty step id");
    double* times[2] = {&s.t_start, &s.t_end};
    for (int k = 1; k < 3; ++k) {
      const std::string_view f = fields[index[k]];
      const NumberStatus status = ParseNumber(f, times[k - 1]);
      if (status != NumberStatus::kOk) {
        throw InputError(path, n,
                         std::string("column '") + names[k] + "': " + DescribeNumberError(f, status));
      }
    }
    if (!(s.t_end > s.t_start)) {
      throw InputError(path, n,
                       "step '" + s.step + "': t_end " + FormatShortest(s.t_end) +
                           " is not after t_start " + FormatShortest(s.t_start));
    }
    const auto [it, inserted] = first_line.emplace(s.step, n);
    if (!inserted) {
      throw InputError(path, n,
                       "duplicate step '" + s.step + "' (first on line " +
                           std::to_string(it->second) + ")");
    }
    segments.rows.push_back(std::move(s));
  }
  return segments;
}

namespace {

// text as "# " lines, one a line of text.
void AppendComment(const std::string& text, std::string* out) {
  size_t begin = 0;
  while (begin < text.size()) {
    const size_t end = std::min(text.find('\n', begin), text.size());
    *out += "# " + text.substr(begin, end - begin) + "\n";
    begin = end + 1;
  }
}

}  // namespace

void WriteSegmentsCsv(const Segments& segments, const std::string& path) {
  std::string out;
  AppendComment(segments.comment, &out);
  out += std::string(kHeader) + "\n";
  for (const Segment& s : segments.rows) {
    if (!std::isfinite(s.t_start) || !std::isfinite(s.t_end)) {
      throw InputError(path, 0, "cannot write step '" + s.step + "': time not finite");
    }
    AppendComment(s.comment, &out);
    out += s.step;
    out += ',';
    AppendFixed(&out, s.t_start, 6);
    out += ',';
    AppendFixed(&out, s.t_end, 6);
    out += '\n';
  }
  AppendComment(segments.trailing_comment, &out);
  WriteFileAtomic(path, out);
}

void CheckSegments(const Segments& segments, const Plan& plan, const std::string& path) {
  std::vector<const Segment*> by_step(plan.steps.size(), nullptr);
  for (const Segment& s : segments.rows) {
    const int i = plan.Find(s.step);
    if (i < 0) throw InputError(path, s.line, "step '" + s.step + "' is not in plan.yaml");
    by_step[i] = &s;
  }
  for (size_t i = 0; i < plan.steps.size(); ++i) {
    if (by_step[i] == nullptr) {
      throw InputError(path, 0, "plan step '" + plan.steps[i].id + "' has no row");
    }
  }
  for (size_t i = 1; i < by_step.size(); ++i) {
    const Segment& prev = *by_step[i - 1];
    const Segment& cur = *by_step[i];
    if (cur.t_start < prev.t_start) {
      throw InputError(path, cur.line,
                       "step '" + cur.step + "' (" + cur.TimeRange() + ") starts before step '" +
                           prev.step + "' (" + prev.TimeRange() +
                           ") which comes before it in the plan");
    }
    if (cur.t_start < prev.t_end) {
      throw InputError(path, cur.line,
                       "step '" + cur.step + "' (" + cur.TimeRange() + ") overlaps step '" +
                           prev.step + "' (" + prev.TimeRange() + ")");
    }
  }
}

}  // namespace simucal
