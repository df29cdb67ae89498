// Which extended terms (issue 16) a joint problem estimates beside the 21:
// `extended` every group the plan observes, `auto` those the data support,
// by a likelihood-ratio test per group (docs/design.md "The extended
// model"). The joint problem itself is problems/joint_problem.h with
// JointInput::extended.
#pragma once

#include <string>

#include "problems/joint_problem.h"

namespace simucal {

// The joint solve with the model JointOptions::model chooses among the
// groups JointOptions::model_groups:
// - kExtended: every group with at least one observable term (the others
//   are named in JointResult::model_tests with the measurement that would
//   observe them), estimated together with the 21 and the velocity links;
// - kAuto: from that fit, each group is left out in turn and kept when the
//   chi-square rises by more than its degrees of freedom allow at
//   JointOptions::model_false_alarm (the rise divided by the fit's reduced
//   chi-square when that exceeds 1); the final fit estimates the kept groups.
// kPaper is SolveJoint unchanged.
JointResult SolveWithModel(const JointInput& input, const JointOptions& options);

// "gyro g-sensitivity: chi-square drop 85.2 for 9 dof, kept", or why a
// group was not estimated.
std::string FormatModelTest(const ModelGroupTest& t);

}  // namespace simucal
