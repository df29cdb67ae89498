// NOISE.json (contract.md "Extensions", Noise; docs/formats.md), its
// natural units and the console table of `simucal noise`, and what other
// commands take from it (the Kalibr export's noise keys, a unit's noise for
// plan evaluate / require).
#pragma once

#include <array>
#include <optional>
#include <string>

#include "src/data/unit_spec.h"
#include "src/noise/noise_analysis.h"

namespace simucal {

// The SI and natural unit of a term's coefficient for a gyro or an
// accelerometer channel; natural = SI * per_si.
struct NoiseTermUnit {
  const char* si;
  const char* natural;
  double per_si;
};
NoiseTermUnit TermUnit(int term, bool gyro);
// The unit of the Allan deviation itself: rad/s (deg/h), m/s^2 (ug).
NoiseTermUnit AdevUnit(bool gyro);

// A note on an unresolved term, natural units ("" when resolved).
std::string TermNote(const NoiseResult& r, int channel, int term);

// The whole of NOISE.json.
std::string NoiseJson(const NoiseResult& r);
// The console table: per channel the fitted terms in natural units with
// their sigmas, then the Allan deviation at one averaging time per decade.
std::string FormatNoiseTable(const NoiseResult& r);

// What NOISE.json says of one term of one channel.
struct NoiseTermValue {
  std::optional<double> value, sigma;  // SI; null when not resolved
  double upper_bound = 0.0;             // not resolved: the 2-sigma bound (0: none)
};
struct NoiseSummary {
  std::string path;
  std::array<std::array<NoiseTermValue, kNumNoiseTerms>, kNoiseChannels> terms;
  // Averaging time of the fitted model's lowest deviation per channel (the
  // bias instability's place), s.
  std::array<double, kNoiseChannels> floor_tau_s{};
};
// Reads NOISE.json; InputError naming the file for a missing key or a
// wrong type.
NoiseSummary ReadNoiseJson(const std::string& path);

// One number for a triad from its three axes: the largest (conservative for
// a filter or a prediction). Resolved values are used; with allow_bound an
// unresolved axis contributes its upper bound, and *bound says one did.
// nullopt when no axis gives a number.
std::optional<double> TriadValue(const NoiseSummary& s, bool gyro, int term, bool allow_bound, bool* bound);

// The white noise and the bias instability of NOISE.json in place of a
// unit.yaml's noise and bias_instability blocks (plan evaluate / require):
// ARW and VRW are the triads' white noise N (TriadValue); the flicker floor
// B becomes the unit's first-order Gauss-Markov bias of 1-sigma
// 0.664 B / 0.617 = 1.076 B (the Gauss-Markov deviation peaks at 0.617
// sigma, at tau = 1.89 Tc: the peak equals the floor) with correlation time
// tau_floor / 1.89 (tau_floor: where the fitted deviation is lowest, the
// longer of the two triads'); an unresolved B gives no bias instability.
// Returns a line per choice made, for the user.
std::string ApplyNoiseToUnit(const NoiseSummary& s, UnitSpec* unit);

// The same mapping in the files' units: the white noise (largest axis of
// each triad) and, when NOISE.json resolves a flicker floor, the
// Gauss-Markov bias instability. notes gets a line per choice made.
struct NoiseFromJson {
  NoiseSpec noise;
  std::optional<BiasInstabilitySpec> bias_instability;
  std::string notes;
};
NoiseFromJson MapNoiseJson(const NoiseSummary& s);

// campaign.yaml imu.noise_json resolved (a no-op without it): reads the
// NOISE.json (relative to campaign_dir) and sets config->noise from it, and
// config->bias_instability unless NOISE.json resolves no floor (then an
// imu.bias_instability of campaign.yaml is kept; one given beside a
// resolved floor is an InputError: two sources of one number).
// config->noise_source then names the file. Returns the notes of
// MapNoiseJson. Call it once after LoadCampaign, before calibrating.
std::string ResolveNoiseJson(const std::string& campaign_dir, CampaignConfig* config);

}  // namespace simucal
