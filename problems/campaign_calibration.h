// A whole campaign calibrated, as `simucal calibrate` and `simucal report`
// do it: per run segments (given or found), measurements, the unit check,
// the chosen method (for joint: the closed-form cross-check and its
// convergence beside it), then the run-to-run statistics and, when asked,
// the pooled refit with its verdict. Options in, a result out; nothing is
// printed or written here (the caller prints the text and writes the files).
#pragma once

#include <functional>
#include <string>

#include "problems/joint_problem.h"
#include "problems/thermal_calibration.h"
#include "src/data/io/campaign_io.h"
#include "src/data/measurements.h"
#include "src/data/segmentation.h"
#include "src/methods/closed_form.h"
#include "src/report/report.h"

namespace simucal {

enum class CalibrationMethod { kJoint, kSequential, kScalar };

// "joint", "sequential" or "scalar" (REPORT.json's "method").
const char* CalibrationMethodName(CalibrationMethod method);
// The method of that name; false (method untouched) for any other name.
bool ParseCalibrationMethod(const std::string& name, CalibrationMethod* method);

struct CampaignCalibrationOptions {
  CalibrationMethod method = CalibrationMethod::kJoint;
  // The closed-form methods, and for joint those of the cross-check.
  // iterations in 1..20 (checked by the caller).
  ClosedFormOptions closed_form;
  JointOptions joint;  // robust_loss_scale >= 0
  // Finding the steps of a run without segments.csv, and checking a given
  // segments.csv for motion inside its statics.
  SegmentationOptions segmentation;
  // Gaps tolerated or bridged inside the steps (with segmentation.knock
  // kDownweight, the knocks FindKnocks finds are left out of the means).
  MeasurementOptions measurement;
  std::string run;      // only this run (empty: every run of campaign.yaml)
  bool pooled = false;  // joint, two runs or more: also the pooled refit
  // Joint: the thermal model over the runs (problems/thermal_calibration.h);
  // degree 0 and not auto_degree: none.
  ThermalOptions thermal;
  int threads = 2;      // runs calibrated in parallel; results do not depend on it
};

struct CampaignCalibration {
  Report report;
  // The readable tables of every run (natural units), the fit, the
  // cross-check, the run-to-run statistics and the pooled refit.
  std::string text;
  // Joint: how the closed-form iterations approach the joint solution,
  // "run,method,iteration,parameter,distance_sigma" (the header only for
  // the closed-form methods).
  std::string convergence_csv;
  // Where the CPU time went, by stage, summed over the runs (each timed on
  // the thread that calibrated it): `calibrate --profile`.
  StageProfile profile;
};

// Calibrates the runs of a loaded campaign (LoadCampaign) independently in
// threads, kept in run order; the first failure in run order is thrown
// (InputError for anything the data can cause) and nothing is returned.
// progress, when given, receives one line at a time of what is being done
// (from worker threads, one call per line, no newline).
CampaignCalibration CalibrateCampaign(const Campaign& campaign, const CampaignCalibrationOptions& options,
                                      const std::function<void(const std::string& line)>& progress = nullptr);

}  // namespace simucal
