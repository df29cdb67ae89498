// simucal simulate: writes a complete simulated campaign with truth.json.
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

#include <gflags/gflags.h>

#include "src/model/earth.h"
#include "src/base/error.h"
#include "src/data/io/campaign_io.h"
#include "src/data/io/file_util.h"
#include "src/sim/simulator.h"
#include "tools/commands.h"

DEFINE_int32(runs, 1, "number of runs (power-ups) of the unit, each its own folder runNN");
DEFINE_uint64(seed, 1, "random seed: the same seed gives byte-identical files");
DEFINE_string(preset, "nav", "unit grade: nav (FOG, navigation grade) or mems");
DEFINE_string(plan, "",
              "plan.yaml to simulate (default: the paper's nine attitudes and three series); import-bag: the "
              "plan the bench ran, copied into the campaign (default: none, a handheld session)");
DEFINE_double(roughness_deg, 1.5,
              "table roughness: per-axis 1-sigma of each set-up attitude, deg; campaign.yaml states it as "
              "imu.turntable_accuracy_deg (0, a perfect table, is stated as 0.01: the accuracy must be positive)");
DEFINE_double(turn_axis_roughness_deg, -1.0,
              "per-axis 1-sigma of each turn axis, deg (negative: a third of --roughness_deg)");
DEFINE_double(turn_angle_rel, 0.002, "1-sigma relative error of each turn angle (0.002 = 0.2 %)");
DEFINE_double(rate_hz, 100.0, "sample rate, Hz");
DEFINE_string(output, "increment", "sample kind: increment (rad, m/s) or rate (rad/s, m/s^2)");
DEFINE_double(static_s, 60.0, "duration of each static, s");
DEFINE_double(turn_s, 20.0, "duration of each turn, s");
DEFINE_double(move_s, 10.0, "duration of each move between set-ups, s");
DEFINE_double(pad_s, 0.5, "rest between a static and the motion next to it, s");
DEFINE_double(arw_deg_sqrt_h, -1.0, "gyro angle random walk, deg/sqrt(h) (negative: the preset's)");
DEFINE_double(vrw_mps_sqrt_h, -1.0,
              "accelerometer velocity random walk, m/s/sqrt(h) (negative: the preset's)");
DEFINE_bool(noise_free, false, "no sensor noise at all (overrides --arw/--vrw)");
DEFINE_double(spread_bias, 0.3, "run-to-run 1-sigma of the biases, fraction of their magnitude");
DEFINE_double(spread_other, 0.05,
              "run-to-run 1-sigma of scale factors and angles, fraction of their magnitude");
DEFINE_double(bias_instability_acc_ug, 0.0,
              "accelerometer bias instability (Gauss-Markov 1-sigma), micro-g (0: off)");
DEFINE_double(bias_instability_gyro_deg_h, 0.0,
              "gyro bias instability (Gauss-Markov 1-sigma), deg/h (0: off)");
DEFINE_double(bias_tau_s, 300.0, "correlation time of the bias instability, s");
DEFINE_double(latitude_deg, 56.84, "site latitude, deg");
DEFINE_double(height_m, 270.0, "site height, m");
DEFINE_double(gravity_mps2, 0.0, "local g, m/s^2 (0: WGS-84 normal gravity at the site)");
DEFINE_bool(gzip, false, "write imu.csv.gz instead of imu.csv");
DEFINE_string(temperatures_c, "",
              "thermal campaign: each run's soak temperature, degC, comma-separated, one a run (--runs defaults "
              "to their count); imu.csv gets a temp_c column and truth.json the thermal polynomials");
DEFINE_int32(thermal_true_degree, 3, "degree of the parameters' true polynomials in temperature (0 to 3)");
DEFINE_double(thermal_magnitude, 1.0,
              "size of the true thermal terms: each term moves a parameter by about this many times its "
              "group's magnitude at 50 degC from the reference temperature");
DEFINE_double(thermometer_noise_c, 0.05, "1-sigma white noise of each thermometer sample, degC");
DEFINE_string(ramp_c_per_min, "",
              "thermal campaign: the temperature ramps from each run's --temperatures_c at this rate, degC/min "
              "(one rate for every run, or one a run, comma-separated; empty: soaks)");
DEFINE_string(settle_from_c, "",
              "thermal campaign: each run starts at this temperature and settles to its --temperatures_c "
              "(exponentially with --settle_tau_s, or with --overshoot); unset: no settling");
DEFINE_double(settle_tau_s, 600.0, "time constant of the chamber's settling, s");
DEFINE_double(overshoot, 0.0,
              "the chamber's overshoot when settling, a fraction of the step in [0, 1) (0: first-order "
              "exponential settling; else second-order, its first swing past the target that fraction)");
