#include "src/data/io/imutk_import.h"

#include <cmath>
#include <string_view>
#include <vector>

#include "src/base/error.h"
#include "src/data/io/file_util.h"

namespace simucal {

namespace {

struct Row {
  double t, x, y, z;
  int line;
};

std::vector<Row> ReadColumns(const std::string& path) {
  const FileContents contents(path);
  std::string_view text = contents.view();
  std::vector<Row> rows;
  int line = 0;
  size_t pos = 0;
  while (pos < text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view l = text.substr(pos, end - pos);
    pos = end + 1;
    ++line;
    if (!l.empty() && l.back() == '\r') l.remove_suffix(1);
    double v[4];
    int n = 0;
    size_t i = 0;
    while (i < l.size()) {
      while (i < l.size() && (l[i] == ' ' || l[i] == '\t')) ++i;
      if (i >= l.size()) break;
      size_t j = i;
      while (j < l.size() && l[j] != ' ' && l[j] != '\t') ++j;
      if (n == 4) throw InputError(path, line, "more than four columns (expected: t x y z)");
      const NumberStatus st = ParseNumber(l.substr(i, j - i), &v[n]);
      if (st != NumberStatus::kOk) throw InputError(path, line, DescribeNumberError(l.substr(i, j - i), st));
      ++n;
      i = j;
    }
    if (n == 0 || (l.size() > 0 && TrimBlanks(l).front() == '#')) continue;
    if (n != 4) throw InputError(path, line, std::to_string(n) + " columns, expected four: t x y z");
    if (!rows.empty() && !(v[0] > rows.back().t)) {
      throw InputError(path, line, "time " + std::to_string(v[0]) + " s does not ascend (previous " +
                                       std::to_string(rows.back().t) + " s)");
    }
    rows.push_back({v[0], v[1], v[2], v[3], line});
  }
  if (rows.size() < 2) throw InputError(path, 0, "fewer than two samples");
  return rows;
}

}  // namespace

ImuLog ReadImuTk(const std::string& acc_path, const std::string& gyro_path) {
  const std::vector<Row> acc = ReadColumns(acc_path);
  const std::vector<Row> gyro = ReadColumns(gyro_path);
  if (acc.size() != gyro.size()) {
    throw InputError(gyro_path, 0, std::to_string(gyro.size()) + " samples, but " + acc_path + " has " +
                                       std::to_string(acc.size()));
  }
  ImuLog log;
  log.kind = OutputKind::kRate;
  for (size_t i = 0; i < acc.size(); ++i) {
    if (std::abs(acc[i].t - gyro[i].t) > 1e-9) {
      throw InputError(gyro_path, gyro[i].line,
                       "time " + std::to_string(gyro[i].t) + " s differs from " + acc_path + ":" +
                           std::to_string(acc[i].line) + " (" + std::to_string(acc[i].t) + " s)");
    }
    log.t.push_back(acc[i].t);
    log.v.push_back({gyro[i].x, gyro[i].y, gyro[i].z, acc[i].x, acc[i].y, acc[i].z});
    log.line.push_back(acc[i].line);
  }
  return log;
}

}  // namespace simucal
