// Diagnosis of gross errors (issue 13): the usual mistakes of a lab, tested
// on a run's measurements against the plan, each finding naming the cause
// and the file and line to fix. Cheap (a pass over the turn samples), so
// the pipeline runs it on every run: it also explains a misfit, and any
// finding fails the run (src/report/verdict.h). It must not fire on good
// data: the bundled dataset, clean nav and MEMS simulations and the real
// Xsens log stay silent (tests/methods/diagnosis_test.cc).
//
//  - A signed permutation of either triad's columns (all 48, handedness
//    included). The accelerometers against the plan's up of every static;
//    the gyros against the accelerometers through every turn or handheld
//    motion (the integrated rotation must carry the specific force of the
//    static before it onto that of the static after it), or, in a plan
//    without turns, against Earth rate where the statics resolve it. A map
//    is reported only when it is the one of the 48 that fits and the file's
//    own does not (a plan whose ups cannot tell two maps apart reports
//    none).
//  - A static whose measured up, or heading (where the gyros resolve the
//    horizontal Earth rate), differs from the plan's by more than
//    max(10 deg, 5 turntable_accuracy_deg).
//  - A turn whose integrated angle or axis differs from the programmed one
//    by more than that.
//
// Wrong units are CheckPlausibleUnits' (src/data/sensor_units.h); a turn
// mistaken for a static in a given segments.csv is CheckGivenSegments'
// (src/data/segmentation.h). Both are errors of the input, raised before
// any fit.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "src/data/campaign.h"
#include "src/data/measurements.h"
#include "src/model/earth.h"
#include "src/plan/plan.h"

namespace simucal {

// A signed permutation of a triad's columns: instrument axis i is
// sign[i] times the column column[i] of the file.
struct AxisMap {
  std::array<int, 3> column{{0, 1, 2}};
  std::array<int, 3> sign{{1, 1, 1}};

  bool identity() const;
  bool right_handed() const;
  // The matrix P with (instrument axes) = P (columns as read).
  Mat3<double> Matrix() const;
  // All 48, the identity first.
  static std::vector<AxisMap> All();
};

struct AxisDiagnosis {
  std::optional<AxisMap> acc, gyro;  // set: the unique map that fits, not the file's
};

struct DiagnosisInput {
  // Statics (step: the plan's static step, -1 for a handheld session) and
  // turns (step: the plan's rotation) or handheld motions (step -1), with
  // the statics before and after each.
  const RunMeasurements* measurements = nullptr;
  const Plan* plan = nullptr;  // null: a handheld session
  Site site;
  double turntable_accuracy_deg = 2.0;
  OutputKind output = OutputKind::kRate;  // for the column names
  std::string imu_path, plan_path;
};

// The angle beyond which a static's up or heading, or a turn, is called
// different from the plan: max(10 deg, 5 turntable_accuracy_deg). 10 deg
// is beyond every error a working unit on a table of that accuracy makes
// (5-sigma set-up errors; gyro scale errors of a consumer unit are 1 % of
// a turn); a typo or a wrong axis is 45 deg or more.
double DiagnosisToleranceRad(double turntable_accuracy_deg);

AxisDiagnosis DiagnoseAxes(const DiagnosisInput& in);

// Every finding, in this order: the axis maps, then (with the maps found
// applied) each static's up and heading, then each turn.
std::vector<std::string> DiagnoseRun(const DiagnosisInput& in);

// The statics and motions of a run segmented without its plan
// (ExtractHandheld) laid onto the plan in order: the i-th static becomes the
// plan's i-th static step, a motion between two statics that the plan links
// by a rotation becomes that rotation, the others (free moves) are dropped.
// False, and m unchanged, when the number of statics differs.
bool MapOntoPlan(const Plan& plan, RunMeasurements* m);

// The log with its columns put right by the maps found.
ImuLog WithAxesMapped(const ImuLog& log, const AxisDiagnosis& d);

}  // namespace simucal
