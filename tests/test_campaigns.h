// Simulated campaigns several tests share.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "src/data/measurements.h"
#include "src/sim/simulator.h"

namespace simucal {

// Noise-free campaigns: statics need no length, turns only a smooth
// profile (50 Hz, 1 s statics, 5 s turns, 1 s moves).
inline SimulatorOptions NoiseFreeShort(double roughness_deg, uint64_t seed) {
  SimulatorOptions o;
  o.seed = seed;
  o.rate_hz = 50.0;
  o.static_s = 1.0;
  o.turn_s = 5.0;
  o.move_s = 1.0;
  o.noise = NoiseSpec{};
  o.roughness_deg = roughness_deg;
  return o;
}

// Short noisy campaigns where the physics allows: rate output at 20 Hz,
// 10 s statics (a nav static's mean rate to 2e-7 rad/s per axis, 0.5 % of
// the horizontal Earth rate), 5 s turns, 2 s moves, one run.
inline SimulatorOptions ShortRate(uint64_t seed, const std::string& preset = "nav") {
  SimulatorOptions o;
  o.preset = preset;
  o.seed = seed;
  o.rate_hz = 20.0;
  o.static_s = 10.0;
  o.turn_s = 5.0;
  o.move_s = 2.0;
  o.output = OutputKind::kRate;
  return o;
}

// ShortRate runs with no run-to-run spread, the temperature ramping from
// each run's start at its rate (simulate --temperatures_c --ramp_c_per_min:
// one rate for every run or one a run): 298 s a run.
inline SimulatorOptions Ramps(const std::vector<double>& start_c, const std::vector<double>& ramp_c_per_min,
                              const std::string& preset, uint64_t seed) {
  SimulatorOptions o = ShortRate(seed, preset);
  o.runs = static_cast<int>(start_c.size());
  o.temperatures_c = start_c;
  o.ramp_c_per_min = ramp_c_per_min;
  o.spread_bias = 0.0;
  o.spread_other = 0.0;
  return o;
}

// A simulated campaign and the measurements of its first run.
struct Case {
  SimulatedCampaign campaign;
  RunMeasurements measurements;
  const Params& truth() const { return campaign.runs[0].truth.params; }
};

inline Case Make(const SimulatorOptions& o) {
  Case c{Simulate(o), {}};
  const SimulatedRun& run = c.campaign.runs[0];
  c.measurements = ExtractMeasurements(run.log, run.segments, c.campaign.plan, "sim");
  return c;
}

}  // namespace simucal
