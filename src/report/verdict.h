// One verdict per run and per campaign (issue 13): may the numbers be
// trusted, and if not, why. Decided here once, from a plain record of the
// evidence, for the console, REPORT.json and report.html alike:
//
//   failed  the solve did not converge (a termination other than
//           CONVERGENCE, or the re-linearisation cap hit with a turn still
//           beyond its threshold); a gross mismatch (RMS whitened residual
//           above kGrossRmsWhitened); an estimate beyond PlausibleLimit of
//           the unit's grade; any finding of the diagnosis of gross errors.
//   misfit  the chi-square's upper tail below kMisfitPValue: the model is
//           plausible but the residuals exceed the white noise; the sigmas
//           are to be scaled by sigma_scale = sqrt(chi2 / dof).
//   ok      otherwise. Only a converged solve is ok. A chi-square whose
//           lower tail is below kMisfitPValue stays ok (its sigmas err on
//           the safe side), and its reason says the noise in use is larger
//           than the data's.
//
// The closed-form methods give no chi-square: their verdict rests on the
// plausibility of the estimate and the diagnosis only (the reasons say so).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "src/data/grade.h"
#include "src/model/extended_params.h"
#include "src/model/params.h"

namespace simucal {

enum class Verdict { kOk, kMisfit, kFailed };  // from best to worst

// "ok", "misfit", "failed" (REPORT.json fit.verdict and the top-level verdict).
const char* VerdictName(Verdict verdict);
// The verdict of that name, or nothing.
std::optional<Verdict> VerdictFromName(const std::string& name);
Verdict Worst(Verdict a, Verdict b);

// A chi-square whose upper tail is below this is a misfit: at 1e-3 a run
// consistent with its noise is called a misfit once in a thousand runs.
constexpr double kMisfitPValue = 1e-3;
// An RMS whitened residual (sqrt(chi2 / dof)) above this fails the run: an
// order of magnitude beyond the noise is a wrong model or wrong input
// (swapped axes, a typo in the plan, wrong units), not the drift of a
// working unit, whose unmodelled errors give a few times the noise (the
// Xsens log: 5.3).
constexpr double kGrossRmsWhitened = 10.0;

// What a least-squares solve reported (the joint method).
struct SolveEvidence {
  std::string termination;  // the solver's termination, e.g. "CONVERGENCE", "NO_CONVERGENCE"
  bool converged = false;   // termination CONVERGENCE
  int iterations = 0;
  double final_gradient = 0.0;           // max-norm of the cost's gradient at the solution
  int relinearizations = 0;              // re-integrations of the turns
  bool relinearization_cap_hit = false;  // stopped at the cap with a turn still beyond the threshold
  double chi_square = 0.0;               // of the whitened residuals
  int degrees_of_freedom = 0;
  // The chi-square's mean and variance under the stated bias instability
  // (JointResult::chi_square_mean); 0: white noise alone (dof, 2 dof).
  double chi_square_mean = 0.0, chi_square_variance = 0.0;
};

// The misfit test of a fit's chi-square: its mean under the noise in use
// (the degrees of freedom, or chi_square_mean with a stated bias
// instability), the residuals' RMS against it, and the upper-tail p (with
// an instability, of the scaled chi-square a chi2(nu) of the same two
// moments: a = variance / (2 mean), nu = 2 mean^2 / variance).
struct ChiSquareTest {
  bool instability = false;
  double mean = 0.0, rms = 0.0, p = 1.0;
};
ChiSquareTest TestChiSquare(const SolveEvidence& s);  // s.degrees_of_freedom > 0

struct VerdictEvidence {
  std::optional<SolveEvidence> solve;  // none: a closed-form method
  Params estimate;
  // The extended terms the fit models (issue 16; modelled 0: none): each
  // beyond PlausibleExtLimit of its group and the grade is implausible.
  Extended extended_estimate;
  UnitGrade grade = UnitGrade::kNavigation;  // for the plausibility limits
  std::string grade_source;                  // "imu.grade", or how it was inferred
  // Findings of the diagnosis of gross errors (src/methods/diagnosis.h),
  // each naming the cause and the file and line to fix.
  std::vector<std::string> diagnosis;
  // Parameters the campaign does not observe or observes only weakly,
  // "name: reason". Named among the reasons; they do not change the
  // verdict, because their sigma (null, or large) already says what the
  // value is worth.
  std::vector<std::string> not_observed;
};

struct VerdictResult {
  Verdict verdict = Verdict::kOk;
  // Why, one statement each: the failures first (the diagnosis first of
  // them), then the chi-square's (the misfit's), the solve's and the
  // plausibility's statements, then what the campaign does not observe.
  // The first reason is the one that decided the verdict.
  std::vector<std::string> reasons;
  // sqrt(chi2 / dof) when the chi-square fails the misfit test (the sigmas
  // of REPORT.json are multiplied by it); 1 otherwise.
  double sigma_scale = 1.0;
};

VerdictResult DecideVerdict(const VerdictEvidence& evidence);

// The pooled refit of several runs (calibrate --pooled: scale factors and
// angles shared by all runs, biases per run) against the runs' own fits,
// the same problem with those parameters per run: pooling adds
// delta_chi_square for delta_degrees_of_freedom (15 a run beyond the
// first). Divided by misfit_scale, the runs' own chi-square per degree of
// freedom when theirs is a misfit (1 otherwise; --model auto's
// likelihood-ratio test divides its drop alike), so that a misfit of every
// run's own fit does not read as a difference between the runs.
struct SharingEvidence {
  bool tested = false;  // false: the runs' fits are not the pooled problem per run (why_not says why)
  std::string why_not;
  double delta_chi_square = 0.0;
  int delta_degrees_of_freedom = 0;
  double misfit_scale = 1.0;
  double p_value = 1.0;  // upper tail of delta_chi_square / misfit_scale
};

// The sharing test of the pooled chi-square against the runs' own.
SharingEvidence SharingTest(double pooled_chi_square, int pooled_degrees_of_freedom, double runs_chi_square,
                            int runs_degrees_of_freedom);

// The pooled refit's verdict: DecideVerdict of each run's pooled estimate
// with the pooled solve (the worst, the first run of it), then the sharing
// test: p below kMisfitPValue says the runs do not share their scale
// factors and angles (different units, or the unit changed between them),
// a misfit, failed when the increase is beyond kGrossRmsWhitened times the
// runs' own residuals (RMS); the sigmas are then scaled by that RMS ratio
// when it is the larger scale.
VerdictResult DecidePooledVerdict(const std::vector<VerdictEvidence>& runs, const SharingEvidence& sharing);

// "verdict: misfit (sigmas scaled by 5.29)" and a line per reason, for
// the console.
std::string FormatVerdict(const VerdictResult& result);

}  // namespace simucal
