#include "src/sim/static_log.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <glog/logging.h>
#include <nlohmann/json.hpp>

#include "src/base/error.h"
#include "src/data/io/campaign_io.h"
#include "src/data/io/file_util.h"
#include "src/noise/noise_analysis.h"
#include "src/sim/simulator.h"

namespace simucal {

namespace {

constexpr double kPiHere = 3.14159265358979323846;
enum Stream : uint64_t { kWhiteStream = 1, kWalkStream, kQuantStream, kFlickerStream };
constexpr int64_t kMarkovSamplesPerStep = 64;

void Check(const StaticLogOptions& o) {
  auto require = [](bool ok, const std::string& what) {
    if (!ok) throw InputError("simulate-static: " + what);
  };
  require(o.rate_hz > 0.0 && o.rate_hz <= 1e6, "--rate_hz must be in (0, 1e6]");
  const double us = 1e6 / o.rate_hz;
  require(std::abs(us - std::round(us)) < 1e-9 * us,
          "--rate_hz must divide 1e6 (sample times are written in whole microseconds)");
  require(o.duration_s * o.rate_hz >= 2.0, "--duration_s must hold at least 2 sample intervals");
  require(o.flicker_per_decade >= 1, "--flicker_per_decade must be at least 1");
  require(o.flicker_tc_min_s > 0.0, "--flicker_tc_min_s must be positive");
  for (const NoiseCoefficients& c : o.noise) {
    for (double x : c) require(x >= 0.0 && std::isfinite(x), "noise coefficients must be finite and >= 0");
  }
}

}  // namespace

void FlickerComponents(const StaticLogOptions& o, std::vector<double>* tc_s, double* sigma_per_b) {
  const double tc_max = o.flicker_tc_max_s > 0.0 ? o.flicker_tc_max_s : o.duration_s;
  const double ratio = std::pow(10.0, 1.0 / o.flicker_per_decade);
  tc_s->clear();
  for (double tc = o.flicker_tc_min_s; tc <= tc_max * (1.0 + 1e-9); tc *= ratio) tc_s->push_back(tc);
  // Equal variances B^2 ln(r) / pi at ratio r sum to S(f) = B^2 / (pi f).
  *sigma_per_b = std::sqrt(std::log(ratio) / kPiHere);
}

StaticLogGenerator::StaticLogGenerator(const StaticLogOptions& options) : options_(options) {
  Check(options_);
  dt_ = 1.0 / options_.rate_hz;
  intervals_ = static_cast<int64_t>(std::llround(options_.duration_s * options_.rate_hz));
  for (int c = 0; c < kNoiseChannels; ++c) {
    white_.emplace_back(MixSeed(options_.seed, static_cast<uint64_t>(c), kWhiteStream));
    walk_.emplace_back(MixSeed(options_.seed, static_cast<uint64_t>(c), kWalkStream));
    quant_.emplace_back(MixSeed(options_.seed, static_cast<uint64_t>(c), kQuantStream));
    flicker_.emplace_back(MixSeed(options_.seed, static_cast<uint64_t>(c), kFlickerStream));
  }
  std::vector<double> tc;
  FlickerComponents(options_, &tc, &flicker_sigma_per_b_);
  bool any_flicker = false;
  for (const NoiseCoefficients& c : options_.noise) any_flicker |= c[kBiasInstability] > 0.0;
  if (any_flicker) {
    for (double t : tc) {
      Markov m;
      const double steps = std::floor(std::log2(std::max(1.0, t * options_.rate_hz / kMarkovSamplesPerStep)));
      m.step = int64_t{1} << static_cast<int>(steps);
      m.phi = std::exp(-static_cast<double>(m.step) * dt_ / t);
      m.q = std::sqrt(1.0 - m.phi * m.phi);
      if (m.step == 1) {
        // Per unit sigma: Var(x') = 1 - phi^2, Cov(x', I) = tc (1 - phi)^2,
        // Var(I) = 2 tc (dt - 2 tc (1 - phi) + tc (1 - phi^2) / 2).
        m.mean_integral = t * (1.0 - m.phi);
        m.a = t * (1.0 - m.phi) * (1.0 - m.phi) / m.q;
        const double var = 2.0 * t * (dt_ - 2.0 * t * (1.0 - m.phi) + 0.5 * t * (1.0 - m.phi * m.phi));
        m.b = std::sqrt(std::max(0.0, var - m.a * m.a));
      }
      for (int c = 0; c < kNoiseChannels; ++c) {
        const double sigma = flicker_sigma_per_b_ * options_.noise[c][kBiasInstability];
        m.prev[c] = sigma * flicker_[c].Normal();  // stationary start
        if (m.step > 1) m.next[c] = m.phi * m.prev[c] + m.q * sigma * flicker_[c].Normal();
      }
      markov_.push_back(m);
    }
  }
  for (int c = 0; c < kNoiseChannels; ++c) {
    const double step = std::sqrt(12.0) * options_.noise[c][kQuantization];
    quant_error_[c] = (quant_[c].Uniform() - 0.5) * step;
  }
}

void StaticLogGenerator::Next(std::array<double, 6>* v) {
  const double t0 = static_cast<double>(k_ - 1) * dt_;
  const double sqrt_dt = std::sqrt(dt_), dt15 = dt_ * sqrt_dt;
  for (int c = 0; c < kNoiseChannels; ++c) {
    const NoiseCoefficients& n = options_.noise[c];
    double inc = options_.level[c] * dt_;
    if (n[kWhite] > 0.0) inc += n[kWhite] * sqrt_dt * white_[c].Normal();
    if (n[kQuantization] > 0.0) {
      const double e = (quant_[c].Uniform() - 0.5) * std::sqrt(12.0) * n[kQuantization];
      inc += e - quant_error_[c];
      quant_error_[c] = e;
    }
    if (n[kRandomWalk] > 0.0) {
      const double n1 = walk_[c].Normal(), n2 = walk_[c].Normal();
      inc += walk_rate_[c] * dt_ + n[kRandomWalk] * dt15 * (0.5 * n1 + n2 / (2.0 * std::sqrt(3.0)));
      walk_rate_[c] += n[kRandomWalk] * sqrt_dt * n1;
    }
    if (n[kRamp] > 0.0) inc += n[kRamp] * (t0 + 0.5 * dt_) * dt_;
    (*v)[c] = inc;
  }
  for (Markov& m : markov_) {
    if (m.step == 1) {
      for (int c = 0; c < kNoiseChannels; ++c) {
        const double sigma = flicker_sigma_per_b_ * options_.noise[c][kBiasInstability];
        if (sigma == 0.0) continue;
        const double n1 = flicker_[c].Normal(), n2 = flicker_[c].Normal();
        (*v)[c] += m.mean_integral * m.prev[c] + sigma * (m.a * n1 + m.b * n2);
        m.prev[c] = m.phi * m.prev[c] + m.q * sigma * n1;
      }
      continue;
    }
    // The linear path from prev to next over m.step samples, its mean over
    // this sample.
    const double a = (static_cast<double>(m.at) + 0.5) / static_cast<double>(m.step);
    for (int c = 0; c < kNoiseChannels; ++c) (*v)[c] += (m.prev[c] + a * (m.next[c] - m.prev[c])) * dt_;
    if (++m.at == m.step) {
      m.at = 0;
      for (int c = 0; c < kNoiseChannels; ++c) {
        const double sigma = flicker_sigma_per_b_ * options_.noise[c][kBiasInstability];
        m.prev[c] = m.next[c];
        if (sigma > 0.0) m.next[c] = m.phi * m.prev[c] + m.q * sigma * flicker_[c].Normal();
      }
    }
  }
  if (options_.output == OutputKind::kRate) {
    for (double& x : *v) x /= dt_;
  }
  ++k_;
}

ImuLog SimulateStaticLog(const StaticLogOptions& options) {
  StaticLogGenerator gen(options);
  ImuLog log;
  log.kind = options.output;
  const size_t n = static_cast<size_t>(gen.intervals()) + 1;
  ReserveLarge(&log.t, n);
  ReserveLarge(&log.v, n);
  ReserveLarge(&log.line, n);
  for (size_t k = 0; k < n; ++k) {
    std::array<double, 6> v;
    gen.Next(&v);
    log.t.push_back(gen.Time(static_cast<int64_t>(k)));
    log.v.push_back(v);
    log.line.push_back(static_cast<int>(k) + 2);
  }
  return log;
}

void WriteStaticCampaign(const StaticLogOptions& o, const std::string& dir, bool gzip,
                         const std::function<void(double)>& progress) {
  StaticLogGenerator gen(o);
  namespace fs = std::filesystem;
  WriteCampaignFolder(dir, [&](const std::string& folder) {
    CampaignConfig config;
    config.output = o.output;
    config.gravity_mps2 = std::sqrt(o.level[3] * o.level[3] + o.level[4] * o.level[4] + o.level[5] * o.level[5]);
    config.runs = {"run01"};
    config.simulation["generator"] = "simucal simulate-static";
    config.simulation["seed"] = std::to_string(o.seed);
    config.simulation["rate_hz"] = FormatShortest(o.rate_hz);
    config.simulation["duration_s"] = FormatShortest(o.duration_s);
    config.simulation["noise"] = "noise_truth.json";
    WriteCampaignYaml(config, JoinPath(folder, "campaign.yaml"));

    nlohmann::ordered_json truth;
    std::vector<double> tc;
    double sigma_per_b;
    FlickerComponents(o, &tc, &sigma_per_b);
    truth["note"] = "the simulated noise terms, SI, NOISE.json's names (simucal simulate-static)";
    for (int c = 0; c < kNoiseChannels; ++c) {
      nlohmann::ordered_json ch;
      for (int t : {kWhite, kBiasInstability, kRandomWalk, kQuantization, kRamp}) ch[NoiseTermName(t)] = o.noise[c][t];
      ch["level"] = o.level[c];
      truth["channels"][NoiseChannelName(c)] = ch;
    }
    truth["bias_instability_model"] = {{"gauss_markov_tc_s", tc}, {"sigma_per_b", sigma_per_b}};
    WriteFileAtomic(JoinPath(folder, "noise_truth.json"), truth.dump(2) + "\n");

    const std::string run = JoinPath(folder, "run01");
    fs::create_directories(run);
    AtomicFileWriter writer(JoinPath(run, gzip ? "imu.csv.gz" : "imu.csv"));
    std::string text = ImuCsvHeader(o.output);
    constexpr size_t kFlushBytes = size_t{4} << 20;
    text.reserve(kFlushBytes + 256);
    std::array<double, 6> v;
    const int64_t n = gen.intervals();
    for (int64_t k = 0; k <= n; ++k) {
      gen.Next(&v);
      AppendImuCsvLine(&text, gen.Time(k), v);
      if (text.size() >= kFlushBytes) {
        writer.Append(text);
        text.clear();
        if (progress) progress(static_cast<double>(k) / static_cast<double>(n));
      }
    }
    writer.Append(text);
    writer.Commit();
  });
}

}  // namespace simucal
