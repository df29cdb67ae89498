// Simulated campaigns several tests share.
#pragma once

#include <cstdint>

#include "src/simulator.h"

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

}  // namespace simucal
