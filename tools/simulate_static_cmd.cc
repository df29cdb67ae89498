// simucal simulate-static: a long static log with given noise terms
// (src/sim/static_log.h), streamed to disk as a campaign of one run that
// `simucal noise --campaign DIR` reads.
#include <chrono>
#include <cstdio>
#include <string>

#include <gflags/gflags.h>

#include "src/base/error.h"
#include "src/model/earth.h"
#include "src/noise/noise_json.h"
#include "src/sim/simulator.h"
#include "src/sim/static_log.h"
#include "tools/commands.h"

DEFINE_double(duration_s, 3600.0, "simulate-static: length of the log, s");
DEFINE_double(gyro_bias_instability_deg_h, 0.0,
              "simulate-static: gyro bias instability B (flicker floor, Allan deviation 0.664 B), deg/h");
DEFINE_double(acc_bias_instability_ug, 0.0, "simulate-static: accelerometer bias instability B, micro-g");
DEFINE_double(gyro_random_walk_deg_h_sqrt_h, 0.0, "simulate-static: gyro rate random walk K, deg/h/sqrt(h)");
DEFINE_double(acc_random_walk_ug_sqrt_s, 0.0, "simulate-static: accelerometer random walk K, micro-g/sqrt(s)");
DEFINE_double(gyro_quantization_arcsec, 0.0,
              "simulate-static: gyro angle quantization Q, arcsec (a white angle error, uniform over sqrt(12) Q)");
DEFINE_double(acc_quantization_mm_s, 0.0, "simulate-static: accelerometer velocity quantization Q, mm/s");
DEFINE_double(gyro_ramp_deg_h_h, 0.0, "simulate-static: gyro rate ramp R, deg/h per hour");
DEFINE_double(acc_ramp_ug_h, 0.0, "simulate-static: accelerometer ramp R, micro-g per hour");
DEFINE_double(flicker_tc_min_s, 0.1,
              "simulate-static: shortest correlation time of the Gauss-Markov sum that makes the bias instability, s "
              "(the floor is flat from about 30 times it)");
DEFINE_double(flicker_tc_max_s, 0.0,
              "simulate-static: longest correlation time of that sum, s (0: the log's length)");
DEFINE_int32(flicker_per_decade, 3, "simulate-static: Gauss-Markov processes a decade in that sum");
DECLARE_double(rate_hz);
DECLARE_uint64(seed);
DECLARE_bool(gzip);
DECLARE_double(arw_deg_sqrt_h);
DECLARE_double(vrw_mps_sqrt_h);
DECLARE_string(out);

namespace simucal::tools {

int RunSimulateStatic() {
  if (FLAGS_out.empty()) throw InputError("--out is required (the campaign folder to write)");
  StaticLogOptions o;
  o.rate_hz = FLAGS_rate_hz;
  o.duration_s = FLAGS_duration_s;
  o.seed = FLAGS_seed;
  o.output = OutputKindFromFlag();
  o.flicker_tc_min_s = FLAGS_flicker_tc_min_s;
  o.flicker_tc_max_s = FLAGS_flicker_tc_max_s;
  o.flicker_per_decade = FLAGS_flicker_per_decade;
  // Natural units to SI by the units NOISE.json reports in.
  const NoiseSpec preset = Preset("nav").noise;
  const double arw = FLAGS_arw_deg_sqrt_h >= 0.0 ? FLAGS_arw_deg_sqrt_h : preset.arw_deg_sqrt_h;
  const double vrw = FLAGS_vrw_mps_sqrt_h >= 0.0 ? FLAGS_vrw_mps_sqrt_h : preset.vrw_mps_sqrt_h;
  const double gyro[kNumNoiseTerms] = {FLAGS_gyro_quantization_arcsec, arw, FLAGS_gyro_bias_instability_deg_h,
                                       FLAGS_gyro_random_walk_deg_h_sqrt_h, FLAGS_gyro_ramp_deg_h_h};
  const double acc[kNumNoiseTerms] = {FLAGS_acc_quantization_mm_s, vrw, FLAGS_acc_bias_instability_ug,
                                      FLAGS_acc_random_walk_ug_sqrt_s, FLAGS_acc_ramp_ug_h};
  for (int c = 0; c < 6; ++c) {
    for (int t = 0; t < kNumNoiseTerms; ++t) {
      const bool is_gyro = c < 3;
      o.noise[c][t] = (is_gyro ? gyro[t] : acc[t]) / TermUnit(t, is_gyro).per_si;
    }
  }
  const auto start = std::chrono::steady_clock::now();
  std::fprintf(stderr, "simulating %.6g s of static log at %.6g Hz (%s) into %s ...\n", o.duration_s, o.rate_hz,
               OutputKindName(o.output), FLAGS_out.c_str());
  int shown = -1;
  WriteStaticCampaign(o, FLAGS_out, FLAGS_gzip, [&](double done) {
    const int percent = static_cast<int>(100.0 * done);
    if (percent / 10 != shown / 10) {
      std::fprintf(stderr, "\r%d %%", percent);
      shown = percent;
    }
  });
  std::fprintf(stderr, "\r");
  const double elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("wrote %s: run01, %lld samples over %.6g s (noise_truth.json inside) in %.1f s\n", FLAGS_out.c_str(),
              static_cast<long long>(StaticLogGenerator(o).intervals() + 1), o.duration_s, elapsed_s);
  return 0;
}

}  // namespace simucal::tools
