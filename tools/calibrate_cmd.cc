// simucal calibrate: one calibration per run of a campaign, REPORT.json and
// a readable table on stdout.
#include <algorithm>
#include <cstdio>
#include <exception>
#include <optional>
#include <string>

#include <gflags/gflags.h>

#include "problems/joint_calibration.h"
#include "src/methods/closed_form.h"
#include "src/base/error.h"
#include "src/data/io/campaign_io.h"
#include "src/data/io/file_util.h"
#include "src/data/measurements.h"
#include <cmath>
#include "src/base/parallel.h"
#include "src/base/statistics.h"
#include "src/report/report.h"
#include "src/report/run_stats.h"
#include "src/data/segmentation.h"
#include "src/data/sensor_units.h"
#include "src/model/units.h"
#include "src/model/sensor_model.h"
#include "tools/commands.h"

DEFINE_string(method, "joint", "joint (the Ceres batch estimator, with sigmas) | sequential | scalar (the paper's closed-form methods)");
DEFINE_int32(iterations, 2, "closed-form iterations (the paper uses 2); for joint, those of the cross-check");
DEFINE_bool(scalar_all_statics, false, "scalar method: use every static, not only the nine set-up attitudes");
DEFINE_bool(scalar_programmed, false,
            "scalar method: coefficients from the programmed attitudes instead of the measured direction");
DEFINE_bool(programmed_azimuth, false,
            "gyro stages: north from the plan instead of the gyros' Earth-rate reading (MEMS units)");
DEFINE_bool(series_in_direct, false, "the statics of the rotation series join stages 1 and 3");
DEFINE_bool(quiet, false, "no table on stdout");
DEFINE_string(convergence_csv, "",
              "joint: also write how the closed-form iterations approach the joint solution, as CSV");
DEFINE_bool(pooled, false,
            "joint, two runs or more: also the pooled refit, scale factors and angles shared by all runs, "
            "biases per run");
DEFINE_double(robust_loss, 0.0,
              "joint: Huber loss scale in sigmas on every residual, for outliers (0: plain least squares)");

DECLARE_string(campaign);
DECLARE_string(out);

DECLARE_int32(threads);

DECLARE_string(run);

