#include "src/plan/plan_make.h"

#include <cmath>

#include "src/model/earth.h"
#include "src/base/error.h"

namespace simucal {

Plan StandardPlan(const StandardPlanOptions& o) {
  if (o.repeats < 1) throw InputError("a standard plan needs repeats >= 1");
  const double s = 1.0 / std::sqrt(2.0);
  const Vec3<double> x(1, 0, 0), y(0, 1, 0), z(0, 0, 1);
  struct Attitude {
    const char* id;
    Vec3<double> up, north;
  };
  // Nine attitudes (method.md section 4 table), then the mirrored pairs.
  const Attitude up_down[6] = {{"A1", x, y}, {"A2", -x, y}, {"A3", y, z},
                               {"A4", -y, z}, {"A5", z, x}, {"A6", -z, x}};
  const Attitude pairs[3] = {{"A7", Vec3<double>(s, -s, 0), z},
                             {"A8", Vec3<double>(s, 0, -s), y},
                             {"A9", Vec3<double>(0, s, -s), x}};
  const Attitude mirrored[3] = {{"A10", Vec3<double>(-s, s, 0), z},
                                {"A11", Vec3<double>(-s, 0, s), y},
                                {"A12", Vec3<double>(0, -s, s), x}};
  Plan plan;
  auto add = [&](const Attitude& a) {
    for (int r = 0; r < o.repeats; ++r) {
      const std::string id = r == 0 ? a.id : std::string(a.id) + "r" + std::to_string(r + 1);
      plan.steps.push_back(StaticStep(id, a.up, a.north));
    }
  };
  if (o.up_down) for (const Attitude& a : up_down) add(a);
  if (o.pairs) for (const Attitude& a : pairs) add(a);
  if (o.mirrored_pairs) for (const Attitude& a : mirrored) add(a);
  // Three series: 180 deg about north, then up, then north.
  struct Series {
    const char* name;
    Vec3<double> north, up;
  };
  const Series series[3] = {{"S1", x, y}, {"S2", y, z}, {"S3", z, x}};
  const GeoAxis turns[5] = {GeoAxis::kNorth, GeoAxis::kUp, GeoAxis::kNorth, GeoAxis::kEast, GeoAxis::kEast};
  for (int k = 0; k < 3; ++k) {
    if (!o.series[k]) continue;
    const Series& ser = series[k];
    const std::string name = ser.name;
    Mat3<double> l = AttitudeFromUpNorth(ser.up, ser.north);
    plan.steps.push_back(StaticStep(name + "P0", ser.up, ser.north));
    for (int t = 0; t < (o.east_turns ? 5 : 3); ++t) {
      Step r = RotationStep(name + "R" + std::to_string(t + 1), turns[t], kPi);
      l = r.Turn() * l;
      plan.steps.push_back(r);
      plan.steps.push_back(StaticStep(name + "P" + std::to_string(t + 1), UpOf(l), NorthOf(l)));
    }
  }
  if (plan.steps.empty()) throw InputError("a standard plan needs at least one attitude or series");
  return plan;
}

const char* StandardPlanVariantNames() {
  return "paper, no-pairs, no-series1, mirrored-pairs, double-attitudes, extended";
}

StandardPlanOptions StandardPlanVariant(const std::string& name) {
  StandardPlanOptions o;
  if (name == "paper") return o;
  if (name == "no-pairs") {
    o.pairs = false;
  } else if (name == "no-series1") {
    o.series[0] = false;
  } else if (name == "mirrored-pairs") {
    o.mirrored_pairs = true;
  } else if (name == "double-attitudes") {
    o.repeats = 2;
  } else if (name == "extended") {
    o.mirrored_pairs = true;
    o.east_turns = true;
  } else {
    throw InputError("unknown plan variant '" + name + "' (known: " + StandardPlanVariantNames() + ")");
  }
  return o;
}

Plan DefaultPlan() { return StandardPlan(StandardPlanOptions{}); }

}  // namespace simucal
