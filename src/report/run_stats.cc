#include "src/report/run_stats.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "src/base/statistics.h"
#include "src/model/units.h"

namespace simucal {

std::array<ParamRunStats, kNumParams> RunToRunStats(const std::vector<RunReport>& runs) {
  std::array<ParamRunStats, kNumParams> out;
  const int n = static_cast<int>(runs.size());
  for (int i = 0; i < kNumParams && n > 0; ++i) {
    ParamRunStats& s = out[i];
    s.min = s.max = runs[0].parameters[i].value;
    double sum = 0.0;
    for (const RunReport& r : runs) {
      const double v = r.parameters[i].value;
      sum += v;
      s.min = std::min(s.min, v);
      s.max = std::max(s.max, v);
    }
    s.mean = sum / n;
    double ss = 0.0;
    for (const RunReport& r : runs) ss += std::pow(r.parameters[i].value - s.mean, 2);
    s.std_dev = n > 1 ? std::sqrt(ss / (n - 1)) : 0.0;
    s.has_sigma = std::all_of(runs.begin(), runs.end(), [&](const RunReport& r) {
      return r.parameters[i].sigma.has_value() && *r.parameters[i].sigma > 0.0;
    });
    if (!s.has_sigma || n < 2) continue;
    double w_sum = 0.0, wv_sum = 0.0;
    for (const RunReport& r : runs) {
      const double w = 1.0 / std::pow(*r.parameters[i].sigma, 2);
      w_sum += w;
      wv_sum += w * r.parameters[i].value;
    }
    s.weighted_mean = wv_sum / w_sum;
    for (const RunReport& r : runs) {
      s.chi_square += std::pow((r.parameters[i].value - s.weighted_mean) / *r.parameters[i].sigma, 2);
    }
    s.degrees_of_freedom = n - 1;
    s.p_value = ChiSquareUpperTail(s.chi_square, s.degrees_of_freedom);
    s.differs = s.p_value < 1e-3;
  }
  return out;
}

std::string FormatRunToRun(const std::array<ParamRunStats, kNumParams>& stats, int runs) {
  std::string out;
  char buf[256];
  std::snprintf(buf, sizeof(buf), "run-to-run over %d runs (std: sample standard deviation; chi2 of the runs about "
                                  "their weighted mean, %d dof)\n", runs, runs - 1);
  out += buf;
  std::snprintf(buf, sizeof(buf), "%-18s %-7s %12s %12s %12s %12s %9s\n", "parameter", "unit", "mean", "std", "min",
                "max", "chi2");
  out += buf;
  for (int i = 0; i < kNumParams; ++i) {
    const ParamInfo& info = ParamTable()[i];
    const NaturalUnit u = NaturalUnitOf(info);
    const ParamRunStats& s = stats[i];
    std::snprintf(buf, sizeof(buf), "%-18s %-7s %12.4f %12.4f %12.4f %12.4f", info.name, u.name, s.mean * u.per_si,
                  s.std_dev * u.per_si, s.min * u.per_si, s.max * u.per_si);
    out += buf;
    if (s.has_sigma && s.degrees_of_freedom > 0) {
      std::snprintf(buf, sizeof(buf), " %9.1f%s", s.chi_square,
                    s.differs ? "  differs between runs beyond the error bars" : "");
      out += buf;
    }
    out += "\n";
  }
  return out;
}

}  // namespace simucal