namespace simucal::tools {

namespace {

const Params* TruthOf(const Campaign& campaign, const std::string& run) {
  if (!campaign.truth) return nullptr;
  auto it = campaign.truth->runs.find(run);
  return it == campaign.truth->runs.end() ? nullptr : &it->second.params;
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

// The fit statistics of a joint solve for REPORT.json.
FitStats FitOf(const JointRun& jr) {
  FitStats fit;
  fit.chi_square = 2.0 * jr.result.final_cost;
  fit.degrees_of_freedom = jr.result.degrees_of_freedom;
  fit.residuals = jr.result.residuals;
  fit.noise = jr.noise.measured ? "measured from the statics" : "campaign.yaml imu.noise";
  fit.arw_rad_sqrt_s = jr.noise.arw_rad_sqrt_s;
  fit.vrw_mps_sqrt_s = jr.noise.vrw_mps_sqrt_s;
  return fit;
}

// Samples per second of a log: its intervals over its span.
double SampleRateHz(const ImuLog& log) {
  return log.size() < 2 ? 0.0 : static_cast<double>(log.size() - 1) / (log.t.back() - log.t.front());
}

// The fit of a joint solve: chi-square against its degrees of freedom, by
// measurement type, the noise used, the start and the solver's effort.
std::string FormatFit(const JointRun& jr) {
  const JointResult& r = jr.result;
  const double chi2 = 2.0 * r.final_cost;
  char buf[640];
  std::snprintf(buf, sizeof(buf),
                "fit: chi-square %.1f for %d degrees of freedom (%.2f per dof; 1 expected), noise %s "
                "(ARW %.4g deg/sqrt(h), VRW %.4g m/s/sqrt(h)); start: %s; %d solver iterations, "
                "%d re-integration(s) of the turns\n",
                chi2, r.degrees_of_freedom, chi2 / r.degrees_of_freedom,
                jr.noise.measured ? "measured from the statics" : "campaign.yaml imu.noise",
                jr.noise.arw_rad_sqrt_s * 60.0 / kDegToRad, jr.noise.vrw_mps_sqrt_s * 60.0, jr.start_method.c_str(),
                r.solver_iterations, r.relinearizations);
  std::string out = buf;
  if (ChiSquareUpperTail(chi2, r.degrees_of_freedom) < 1e-3) {
    std::snprintf(buf, sizeof(buf),
                  "note: the residuals are %.2f times the white noise (RMS): errors the model lacks (bias drift, "
                  "temperature, timing) dominate; the sigmas above assume white noise, multiply them by %.2f for "
                  "an uncertainty that covers the misfit\n",
                  std::sqrt(chi2 / r.degrees_of_freedom), std::sqrt(chi2 / r.degrees_of_freedom));
    out += buf;
  }
  for (const std::string& o : r.outliers) {
    out += "outlier: " + o + (FLAGS_robust_loss > 0.0 ? " (down-weighted by the robust loss)\n"
                                                       : " (consider --robust_loss=3)\n");
  }
  for (const JointResult::TypeFit& t : r.by_type) {
    std::snprintf(buf, sizeof(buf), "  %-28s %4d residuals, chi-square %9.1f, RMS whitened residual %.3f\n",
                  t.type.c_str(), t.residuals, t.chi_square, std::sqrt(t.chi_square / t.residuals));
    out += buf;
  }
  return out;
}

}  // namespace

CampaignCalibration CalibrateCampaign(const std::string& method_name) {
  if (FLAGS_campaign.empty()) throw InputError("--campaign is required (the campaign folder)");
  const bool joint = method_name == "joint";
  ClosedFormMethod method = ClosedFormMethod::kSequential;
  if (method_name == "scalar") {
    method = ClosedFormMethod::kScalar;
  } else if (!joint && method_name != "sequential") {
    throw InputError("--method must be joint, sequential or scalar, not '" + method_name + "'");
  }
  ClosedFormOptions options;
  options.iterations = FLAGS_iterations;
  options.scalar_all_statics = FLAGS_scalar_all_statics;
  options.scalar_programmed = FLAGS_scalar_programmed;
  options.programmed_azimuth = FLAGS_programmed_azimuth;
  options.series_in_direct = FLAGS_series_in_direct;
  if (options.iterations < 1 || options.iterations > 20) {
    throw InputError("--iterations must be between 1 and 20");
  }
  if (FLAGS_robust_loss < 0.0) throw InputError("--robust_loss must not be negative");
  JointOptions joint_options;
  joint_options.robust_loss_scale = FLAGS_robust_loss;

  std::fprintf(stderr, "reading %s ...\n", FLAGS_campaign.c_str());
  const Campaign campaign = LoadCampaignFromFlags();
  // No plan.yaml: a handheld session (contract.md), joint method only.
  const bool handheld = !campaign.plan;
  if (handheld && !joint) {
    throw InputError(FLAGS_campaign, 0,
                     "no plan.yaml: a handheld session has no programmed attitudes for the closed-form "
                     "methods; use --method joint");
  }
  if (handheld && FLAGS_pooled) throw InputError("--pooled needs a turntable campaign (plan.yaml)");
  const Plan empty_plan;
  const Plan& plan = handheld ? empty_plan : *campaign.plan;
  CampaignCalibration result;
  Report& report = result.report;
  report.method = method_name;
  report.campaign = FLAGS_campaign;
  report.units = campaign.config.Units();  // what the parameters are deviations from
  std::string& text = result.text;  // printed only once every run succeeded
  std::string& convergence_csv = result.convergence_csv;
  convergence_csv = "run,method,iteration,parameter,distance_sigma\n";
  char buf[512];
  std::snprintf(buf, sizeof(buf), "campaign %s, method %s, g = %.8f m/s^2, latitude %.4f deg\n",
                FLAGS_campaign.c_str(), method_name.c_str(), campaign.site.gravity_mps2,
                campaign.site.latitude_rad / kDegToRad);
  if (!campaign.config.HasLatitude()) {
    std::snprintf(buf, sizeof(buf), "campaign %s, method %s, g = %.8f m/s^2 (given), latitude not given: Earth rate left out\n",
                  FLAGS_campaign.c_str(), method_name.c_str(), campaign.site.gravity_mps2);
  }
  text += buf;
  // Every run on its own, in parallel; results are kept in run order and
  // the first failure (in run order) stops the command before any output.
  std::vector<const RunData*> selected;
  for (const RunData& run : campaign.runs) {
    if (FLAGS_run.empty() || run.name == FLAGS_run) selected.push_back(&run);
  }
  if (selected.empty()) throw InputError("--run '" + FLAGS_run + "' is not a run of " + FLAGS_campaign);
  struct RunOutcome {
    RunReport report;
    RunMeasurements measurements;  // kept for the pooled refit
    std::string text, csv;
    std::exception_ptr error;
  };
  std::vector<RunOutcome> outcomes(selected.size());
  const SegmentationOptions segmentation = SegmentationOptionsFromFlags();
  auto calibrate_one = [&](const RunData& run) -> RunOutcome {
    RunOutcome out;
    SegmentationSummary found;  // its notes: what the segmentation decided (knocks)
    std::vector<std::string> notes;
    if (handheld) {
      const Segments segments =
          run.segments ? *run.segments : FindSegments(run.log, nullptr, segmentation, run.imu_path, &found);
      notes = found.notes;
      const MeasurementOptions mo = MeasurementOptionsFromFlags(run.log, segments, nullptr, run.imu_path, &notes);
      const RunMeasurements m = ExtractHandheld(run.log, segments, run.imu_path, mo);
      CheckPlausibleUnits(m, nullptr, campaign.site, run.imu_path);
      std::fprintf(stderr, "%s: handheld session, %zu statics, %zu motions between them, joint method ...\n",
                   run.name.c_str(), m.statics.size(), m.turns.size());
      const JointRun jr = CalibrateHandheld(m, campaign.config, campaign.site, joint_options);
      out.report = MakeJointRunReport(run.name, jr.result);
      out.report.notes = jr.notes;
      out.report.notes.insert(out.report.notes.begin(),
                              std::to_string(m.statics.size()) + " statics " +
                                  (run.segments ? "from segments.csv" : "found in the samples") + ", " +
                                  std::to_string(m.turns.size()) + " motions between them; attitudes free");
      out.report.notes.insert(out.report.notes.end(), notes.begin(), notes.end());
      out.report.notes.insert(out.report.notes.end(), m.notes.begin(), m.notes.end());
      out.report.fit = FitOf(jr);
      out.report.sample_rate_hz = SampleRateHz(run.log);
      out.text += "\nrun " + run.name + " (handheld session)\n";
      for (const std::string& note : out.report.notes) out.text += "note: " + note + "\n";
      out.text += FormatRunTable(out.report, TruthOf(campaign, run.name));
      out.text += FormatFit(jr);
      return out;
    }
    // segments.csv when given (checked: motion inside a static is an error),
    // otherwise found in the samples.
    const std::string segments_path = JoinPath(JoinPath(FLAGS_campaign, run.name), "segments.csv");
    Segments segments;
    if (run.segments) {
      segments = *run.segments;
    } else {
      FoundSegments f = FindSegmentsOrDisagreement(run.log, &plan, segmentation, run.imu_path, &found);
      if (!f.disagreement.empty()) {
        throw InputError(f.disagreement + " (simucal segment writes what it found to " +
                         JoinPath(run.name, "segments.found.csv") + ", marked where the log and the plan disagree, "
                         "to edit into segments.csv)");
      }
      segments = std::move(f.segments);
      out.text += "\n" + run.name + ": no segments.csv, segments found in the samples (simucal segment writes them)";
    }
    notes = found.notes;
    const MeasurementOptions mo = MeasurementOptionsFromFlags(run.log, segments, &plan, run.imu_path, &notes);
    // Gaps and saturation first (their messages are the specific ones), then
    // motion inside the given statics; both stop before anything is used.
    out.measurements = ExtractMeasurements(run.log, segments, plan, run.imu_path, mo);
    const RunMeasurements& m = out.measurements;
    notes.insert(notes.end(), m.notes.begin(), m.notes.end());
    std::string notes_text;
    for (const std::string& note : notes) notes_text += "note: " + note + "\n";
    if (run.segments) CheckGivenSegments(run.log, *run.segments, plan, segmentation, segments_path);
    CheckPlausibleUnits(m, &plan, campaign.site, run.imu_path);
    std::fprintf(stderr, "%s: %zu statics, %zu turns, %s method ...\n", run.name.c_str(), m.statics.size(),
                 m.turns.size(), method_name.c_str());
    const Params* truth = TruthOf(campaign, run.name);
    if (!joint) {
      const ClosedFormResult r = CalibrateClosedForm(method, m, plan, campaign.site, options);
      RunReport rr;
      rr.name = run.name;
      rr.SetValues(r.parameters);
      rr.iterations = r.iterations;
      rr.sample_rate_hz = SampleRateHz(run.log);
      rr.notes = notes;
      out.report = rr;
      out.text += "\nrun " + run.name + (truth ? " (truth.json present: truth and error shown)" : "") +
              "\n" + notes_text + "iter k: the residual model found by iteration k; estimate: their composition\n" +
              FormatRunTable(rr, truth);
      return out;
    }
    const JointRun jr = CalibrateJoint(m, &plan, campaign.config, campaign.site, joint_options);
    RunReport rr = MakeJointRunReport(run.name, jr.result);
    rr.notes.insert(rr.notes.begin(), notes.begin(), notes.end());
    rr.fit = FitOf(jr);
    rr.sample_rate_hz = SampleRateHz(run.log);
    std::string why_seq, why_sca;
    const auto seq = TryClosedForm(ClosedFormMethod::kSequential, m, plan, campaign.site, options, &why_seq);
    const auto sca = TryClosedForm(ClosedFormMethod::kScalar, m, plan, campaign.site, options, &why_sca);
    out.text += "\nrun " + run.name + (truth ? " (truth.json present: truth and error shown)" : "") + "\n" +
            notes_text + FormatRunTable(rr, truth);
    out.text += FormatFit(jr);
    out.text += "\ncross-check (" + std::to_string(options.iterations) +
            " closed-form iterations; d = closed-form minus joint):\n" +
            FormatCrossCheck(rr, seq ? &seq->parameters : nullptr, sca ? &sca->parameters : nullptr);
    if (!seq) text += "sequential: " + why_seq + "\n";
    if (!sca) text += "scalar: " + why_sca + "\n";
    std::vector<IterationTrack> tracks;
    if (seq) tracks.push_back({"sequential", ComposeIterations(seq->iterations)});
    if (sca) tracks.push_back({"scalar", ComposeIterations(sca->iterations)});
    rr.closed_form = tracks;
    out.report = rr;
    if (!tracks.empty()) {
      out.text += "\nclosed-form iterations against the joint solution, (closed-form - joint) / joint sigma:\n" +
              FormatConvergence(rr, tracks, &out.csv);
    }
    return out;
  };
  ParallelFor(static_cast<int>(selected.size()), FLAGS_threads, [&](int i) {
    try {
      outcomes[i] = calibrate_one(*selected[i]);
    } catch (...) {
      outcomes[i].error = std::current_exception();  // reported in run order below
    }
  });
  for (RunOutcome& o : outcomes) {
    if (o.error) std::rethrow_exception(o.error);
    report.runs.push_back(o.report);
    text += o.text;
    convergence_csv += o.csv;
  }
  if (report.runs.size() >= 2) {
    report.run_to_run = RunToRunStats(report.runs);
    text += "\n" + FormatRunToRun(*report.run_to_run, static_cast<int>(report.runs.size()));
  }
  if (FLAGS_pooled) {
    if (!joint || report.runs.size() < 2) throw InputError("--pooled needs --method joint and two runs or more");
    std::fprintf(stderr, "pooled refit of %zu runs ...\n", report.runs.size());
    std::vector<const RunMeasurements*> ptrs;
    for (const RunOutcome& o : outcomes) ptrs.push_back(&o.measurements);
    const std::vector<JointResult> pooled = CalibratePooled(ptrs, &plan, campaign.config, campaign.site, joint_options);
    for (size_t r = 0; r < pooled.size(); ++r) report.pooled.push_back(MakeJointRunReport(selected[r]->name, pooled[r]));
    text += "\npooled refit: scale factors and angles shared by all runs, biases per run\n";
    const double chi2 = 2.0 * pooled[0].final_cost;
    const double p_value = ChiSquareUpperTail(chi2, pooled[0].degrees_of_freedom);
    std::snprintf(buf, sizeof(buf), "fit: chi-square %.1f for %d degrees of freedom (p = %.2g)%s\n", chi2,
                  pooled[0].degrees_of_freedom, p_value,
                  p_value < 1e-3 ? ": the runs are NOT consistent with shared scale factors and angles; their "
                                   "run-to-run change is real (see the run-to-run table), use the per-run values"
                                 : "");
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
                    ParamValue(pooled[0].params, i) * u.per_si, pooled[0].sigma[i] * u.per_si, best * u.per_si);
      text += buf;
    }
  }
  return result;
}

int RunCalibrate() {
  if (FLAGS_campaign.empty()) throw InputError("--campaign is required (the campaign folder)");
  if (FLAGS_out.empty()) throw InputError("--out is required (the REPORT.json to write)");
  const CampaignCalibration c = CalibrateCampaign(FLAGS_method);
  WriteReportJson(c.report, FLAGS_out);
  if (FLAGS_method == "joint" && !FLAGS_convergence_csv.empty()) {
    WriteFileAtomic(FLAGS_convergence_csv, c.convergence_csv);
  }
  if (!FLAGS_quiet) std::fputs(c.text.c_str(), stdout);
  std::printf("\nwrote %s\n", FLAGS_out.c_str());
  return 0;
}

}  // namespace simucal::tools
