// simucal summarize: one CSV of every REPORT.json under a folder (the
// output of scripts/batch over many campaigns), a row per run.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <gflags/gflags.h>

#include "src/base/error.h"
#include "src/data/io/file_util.h"
#include "src/report/report.h"
#include "src/report/report_summary.h"
#include "tools/commands.h"

DEFINE_string(reports_dir, "", "folder searched (with its subfolders) for files named REPORT.json");
DECLARE_string(out);

namespace simucal::tools {

int RunSummarize() {
  if (FLAGS_reports_dir.empty()) throw InputError("--reports_dir is required (the folder of the REPORT.json files)");
  if (FLAGS_out.empty()) throw InputError("--out is required (the summary CSV to write)");
  if (!IsDirectory(FLAGS_reports_dir)) throw InputError(FLAGS_reports_dir, 0, "folder does not exist");
  std::vector<std::string> paths;
  namespace fs = std::filesystem;
  for (const fs::directory_entry& e : fs::recursive_directory_iterator(FLAGS_reports_dir)) {
    if (e.is_regular_file() && e.path().filename() == "REPORT.json") paths.push_back(e.path().string());
  }
  std::sort(paths.begin(), paths.end());
  if (paths.empty()) throw InputError(FLAGS_reports_dir, 0, "holds no REPORT.json (in any subfolder)");
  std::string csv = SummaryCsvHeader();
  size_t runs = 0;
  for (const std::string& p : paths) {
    const Report report = ReadReportJson(p);  // a bad one stops the summary, naming it
    AppendSummaryRows(report, p, &csv);
    runs += report.runs.size();
  }
  WriteFileAtomic(FLAGS_out, csv);
  std::printf("wrote %s: %zu runs of %zu reports (values and sigmas in ug, deg/h, ppm, arcsec)\n",
              FLAGS_out.c_str(), runs, paths.size());
  return 0;
}

}  // namespace simucal::tools
