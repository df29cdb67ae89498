// Run-to-run statistics of a campaign (method.md section 1: the spread of
// the per-run estimates is the unit's run-to-run instability; the paper
// calibrates over seven runs).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "src/report/report.h"

namespace simucal {

std::array<ParamRunStats, kNumParams> RunToRunStats(const std::vector<RunReport>& runs);

std::string FormatRunToRun(const std::array<ParamRunStats, kNumParams>& stats, int runs);

}  // namespace simucal
