#include "src/report/run_stats.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "src/model/units.h"

namespace simucal {

double Rms(const std::vector<double>& v) {
  if (v.empty()) return 0.0;
  double s = 0.0;
  for (double x : v) s += x * x;
  return std::sqrt(s / static_cast<double>(v.size()));
}

double ChiSquareUpperTail(double x, int k) {
  // Q(k/2, x/2): the regularised upper incomplete gamma function, by its
  // series below a + 1 and its continued fraction above (Numerical Recipes).
  if (x <= 0.0) return 1.0;
  const double a = 0.5 * k, z = 0.5 * x;
  const double log_prefix = -z + a * std::log(z) - std::lgamma(a);
  if (z < a + 1.0) {
    double term = 1.0 / a, sum = term;
    for (int n = 1; n < 500; ++n) {
      term *= z / (a + n);
      sum += term;
      if (std::abs(term) < 1e-15 * std::abs(sum)) break;
    }
    return std::max(0.0, 1.0 - sum * std::exp(log_prefix));
  }
  double b = z + 1.0 - a, c = 1e300, d = 1.0 / b, h = d;
  for (int i = 1; i < 500; ++i) {
    const double an = -i * (i - a);
    b += 2.0;
    d = an * d + b;
    if (std::abs(d) < 1e-300) d = 1e-300;
    c = b + an / c;
    if (std::abs(c) < 1e-300) c = 1e-300;
    d = 1.0 / d;
    const double delta = d * c;
    h *= delta;
    if (std::abs(delta - 1.0) < 1e-15) break;
  }
  return std::exp(log_prefix) * h;
}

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
