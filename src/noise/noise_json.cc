#include "src/noise/noise_json.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <glog/logging.h>
#include <nlohmann/json.hpp>

#include "src/base/error.h"
#include "src/data/io/file_util.h"
#include "src/model/earth.h"

namespace simucal {

namespace {

using Json = nlohmann::ordered_json;

constexpr double kRadToDeg = 180.0 / kPi;
constexpr double kMicroG = 1e-6 * kStandardGravityMps2;
// The terms in the order NOISE.json and the table show them.
constexpr int kShownTerms[kNumNoiseTerms] = {kWhite, kBiasInstability, kRandomWalk, kQuantization, kRamp};

std::string G(double v, int digits = 4) { return FormatGeneral(v, digits); }

// The averaging time where the fitted model's deviation is lowest, over the
// measured ones.
size_t FloorIndex(const ChannelNoise& ch) {
  size_t best = 0;
  for (size_t i = 1; i < ch.tau_s.size(); ++i) {
    if (ModelAvar(ch.fit.model, ch.tau_s[i]) < ModelAvar(ch.fit.model, ch.tau_s[best])) best = i;
  }
  return best;
}

// The summary of a result, as ReadNoiseJson gives it back.
NoiseSummary SummaryOf(const NoiseResult& r) {
  NoiseSummary s;
  s.path = r.source;
  for (int c = 0; c < kNoiseChannels; ++c) {
    const ChannelNoise& ch = r.channels[c];
    for (int t = 0; t < kNumNoiseTerms; ++t) {
      const TermEstimate& e = ch.fit.terms[t];
      NoiseTermValue& v = s.terms[c][t];
      if (e.resolved) {
        v.value = e.value;
        v.sigma = e.sigma;
      } else {
        v.upper_bound = e.upper_bound;
      }
    }
    s.floor_tau_s[c] = ch.tau_s.empty() ? 0.0 : ch.tau_s[FloorIndex(ch)];
  }
  return s;
}

Json Nullable(const std::optional<double>& v) { return v ? Json(*v) : Json(nullptr); }

}  // namespace

NoiseTermUnit TermUnit(int term, bool gyro) {
  switch (term) {
    case kQuantization:
      return gyro ? NoiseTermUnit{"rad", "arcsec", kRadToDeg * 3600.0} : NoiseTermUnit{"m/s", "mm/s", 1e3};
    case kWhite:
      return gyro ? NoiseTermUnit{"rad/s/sqrt(Hz)", "deg/sqrt(h)", kRadToDeg * 60.0}
                  : NoiseTermUnit{"m/s^2/sqrt(Hz)", "m/s/sqrt(h)", 60.0};
    case kBiasInstability:
      return gyro ? NoiseTermUnit{"rad/s", "deg/h", kRadToDeg * 3600.0} : NoiseTermUnit{"m/s^2", "ug", 1.0 / kMicroG};
    case kRandomWalk:
      return gyro ? NoiseTermUnit{"rad/s^2/sqrt(Hz)", "deg/h/sqrt(h)", kRadToDeg * 3600.0 * 60.0}
                  : NoiseTermUnit{"m/s^3/sqrt(Hz)", "ug/sqrt(s)", 1.0 / kMicroG};
    case kRamp:
      return gyro ? NoiseTermUnit{"rad/s^2", "deg/h/h", kRadToDeg * 3600.0 * 3600.0}
                  : NoiseTermUnit{"m/s^3", "ug/h", 3600.0 / kMicroG};
  }
  LOG(FATAL) << "no term " << term;
  return {};
}

NoiseTermUnit AdevUnit(bool gyro) {
  return gyro ? NoiseTermUnit{"rad/s", "deg/h", kRadToDeg * 3600.0} : NoiseTermUnit{"m/s^2", "ug", 1.0 / kMicroG};
}

std::string TermNote(const NoiseResult& r, int channel, int term) {
  const ChannelNoise& ch = r.channels[channel];
  const TermEstimate& e = ch.fit.terms[term];
  if (e.resolved) return "";
  const NoiseTermUnit u = TermUnit(term, IsGyroChannel(channel));
  std::string note = "not resolved by this log (" + G(r.duration_s()) + " s";
  if (!ch.tau_s.empty()) note += ", averaging times " + G(ch.tau_s.front()) + " .. " + G(ch.tau_s.back()) + " s";
  note += "): ";
  if (e.estimate_sq > 0.0) {
    const double v = std::sqrt(e.estimate_sq);
    note += "its estimate, " + G(v * u.per_si) + " " + u.natural + ", is within " +
            G(r.options.fit.significance, 2) + " sigma of zero (in the Allan variance)";
  } else {
    note += "the fit puts it at zero";
  }
  note += "; upper bound (" + G(r.options.fit.bound_sigmas, 2) + " sigma) " + G(e.upper_bound * u.per_si) + " " +
          u.natural;
  return note;
}

std::optional<double> TriadValue(const NoiseSummary& s, bool gyro, int term, bool allow_bound, bool* bound) {
  std::optional<double> out;
  if (bound != nullptr) *bound = false;
  for (int c = gyro ? 0 : 3; c < (gyro ? 3 : 6); ++c) {
    const NoiseTermValue& v = s.terms[c][term];
    double x;
    if (v.value) {
      x = *v.value;
    } else if (allow_bound && v.upper_bound > 0.0) {
      x = v.upper_bound;
      if (bound != nullptr) *bound = true;
    } else {
      continue;
    }
    out = std::max(out.value_or(0.0), x);
  }
  return out;
}

std::string NoiseJson(const NoiseResult& r) {
  Json root;
  root["source"] = {{"path", r.source},
                    {"output", OutputKindName(r.kind)},
                    {"t_first_s", r.t_first},
                    {"t_last_s", r.t_last},
                    {"intervals", r.intervals},
                    {"sample_interval_s", r.tau0_s}};
  if (!r.static_note.empty()) root["source"]["static_check_note"] = r.static_note;
  root["method"] = {
      {"estimator", "overlapping Allan deviation of the rates (an increment over the sample interval), SI"},
      {"taus_per_decade", r.options.allan.taus_per_decade},
      {"stride_note", "clusters over " + std::to_string(r.options.allan.exact_clusters) +
                          " samples take their terms every stride_samples samples (stride_samples = 2^L, "
                          "cluster_samples / stride_samples >= " +
                          std::to_string(r.options.allan.exact_clusters / 2) + "); edf counts the stride"},
      {"edf", "2 E[AVAR]^2 / Var(AVAR) under the fitted terms, from the generalized autocovariance of each term "
              "(Greenhall and Riley 2003), summed over the estimator's terms"},
      {"confidence_sigma", r.options.confidence_z},
      {"confidence", std::erf(r.options.confidence_z / std::sqrt(2.0))},
      {"interval", "adev_low .. adev_high: chi-square with edf degrees of freedom (Wilson-Hilferty)"},
      {"static_check_windows", r.static_windows},
      {"static_check_window_s", r.window_s}};
  Json channels = Json::object();
  for (int c = 0; c < kNoiseChannels; ++c) {
    const ChannelNoise& ch = r.channels[c];
    const bool gyro = IsGyroChannel(c);
    Json j;
    j["unit"] = AdevUnit(gyro).si;
    j["tau_s"] = ch.tau_s;
    std::vector<int64_t> m, stride;
    for (const AllanPoint& p : ch.points) {
      m.push_back(p.m);
      stride.push_back(p.stride);
    }
    j["cluster_samples"] = m;
    j["stride_samples"] = stride;
    j["adev"] = ch.adev;
    j["adev_low"] = ch.adev_low;
    j["adev_high"] = ch.adev_high;
    std::vector<double> fitted;
    for (double tau : ch.tau_s) fitted.push_back(std::sqrt(ModelAvar(ch.fit.model, tau)));
    j["adev_fit"] = fitted;
    Json edf = Json::array();
    for (double e : ch.edf) edf.push_back(std::isfinite(e) ? Json(e) : Json(nullptr));
    j["edf"] = edf;
    Json fit = Json::object();
    for (int t : kShownTerms) {
      const TermEstimate& e = ch.fit.terms[t];
      const NoiseTermUnit u = TermUnit(t, gyro);
      Json term;
      if (e.resolved) {
        term["value"] = e.value;
        term["sigma"] = e.sigma;
        term["unit"] = u.si;
        term["natural"] = {{"value", e.value * u.per_si}, {"sigma", e.sigma * u.per_si}, {"unit", u.natural}};
      } else {
        term["value"] = nullptr;
        term["sigma"] = nullptr;
        term["upper_bound"] = e.upper_bound;
        term["unit"] = u.si;
        term["natural"] = {{"upper_bound", e.upper_bound * u.per_si}, {"unit", u.natural}};
        term["note"] = TermNote(r, c, t);
      }
      fit[NoiseTermName(t)] = term;
    }
    j["fit"] = fit;
    if (!ch.tau_s.empty()) {
      const size_t k = FloorIndex(ch);
      j["floor"] = {{"tau_s", ch.tau_s[k]}, {"adev", std::sqrt(ModelAvar(ch.fit.model, ch.tau_s[k]))}};
    }
    channels[NoiseChannelName(c)] = j;
  }
  root["channels"] = channels;
  const NoiseSummary s = SummaryOf(r);
  Json kalibr;
  bool bound = false;
  kalibr["gyroscope_noise_density"] = Nullable(TriadValue(s, true, kWhite, false, nullptr));
  kalibr["gyroscope_random_walk"] = Nullable(TriadValue(s, true, kRandomWalk, true, &bound));
  kalibr["gyroscope_random_walk_is_bound"] = bound;
  kalibr["accelerometer_noise_density"] = Nullable(TriadValue(s, false, kWhite, false, nullptr));
  kalibr["accelerometer_random_walk"] = Nullable(TriadValue(s, false, kRandomWalk, true, &bound));
  kalibr["accelerometer_random_walk_is_bound"] = bound;
  kalibr["note"] = "the largest of the three axes; a random walk the log does not resolve is its upper bound";
  root["kalibr"] = kalibr;
  return root.dump(2) + "\n";
}

std::string FormatNoiseTable(const NoiseResult& r) {
  std::string out;
  char line[512];
  const ChannelNoise& first = r.channels[0];
  std::snprintf(line, sizeof(line),
                "noise of %s (%s log, %.6g s from t = %.3f to %.3f s, %lld intervals of %.6g s)\n"
                "overlapping Allan deviation at %zu averaging times %.4g .. %.4g s; static check: %s\n\n",
                r.source.c_str(), OutputKindName(r.kind), r.duration_s(), r.t_first, r.t_last,
                static_cast<long long>(r.intervals), r.tau0_s, first.tau_s.size(),
                first.tau_s.empty() ? 0.0 : first.tau_s.front(), first.tau_s.empty() ? 0.0 : first.tau_s.back(),
                r.static_windows > 0 ? (std::to_string(r.static_windows) + " windows of " + G(r.window_s) + " s, no motion").c_str()
                                     : "off or too short");
  out += line;
  if (!r.static_note.empty()) out += "note: " + r.static_note + "\n\n";
  for (int sensor = 0; sensor < 2; ++sensor) {
    const bool gyro = sensor == 0;
    std::snprintf(line, sizeof(line), "%-6s", gyro ? "gyro" : "acc");
    out += line;
    for (int t : kShownTerms) {
      const std::string head = std::string(NoiseTermName(t)) + " (" + TermUnit(t, gyro).natural + ")";
      std::snprintf(line, sizeof(line), " %26s", head.c_str());
      out += line;
    }
    out += "\n";
    for (int c = 3 * sensor; c < 3 * sensor + 3; ++c) {
      std::snprintf(line, sizeof(line), "%-6s", NoiseChannelName(c));
      out += line;
      for (int t : kShownTerms) {
        const TermEstimate& e = r.channels[c].fit.terms[t];
        const double per = TermUnit(t, gyro).per_si;
        const std::string cell = e.resolved ? G(e.value * per) + " +- " + G(e.sigma * per, 2)
                                            : "< " + G(e.upper_bound * per, 3) + " (n.r.)";
        std::snprintf(line, sizeof(line), " %26s", cell.c_str());
        out += line;
      }
      out += "\n";
    }
    out += "\n";
  }
  out += "n.r.: not resolved by the log (under " + G(r.options.fit.significance, 2) +
         " sigma; value null in NOISE.json, with a note): its " + G(r.options.fit.bound_sigmas, 2) +
         "-sigma upper bound.\n";
  const NoiseSummary s = SummaryOf(r);
  auto kalibr = [&](bool gyro, int term) {
    bool bound = false;
    const std::optional<double> v = TriadValue(s, gyro, term, term == kRandomWalk, &bound);
    return v ? G(*v) + (bound ? " (upper bound)" : "") : std::string("none");
  };
  out += "Kalibr (largest axis, SI): gyroscope_noise_density " + kalibr(true, kWhite) + ", gyroscope_random_walk " +
         kalibr(true, kRandomWalk) + ", accelerometer_noise_density " + kalibr(false, kWhite) +
         ", accelerometer_random_walk " + kalibr(false, kRandomWalk) + "\n\n";
  // The deviation at the grid point nearest each power of ten.
  out += "Allan deviation (gyros deg/h, accelerometers ug) with its " +
         G(100.0 * std::erf(r.options.confidence_z / std::sqrt(2.0)), 3) + " % interval\n";
  std::snprintf(line, sizeof(line), "%10s", "tau_s");
  out += line;
  for (int c = 0; c < kNoiseChannels; ++c) {
    std::snprintf(line, sizeof(line), " %24s", NoiseChannelName(c));
    out += line;
  }
  out += "\n";
  if (first.tau_s.empty()) return out;
  const int lo = static_cast<int>(std::ceil(std::log10(first.tau_s.front()) - 1e-9));
  const int hi = static_cast<int>(std::floor(std::log10(first.tau_s.back()) + 1e-9));
  std::vector<size_t> rows = {0};
  for (int d = lo; d <= hi; ++d) {
    size_t best = 0;
    for (size_t i = 1; i < first.tau_s.size(); ++i) {
      if (std::abs(std::log(first.tau_s[i]) - d * std::log(10.0)) <
          std::abs(std::log(first.tau_s[best]) - d * std::log(10.0))) {
        best = i;
      }
    }
    if (best != rows.back()) rows.push_back(best);
  }
  if (rows.back() != first.tau_s.size() - 1) rows.push_back(first.tau_s.size() - 1);
  for (size_t i : rows) {
    std::snprintf(line, sizeof(line), "%10.4g", first.tau_s[i]);
    out += line;
    for (int c = 0; c < kNoiseChannels; ++c) {
      const ChannelNoise& ch = r.channels[c];
      const double per = AdevUnit(IsGyroChannel(c)).per_si;
      const std::string cell =
          G(ch.adev[i] * per) + " (" + G(ch.adev_low[i] * per, 3) + "-" + G(ch.adev_high[i] * per, 3) + ")";
      std::snprintf(line, sizeof(line), " %24s", cell.c_str());
      out += line;
    }
    out += "\n";
  }
  return out;
}

NoiseSummary ReadNoiseJson(const std::string& path) {
  const FileContents text(path);
  nlohmann::json root;
  try {
    root = nlohmann::json::parse(text.view());
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(path, 0, std::string("not JSON: ") + e.what());
  }
  auto fail = [&](const std::string& what) { throw InputError(path, 0, what); };
  if (!root.is_object() || !root.contains("channels") || !root["channels"].is_object()) {
    fail("no \"channels\" object: not a NOISE.json of simucal noise");
  }
  NoiseSummary s;
  s.path = path;
  for (int c = 0; c < kNoiseChannels; ++c) {
    const std::string name = NoiseChannelName(c);
    const auto& channels = root["channels"];
    if (!channels.contains(name)) fail("channels." + name + ": missing");
    const auto& ch = channels[name];
    if (!ch.is_object() || !ch.contains("fit") || !ch["fit"].is_object()) fail("channels." + name + ".fit: missing");
    for (int t = 0; t < kNumNoiseTerms; ++t) {
      const std::string where = "channels." + name + ".fit." + NoiseTermName(t);
      const auto& fit = ch["fit"];
      if (!fit.contains(NoiseTermName(t))) fail(where + ": missing");
      const auto& term = fit[NoiseTermName(t)];
      if (!term.is_object() || !term.contains("value")) fail(where + ".value: missing");
      NoiseTermValue& v = s.terms[c][t];
      auto number = [&](const char* key, bool required) -> std::optional<double> {
        if (!term.contains(key) || term[key].is_null()) {
          if (required) fail(where + "." + key + ": missing");
          return std::nullopt;
        }
        if (!term[key].is_number()) fail(where + "." + key + ": not a number");
        const double x = term[key].get<double>();
        if (!std::isfinite(x) || x < 0.0) fail(where + "." + key + ": must be a finite number >= 0");
        return x;
      };
      v.value = number("value", false);
      v.sigma = number("sigma", false);
      v.upper_bound = number("upper_bound", false).value_or(0.0);
    }
    if (ch.contains("floor") && ch["floor"].is_object() && ch["floor"].contains("tau_s") &&
        ch["floor"]["tau_s"].is_number()) {
      s.floor_tau_s[c] = ch["floor"]["tau_s"].get<double>();
    }
  }
  return s;
}

NoiseFromJson MapNoiseJson(const NoiseSummary& s) {
  NoiseFromJson out;
  const std::optional<double> arw = TriadValue(s, true, kWhite, false, nullptr);
  const std::optional<double> vrw = TriadValue(s, false, kWhite, false, nullptr);
  if (!arw || !vrw) {
    throw InputError(s.path, 0,
                     std::string("no resolved white noise of the ") + (arw ? "accelerometers" : "gyros") +
                         ": the unit's noise cannot come from this NOISE.json");
  }
  out.noise.arw_deg_sqrt_h = *arw * TermUnit(kWhite, true).per_si;
  out.noise.vrw_mps_sqrt_h = *vrw * TermUnit(kWhite, false).per_si;
  out.notes += "noise from " + s.path + " (largest axis): arw_deg_sqrt_h " + G(out.noise.arw_deg_sqrt_h) +
               ", vrw_mps_sqrt_h " + G(out.noise.vrw_mps_sqrt_h) + "\n";
  double peak_x, peak_adev;
  GaussMarkovPeak(&peak_x, &peak_adev);
  const double per_b = std::sqrt(TermAvar(kBiasInstability, 1.0)) / peak_adev;
  const std::optional<double> bg = TriadValue(s, true, kBiasInstability, false, nullptr);
  const std::optional<double> ba = TriadValue(s, false, kBiasInstability, false, nullptr);
  if (!bg && !ba) {
    out.notes += "no bias instability: NOISE.json resolves none\n";
    return out;
  }
  BiasInstabilitySpec b;
  b.gyro_deg_h = bg ? per_b * *bg * TermUnit(kBiasInstability, true).per_si : 0.0;
  b.acc_ug = ba ? per_b * *ba * TermUnit(kBiasInstability, false).per_si : 0.0;
  double floor_tau = 0.0;
  for (int c = 0; c < kNoiseChannels; ++c) {
    if (s.terms[c][kBiasInstability].value) floor_tau = std::max(floor_tau, s.floor_tau_s[c]);
  }
  if (floor_tau > 0.0) b.tau_s = floor_tau / peak_x;
  out.notes += "bias instability from the flicker floor B: Gauss-Markov 1-sigma " + G(per_b, 4) +
               " B (the Gauss-Markov deviation peaks at " + G(peak_adev, 4) + " sigma, the floor is " +
               G(std::sqrt(TermAvar(kBiasInstability, 1.0)), 4) + " B): gyro_deg_h " + G(b.gyro_deg_h) +
               ", acc_ug " + G(b.acc_ug) + ", tau_s " + G(b.tau_s) + " (the floor's averaging time " +
               G(floor_tau) + " s / " + G(peak_x, 4) + ")\n";
  out.bias_instability = b;
  return out;
}

std::string ApplyNoiseToUnit(const NoiseSummary& s, UnitSpec* unit) {
  const NoiseFromJson n = MapNoiseJson(s);
  unit->noise = n.noise;
  if (n.bias_instability) {
    unit->bias_instability_gyro_radps = n.bias_instability->gyro_radps();
    unit->bias_instability_acc_mps2 = n.bias_instability->acc_mps2();
    unit->bias_tau_s = n.bias_instability->tau_s;
  } else {
    unit->bias_instability_gyro_radps = 0.0;
    unit->bias_instability_acc_mps2 = 0.0;
  }
  return n.notes;
}

std::string ResolveNoiseJson(const std::string& campaign_dir, CampaignConfig* config) {
  if (config->noise_json.empty() || !config->noise_source.empty()) return "";
  const std::string path = PathFrom(campaign_dir, config->noise_json);
  if (!PathExists(path)) {
    throw InputError(JoinPath(campaign_dir, "campaign.yaml"), 0,
                     "imu.noise_json: " + path + " does not exist (write it with simucal noise --out)");
  }
  const NoiseFromJson n = MapNoiseJson(ReadNoiseJson(path));
  config->noise = n.noise;
  if (n.bias_instability) {
    if (config->bias_instability) {
      throw InputError(JoinPath(campaign_dir, "campaign.yaml"), 0,
                       "imu.bias_instability and imu.noise_json (" + path +
                           ", which resolves a flicker floor) both give the bias instability: keep one");
    }
    config->bias_instability = n.bias_instability;
    config->bias_instability_from_noise_json = true;
  }
  config->noise_source = "NOISE.json " + path + " (campaign.yaml imu.noise_json)";
  return n.notes;
}

}  // namespace simucal
