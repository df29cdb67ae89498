// One table of many REPORT.json files (a batch of campaigns, months of
// archives): a CSV row per run with the 21 values and sigmas in natural
// units and the fit of each run.
#pragma once

#include <string>

#include "src/report/report.h"

namespace simucal {

// "report,campaign,method,run,chi_square,degrees_of_freedom,acc_bias_x_ug,
// acc_bias_x_sigma_ug,...,verdict,sigma_scale": every parameter's value and
// sigma columns, named with their units, then the run's verdict (ok, misfit,
// failed; empty for a report written before verdicts) and the factor its
// sigmas were scaled by.
std::string SummaryCsvHeader();

// One row per run of report (read from report_path) appended to csv; an
// empty field where the method gives no sigma or the parameter is not
// observable, or the run has no fit statistics or verdict.
void AppendSummaryRows(const Report& report, const std::string& report_path, std::string* csv);

}  // namespace simucal
