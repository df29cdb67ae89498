#include "src/report/report_summary.h"

#include "src/data/io/file_util.h"
#include "src/model/units.h"

namespace simucal {

namespace {

// A CSV field: quoted when it holds a comma or a quote.
std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

}  // namespace

std::string SummaryCsvHeader() {
  std::string h = "report,campaign,method,run,chi_square,degrees_of_freedom";
  for (const ParamInfo& info : ParamTable()) {
    const std::string unit = NaturalUnitOf(info).name;
    std::string u = unit == "deg/h" ? "deg_h" : unit;
    h += std::string(",") + info.name + "_" + u + "," + info.name + "_sigma_" + u;
  }
  return h + ",verdict,sigma_scale\n";
}

void AppendSummaryRows(const Report& report, const std::string& report_path, std::string* csv) {
  for (const RunReport& run : report.runs) {
    *csv += CsvField(report_path) + "," + CsvField(report.campaign) + "," + CsvField(report.method) + "," +
            CsvField(run.name) + ",";
    if (run.fit) {
      AppendGeneral(csv, run.fit->chi_square, 8);
      *csv += "," + std::to_string(run.fit->degrees_of_freedom);
    } else {
      *csv += ",";
    }
    for (int i = 0; i < kNumParams; ++i) {
      const double per_si = NaturalUnitOf(ParamTable()[i]).per_si;
      const ParamEstimate& e = run.parameters[i];
      *csv += ",";
      AppendGeneral(csv, e.value * per_si, 10);
      *csv += ",";
      if (e.sigma && e.observable) AppendGeneral(csv, *e.sigma * per_si, 6);
    }
    *csv += ",";
    if (run.verdict) {
      *csv += std::string(VerdictName(run.verdict->verdict)) + ",";
      AppendGeneral(csv, run.verdict->sigma_scale, 6);
    } else {
      *csv += ",";
    }
    *csv += "\n";
  }
}

}  // namespace simucal
