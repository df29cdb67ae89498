// What a campaign designer knows before the bench (issue: designing a
// campaign): the unit's specification (unit.yaml) and the accuracy the
// calibration must reach (target.yaml). Formats in docs/formats.md.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "src/data/campaign.h"
#include "src/model/gauss_markov.h"
#include "src/model/params.h"

namespace simucal {

struct UnitSpec {
  NoiseSpec noise;  // white noise: ARW, VRW
  // First-order Gauss-Markov bias instability, stationary 1-sigma (0: none).
  double bias_instability_acc_mps2 = 0.0;
  double bias_instability_gyro_radps = 0.0;
  double bias_tau_s = 300.0;
  ExpectedMagnitudes expected;  // typical 1-sigma of the parameters
  // 1-sigma knowledge of local g (0: exact), m/s^2.
  double gravity_sigma_mps2 = 0.0;
  double rate_hz = 100.0;
  double latitude_deg = 56.84;
  double height_m = 0.0;
  std::optional<double> gravity_mps2;  // default: WGS-84 normal gravity

  Site MakeSite() const;
  GaussMarkovBias BiasInstability() const;
};

// Natural unit suffix of a parameter's key in target.yaml: ug, ppm,
// arcsec, deg_h.
std::string TargetUnitSuffix(int param);

struct TargetSpec {
  // 1-sigma target per parameter, SI; absent where none is given.
  std::array<std::optional<double>, kNumParams> sigma;
  std::vector<std::string> methods = {"joint", "sequential", "scalar"};
  int iteration = 2;  // the closed-form iteration that must meet the targets
};

// unit.yaml and target.yaml; InputError "FILE:LINE: message".
// noise_elsewhere: the noise comes from elsewhere (plan --noise_json), so
// the noise block may be absent.
UnitSpec ReadUnitYaml(const std::string& path, bool noise_elsewhere = false);
TargetSpec ReadTargetYaml(const std::string& path);

}  // namespace simucal
