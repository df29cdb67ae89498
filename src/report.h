// REPORT.json (contract.md): per run the final estimate of each of the 21
// parameters (value, sigma where the method gives one, observability), and
// for iterative methods what each iteration found.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "src/params.h"

namespace simucal {

struct ParamEstimate {
  double value = 0.0;
  bool has_sigma = false;           // the method gives a sigma
  std::optional<double> sigma;      // null where rank-deficient
  bool observable = true;
  std::string reason;               // why not observable
};

struct RunReport {
  std::string name;
  std::array<ParamEstimate, kNumParams> parameters;
  std::vector<Params> iterations;  // iterative methods only

  Params Values() const;
  void SetValues(const Params& p);
};

struct Report {
  std::string method;
  std::string campaign;  // extension: the campaign folder
  std::vector<RunReport> runs;

  const RunReport* FindRun(const std::string& name) const;
};

// Atomic write: no partial file on failure.
void WriteReportJson(const Report& report, const std::string& path);
Report ReadReportJson(const std::string& path);

// The readable table of one run on stdout-ready text: natural units, the
// iterations side by side, and the truth with the error when given.
std::string FormatRunTable(const RunReport& run, const Params* truth);

}  // namespace simucal
