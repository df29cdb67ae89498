// The calibration plan (method.md section 4, contract.md plan.yaml): the
// programmed steps in order. A static step is an attitude given by the
// directions of geographic up and north in instrument axes; a rotation step
// is a turn of the table about a geographic axis and stands between two
// statics. A set-up static is one not reached by a turn.
#pragma once

#include <string>
#include <vector>

#include "src/model/frames.h"

namespace simucal {

enum class StepKind { kStatic, kRotation };

struct Step {
  std::string id;
  StepKind kind = StepKind::kStatic;
  // Static: up and north in b as written in the plan (normalised on reading).
  Vec3<double> up_b = Vec3<double>::Zero();
  Vec3<double> north_b = Vec3<double>::Zero();
  // Rotation: right-handed turn of angle_rad about a geographic axis.
  GeoAxis axis = GeoAxis::kNorth;
  double angle_rad = 0.0;
  int line = 0;  // line of the step in plan.yaml; 0 when made in code

  bool is_static() const { return kind == StepKind::kStatic; }
  // Programmed attitude L = C_b^n of a static step.
  Mat3<double> Attitude() const { return AttitudeFromUpNorth(up_b, north_b); }
  // Programmed turn, as a rotation in n.
  Mat3<double> Turn() const { return RotationAbout<double>(GeoUnit(axis), angle_rad); }
};

struct Plan {
  std::vector<Step> steps;

  // Index of the step with this id, or -1.
  int Find(const std::string& id) const;
  // A static not reached by a turn (method.md section 4).
  bool IsSetUp(int i) const;
  std::vector<int> StaticIndices() const;
  std::vector<int> RotationIndices() const;
};

// Steps made in code (line 0). A static keeps up and north as given, with
// a residue within 1e-12 of 0 or +-1 rounded to it; StaticStep from an
// attitude takes its up and north rows.
Step StaticStep(const std::string& id, const Vec3<double>& up_b, const Vec3<double>& north_b);
Step StaticStep(const std::string& id, const Mat3<double>& attitude);
Step RotationStep(const std::string& id, GeoAxis axis, double angle_rad);

// Checks the contract's rules: unique ids, a rotation always between two
// statics, up and north orthogonal within 1 degree, the static after a
// turn equal to the programmed turn of the static before it within 1
// degree. Throws InputError naming `file`, the step's line and the problem.
void ValidatePlan(const Plan& plan, const std::string& file);

const char* GeoAxisName(GeoAxis axis);

}  // namespace simucal
