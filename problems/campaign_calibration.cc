#include "problems/campaign_calibration.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <optional>
#include <string>
#include <vector>

#include <ceres/types.h>
#include <glog/logging.h>

#include "problems/joint_calibration.h"
#include "problems/model_selection.h"
#include "src/base/enum_names.h"
#include "src/base/cpu_time.h"
#include "src/base/error.h"
#include "src/base/parallel.h"
#include "src/base/statistics.h"
#include "src/data/grade.h"
#include "src/data/io/file_util.h"
#include "src/data/measurements.h"
#include "src/data/sensor_units.h"
#include "src/methods/diagnosis.h"
#include "src/model/sensor_model.h"
#include "src/model/units.h"
#include "src/report/run_stats.h"
#include "src/report/verdict.h"

namespace simucal {

namespace {

const Params* TruthOf(const Campaign& campaign, const std::string& run) {
  if (!campaign.truth) return nullptr;
  auto it = campaign.truth->runs.find(run);
  return it == campaign.truth->runs.end() ? nullptr : &it->second.params;
}

const Extended* ExtendedTruthOf(const Campaign& campaign, const std::string& run) {
  if (!campaign.truth) return nullptr;
  auto it = campaign.truth->runs.find(run);
  return it == campaign.truth->runs.end() ? nullptr : &it->second.extended;
}

// A closed-form calibration for the cross-check, or nothing when the plan
// does not support the method.
std::optional<ClosedFormResult> TryClosedForm(ClosedFormMethod method, const RunMeasurements& m,
                                              const Plan& plan, const Site& site,
                                              const ClosedFormOptions& options, std::string* why) {
  try {
    return CalibrateClosedForm(method, m, plan, site, options);
  } catch (const InputError& e) {
    *why = e.what();
    return std::nullopt;
  }
}

// Where the whitening noise came from.
std::string NoiseSource(const NoiseLevels& noise) {
  if (!noise.source.empty()) return noise.source;
  if (!noise.measured) return "campaign.yaml imu.noise";
  return noise.arw_axes_rad_sqrt_s ? "measured from the statics (scatter of block means, per axis)"
                                   : "measured from the statics";
}

// The fit statistics of a joint solve for REPORT.json, but for the noise
// (a pooled solve whitens each run with its own).
FitStats FitOf(const JointResult& r) {
  FitStats fit;
  fit.chi_square = 2.0 * r.final_cost;
  fit.degrees_of_freedom = r.degrees_of_freedom;
  fit.residuals = r.residuals;
  fit.sigma_model = r.sigma_model;
  const JointSolverSummary& solver = r.solver;
  fit.termination = ceres::TerminationTypeToString(solver.termination);
  fit.iterations = solver.iterations;
  fit.final_gradient = solver.gradient_max_norm;
  fit.solver_report = solver.brief_report;
  return fit;
}

FitStats FitOf(const JointRun& jr) {
  FitStats fit = FitOf(jr.result);
  fit.noise = NoiseSource(jr.noise);
  fit.arw_rad_sqrt_s = jr.noise.arw_rad_sqrt_s;
  fit.vrw_mps_sqrt_s = jr.noise.vrw_mps_sqrt_s;
  return fit;
}

// What the solver of a joint run said, for the verdict.
SolveEvidence SolveEvidenceOf(const JointResult& r) {
  SolveEvidence s;
  s.termination = ceres::TerminationTypeToString(r.solver.termination);
  s.converged = r.solver.converged;
  s.iterations = r.solver.iterations;
  s.final_gradient = r.solver.gradient_max_norm;
  s.relinearizations = r.solver.relinearizations;
  s.relinearization_cap_hit = r.solver.relinearization_cap_hit;
  s.chi_square = 2.0 * r.final_cost;
  s.degrees_of_freedom = r.degrees_of_freedom;
  s.chi_square_mean = r.chi_square_mean;
  s.chi_square_variance = r.chi_square_variance;
  return s;
}

// The evidence of an estimate: the estimate, the unit's grade (imu.grade,
// else inferred from the white noise arw_rad_sqrt_s the run whitens with,
// or would: the closed-form methods do not whiten) and what the campaign
// does not observe.
VerdictEvidence EstimateEvidenceOf(const RunReport& rr, const CampaignConfig& config, double arw_rad_sqrt_s) {
  VerdictEvidence e;
  e.estimate = rr.Values();
  e.extended_estimate = rr.ExtendedValues();
  e.grade = GradeOf(config, arw_rad_sqrt_s, &e.grade_source);
  for (int i = 0; i < kNumParams; ++i) {
    const ParamEstimate& p = rr.parameters[i];
    if (!p.observable || p.weakly_observed) {
      e.not_observed.push_back(std::string(ParamTable()[i].name) + (p.observable ? " (weakly observed): " : ": ") +
                               p.reason);
    }
  }
  // The extended terms modelled (issue 16) go through the verdict like the
  // 21: their chi-square is the fit's, what they leave unobserved is named.
  for (int i = 0; i < kNumExtParams; ++i) {
    const ExtParamInfo& info = ExtendedParamTable()[i];
    if (!(rr.extended_modelled & ExtGroupBit(info.group))) continue;
    const ParamEstimate& p = rr.extended_parameters[i];
    if (!p.observable || p.weakly_observed) {
      e.not_observed.push_back(std::string(info.name) + (p.observable ? " (weakly observed): " : ": ") + p.reason);
    }
  }
  return e;
}

// The evidence every method shares: the estimate's, and the diagnosis of
// gross errors.
VerdictEvidence EvidenceOf(const RunReport& rr, const CampaignConfig& config, const NoiseLevels& noise,
                           const DiagnosisInput& diagnosis) {
  VerdictEvidence e = EstimateEvidenceOf(rr, config, noise.arw_rad_sqrt_s);
  e.diagnosis = DiagnoseRun(diagnosis);
  return e;
}

// The sigmas of a report entry multiplied by a verdict's sigma_scale.
void ScaleSigmas(double sigma_scale, RunReport* rr) {
  for (ParamEstimate& p : rr->parameters) {
    if (p.sigma) *p.sigma *= sigma_scale;
  }
  for (ParamEstimate& p : rr->extended_parameters) {
    if (p.sigma) *p.sigma *= sigma_scale;
  }
}

// The verdict into the report entry: sigmas scaled by sigma_scale.
void SetVerdict(const VerdictResult& verdict, RunReport* rr) {
  rr->verdict = verdict;
  ScaleSigmas(verdict.sigma_scale, rr);
}

// A closed-form method gives a value for every parameter its stages reach,
// observed or not: where the plan lacks the information (turns of 360 or
// 720 deg only, turns about one axis only), its stages take it from the
// programmed attitudes, which the table holds only to its accuracy, and
// the value is as wrong as the table (gyro angles 60 arcsec off at 1.5 deg,
// with nothing to show it). No estimator can resolve what the data cannot
// observe (the Cramer-Rao bound holds for every one), so what the joint
// problem on the same measurements cannot observe, or observes mostly
// through the attitude priors, is marked in the closed-form report too.
void MarkWhatTheDataCannotObserve(const RunMeasurements& m, const Plan* plan, const Campaign& campaign,
                                  const CampaignCalibrationOptions& options, ClosedFormMethod method,
                                  const ClosedFormResult& closed_form, RunReport* rr) {
  // The scalar method's first iteration is the joint solve's own start
  // with the default stages (as in the cross-check).
  const bool start_given =
      method == ClosedFormMethod::kScalar && SameIterationOptions(options.closed_form, ClosedFormOptions{});
  JointRun jr;
  try {
    jr = CalibrateJoint(m, plan, campaign.config, campaign.site, options.joint,
                        start_given ? &closed_form.iterations[0] : nullptr);
  } catch (const InputError& e) {
    // The closed form stands on its own; what it cannot resolve is then not known.
    rr->notes.push_back(std::string("observability not checked (the joint problem on these measurements: ") +
                        e.what() + ")");
    return;
  }
  const JointResult& j = jr.result;
  for (int i = 0; i < kNumParams; ++i) {
    if (j.observable[i] && !j.weakly_observed[i]) continue;
    ParamEstimate& e = rr->parameters[i];
    e.observable = j.observable[i];
    e.weakly_observed = j.weakly_observed[i];
    e.reason = j.reason[i] + (j.observable[i] ? "; the closed form takes it mostly from the programmed attitudes"
                                              : "; the closed form's value rests on the programmed attitudes") +
               " (the joint problem on the same measurements)";
  }
}

DiagnosisInput DiagnosisOf(const Campaign& campaign, const RunData& run, const RunMeasurements& m) {
  DiagnosisInput d;
  d.measurements = &m;
  d.plan = campaign.plan ? &*campaign.plan : nullptr;
  d.site = campaign.site;
  d.turntable_accuracy_deg = campaign.config.turntable_accuracy_deg;
  d.output = campaign.config.output;
  d.imu_path = run.imu_path;
  d.plan_path = JoinPath(campaign.dir, "plan.yaml");
  return d;
}

// The steps of a run without segments.csv, found in the samples against
// the plan (summary: what the segmentation decided). When the log does not
// match the plan, the cause is looked for on the statics found without it:
// wrong units (CheckPlausibleUnits' hints, an InputError) or swapped axes
// (with the columns mapped right the log matches the plan: those segments
// are used, the original samples calibrated, and the diagnosis of the fit
// names the map). Otherwise the disagreement itself is thrown.
Segments FindPlanSegments(const Campaign& campaign, const RunData& run, const SegmentationOptions& options,
                          SegmentationSummary* summary, std::string* note) {
  const Plan& plan = *campaign.plan;
  FoundSegments f = FindSegmentsOrDisagreement(run.log, &plan, options, run.imu_path, summary);
  if (f.disagreement.empty()) return std::move(f.segments);
  const InputError mismatch(f.disagreement + " (simucal segment writes what it found to " +
                            JoinPath(run.name, "segments.found.csv") +
                            ", marked where the log and the plan disagree, to edit into segments.csv)");
  RunMeasurements found;
  try {
    found = ExtractHandheld(run.log, FindSegments(run.log, nullptr, options, run.imu_path), run.imu_path);
  } catch (const InputError&) {
    throw mismatch;
  }
  CheckPlausibleUnits(found, nullptr, campaign.site, run.imu_path, campaign.config.Units());
  if (!MapOntoPlan(plan, &found)) throw mismatch;
  CheckPlausibleUnits(found, &plan, campaign.site, run.imu_path, campaign.config.Units());
  const AxisDiagnosis axes = DiagnoseAxes(DiagnosisOf(campaign, run, found));
  if (!axes.acc && !axes.gyro) throw mismatch;
  const ImuLog mapped = WithAxesMapped(run.log, axes);
  f = FindSegmentsOrDisagreement(mapped, &plan, options, run.imu_path, summary);
  if (!f.disagreement.empty()) throw mismatch;
  *note = "\n" + run.name + ": the samples do not match plan.yaml (" + mismatch.what() +
          "); with the axes mapped as the diagnosis says they do, and the steps found so are used";
  return std::move(f.segments);
}

// Samples per second of a run's log: its intervals over its span (m: its
// measurements, which know the span of a streamed log).
double SampleRateHz(const RunData& run, const RunMeasurements& m) {
  const size_t n = run.streamed() ? m.log_samples : run.log.size();
  if (n < 2) return 0.0;
  return static_cast<double>(n - 1) / (run.streamed() ? m.t_end_s - m.t_begin_s : run.log.t.back() - run.log.t.front());
}

// The fit of a joint solve: chi-square against its degrees of freedom, by
// measurement type, the noise used, the start and the solver's effort, and
// the outliers (whether it is a misfit is the verdict's).
std::string FormatFit(const JointRun& jr, bool robust) {
  const JointResult& r = jr.result;
  const double chi2 = 2.0 * r.final_cost;
  char buf[1200];
  std::snprintf(buf, sizeof(buf),
                "fit: chi-square %.1f for %d degrees of freedom (%.2f per dof; 1 expected), noise %s "
                "(ARW %.4g deg/sqrt(h), VRW %.4g m/s/sqrt(h)); start: %s; %d solver iterations, "
                "%d re-integration(s) of the turns\n",
                chi2, r.degrees_of_freedom, chi2 / r.degrees_of_freedom, NoiseSource(jr.noise).c_str(),
                jr.noise.arw_rad_sqrt_s * 60.0 / kDegToRad, jr.noise.vrw_mps_sqrt_s * 60.0, jr.start_method.c_str(),
                r.solver.iterations, r.solver.relinearizations);
  std::string out = buf;
  if (r.sigma_model != kSigmaModelWhite) out += "sigmas: " + r.sigma_model + "\n";
  for (const std::string& o : r.outliers) {
    if (o.find(" prior '") != std::string::npos) {  // a prior: no loss, the table's statement is wrong
      out += "outlier: " + o + " (the table, or plan.yaml, is off by more than its stated accuracy)\n";
      continue;
    }
    out += "outlier: " + o + (robust ? " (down-weighted by the robust loss)\n" : " (consider --robust_loss=3)\n");
  }
  for (const JointResult::TypeFit& t : r.by_type) {
    std::snprintf(buf, sizeof(buf), "  %-28s %4d residuals, chi-square %9.1f, RMS whitened residual %.3f\n",
                  t.type.c_str(), t.residuals, t.chi_square, std::sqrt(t.chi_square / t.residuals));
    out += buf;
  }
  for (const ModelGroupTest& t : r.model_tests) out += "model: " + FormatModelTest(t) + "\n";
  return out;
}

// The pooled refit against the runs: its verdict (the runs share their
// scale factors and angles, or they do not: DecidePooledVerdict), its
// chi-square, then each shared parameter with its sigma beside the best
// single run's.
std::string FormatPooled(const Report& report) {
  const RunReport& pooled = report.pooled[0];
  std::string text = "\npooled refit: scale factors and angles shared by all runs, biases per run\n" +
                     FormatVerdict(*report.pooled_verdict);
  char buf[512];
  const FitStats& fit = *report.pooled_fit;
  std::snprintf(buf, sizeof(buf), "fit: chi-square %.1f for %d degrees of freedom (p = %.2g)\n", fit.chi_square,
                fit.degrees_of_freedom, ChiSquareUpperTail(fit.chi_square, fit.degrees_of_freedom));
  text += buf;
  std::snprintf(buf, sizeof(buf), "%-18s %-7s %12s %12s %18s\n", "parameter", "unit", "pooled", "+- sigma",
                "best single sigma");
  text += buf;
  for (int i = 0; i < kNumParams; ++i) {
    const ParamInfo& info = ParamTable()[i];
    if (info.field == Field::kBias) continue;
    const NaturalUnit u = NaturalUnitOf(info);
    double best = 1e300;
    for (const RunReport& rr : report.runs) best = std::min(best, rr.parameters[i].sigma.value_or(1e300));
    std::snprintf(buf, sizeof(buf), "%-18s %-7s %12.4f %12.4f %18.4f\n", info.name, u.name,
                  pooled.parameters[i].value * u.per_si, pooled.parameters[i].sigma.value_or(std::nan("")) * u.per_si,
                  best * u.per_si);
    text += buf;
  }
  return text;
}

// The pooled refit's verdict: each run's pooled estimate judged as a run's
// is (DecideVerdict, with the pooled solve and each run's own grade; the
// runs' diagnosis findings carried over, their input is the pooled
// problem's), then the sharing test against the runs' own fits.
VerdictResult PooledVerdict(const Report& report, const JointResult& pooled, const CampaignConfig& config,
                            std::optional<SharingEvidence>* sharing_out) {
  std::vector<VerdictEvidence> evidence;
  double runs_chi_square = 0.0;
  int runs_dof = 0;
  bool nested = true;  // the runs' fits are the pooled problem per run
  const std::string kDiagnosis = "diagnosis: ";
  for (size_t r = 0; r < report.pooled.size(); ++r) {
    const RunReport& own = report.runs[r];
    VerdictEvidence e = EstimateEvidenceOf(report.pooled[r], config, own.fit->arw_rad_sqrt_s);
    e.solve = SolveEvidenceOf(pooled);
    for (const std::string& reason : own.verdict->reasons) {
      if (reason.compare(0, kDiagnosis.size(), kDiagnosis) != 0) continue;
      e.diagnosis.push_back("run " + own.name + ": " + reason.substr(kDiagnosis.size()));
    }
    evidence.push_back(e);
    runs_chi_square += own.fit->chi_square;
    runs_dof += own.fit->degrees_of_freedom;
    nested = nested && own.extended_modelled == 0;
  }
  SharingEvidence sharing;
  if (nested) {
    sharing = SharingTest(2.0 * pooled.final_cost, pooled.degrees_of_freedom, runs_chi_square, runs_dof);
  } else {
    sharing.why_not = "the runs' own fits model extended terms (--model) that the pooled refit, of the 21 "
                      "parameters, does not, so their chi-squares do not compare";
  }
  *sharing_out = sharing;
  return DecidePooledVerdict(evidence, sharing);
}

// The measurement options of a run: the gap limits and, with
// Knock::kDownweight, the knocks inside the statics of segments left out of
// their means (said in notes).
MeasurementOptions RunMeasurementOptions(const RunData& run, const Segments& segments, const Plan* plan,
                                         const CampaignCalibrationOptions& options, std::vector<std::string>* notes) {
  MeasurementOptions m = options.measurement;
  if (options.segmentation.knock != SegmentationOptions::Knock::kDownweight) return m;
  if (run.streamed()) {
    throw InputError(run.imu_path, 0,
                     "--knock downweight looks for knocks in the samples of the statics, which a streamed log "
                     "(--stream_min_mb) does not hold; use --knock split, or a --stream_min_mb above the log's size");
  }
  for (const KnockFound& k : FindKnocks(run.log, segments, plan, options.segmentation, run.imu_path)) {
    m.excluded.push_back({k.t0, k.t1});
    notes->push_back(k.note);
  }
  return m;
}

// What one run gave, kept in run order.
struct RunOutcome {
  RunReport report;
  RunMeasurements measurements;  // kept for the pooled refit
  std::string notes;             // printed after the campaign's header line
  std::string text, csv;
  std::exception_ptr error;
  StageProfile profile;          // CPU time by stage
};

// The joint solve's share of the profile: the start, the passes over the
// turns, the Ceres solves, the covariance, and what else it did (the fit,
// the residuals) as "joint: fit".
void AddJointProfile(const JointRun& jr, double total_s, StageProfile* profile) {
  const JointResult& r = jr.result;
  profile->Add("closed form: joint start", jr.start_s);
  profile->Add("preintegration", r.preintegration_s);
  profile->Add("solve", r.solve_s);
  profile->Add("covariance", r.covariance_s);
  profile->Add("joint: fit, residuals", total_s - jr.start_s - r.preintegration_s - r.solve_s - r.covariance_s);
}

// A handheld session (no plan.yaml): statics given or found in the
// samples, the joint method with free attitudes.
RunOutcome CalibrateHandheldRun(const Campaign& campaign, const RunData& run,
                                const CampaignCalibrationOptions& options,
                                const std::function<void(const std::string&)>& progress) {
  RunOutcome out;
  auto clock = ThreadCpuClock::now();
  const auto lap = [&](const char* stage) {
    out.profile.Add(stage, CpuSecondsSince(clock));
    clock = ThreadCpuClock::now();
  };
  if (!run.segments) CheckPlausibleLogUnits(run.log, nullptr, campaign.site, run.imu_path, campaign.config.Units());
  SegmentationSummary found;  // its notes: what the segmentation decided (knocks)
  const Segments segments =
      run.segments ? *run.segments : FindSegments(run.log, nullptr, options.segmentation, run.imu_path, &found);
  std::vector<std::string> notes = found.notes;
  const MeasurementOptions mo = RunMeasurementOptions(run, segments, nullptr, options, &notes);
  lap("segmentation");
  const RunMeasurements m = ExtractHandheld(run.log, segments, run.imu_path, mo);
  // A turn mistaken for a static in a given segments.csv.
  if (run.segments) {
    CheckGivenSegments(run.log, *run.segments, nullptr, options.segmentation,
                       JoinPath(JoinPath(campaign.dir, run.name), "segments.csv"));
  }
  CheckPlausibleUnits(m, nullptr, campaign.site, run.imu_path, campaign.config.Units());
  lap("measurements");
  progress(run.name + ": handheld session, " + std::to_string(m.statics.size()) + " statics, " +
           std::to_string(m.turns.size()) + " motions between them, joint method ...");
  const JointRun jr = CalibrateHandheld(m, campaign.config, campaign.site, options.joint);
  AddJointProfile(jr, CpuSecondsSince(clock), &out.profile);
  clock = ThreadCpuClock::now();
  out.report = MakeJointRunReport(run.name, jr.result);
  out.report.notes = jr.notes;
  out.report.notes.insert(out.report.notes.begin(),
                          std::to_string(m.statics.size()) + " statics " +
                              (run.segments ? "from segments.csv" : "found in the samples") + ", " +
                              std::to_string(m.turns.size()) + " motions between them; attitudes free");
  out.report.notes.insert(out.report.notes.end(), notes.begin(), notes.end());
  out.report.notes.insert(out.report.notes.end(), m.notes.begin(), m.notes.end());
  out.report.fit = FitOf(jr);
  out.report.sample_rate_hz = SampleRateHz(run, m);
  lap("report entry, text");
  VerdictEvidence evidence = EvidenceOf(out.report, campaign.config, jr.noise, DiagnosisOf(campaign, run, m));
  evidence.solve = SolveEvidenceOf(jr.result);
  SetVerdict(DecideVerdict(evidence), &out.report);
  lap("verdict (diagnosis)");
  out.text += "\nrun " + run.name + " (handheld session)\n" + FormatVerdict(*out.report.verdict);
  for (const std::string& note : out.report.notes) out.text += "note: " + note + "\n";
  out.text += FormatRunTable(out.report, TruthOf(campaign, run.name), ExtendedTruthOf(campaign, run.name));
  out.text += FormatFit(jr, options.joint.robust_loss_scale > 0.0);
  lap("report entry, text");
  return out;
}

// A turntable run: segments.csv when given (checked: motion inside a
// static is an error), otherwise found in the samples; then the method.
// threads: 2 runs the independent stages of the run two at a time (the
// measurements beside the check of segments.csv, the sequential cross-check
// beside the scalar one and the joint solve); the results are the same.
RunOutcome CalibrateTurntableRun(const Campaign& campaign, const RunData& run,
                                 const CampaignCalibrationOptions& options,
                                 const std::function<void(const std::string&)>& progress, int threads) {
  RunOutcome out;
  auto clock = ThreadCpuClock::now();
  const auto lap = [&](const char* stage) {
    out.profile.Add(stage, CpuSecondsSince(clock));
    clock = ThreadCpuClock::now();
  };
  const Plan& plan = *campaign.plan;
  const std::string segments_path = JoinPath(JoinPath(campaign.dir, run.name), "segments.csv");
  Segments segments;
  SegmentationSummary found;  // its notes: what the segmentation decided (knocks)
  if (run.segments) {
    segments = *run.segments;
  } else {
    CheckPlausibleLogUnits(run.log, &plan, campaign.site, run.imu_path, campaign.config.Units());
    std::string mapped_note;
    segments = FindPlanSegments(campaign, run, options.segmentation, &found, &mapped_note);
    out.text += "\n" + run.name + ": no segments.csv, segments found in the samples (simucal segment writes them)" +
                mapped_note;
  }
  std::vector<std::string> notes = found.notes;
  const MeasurementOptions mo = RunMeasurementOptions(run, segments, &plan, options, &notes);
  lap("segmentation");
  // Gaps and saturation first (their messages are the specific ones), then
  // motion inside the given statics; both stop before anything is used.
  StageProfile other;  // of the second thread
  if (run.streamed()) {
    // A long log (issue 17): reduced as it streams past, several passes
    // (LoadCampaign streams only runs with segments.csv). The check of
    // segments.csv for motion inside a static needs the samples of the
    // statics: not done, said in the report.
    out.measurements =
        ExtractMeasurementsStreamed(run.stream, campaign.config.output, segments, plan, run.imu_path, mo);
    notes.push_back("log streamed (over --stream_min_mb), not held in memory: segments.csv not checked for motion "
                    "inside its statics");
  } else {
    RunBoth(
        threads, [&] { out.measurements = ExtractMeasurements(run.log, segments, plan, run.imu_path, mo); },
        [&] {
          const StageTimer timer(&other, "segmentation");
          if (run.segments) CheckGivenSegments(run.log, *run.segments, &plan, options.segmentation, segments_path);
        });
  }
  lap("measurements");
  out.profile.Merge(other);
  other = StageProfile();
  const RunMeasurements& m = out.measurements;
  notes.insert(notes.end(), m.notes.begin(), m.notes.end());
  std::string notes_text;
  for (const std::string& note : notes) notes_text += "note: " + note + "\n";
  CheckPlausibleUnits(m, &plan, campaign.site, run.imu_path, campaign.config.Units());
  lap("measurements");
  progress(run.name + ": " + std::to_string(m.statics.size()) + " statics, " + std::to_string(m.turns.size()) +
           " turns, " + CalibrationMethodName(options.method) + " method ...");
  const Params* truth = TruthOf(campaign, run.name);
  const std::string heading =
      "\nrun " + run.name + (truth ? " (truth.json present: truth and error shown)" : "");
  if (options.method != CalibrationMethod::kJoint) {
    const ClosedFormMethod method =
        options.method == CalibrationMethod::kScalar ? ClosedFormMethod::kScalar : ClosedFormMethod::kSequential;
    const ClosedFormResult r = CalibrateClosedForm(method, m, plan, campaign.site, options.closed_form);
    lap("closed form");
    RunReport rr;
    rr.name = run.name;
    rr.SetValues(r.parameters);
    rr.iterations = r.iterations;
    rr.sample_rate_hz = SampleRateHz(run, m);
    rr.notes = notes;
    MarkWhatTheDataCannotObserve(m, &plan, campaign, options, method, r, &rr);
    for (size_t k = notes.size(); k < rr.notes.size(); ++k) notes_text += "note: " + rr.notes[k] + "\n";
    lap("closed form: observability");
    SetVerdict(DecideVerdict(EvidenceOf(rr, campaign.config, ResolveNoise(campaign.config.noise, m),
                                        DiagnosisOf(campaign, run, m))),
               &rr);
    lap("verdict (diagnosis)");
    out.report = rr;
    out.text += heading + "\n" + FormatVerdict(*rr.verdict) + notes_text +
                "iter k: the residual model found by iteration k; estimate: their composition\n" +
                FormatRunTable(rr, truth);
    lap("report entry, text");
    return out;
  }
  // The cross-check: both closed-form methods where the plan supports them.
  // The scalar one first: with the default stages its first iteration is
  // the joint solve's start (CalibrateJoint would compute it again); the
  // sequential one beside them.
  std::string why_seq, why_sca;
  std::optional<ClosedFormResult> sca, seq;
  JointRun jr;
  RunBoth(
      threads,
      [&] {
        sca = TryClosedForm(ClosedFormMethod::kScalar, m, plan, campaign.site, options.closed_form, &why_sca);
        lap("closed form: cross-check");
        const bool start_given = sca && SameIterationOptions(options.closed_form, ClosedFormOptions{});
        jr = CalibrateJoint(m, &plan, campaign.config, campaign.site, options.joint,
                            start_given ? &sca->iterations[0] : nullptr);
        AddJointProfile(jr, CpuSecondsSince(clock), &out.profile);
      },
      [&] {
        const StageTimer timer(&other, "closed form: cross-check");
        seq = TryClosedForm(ClosedFormMethod::kSequential, m, plan, campaign.site, options.closed_form, &why_seq);
      });
  out.profile.Merge(other);
  clock = ThreadCpuClock::now();
  RunReport rr = MakeJointRunReport(run.name, jr.result);
  // The measurements' notes, then the solve's (e.g. the starts tried).
  notes.insert(notes.end(), jr.notes.begin(), jr.notes.end());
  for (const std::string& note : jr.notes) notes_text += "note: " + note + "\n";
  rr.notes.insert(rr.notes.begin(), notes.begin(), notes.end());
  rr.fit = FitOf(jr);
  rr.sample_rate_hz = SampleRateHz(run, m);
  lap("report entry, text");
  VerdictEvidence evidence = EvidenceOf(rr, campaign.config, jr.noise, DiagnosisOf(campaign, run, m));
  evidence.solve = SolveEvidenceOf(jr.result);
  SetVerdict(DecideVerdict(evidence), &rr);
  lap("verdict (diagnosis)");
  out.text += heading + "\n" + FormatVerdict(*rr.verdict) + notes_text + FormatRunTable(rr, truth, ExtendedTruthOf(campaign, run.name));
  out.text += FormatFit(jr, options.joint.robust_loss_scale > 0.0);
  out.text += "\ncross-check (" + std::to_string(options.closed_form.iterations) +
              " closed-form iterations; d = closed-form minus joint):\n" +
              FormatCrossCheck(rr, seq ? &seq->parameters : nullptr, sca ? &sca->parameters : nullptr);
  if (!seq) out.notes += "sequential: " + why_seq + "\n";
  if (!sca) out.notes += "scalar: " + why_sca + "\n";
  std::vector<IterationTrack> tracks;
  if (seq) tracks.push_back({"sequential", ComposeIterations(seq->iterations)});
  if (sca) tracks.push_back({"scalar", ComposeIterations(sca->iterations)});
  rr.closed_form = tracks;
  out.report = rr;
  if (!tracks.empty()) {
    out.text += "\nclosed-form iterations against the joint solution, (closed-form - joint) / joint sigma:\n" +
                FormatConvergence(rr, tracks, &out.csv);
  }
  lap("report entry, text");
  return out;
}

}  // namespace

const char* CalibrationMethodName(CalibrationMethod method) {
  static constexpr const char* kNames[] = {"joint", "sequential", "scalar"};  // CalibrationMethod order
  return EnumName(method, kNames);
}

bool ParseCalibrationMethod(const std::string& name, CalibrationMethod* method) {
  for (CalibrationMethod m : {CalibrationMethod::kJoint, CalibrationMethod::kSequential, CalibrationMethod::kScalar}) {
    if (name == CalibrationMethodName(m)) {
      *method = m;
      return true;
    }
  }
  return false;
}

namespace {

// The campaign's verdict when the joint thermal problem models a drift
// inside the runs: its own solve and chi-square decide (misfit when p <
// 1e-3), and what would fail any fit fails it too, each with a note: the
// solve not converged or the turns not settled, residuals beyond
// kGrossRmsWhitened times the noise, and every gross error the runs'
// diagnosis found (swapped or reversed axes, a wrong attitude: a run's
// constant-parameter fit fails on a ramp anyway, but its diagnosis still
// names input the thermal problem shares).
Verdict ThermalCampaignVerdict(const std::vector<RunReport>& runs, UnitGrade grade, ThermalReport* t) {
  Verdict v = t->p_value < 1e-3 ? Verdict::kMisfit : Verdict::kOk;
  char buf[240];
  // A MEMS (or consumer) unit's gyro scale factors and axis angles as
  // polynomials of degree 2 or 3 from temperatures that drift inside the
  // runs: the cubics' uncertainty at the range's ends (1e-3 of scale, 1e-3
  // rad) is where the turns' rotation stops being linear in them, and the
  // sigmas then do not describe the error: over seeded MEMS ramp campaigns
  // (simulate --preset mems --temperatures_c -40,60 --ramp_c_per_min
  // 20,-20, seeds 1-12) coefficients fell 4.7 and 6.7 sigma from the truth
  // on two seeds, each with a chi-square within its degrees of freedom
  // (README "Thermal calibration"); navigation-grade ramps stay within
  // their sigmas. Not trusted, with the way out.
  const int gyro_degree =
      std::max(t->GroupDegree(ThermalGroup::kGyroScale), t->GroupDegree(ThermalGroup::kGyroMisalign));
  const bool mems = grade == UnitGrade::kMems || grade == UnitGrade::kConsumer;
  if (TemperatureDriftsInsideRuns(t->runs) && gyro_degree >= 2 && mems) {
    t->notes.push_back(std::string("failed: the gyro scale factors and axis angles of a ") + UnitGradeName(grade) +
                       " unit to degree " + std::to_string(gyro_degree) +
                       " from temperatures drifting inside the runs: the joint thermal problem is not linear over "
                       "its sigmas there (seeded MEMS ramps held coefficients up to 7 sigma from the truth with a "
                       "good chi-square), so they are not to be trusted; soak at several temperatures "
                       "(--thermal_route runs) or fit those groups to degree 1 (--thermal_degree "
                       "gyro_scale=1,gyro_misalign=1,other=3)");
    v = Verdict::kFailed;
  }
  if (!t->converged || t->relinearization_cap_hit) {
    std::snprintf(buf, sizeof(buf), "failed: the joint thermal solve %s (%s after %d iterations)",
                  t->converged ? "did not settle the turns within the re-integration cap" : "did not converge",
                  t->termination.c_str(), t->iterations);
    t->notes.push_back(buf);
    v = Verdict::kFailed;
  }
  if (t->degrees_of_freedom > 0) {
    const double rms = std::sqrt(t->chi_square / t->degrees_of_freedom);
    if (rms > kGrossRmsWhitened) {
      std::snprintf(buf, sizeof(buf),
                    "failed: gross mismatch of the joint thermal problem, residuals %.4g times the white noise "
                    "(RMS), beyond %g: a wrong model or wrong input",
                    rms, kGrossRmsWhitened);
      t->notes.push_back(buf);
      v = Verdict::kFailed;
    }
  }
  const std::string kDiagnosis = "diagnosis: ";
  for (const RunReport& r : runs) {
    if (!r.verdict) continue;
    for (const std::string& reason : r.verdict->reasons) {
      if (reason.compare(0, kDiagnosis.size(), kDiagnosis) != 0) continue;
      t->notes.push_back("failed: run " + r.name + " " + reason);
      v = Verdict::kFailed;
    }
  }
  return v;
}

}  // namespace

CampaignCalibration CalibrateCampaign(const Campaign& campaign, const CampaignCalibrationOptions& options,
                                      const std::function<void(const std::string& line)>& progress_fn) {
  const auto progress = [&](const std::string& line) {
    if (progress_fn) progress_fn(line);
  };
  const bool joint = options.method == CalibrationMethod::kJoint;
  const std::string method_name = CalibrationMethodName(options.method);
  // No plan.yaml: a handheld session (contract.md), joint method only.
  CHECK(campaign.config.noise_json.empty() || !campaign.config.noise_source.empty())
      << "imu.noise_json not resolved: call ResolveNoiseJson after LoadCampaign";
  const bool handheld = !campaign.plan;
  if (handheld && !joint) {
    throw InputError(campaign.dir, 0,
                     "no plan.yaml: a handheld session has no programmed attitudes for the closed-form "
                     "methods; use --method joint");
  }
  if (handheld && options.pooled) throw InputError("--pooled needs a turntable campaign (plan.yaml)");
  const std::vector<const RunData*> selected = SelectRuns(campaign, options.run);
  // The thermal model's refusals come before any run is calibrated (the
  // support checks of a campaign with a streamed run: after, below).
  const bool thermal = options.thermal.degree > 0 || options.thermal.auto_degree;
  if (thermal && !joint) {
    throw InputError(options.thermal.flag + " needs --method joint: the thermal fit weighs each run's estimates "
                     "by their covariance");
  }
  // The thermal fit holds the 21 parameters' polynomials only: the extended
  // terms of each run would be neither in it nor applied by apply --thermal.
  if (thermal && options.joint.model != ModelChoice::kPaper) {
    throw InputError(campaign.dir, 0, options.thermal.flag + " with the extended model (--model " +
                     (options.joint.model == ModelChoice::kAuto ? "auto" : "extended") +
                     "): the thermal fit models the 21 parameters only and has no polynomials of the extended "
                     "terms; calibrate with --model paper, or without the thermal model");
  }
  if (thermal && handheld && options.thermal.route == ThermalRoute::kJoint) {
    throw InputError(campaign.dir, 0, "--thermal_route joint needs a turntable campaign (plan.yaml)");
  }
  // A streamed run's thermometers are summed by its measurements' passes
  // (RunMeasurements::temperature): with one, the support checks (the same
  // checks and messages) wait for the runs' measurements.
  const bool streamed = std::any_of(selected.begin(), selected.end(), [](const RunData* r) { return r->streamed(); });
  ThermalSupport thermal_support;
  int thermal_max_degree =
      thermal && !streamed ? CheckThermalSupport(campaign, selected, options.thermal, {}, &thermal_support) : 0;

  CampaignCalibration result;
  Report& report = result.report;
  report.method = method_name;
  report.campaign = campaign.dir;
  report.units = campaign.config.Units();  // what the parameters are deviations from
  std::string& text = result.text;
  char buf[512];
  if (campaign.config.HasLatitude()) {
    std::snprintf(buf, sizeof(buf), "campaign %s, method %s, g = %.8f m/s^2, latitude %.4f deg\n",
                  campaign.dir.c_str(), method_name.c_str(), campaign.site.gravity_mps2,
                  campaign.site.latitude_rad / kDegToRad);
  } else {
    std::snprintf(buf, sizeof(buf),
                  "campaign %s, method %s, g = %.8f m/s^2 (given), latitude not given: Earth rate left out\n",
                  campaign.dir.c_str(), method_name.c_str(), campaign.site.gravity_mps2);
  }
  text += buf;
  // A g not given is normal gravity, which the site's own g departs from by
  // its anomaly: the accelerometer scale factors carry that, unseen.
  // A g given without a latitude is checked only against every site's
  // window (9.766 .. 9.837 m/s^2): 9.81 typed for 9.8158 passes, and the
  // scale factors carry the 580 mGal as 580 ppm, unseen.
  std::string normal_gravity_note;
  if (!campaign.config.gravity_mps2) {
    normal_gravity_note =
        "g is WGS-84 normal gravity at the site (campaign.yaml gives no site.gravity_mps2): the site's own g "
        "departs from it by its gravity anomaly, often tens of mGal, which the three accelerometer scale "
        "factors carry in common (1 ppm per mGal) and their sigmas do not include; give the measured local g "
        "for scale factors to the ppm";
  } else if (!campaign.config.latitude_deg) {
    normal_gravity_note =
        "g is as given (site.gravity_mps2) with no latitude to check it against: an error in it is carried by the "
        "three accelerometer scale factors in common (1 ppm per mGal) and not by their sigmas, so it must be the "
        "measured local g (site.latitude_deg and height_m would let simucal check it)";
  }

  // Every run on its own, in parallel; results are kept in run order and
  // the first failure (in run order) stops the calibration.
  std::vector<RunOutcome> outcomes(selected.size());
  // Threads beyond the runs' go inside the runs.
  const int inner_threads = static_cast<int>(selected.size()) < options.threads ? 2 : 1;
  ParallelFor(static_cast<int>(selected.size()), options.threads, [&](int i) {
    try {
      outcomes[i] = handheld ? CalibrateHandheldRun(campaign, *selected[i], options, progress)
                             : CalibrateTurntableRun(campaign, *selected[i], options, progress, inner_threads);
    } catch (...) {
      outcomes[i].error = std::current_exception();  // reported in run order below
    }
  });
  for (const RunOutcome& o : outcomes) {
    if (o.error) std::rethrow_exception(o.error);
  }
  if (thermal && streamed) {
    std::vector<const RunMeasurements*> measured;
    for (const RunOutcome& o : outcomes) measured.push_back(&o.measurements);
    thermal_max_degree = CheckThermalSupport(campaign, selected, options.thermal, measured, &thermal_support);
  }
  result.convergence_csv = "run,method,iteration,parameter,distance_sigma\n";
  // The campaign's verdict, the worst of its runs', first.
  std::string verdicts;
  Verdict worst = Verdict::kOk;
  for (const RunOutcome& o : outcomes) {
    worst = Worst(worst, o.report.verdict->verdict);
    verdicts += std::string(verdicts.empty() ? "" : ", ") + o.report.name + " " + VerdictName(o.report.verdict->verdict);
  }
  report.verdict = worst;
  // The first line of the console; written below, once the campaign's
  // verdict is known (a joint thermal problem decides it).
  const size_t verdict_line_at = text.size();
  if (!normal_gravity_note.empty()) text += "note: " + normal_gravity_note + "\n";
  for (const RunOutcome& o : outcomes) text += o.notes;
  for (const RunOutcome& o : outcomes) {
    result.profile.Merge(o.profile);
    report.runs.push_back(o.report);
    if (!normal_gravity_note.empty()) report.runs.back().notes.push_back(normal_gravity_note);
    text += o.text;
    result.convergence_csv += o.csv;
  }
  if (report.runs.size() >= 2) {
    report.run_to_run = RunToRunStats(report.runs);
    text += "\n" + FormatRunToRun(*report.run_to_run, static_cast<int>(report.runs.size()));
  }
  std::string pooled_line;  // the pooled refit's verdict, on the first line after the campaign's
  if (options.pooled) {
    if (!joint || report.runs.size() < 2) throw InputError("--pooled needs --method joint and two runs or more");
    progress("pooled refit of " + std::to_string(report.runs.size()) + " runs ...");
    std::vector<const RunMeasurements*> ptrs;
    for (const RunOutcome& o : outcomes) ptrs.push_back(&o.measurements);
    const StageTimer timer(&result.profile, "pooled refit");
    const std::vector<JointResult> pooled =
        CalibratePooled(ptrs, &*campaign.plan, campaign.config, campaign.site, options.joint);
    for (size_t r = 0; r < pooled.size(); ++r) report.pooled.push_back(MakeJointRunReport(selected[r]->name, pooled[r]));
    report.pooled_fit = FitOf(pooled[0]);
    report.pooled_fit->noise = "each run's own (runs[].fit.noise)";
    report.pooled_verdict = PooledVerdict(report, pooled[0], campaign.config, &report.pooled_sharing);
    for (RunReport& rr : report.pooled) ScaleSigmas(report.pooled_verdict->sigma_scale, &rr);
    text += FormatPooled(report);
    pooled_line = "; pooled refit: " + std::string(VerdictName(report.pooled_verdict->verdict)) +
                  " (not in the campaign's verdict)";
  }
  if (thermal) {
    progress("thermal fit over " + std::to_string(report.runs.size()) + " runs ...");
    std::vector<ThermalRunTemperature> temps;
    for (size_t r = 0; r < outcomes.size(); ++r) {
      temps.push_back(RunTemperatureOf(campaign, *selected[r], outcomes[r].measurements));
    }
    if (UseThermalJoint(options.thermal, temps) && !handheld) {
      progress("joint thermal problem over " + std::to_string(report.runs.size()) + " runs ...");
      const StageTimer timer(&result.profile, "joint thermal problem");
      std::vector<ThermalJointRun> runs;
      for (size_t r = 0; r < outcomes.size(); ++r) {
        const RunMeasurements& m = outcomes[r].measurements;
        runs.push_back(ThermalJointRunOf(campaign, *selected[r], m,
                                         PrepareJointInput(m, &*campaign.plan, campaign.config, campaign.site)));
      }
      CheckThermalRate(campaign, runs, options.thermal);
      report.thermal =
          CalibrateThermalJoint(runs, report.runs, temps, options.thermal, thermal_max_degree, options.joint);
      // Each run's own verdict judges it with constant parameters, which a
      // temperature drifting inside it breaks (a ramp misfits by design);
      // the campaign's verdict is then the joint thermal problem's, which
      // models the drift: misfit when its chi-square is beyond its degrees
      // of freedom (p < 1e-3), else ok.
      // The grade from every run's whitening noise, the lowest (it was the
      // first run's fit alone, and none when that run had no fit).
      std::vector<double> arws;
      for (const ThermalJointRun& run : runs) arws.push_back(run.input.noise.arw_rad_sqrt_s);
      const Verdict thermal_verdict =
          ThermalCampaignVerdict(report.runs, LowestGradeOf(campaign.config, arws), &*report.thermal);
      if (report.verdict && *report.verdict != thermal_verdict) {
        report.thermal->notes.push_back(std::string("the campaign's verdict is the joint thermal problem's, ") +
                                        VerdictName(thermal_verdict) + ", not the runs' worst (" +
                                        VerdictName(*report.verdict) +
                                        "): each run's own fit holds its parameters constant through its drift");
      }
      report.verdict = thermal_verdict;
      verdicts = "the joint thermal problem's; each run's own fit: " + verdicts;
    } else {
      if (options.thermal.gyro_bias_tdot) {
        throw InputError(campaign.dir, 0, "--thermal_tdot needs the joint route (--thermal_route joint or auto, "
                                          "a turntable campaign)");
      }
      report.thermal = CalibrateThermal(report.runs, temps, options.thermal, thermal_max_degree);
    }
    NoteUntestedDegree(thermal_support, &*report.thermal);
    NoteUntestedGaps(&*report.thermal);
    const ThermalParams* truth = campaign.truth && campaign.truth->thermal ? &*campaign.truth->thermal : nullptr;
    text += FormatThermal(*report.thermal, truth);
  }
  text.insert(verdict_line_at,
              std::string("verdict: ") + VerdictName(*report.verdict) + " (" + verdicts + ")" + pooled_line + "\n");
  return result;
}

}  // namespace simucal