DEFINE_double(thermometer_lag_s, 0.0, "first-order lag of the thermometer behind the sensor's temperature, s");
DEFINE_double(gyro_bias_tdot, 0.0,
              "1-sigma of each axis's true gyro_bias_i_tdot, the gyro bias per rate of temperature change, rad/s "
              "per degC/s (the thermal-gradient effect of FOGs; 0: none)");
DEFINE_string(nominal_gyro_offset, "32768,32768,32768",
              "counts: the gyro counts at zero rate, x,y,z (raw = si scale + offset; counts are not rounded)");
DEFINE_string(nominal_gyro_scale, "4770,4770,4770", "counts: gyro counts per rad/s, x,y,z");
DEFINE_string(nominal_acc_offset, "32768,32768,32768", "counts: the accelerometer counts at zero, x,y,z");
DEFINE_string(nominal_acc_scale, "414,414,414", "counts: accelerometer counts per m/s^2, x,y,z");
// The extended model's terms (src/model/extended_model.h), off by default.
DEFINE_double(gsens_radps_per_mps2, 0.0,
              "1-sigma of each gyro g-sensitivity entry G_ij, rad/s per m/s^2, drawn once per campaign "
              "(0: none)");
DEFINE_double(acc_k2_per_mps2, 0.0,
              "1-sigma of each accelerometer second-order scale k2_i, 1/(m/s^2), drawn once per campaign "
              "(0: none)");
DEFINE_double(acc_lever_m, 0.0,
              "1-sigma of each component of each accelerometer's position from the instrument origin (size "
              "effect), m, drawn once per campaign (0: none)");
DEFINE_double(time_offset_s, 0.0,
              "1-sigma of the gyro samples' time minus the accelerometers', s, drawn once per campaign (0: none)");

DECLARE_string(out);
DECLARE_string(gyro_unit);
DECLARE_string(acc_unit);

