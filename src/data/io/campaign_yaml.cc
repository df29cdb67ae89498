// campaign.yaml and plan.yaml (contract.md) with yaml-cpp. Numbers are
// parsed with std::from_chars from the scalar text and written in their
// shortest exact form, so a file written and read back gives the same
// doubles.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <set>
#include <string>

#include <glog/logging.h>
#include <yaml-cpp/yaml.h>

#include "src/base/error.h"
#include "src/data/grade.h"
#include "src/data/io/campaign_io.h"
#include "src/data/io/file_util.h"
#include "src/data/io/yaml_reader.h"
#include "src/data/sensor_units.h"
#include "src/model/earth.h"

namespace simucal {

namespace {

// The stored (rate) form of a unit; a spelling times seconds is accepted
// for output: increment.
std::string ReadUnit(const YamlReader& r, const YAML::Node& n, const std::string& name,
                     const std::vector<UnitName>& units, OutputKind kind) {
  const std::string text = r.String(n, name);
  std::string allowed;
  for (const UnitName& u : units) {
    if (text == u.name) return u.name;
    if (kind == OutputKind::kIncrement && u.increment != nullptr && text == u.increment) {
      return u.name;
    }
    allowed += std::string(allowed.empty() ? "" : ", ") + u.name;
    if (kind == OutputKind::kIncrement && u.increment != nullptr) {
      allowed += std::string(" or ") + u.increment;
    }
  }
  r.Fail(n, name + ": unknown unit '" + text + "' for output: " + OutputKindName(kind) +
                " (allowed: " + allowed + ")");
}

void ReadSite(const YamlReader& r, const YAML::Node& root, CampaignConfig* c) {
  const YAML::Node site = r.RequireMap(root, "site", "site");
  r.RejectUnknownKeys(site, {"latitude_deg", "height_m", "gravity_mps2"}, "site.");
  c->latitude_deg = r.OptionalNumber(site, "latitude_deg", "site.latitude_deg");
  if (c->latitude_deg && std::abs(*c->latitude_deg) > 90.0) {
    r.Fail(r.Get(site, "latitude_deg"), "site.latitude_deg: " + FormatShortest(*c->latitude_deg) +
                                            " is not a latitude (-90 .. 90)");
  }
  c->height_m = r.OptionalNumber(site, "height_m", "site.height_m").value_or(0.0);
  c->gravity_mps2 = r.OptionalNumber(site, "gravity_mps2", "site.gravity_mps2");
  if (c->gravity_mps2 && !(*c->gravity_mps2 > 0.0)) {
    r.Fail(r.Get(site, "gravity_mps2"), "site.gravity_mps2: must be positive");
  }
  if (c->gravity_mps2) {
    // Without a latitude (a handheld session): the window of every site.
    const double latitude_rad = c->latitude_deg ? *c->latitude_deg * kDegToRad : std::nan("");
    const std::string why = ImplausibleGravity(*c->gravity_mps2, latitude_rad, c->height_m);
    if (!why.empty()) r.Fail(r.Get(site, "gravity_mps2"), "site.gravity_mps2: " + why);
  }
  if (!c->latitude_deg && !c->gravity_mps2) {
    r.Fail(site,
           "missing required key 'site.latitude_deg' (only a handheld session that gives "
           "site.gravity_mps2 may omit it)");
  }
}

NominalConversion ReadNominal(const YamlReader& r, const YAML::Node& n) {
  NominalConversion nom;
  struct Entry {
    const char* key;
    std::array<double, 3>* value;
    bool is_scale;
  };
  const Entry entries[] = {{"gyro_offset", &nom.gyro_offset, false},
                           {"gyro_scale", &nom.gyro_scale, true},
                           {"acc_offset", &nom.acc_offset, false},
                           {"acc_scale", &nom.acc_scale, true}};
  r.RejectUnknownKeys(n, {"gyro_offset", "gyro_scale", "acc_offset", "acc_scale"}, "imu.nominal.");
  for (const Entry& e : entries) {
    const YAML::Node v = r.Get(n, e.key);
    if (!v.IsDefined()) continue;
    const std::string name = std::string("imu.nominal.") + e.key;
    *e.value = r.Vector3(v, name);
    if (e.is_scale && std::find(e.value->begin(), e.value->end(), 0.0) != e.value->end()) {
      r.Fail(v, name + ": a scale must not be zero");
    }
  }
  return nom;
}

void ReadImu(const YamlReader& r, const YAML::Node& root, CampaignConfig* c) {
  const YAML::Node imu = r.RequireMap(root, "imu", "imu");
  r.RejectUnknownKeys(imu,
                      {"output", "turntable_accuracy_deg", "turn_angle_accuracy_deg", "noise", "gyro_unit",
                       "acc_unit", "nominal", "expected", "bias_instability", "noise_json", "grade"},
                      "imu.");
  const YAML::Node output = r.Require(imu, "output", "imu.output");
  const std::string kind = r.String(output, "imu.output");
  if (kind == "rate") {
    c->output = OutputKind::kRate;
  } else if (kind == "increment") {
    c->output = OutputKind::kIncrement;
  } else {
    r.Fail(output, "imu.output: unknown output kind '" + kind + "' (allowed: rate, increment)");
  }
  const YAML::Node accuracy = r.Get(imu, "turntable_accuracy_deg");
  if (accuracy.IsDefined()) {
    c->turntable_accuracy_deg = r.Positive(accuracy, "imu.turntable_accuracy_deg",
                                           "the 1-sigma of a set-up attitude; even a precise table has one, "
                                           "e.g. 0.01");
  }
  const YAML::Node turn_accuracy = r.Get(imu, "turn_angle_accuracy_deg");
  if (turn_accuracy.IsDefined()) {
    c->turn_angle_accuracy_deg =
        r.Positive(turn_accuracy, "imu.turn_angle_accuracy_deg", "the 1-sigma of a programmed turn angle");
  }
  if (r.Get(imu, "bias_instability").IsDefined()) {
    c->bias_instability = ReadBiasInstability(r, r.RequireMap(imu, "bias_instability", "imu.bias_instability"),
                                              "imu.bias_instability.");
  }
  if (r.Get(imu, "noise").IsDefined()) {
    c->noise = ReadNoiseSpec(r, r.RequireMap(imu, "noise", "imu.noise"), "imu.noise.");
  }
  const YAML::Node noise_json = r.Get(imu, "noise_json");
  if (noise_json.IsDefined()) {
    c->noise_json = r.String(noise_json, "imu.noise_json");
    if (c->noise_json.empty()) r.Fail(noise_json, "imu.noise_json: the path of a NOISE.json (simucal noise --out)");
    if (c->noise) {
      r.Fail(noise_json, "imu.noise_json and imu.noise both give the white noise: keep one");
    }
  }
  const YAML::Node gyro_unit = r.Get(imu, "gyro_unit");
  if (gyro_unit.IsDefined()) {
    c->gyro_unit = ReadUnit(r, gyro_unit, "imu.gyro_unit", GyroUnitNames(), c->output);
  }
  const YAML::Node acc_unit = r.Get(imu, "acc_unit");
  if (acc_unit.IsDefined()) {
    c->acc_unit = ReadUnit(r, acc_unit, "imu.acc_unit", AccUnitNames(), c->output);
  }
  if (r.Get(imu, "nominal").IsDefined()) {
    c->nominal = ReadNominal(r, r.RequireMap(imu, "nominal", "imu.nominal"));
  } else if (c->gyro_unit == "counts" || c->acc_unit == "counts") {
    r.Fail(imu, "unit counts needs imu.nominal (offsets and scales: si = (raw - offset) / scale)");
  }
  if (r.Get(imu, "expected").IsDefined()) {
    c->expected = ReadExpectedMagnitudes(r, r.RequireMap(imu, "expected", "imu.expected"), "imu.expected.");
  }
  const YAML::Node grade = r.Get(imu, "grade");
  if (grade.IsDefined()) {
    try {
      c->grade = ParseUnitGrade(r.String(grade, "imu.grade"));
    } catch (const InputError& e) {
      r.Fail(grade, std::string("imu.grade: ") + e.what());
    }
  }
}

void ReadRuns(const YamlReader& r, const YAML::Node& root, CampaignConfig* c) {
  const YAML::Node runs = r.Require(root, "runs", "runs");
  if (!runs.IsSequence() || runs.size() == 0) {
    r.Fail(runs, "runs: expected a non-empty list of run folder names");
  }
  std::set<std::string> seen;
  for (size_t i = 0; i < runs.size(); ++i) {
    const YAML::Node entry = runs[i];
    const std::string index = "runs[" + std::to_string(i) + "]";
    // A folder name, or a map {name: run01, temperature_c: 25.0}. (No
    // YAML::Node is assigned to: that would rebind the node in the file.)
    const bool is_map = entry.IsMap();
    if (is_map) r.RejectUnknownKeys(entry, {"name", "temperature_c"}, index + ".");
    const YAML::Node item = is_map ? r.Require(entry, "name", index + ".name") : entry;
    std::optional<double> temperature_c;
    if (is_map) {
      if (const auto t = r.OptionalNumber(entry, "temperature_c", index + ".temperature_c")) {
        if (!(*t > -273.15)) r.Fail(r.Get(entry, "temperature_c"), index + ".temperature_c: below absolute zero");
        const std::string hot = TooHotForAnImu(*t);
        if (!hot.empty()) r.Fail(r.Get(entry, "temperature_c"), index + ".temperature_c: " + hot);
        temperature_c = *t;
      }
    }
    const std::string name = r.String(item, is_map ? index + ".name" : index);
    if (name.empty() || name == "." || name == ".." || name.find('/') != std::string::npos) {
      r.Fail(item, "runs: '" + name + "' is not a folder name");
    }
    if (!seen.insert(name).second) r.Fail(item, "runs: run '" + name + "' is listed twice");
    c->runs.push_back(name);
    if (temperature_c) c->run_temperature_c[name] = *temperature_c;
  }
}

void ReadSimulation(const YamlReader& r, const YAML::Node& root, CampaignConfig* c) {
  const YAML::Node sim = r.Get(root, "simulation");
  if (!sim.IsDefined()) return;
  if (!sim.IsMap()) r.Fail(sim, "simulation: expected a map");
  for (const auto& kv : sim) {
    const std::string key = r.String(kv.first, "simulation key");
    if (!kv.second.IsNull()) r.String(kv.second, "simulation." + key);
    c->simulation[key] = kv.second.Scalar();
  }
}

// Degrees that give back exactly angle_rad on reading (d * kDegToRad): the
// quotient or one of its nearest neighbours; the quotient when none does.
double DegreesFor(double angle_rad) {
  const double q = angle_rad / kDegToRad;
  double lo = q, hi = q;
  for (int k = 0; k < 4; ++k) {
    if (hi * kDegToRad == angle_rad) return hi;
    if (lo * kDegToRad == angle_rad) return lo;
    hi = std::nextafter(hi, HUGE_VAL);
    lo = std::nextafter(lo, -HUGE_VAL);
  }
  return q;
}

// up and north as unit vectors; one already of unit norm is kept exactly.
Vec3<double> Normalised(const std::array<double, 3>& a) {
  const Vec3<double> v(a[0], a[1], a[2]);
  const double n = v.norm();
  if (n == 0.0 || std::abs(n - 1.0) <= 1e-15) return v;
  return v / n;
}

void EmitNumber(YAML::Emitter* out, double v, const std::string& path, const std::string& name) {
  if (!std::isfinite(v)) throw InputError(path, 0, "cannot write " + name + ": not finite");
  *out << FormatShortest(v);
}

template <typename Vector>
void EmitVector3(YAML::Emitter* out, const Vector& v, const std::string& path,
                 const std::string& name) {
  *out << YAML::Flow << YAML::BeginSeq;
  for (int i = 0; i < 3; ++i) EmitNumber(out, v[i], path, name);
  *out << YAML::EndSeq;
}

void WriteEmitted(const YAML::Emitter& out, const std::string& path) {
  CHECK(out.good()) << path << ": " << out.GetLastError();
  WriteFileAtomic(path, std::string(out.c_str()) + "\n");
}

}  // namespace

ExpectedMagnitudes ReadExpectedMagnitudes(const YamlReader& r, const YAML::Node& n, const std::string& prefix) {
  ExpectedMagnitudes e;
  const std::pair<const char*, double*> entries[] = {
      {"acc_bias_mps2", &e.acc_bias_mps2},     {"acc_scale", &e.acc_scale},
      {"acc_misalign_rad", &e.acc_misalign_rad}, {"gyro_bias_radps", &e.gyro_bias_radps},
      {"gyro_scale", &e.gyro_scale},           {"gyro_misalign_rad", &e.gyro_misalign_rad}};
  std::vector<std::string> known;
  for (const auto& entry : entries) known.push_back(entry.first);
  r.RejectUnknownKeys(n, known, prefix);
  for (const auto& [key, value] : entries) {
    const std::string name = prefix + key;
    *value = r.NonNegative(r.Require(n, key, name), name);
  }
  // A typical magnitude beyond what an IMU of any grade has (the verdict's
  // limits, src/data/grade.h) is a number in other units: 300 for a scale
  // factor of 300 ppm made every joint sigma look observable.
  for (int i = 0; i < kNumParams; ++i) {
    const ParamInfo& info = ParamTable()[i];
    const double limit = PlausibleLimit(UnitGrade::kConsumer, i);
    if (e.ForParam(i) <= limit) continue;
    const int group = (info.sensor == Sensor::kGyro ? 3 : 0) +
                      (info.field == Field::kBias ? 0 : info.field == Field::kScale ? 1 : 2);
    const char* key = entries[group].first;
    r.Fail(r.Get(n, key), prefix + key + ": " + FormatShortest(e.ForParam(i)) +
                              " is beyond what an IMU of any grade has (" + FormatShortest(limit) +
                              " at most, after the nominal conversion): the magnitudes are SI (a fraction, not ppm; "
                              "rad/s, not deg/h; rad, not arcsec)");
  }
  return e;
}

BiasInstabilitySpec ReadBiasInstability(const YamlReader& r, const YAML::Node& n, const std::string& prefix) {
  r.RejectUnknownKeys(n, {"acc_ug", "gyro_deg_h", "tau_s"}, prefix);
  BiasInstabilitySpec b;
  if (r.Get(n, "acc_ug").IsDefined()) b.acc_ug = r.NonNegative(r.Get(n, "acc_ug"), prefix + "acc_ug");
  if (r.Get(n, "gyro_deg_h").IsDefined()) {
    b.gyro_deg_h = r.NonNegative(r.Get(n, "gyro_deg_h"), prefix + "gyro_deg_h");
  }
  const YAML::Node tau = r.Require(n, "tau_s", prefix + "tau_s");
  b.tau_s = r.Number(tau, prefix + "tau_s");
  if (!(b.tau_s > 0.0)) r.Fail(tau, prefix + "tau_s: must be positive");
  return b;
}

NoiseSpec ReadNoiseSpec(const YamlReader& r, const YAML::Node& n, const std::string& prefix) {
  r.RejectUnknownKeys(n, {"arw_deg_sqrt_h", "vrw_mps_sqrt_h"}, prefix);
  NoiseSpec spec;
  spec.arw_deg_sqrt_h = r.NonNegative(r.Require(n, "arw_deg_sqrt_h", prefix + "arw_deg_sqrt_h"),
                                      prefix + "arw_deg_sqrt_h");
  spec.vrw_mps_sqrt_h = r.NonNegative(r.Require(n, "vrw_mps_sqrt_h", prefix + "vrw_mps_sqrt_h"),
                                      prefix + "vrw_mps_sqrt_h");
  return spec;
}

CampaignConfig ReadCampaignYaml(const std::string& path) {
  const YamlReader r(path);
  const YAML::Node root = r.Load(FileContents(path).view(), "site, imu and runs");
  r.RejectUnknownKeys(root, {"site", "imu", "runs", "simulation"}, "");
  CampaignConfig c;
  ReadSite(r, root, &c);
  ReadImu(r, root, &c);
  ReadRuns(r, root, &c);
  ReadSimulation(r, root, &c);
  return c;
}

void WriteCampaignYaml(const CampaignConfig& c, const std::string& path) {
  YAML::Emitter out;
  auto number = [&](const char* key, double v, const std::string& name) {
    out << YAML::Key << key << YAML::Value;
    EmitNumber(&out, v, path, name);
  };
  out << YAML::BeginMap;
  out << YAML::Key << "site" << YAML::Value << YAML::BeginMap;
  if (c.latitude_deg) number("latitude_deg", *c.latitude_deg, "site.latitude_deg");
  number("height_m", c.height_m, "site.height_m");
  if (c.gravity_mps2) number("gravity_mps2", *c.gravity_mps2, "site.gravity_mps2");
  out << YAML::EndMap;

  out << YAML::Key << "imu" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "output" << YAML::Value << OutputKindName(c.output);
  if (!(c.turntable_accuracy_deg > 0.0)) {
    throw InputError(path, 0, "cannot write imu.turntable_accuracy_deg: must be positive");
  }
  number("turntable_accuracy_deg", c.turntable_accuracy_deg, "imu.turntable_accuracy_deg");
  if (c.turn_angle_accuracy_deg) {
    number("turn_angle_accuracy_deg", *c.turn_angle_accuracy_deg, "imu.turn_angle_accuracy_deg");
  }
  // What imu.noise_json gave is written as that key, not as numbers.
  if (c.bias_instability && !c.bias_instability_from_noise_json) {
    out << YAML::Key << "bias_instability" << YAML::Value << YAML::BeginMap;
    number("acc_ug", c.bias_instability->acc_ug, "imu.bias_instability.acc_ug");
    number("gyro_deg_h", c.bias_instability->gyro_deg_h, "imu.bias_instability.gyro_deg_h");
    number("tau_s", c.bias_instability->tau_s, "imu.bias_instability.tau_s");
    out << YAML::EndMap;
  }
  if (c.noise && c.noise_json.empty()) {
    out << YAML::Key << "noise" << YAML::Value << YAML::BeginMap;
    number("arw_deg_sqrt_h", c.noise->arw_deg_sqrt_h, "imu.noise.arw_deg_sqrt_h");
    number("vrw_mps_sqrt_h", c.noise->vrw_mps_sqrt_h, "imu.noise.vrw_mps_sqrt_h");
    out << YAML::EndMap;
  }
  if (!c.noise_json.empty()) out << YAML::Key << "noise_json" << YAML::Value << c.noise_json;
  out << YAML::Key << "gyro_unit" << YAML::Value << c.gyro_unit;
  out << YAML::Key << "acc_unit" << YAML::Value << c.acc_unit;
  if (c.nominal) {
    out << YAML::Key << "nominal" << YAML::Value << YAML::BeginMap;
    const std::pair<const char*, const std::array<double, 3>*> entries[] = {
        {"gyro_offset", &c.nominal->gyro_offset},
        {"gyro_scale", &c.nominal->gyro_scale},
        {"acc_offset", &c.nominal->acc_offset},
        {"acc_scale", &c.nominal->acc_scale}};
    for (const auto& [key, value] : entries) {
      out << YAML::Key << key << YAML::Value;
      EmitVector3(&out, *value, path, std::string("imu.nominal.") + key);
    }
    out << YAML::EndMap;
  }
  if (c.expected) {
    const ExpectedMagnitudes& e = *c.expected;
    out << YAML::Key << "expected" << YAML::Value << YAML::BeginMap;
    number("acc_bias_mps2", e.acc_bias_mps2, "imu.expected.acc_bias_mps2");
    number("acc_scale", e.acc_scale, "imu.expected.acc_scale");
    number("acc_misalign_rad", e.acc_misalign_rad, "imu.expected.acc_misalign_rad");
    number("gyro_bias_radps", e.gyro_bias_radps, "imu.expected.gyro_bias_radps");
    number("gyro_scale", e.gyro_scale, "imu.expected.gyro_scale");
    number("gyro_misalign_rad", e.gyro_misalign_rad, "imu.expected.gyro_misalign_rad");
    out << YAML::EndMap;
  }
  if (c.grade) out << YAML::Key << "grade" << YAML::Value << UnitGradeName(*c.grade);
  out << YAML::EndMap;

  if (c.run_temperature_c.empty()) {
    out << YAML::Key << "runs" << YAML::Value << YAML::Flow << c.runs;
  } else {
    out << YAML::Key << "runs" << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (const std::string& run : c.runs) {
      const auto t = c.run_temperature_c.find(run);
      if (t == c.run_temperature_c.end()) {
        out << run;
        continue;
      }
      out << YAML::BeginMap << YAML::Key << "name" << YAML::Value << run;
      number("temperature_c", t->second, "runs temperature_c");
      out << YAML::EndMap;
    }
    out << YAML::EndSeq;
  }
  if (!c.simulation.empty()) {
    out << YAML::Key << "simulation" << YAML::Value << YAML::BeginMap;
    for (const auto& [key, value] : c.simulation) out << YAML::Key << key << YAML::Value << value;
    out << YAML::EndMap;
  }
  out << YAML::EndMap;
  WriteEmitted(out, path);
}

Plan ReadPlanYaml(const std::string& path) {
  YamlReader r(path);
  const YAML::Node root = r.Load(FileContents(path).view(), "steps");
  r.RejectUnknownKeys(root, {"steps"}, "");
  const YAML::Node steps = r.Require(root, "steps", "steps");
  if (!steps.IsSequence()) r.Fail(steps, "steps: expected a list of steps");
  Plan plan;
  for (size_t i = 0; i < steps.size(); ++i) {
    const YAML::Node node = steps[i];
    r.set_context("step " + std::to_string(i + 1) + ": ");
    if (!node.IsMap()) r.Fail(node, "expected a map");
    // Without id or kind a typo of them is likely: hint among every step key.
    if (!r.Get(node, "id").IsDefined() || !r.Get(node, "kind").IsDefined()) {
      r.RejectUnknownKeys(node, {"id", "kind", "up", "north", "axis", "angle_deg"}, "");
    }
    Step step;
    step.line = LineOf(node);
    step.id = r.String(r.Require(node, "id", "id"), "id");
    r.set_context("step '" + step.id + "': ");
    const YAML::Node kind = r.Require(node, "kind", "kind");
    const std::string kind_text = r.String(kind, "kind");
    if (kind_text == "static") {
      r.RejectUnknownKeys(node, {"id", "kind", "up", "north"}, "", " in a static step");
      step.kind = StepKind::kStatic;
      step.up_b = Normalised(r.Vector3(r.Require(node, "up", "up"), "up"));
      step.north_b = Normalised(r.Vector3(r.Require(node, "north", "north"), "north"));
    } else if (kind_text == "rotation") {
      r.RejectUnknownKeys(node, {"id", "kind", "axis", "angle_deg"}, "", " in a rotation step");
      step.kind = StepKind::kRotation;
      const YAML::Node axis = r.Require(node, "axis", "axis");
      const std::string axis_text = r.String(axis, "axis");
      bool known = false;
      for (GeoAxis a : {GeoAxis::kNorth, GeoAxis::kUp, GeoAxis::kEast}) {
        if (axis_text == GeoAxisName(a)) {
          step.axis = a;
          known = true;
        }
      }
      if (!known) r.Fail(axis, "axis: unknown axis '" + axis_text + "' (allowed: north, up, east)");
      const YAML::Node angle = r.Require(node, "angle_deg", "angle_deg");
      step.angle_rad = r.Number(angle, "angle_deg") * kDegToRad;
      // Past about 1e155 degrees the turn is NaN, which ValidatePlan lets pass.
      if (!step.Turn().allFinite()) r.Fail(angle, "angle_deg: too large for a turn");
    } else {
      r.Fail(kind, "kind: unknown step kind '" + kind_text + "' (allowed: static, rotation)");
    }
    plan.steps.push_back(step);
  }
  ValidatePlan(plan, path);
  return plan;
}

void WritePlanYaml(const Plan& plan, const std::string& path) {
  YAML::Emitter out;
  out << YAML::BeginMap << YAML::Key << "steps" << YAML::Value << YAML::BeginSeq;
  for (const Step& s : plan.steps) {
    const std::string where = "step '" + s.id + "' ";
    out << YAML::BeginMap;
    out << YAML::Key << "id" << YAML::Value << s.id;
    out << YAML::Key << "kind" << YAML::Value << (s.is_static() ? "static" : "rotation");
    if (s.is_static()) {
      out << YAML::Key << "up" << YAML::Value;
      EmitVector3(&out, s.up_b, path, where + "up");
      out << YAML::Key << "north" << YAML::Value;
      EmitVector3(&out, s.north_b, path, where + "north");
    } else {
      out << YAML::Key << "axis" << YAML::Value << GeoAxisName(s.axis);
      out << YAML::Key << "angle_deg" << YAML::Value;
      EmitNumber(&out, DegreesFor(s.angle_rad), path, where + "angle_deg");
    }
    out << YAML::EndMap;
  }
  out << YAML::EndSeq << YAML::EndMap;
  WriteEmitted(out, path);
}

}  // namespace simucal
