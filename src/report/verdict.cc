#include "src/report/verdict.h"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>

#include "src/base/enum_names.h"
#include "src/base/statistics.h"
#include "src/model/units.h"

namespace simucal {

namespace {

std::string Format(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
std::string Format(const char* fmt, ...) {
  char buf[1024];
  va_list args;
  va_start(args, fmt);
  std::vsnprintf(buf, sizeof(buf), fmt, args);
  va_end(args);
  return buf;
}

}  // namespace

// With a stated bias instability the chi-square of the white-noise fit is
// a weighted sum of squares (JointResult::chi_square_mean).
ChiSquareTest TestChiSquare(const SolveEvidence& s) {
  ChiSquareTest t;
  t.instability = s.chi_square_mean > 0.0 && s.chi_square_variance > 0.0;
  t.mean = t.instability ? s.chi_square_mean : s.degrees_of_freedom;
  t.rms = std::sqrt(s.chi_square / t.mean);
  if (t.instability) {
    const double scale = s.chi_square_variance / (2.0 * t.mean);
    t.p = ChiSquareUpperTail(s.chi_square / scale, 2.0 * t.mean * t.mean / s.chi_square_variance);
  } else {
    t.p = ChiSquareUpperTail(s.chi_square, s.degrees_of_freedom);
  }
  return t;
}

namespace {

// "p = 0.52", or "p < 1e-16" where the tail underflows.
std::string PValue(double p) { return p < 1e-16 ? std::string("p < 1e-16") : Format("p = %.2g", p); }

}  // namespace

namespace {
constexpr const char* kVerdictNames[] = {"ok", "misfit", "failed"};  // Verdict order
}  // namespace

const char* VerdictName(Verdict verdict) { return EnumName(verdict, kVerdictNames); }

std::optional<Verdict> VerdictFromName(const std::string& name) {
  Verdict v;
  if (!EnumFromName(name, kVerdictNames, &v)) return std::nullopt;
  return v;
}

Verdict Worst(Verdict a, Verdict b) { return static_cast<int>(a) >= static_cast<int>(b) ? a : b; }

VerdictResult DecideVerdict(const VerdictEvidence& e) {
  VerdictResult r;
  bool misfit = false;
  std::vector<std::string> failures, fit;
  // The diagnosis first: it names the cause of what follows.
  for (const std::string& d : e.diagnosis) failures.push_back("diagnosis: " + d);
  if (e.solve) {
    const SolveEvidence& s = *e.solve;
    if (!s.converged) {
      // Ceres ends NO_CONVERGENCE at its iteration (or time) limit.
      const char* why = s.termination == "NO_CONVERGENCE" ? ", its iteration limit" : "";
      failures.push_back(Format("the solve did not converge: the solver ended with %s after %d iterations%s "
                                "(max gradient %.3g); fit.solver_report has its report",
                                s.termination.c_str(), s.iterations, why, s.final_gradient));
    }
    if (s.relinearization_cap_hit) {
      failures.push_back(Format("the turns were re-integrated %d times (the cap) and a turn's first-order "
                                "correction is still beyond its threshold: the solution is not settled",
                                s.relinearizations));
    }
    if (s.degrees_of_freedom > 0) {
      const ChiSquareTest test = TestChiSquare(s);
      const bool instability = test.instability;
      const double mean = test.mean, rms = test.rms, p = test.p;
      const std::string expected =
          instability ? Format(", %.1f expected with the stated bias instability", mean) : std::string();
      const char* noise = instability ? "the stated noise" : "the white noise";
      if (rms > kGrossRmsWhitened) {
        failures.push_back(Format("gross mismatch: the residuals are %.4g times the white noise (RMS), beyond %g: "
                                  "a wrong model or wrong input, not drift of a working unit",
                                  rms, kGrossRmsWhitened));
      }
      if (p < kMisfitPValue) {
        misfit = true;
        r.sigma_scale = rms;
        fit.push_back(Format("misfit: chi-square %.1f for %d degrees of freedom%s (%s, below %g): the "
                             "residuals are %.2f times %s (RMS); errors the model lacks (bias drift, "
                             "temperature, timing) dominate; the sigmas are scaled by %.2f (fit.sigma_scale)",
                             s.chi_square, s.degrees_of_freedom, expected.c_str(), PValue(p).c_str(), kMisfitPValue,
                             rms, noise, rms));
      } else if (1.0 - p < kMisfitPValue) {
        // The lower tail: residuals this far inside the noise mean a noise
        // in use larger than the data's; the sigmas it gives are too large
        // (conservative), and they are left so.
        fit.push_back(Format("chi-square %.1f for %d degrees of freedom%s (a value this small has p = %.2g, below "
                             "%g): the residuals are %.2f times %s in use (RMS), so that noise is "
                             "larger than the data's, in some measurements at least (the fit's table shows "
                             "which): the sigmas they inform are conservative (too large), and are not scaled down",
                             s.chi_square, s.degrees_of_freedom, expected.c_str(), 1.0 - p, kMisfitPValue, rms,
                             noise));
      } else {
        fit.push_back(Format("chi-square %.1f for %d degrees of freedom%s (%s): the residuals are consistent "
                             "with %s",
                             s.chi_square, s.degrees_of_freedom, expected.c_str(), PValue(p).c_str(), noise));
      }
    } else {
      fit.push_back("no degrees of freedom left: the fit cannot be checked against the noise");
    }
    if (s.converged && !s.relinearization_cap_hit) {
      fit.push_back(Format("the solve converged (%s, %d iterations, %d re-integration(s) of the turns)",
                           s.termination.c_str(), s.iterations, s.relinearizations));
    }
  } else {
    fit.push_back("closed-form method: no chi-square, so the verdict rests on the plausibility of the estimate and "
                  "the diagnosis only");
  }
  std::string implausible;
  for (int i = 0; i < kNumParams; ++i) {
    const ParamInfo& info = ParamTable()[i];
    const double value = ParamValue(e.estimate, i);
    const double limit = PlausibleLimit(e.grade, i);
    if (std::abs(value) <= limit) continue;  // NaN fails too
    const NaturalUnit u = NaturalUnitOf(info);
    // A parameter the campaign does not observe has whatever value the
    // solve drifted to: say so, it is the cause to fix (the plan).
    const std::string prefix = std::string(info.name) + ":";
    bool observed = true;
    for (const std::string& n : e.not_observed) observed = observed && n.compare(0, prefix.size(), prefix) != 0;
    implausible += Format("%s%s = %.6g %s (limit %.4g%s)", implausible.empty() ? "" : ", ", info.name,
                          value * u.per_si, u.name, limit * u.per_si, observed ? "" : "; not observed");
  }
  for (int i = 0; i < kNumExtParams; ++i) {
    const ExtParamInfo& info = ExtendedParamTable()[i];
    if (!e.extended_estimate.Has(info.group)) continue;
    const double value = e.extended_estimate.At(i);
    const double limit = PlausibleExtLimit(e.grade, info.group);
    if (std::abs(value) <= limit) continue;  // NaN fails too
    const NaturalUnit u = NaturalUnitOf(info.group);
    implausible += Format("%s%s = %.6g %s (limit %.4g)", implausible.empty() ? "" : ", ", info.name,
                          value * u.per_si, u.name, limit * u.per_si);
  }
  if (!implausible.empty()) {
    failures.push_back(Format("implausible for a %s unit (grade %s; the limit is 30 times the grade's typical "
                              "magnitude): ",
                              UnitGradeName(e.grade), e.grade_source.c_str()) +
                       implausible);
  } else {
    fit.push_back(Format("every estimate is plausible for a %s unit (grade %s)", UnitGradeName(e.grade),
                         e.grade_source.c_str()));
  }

  if (!failures.empty()) {
    r.verdict = Verdict::kFailed;
  } else if (misfit) {
    r.verdict = Verdict::kMisfit;
  }
  r.reasons = failures;
  r.reasons.insert(r.reasons.end(), fit.begin(), fit.end());
  for (const std::string& n : e.not_observed) r.reasons.push_back("not observed: " + n);
  return r;
}

SharingEvidence SharingTest(double pooled_chi_square, int pooled_degrees_of_freedom, double runs_chi_square,
                            int runs_degrees_of_freedom) {
  SharingEvidence s;
  s.delta_degrees_of_freedom = pooled_degrees_of_freedom - runs_degrees_of_freedom;
  if (s.delta_degrees_of_freedom <= 0) {
    s.why_not = "the pooled refit has no more degrees of freedom than the runs' own fits";
    return s;
  }
  s.tested = true;
  // The pooled problem holds each run's problem with fewer parameters: its
  // chi-square is never below the runs' sum but for the solver's tolerance.
  s.delta_chi_square = std::max(0.0, pooled_chi_square - runs_chi_square);
  // Only a misfit of the runs' own fits scales the increase, as only a
  // misfit scales a run's sigmas.
  if (runs_degrees_of_freedom > 0 && ChiSquareUpperTail(runs_chi_square, runs_degrees_of_freedom) < kMisfitPValue) {
    s.misfit_scale = runs_chi_square / runs_degrees_of_freedom;
  }
  s.p_value = ChiSquareUpperTail(s.delta_chi_square / s.misfit_scale, s.delta_degrees_of_freedom);
  return s;
}

VerdictResult DecidePooledVerdict(const std::vector<VerdictEvidence>& runs, const SharingEvidence& sharing) {
  VerdictResult r;
  bool first = true;
  for (const VerdictEvidence& e : runs) {
    VerdictResult v = DecideVerdict(e);
    if (first || static_cast<int>(v.verdict) > static_cast<int>(r.verdict)) r = std::move(v);
    first = false;
  }
  if (!sharing.tested) {
    r.reasons.insert(r.reasons.begin(), "whether the runs share their scale factors and angles is not tested: " +
                                            sharing.why_not);
    return r;
  }
  const double per_dof = sharing.delta_chi_square / sharing.misfit_scale / sharing.delta_degrees_of_freedom;
  const double rms = std::sqrt(per_dof);
  const bool shared = sharing.p_value >= kMisfitPValue;
  const std::string increase =
      Format("pooling them raised the chi-square by %.1f for %d degrees of freedom (", sharing.delta_chi_square,
             sharing.delta_degrees_of_freedom) +
      (sharing.misfit_scale > 1.0 ? Format("%.1f over the runs' own misfit scale %.2f, ",
                                           sharing.delta_chi_square / sharing.misfit_scale, sharing.misfit_scale)
                                  : std::string()) +
      PValue(sharing.p_value) + (shared ? std::string(")") : Format(", below %g)", kMisfitPValue));
  if (shared) {
    r.reasons.insert(r.reasons.begin(), "the runs share their scale factors and angles: " + increase +
                                            ", consistent with the runs' own fits");
    return r;
  }
  // As for a run: beyond kMisfitPValue a misfit whose sigmas are scaled
  // (here by the RMS ratio of the increase, the Birge ratio of the shared
  // parameters), failed beyond kGrossRmsWhitened.
  const bool gross = rms > kGrossRmsWhitened;
  r.verdict = Worst(r.verdict, gross ? Verdict::kFailed : Verdict::kMisfit);
  r.sigma_scale = std::max(r.sigma_scale, rms);
  r.reasons.insert(
      r.reasons.begin(),
      "the runs do not share their scale factors and angles: " + increase +
          (gross ? Format("; the difference is %.4g times the runs' own residuals (RMS), beyond %g", rms,
                          kGrossRmsWhitened)
                 : std::string()) +
          ": different units, or the unit changed between the runs (a shock, temperature, ageing); " +
          (gross ? std::string("the pooled values are not to be trusted")
                 : Format("the pooled values are at best an average of the runs (sigmas scaled by %.2f, "
                          "fit.sigma_scale)",
                          r.sigma_scale)) +
          ", use the per-run values (runs[], and the run-to-run table)");
  return r;
}

std::string FormatVerdict(const VerdictResult& result) {
  std::string out = std::string("verdict: ") + VerdictName(result.verdict);
  if (result.sigma_scale != 1.0) out += Format(" (sigmas scaled by %.2f)", result.sigma_scale);
  out += "\n";
  for (const std::string& reason : result.reasons) out += "  - " + reason + "\n";
  return out;
}

}  // namespace simucal
