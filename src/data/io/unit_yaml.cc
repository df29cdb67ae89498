// unit.yaml and target.yaml (docs/formats.md) with the shared YamlReader.
#include <cmath>
#include <set>
#include <string>

#include "src/model/earth.h"
#include "src/data/io/yaml_reader.h"
#include "src/data/unit_spec.h"
#include "src/model/units.h"

namespace simucal {

UnitSpec ReadUnitYaml(const std::string& path, bool noise_elsewhere) {
  const YamlReader r(path);
  const YAML::Node root = r.Load(FileContents(path).view(), "noise and expected (unit.yaml)");
  r.RejectUnknownKeys(root, {"noise", "bias_instability", "expected", "gravity_sigma_mgal", "rate_hz", "site"}, "");
  UnitSpec u;
  if (!noise_elsewhere || r.Get(root, "noise").IsDefined()) {
    u.noise = ReadNoiseSpec(r, r.RequireMap(root, "noise", "noise"), "noise.");
  }
  u.expected = ReadExpectedMagnitudes(r, r.RequireMap(root, "expected", "expected"), "expected.");
  if (r.Get(root, "bias_instability").IsDefined()) {
    const BiasInstabilitySpec b =
        ReadBiasInstability(r, r.RequireMap(root, "bias_instability", "bias_instability"), "bias_instability.");
    u.bias_instability_acc_mps2 = b.acc_mps2();
    u.bias_instability_gyro_radps = b.gyro_radps();
    u.bias_tau_s = b.tau_s;
  }
  if (r.Get(root, "gravity_sigma_mgal").IsDefined()) {
    u.gravity_sigma_mps2 = r.NonNegative(r.Get(root, "gravity_sigma_mgal"), "gravity_sigma_mgal") * 1e-5;
  }
  if (r.Get(root, "rate_hz").IsDefined()) {
    const YAML::Node n = r.Get(root, "rate_hz");
    u.rate_hz = r.Number(n, "rate_hz");
    if (!(u.rate_hz >= 1.0 && u.rate_hz <= 10000.0)) r.Fail(n, "rate_hz: must be in 1 .. 10000 Hz");
  }
  if (r.Get(root, "site").IsDefined()) {
    const YAML::Node site = r.RequireMap(root, "site", "site");
    r.RejectUnknownKeys(site, {"latitude_deg", "height_m", "gravity_mps2"}, "site.");
    if (auto lat = r.OptionalNumber(site, "latitude_deg", "site.latitude_deg")) {
      if (std::abs(*lat) > 90.0) r.Fail(r.Get(site, "latitude_deg"), "site.latitude_deg: not a latitude (-90 .. 90)");
      u.latitude_deg = *lat;
    }
    u.height_m = r.OptionalNumber(site, "height_m", "site.height_m").value_or(0.0);
    u.gravity_mps2 = r.OptionalNumber(site, "gravity_mps2", "site.gravity_mps2");
    if (u.gravity_mps2 && !(*u.gravity_mps2 > 0.0)) r.Fail(r.Get(site, "gravity_mps2"), "site.gravity_mps2: must be positive");
    if (u.gravity_mps2) {
      const std::string why = ImplausibleGravity(*u.gravity_mps2, u.latitude_deg * kDegToRad, u.height_m);
      if (!why.empty()) r.Fail(r.Get(site, "gravity_mps2"), "site.gravity_mps2: " + why);
    }
  }
  return u;
}

TargetSpec ReadTargetYaml(const std::string& path) {
  const YamlReader r(path);
  const YAML::Node root = r.Load(FileContents(path).view(), "sigma (target.yaml)");
  r.RejectUnknownKeys(root, {"sigma", "methods", "iteration"}, "");
  TargetSpec t;
  const YAML::Node sigma = r.RequireMap(root, "sigma", "sigma");
  auto group_of = [](int i) {
    const ParamInfo& p = ParamTable()[i];
    return std::string(p.sensor == Sensor::kAcc ? "acc_" : "gyro_") +
           (p.field == Field::kBias ? "bias" : p.field == Field::kScale ? "scale" : "misalign");
  };
  // Group keys first, then parameter keys, which win over their group's.
  for (int pass = 0; pass < 2; ++pass) {
    for (const auto& kv : sigma) {
      const std::string key = r.String(kv.first, "sigma key");
      std::string wrong_unit;  // a known name with another unit
      bool known = false;
      for (int i = 0; i < kNumParams; ++i) {
        const std::string base = pass == 0 ? group_of(i) : std::string(ParamTable()[i].name);
        const std::string suffix = "_" + TargetUnitSuffix(i);
        if (key == base + suffix) {
          const double v = r.Number(kv.second, "sigma." + key);
          if (!(v > 0.0)) r.Fail(kv.second, "sigma." + key + ": a target must be positive");
          t.sigma[i] = v / NaturalUnitOf(ParamTable()[i]).per_si;
          known = true;
        } else if (key.rfind(base + "_", 0) == 0 && key.find('_', base.size() + 1) == std::string::npos &&
                   key.size() > base.size() + 2) {
          wrong_unit = "the unit of " + base + " is " + TargetUnitSuffix(i) + " (write " + base + suffix + ")";
        }
      }
      if (known || pass == 0) continue;
      bool group_key = false;
      for (int i = 0; i < kNumParams; ++i) group_key |= key == group_of(i) + "_" + TargetUnitSuffix(i);
      if (group_key) continue;
      if (!wrong_unit.empty()) r.Fail(kv.first, "sigma." + key + ": " + wrong_unit);
      r.Fail(kv.first, "sigma." + key + ": not a parameter or group with its unit (e.g. acc_bias_ug, "
                       "gyro_scale_x_ppm, gyro_misalign_arcsec, gyro_bias_deg_h)");
    }
  }
  bool any = false;
  for (const auto& s : t.sigma) any |= s.has_value();
  if (!any) r.Fail(sigma, "sigma: no target given");
  if (r.Get(root, "methods").IsDefined()) {
    const YAML::Node m = r.Get(root, "methods");
    if (!m.IsSequence() || m.size() == 0) r.Fail(m, "methods: expected a non-empty list of joint, sequential, scalar");
    t.methods.clear();
    for (size_t i = 0; i < m.size(); ++i) {
      const std::string name = r.String(m[i], "methods[" + std::to_string(i) + "]");
      if (name != "joint" && name != "sequential" && name != "scalar") {
        r.Fail(m[i], "methods: unknown method '" + name + "' (known: joint, sequential, scalar)");
      }
      t.methods.push_back(name);
    }
  }
  if (r.Get(root, "iteration").IsDefined()) {
    const YAML::Node n = r.Get(root, "iteration");
    const double it = r.Number(n, "iteration");
    if (it != 1.0 && it != 2.0) r.Fail(n, "iteration: must be 1 or 2");
    t.iteration = static_cast<int>(it);
  }
  return t;
}

}  // namespace simucal
