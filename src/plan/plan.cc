#include "src/plan/plan.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "src/base/enum_names.h"
#include "src/model/earth.h"
#include "src/base/error.h"

namespace simucal {

namespace {

constexpr double kPlanToleranceRad = 1.0 * kDegToRad;

// Rounds away the 1e-16 residue of composed turns so that plan.yaml shows
// the programmed 0, +-1 exactly.
Vec3<double> Clean(const Vec3<double>& v) {
  Vec3<double> out = v;
  for (int i = 0; i < 3; ++i) {
    const double r = std::round(out[i]);
    if (std::abs(out[i] - r) < 1e-12) out[i] = r;
    if (out[i] == 0.0) out[i] = 0.0;  // no negative zero in files
  }
  return out;
}

}  // namespace

Step StaticStep(const std::string& id, const Vec3<double>& up, const Vec3<double>& north) {
  Step s;
  s.id = id;
  s.kind = StepKind::kStatic;
  s.up_b = Clean(up);
  s.north_b = Clean(north);
  return s;
}

Step StaticStep(const std::string& id, const Mat3<double>& attitude) {
  return StaticStep(id, UpOf(attitude), NorthOf(attitude));
}

Step RotationStep(const std::string& id, GeoAxis axis, double angle_rad) {
  Step s;
  s.id = id;
  s.kind = StepKind::kRotation;
  s.axis = axis;
  s.angle_rad = angle_rad;
  return s;
}


const char* GeoAxisName(GeoAxis axis) {
  static constexpr const char* kNames[] = {"north", "up", "east"};  // GeoAxis order (N-U-E)
  return EnumName(axis, kNames);
}

int Plan::Find(const std::string& id) const {
  for (size_t i = 0; i < steps.size(); ++i) {
    if (steps[i].id == id) return static_cast<int>(i);
  }
  return -1;
}

bool Plan::IsSetUp(int i) const {
  return steps[i].is_static() && (i == 0 || steps[i - 1].is_static());
}

std::vector<int> Plan::StaticIndices() const {
  std::vector<int> out;
  for (size_t i = 0; i < steps.size(); ++i) {
    if (steps[i].is_static()) out.push_back(static_cast<int>(i));
  }
  return out;
}

std::vector<int> Plan::RotationIndices() const {
  std::vector<int> out;
  for (size_t i = 0; i < steps.size(); ++i) {
    if (!steps[i].is_static()) out.push_back(static_cast<int>(i));
  }
  return out;
}


void ValidatePlan(const Plan& plan, const std::string& file) {
  if (plan.steps.empty()) throw InputError(file, 0, "the plan has no steps");
  std::set<std::string> ids;
  for (size_t i = 0; i < plan.steps.size(); ++i) {
    const Step& st = plan.steps[i];
    auto fail = [&](const std::string& what) {
      throw InputError(file, st.line, "step '" + st.id + "': " + what);
    };
    if (st.id.empty()) throw InputError(file, st.line, "a step without an id");
    if (!ids.insert(st.id).second) fail("duplicate step id");
    if (st.is_static()) {
      const double nu = st.up_b.norm(), nn = st.north_b.norm();
      if (!(nu > 1e-9) || !(nn > 1e-9)) fail("up and north must be non-zero vectors");
      const double c = st.up_b.dot(st.north_b) / (nu * nn);
      const double off_deg = std::abs(std::asin(std::clamp(c, -1.0, 1.0))) / kDegToRad;
      if (!(off_deg <= 1.0)) {  // NaN-safe
        fail("up and north are not orthogonal within 1 degree (" + std::to_string(off_deg) +
             " degrees off)");
      }
      continue;
    }
    if (i == 0 || i + 1 >= plan.steps.size() || !plan.steps[i - 1].is_static() ||
        !plan.steps[i + 1].is_static()) {
      fail("a rotation must stand between two static steps");
    }
    const Step& before = plan.steps[i - 1];
    const Step& after = plan.steps[i + 1];
    const Mat3<double> expected = st.Turn() * before.Attitude();
    const double err = AngleBetween(expected, after.Attitude());
    if (!(err <= kPlanToleranceRad)) {  // NaN-safe: a non-finite turn fails too
      throw InputError(file, after.line,
                       "static '" + after.id + "' after rotation '" + st.id +
                           "' is not the programmed turn of static '" + before.id + "' (" +
                           std::to_string(err / kDegToRad) + " degrees off, tolerance 1)");
    }
  }
}

}  // namespace simucal