namespace simucal::tools {

OutputKind OutputKindFromFlag() {
  if (FLAGS_output == "increment") return OutputKind::kIncrement;
  if (FLAGS_output == "rate") return OutputKind::kRate;
  throw InputError("--output must be increment or rate, not '" + FLAGS_output + "'");
}

std::vector<double> Numbers(const std::string& text, const std::string& flag) {
  std::vector<std::string_view> fields;
  SplitCsvLine(text, &fields);
  std::vector<double> v(fields.size());
  for (size_t i = 0; i < fields.size(); ++i) {
    const NumberStatus status = ParseNumber(fields[i], &v[i]);
    if (status != NumberStatus::kOk) throw InputError("--" + flag + ": " + DescribeNumberError(fields[i], status));
  }
  return v;
}

namespace {

// "a,b,c" as three numbers; flag names the flag in the message.
std::array<double, 3> Triple(const std::string& text, const std::string& flag) {
  std::vector<std::string_view> fields;
  SplitCsvLine(text, &fields);
  std::array<double, 3> v{};
  if (fields.size() != 3) throw InputError("--" + flag + ": expected three numbers x,y,z, not '" + text + "'");
  for (int i = 0; i < 3; ++i) {
    const NumberStatus status = ParseNumber(fields[i], &v[i]);
    if (status != NumberStatus::kOk) throw InputError("--" + flag + ": " + DescribeNumberError(fields[i], status));
  }
  return v;
}

}  // namespace

SimulatorOptions SimulatorOptionsFromFlags() {
  SimulatorOptions o;
  o.preset = FLAGS_preset;
  o.runs = FLAGS_runs;
  o.seed = FLAGS_seed;
  o.rate_hz = FLAGS_rate_hz;
  o.output = OutputKindFromFlag();
  o.static_s = FLAGS_static_s;
  o.turn_s = FLAGS_turn_s;
  o.move_s = FLAGS_move_s;
  o.pad_s = FLAGS_pad_s;
  o.roughness_deg = FLAGS_roughness_deg;
  if (FLAGS_turn_axis_roughness_deg >= 0.0) o.turn_axis_roughness_deg = FLAGS_turn_axis_roughness_deg;
  o.turn_angle_rel = FLAGS_turn_angle_rel;
  NoiseSpec noise = Preset(FLAGS_preset).noise;
  if (FLAGS_arw_deg_sqrt_h >= 0.0) noise.arw_deg_sqrt_h = FLAGS_arw_deg_sqrt_h;
  if (FLAGS_vrw_mps_sqrt_h >= 0.0) noise.vrw_mps_sqrt_h = FLAGS_vrw_mps_sqrt_h;
  if (FLAGS_noise_free) noise = NoiseSpec{};
  o.noise = noise;
  o.spread_bias = FLAGS_spread_bias;
  o.spread_other = FLAGS_spread_other;
  o.bias_instability_acc_mps2 = FLAGS_bias_instability_acc_ug * 1e-6 * kStandardGravityMps2;
  o.bias_instability_gyro_radps = FLAGS_bias_instability_gyro_deg_h * kDegToRad / 3600.0;
  o.bias_tau_s = FLAGS_bias_tau_s;
  const CampaignConfig site = SiteFromFlags(/*latitude_always=*/true);
  o.latitude_deg = *site.latitude_deg;
  o.height_m = site.height_m;
  if (site.gravity_mps2) o.gravity_mps2 = *site.gravity_mps2;
  if (!FLAGS_plan.empty()) o.plan = ReadPlanYaml(FLAGS_plan);
  o.extended_magnitudes.gsens_radps_per_mps2 = FLAGS_gsens_radps_per_mps2;
  o.extended_magnitudes.acc_k2_per_mps2 = FLAGS_acc_k2_per_mps2;
  o.extended_magnitudes.acc_lever_m = FLAGS_acc_lever_m;
  o.extended_magnitudes.time_offset_s = FLAGS_time_offset_s;
  return o;
}

// The thermal campaign's flags (simulate only).
void ThermalFromFlags(SimulatorOptions* o) {
  if (FLAGS_temperatures_c.empty()) return;
  o->temperatures_c = Numbers(FLAGS_temperatures_c, "temperatures_c");
  if (gflags::GetCommandLineFlagInfoOrDie("runs").is_default) o->runs = static_cast<int>(o->temperatures_c.size());
  o->thermal_degree = FLAGS_thermal_true_degree;
  o->thermal_magnitude = FLAGS_thermal_magnitude;
  o->thermometer_noise_c = FLAGS_thermometer_noise_c;
  if (!FLAGS_ramp_c_per_min.empty()) o->ramp_c_per_min = Numbers(FLAGS_ramp_c_per_min, "ramp_c_per_min");
  if (!FLAGS_settle_from_c.empty()) {
    const std::vector<double> from = Numbers(FLAGS_settle_from_c, "settle_from_c");
    if (from.size() != 1) throw InputError("--settle_from_c must be one temperature, degC");
    o->settle_from_c = from[0];
  }
  o->settle_tau_s = FLAGS_settle_tau_s;
  o->overshoot = FLAGS_overshoot;
  o->thermometer_lag_s = FLAGS_thermometer_lag_s;
  o->gyro_bias_tdot = FLAGS_gyro_bias_tdot;
}

int RunSimulate() {
  if (FLAGS_out.empty()) throw InputError("--out is required (the campaign folder to write)");
  SimulatorOptions o = SimulatorOptionsFromFlags();
  ThermalFromFlags(&o);
  // The units of the written logs (simulate only: the studies simulate SI).
  o.gyro_unit = FLAGS_gyro_unit;
  o.acc_unit = FLAGS_acc_unit;
  if (o.gyro_unit == "counts" || o.acc_unit == "counts") {
    NominalConversion n;
    n.gyro_offset = Triple(FLAGS_nominal_gyro_offset, "nominal_gyro_offset");
    n.gyro_scale = Triple(FLAGS_nominal_gyro_scale, "nominal_gyro_scale");
    n.acc_offset = Triple(FLAGS_nominal_acc_offset, "nominal_acc_offset");
    n.acc_scale = Triple(FLAGS_nominal_acc_scale, "nominal_acc_scale");
    if (o.gyro_unit != "counts") n.gyro_offset = {0, 0, 0}, n.gyro_scale = {1, 1, 1};
    if (o.acc_unit != "counts") n.acc_offset = {0, 0, 0}, n.acc_scale = {1, 1, 1};
    o.nominal = n;
  }

  const auto start = std::chrono::steady_clock::now();
  std::fprintf(stderr, "simulating %d run(s) of the %s unit at %.6g Hz, table roughness %.6g deg...\n",
               o.runs, o.preset.c_str(), o.rate_hz, o.roughness_deg);
  const SimulatedCampaign campaign = Simulate(o);
  std::fprintf(stderr, "writing %s ...\n", FLAGS_out.c_str());
  WriteSimulatedCampaign(campaign, FLAGS_out, FLAGS_gzip);
  const double elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  for (const SimulatedRun& r : campaign.runs) {
    std::printf("%s/%s: %zu samples, %.1f s of log, %zu steps\n", FLAGS_out.c_str(), r.name.c_str(),
                r.log.size(), r.log.t.back() - r.log.t.front(), r.segments.rows.size());
  }
  std::printf("wrote %s (g = %.10g m/s^2, truth.json inside) in %.1f s\n", FLAGS_out.c_str(),
              campaign.site.gravity_mps2, elapsed_s);
  return 0;
}

}  // namespace simucal::tools
