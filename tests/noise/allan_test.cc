// The noise identification (src/noise): the streaming Allan variance
// against the textbook sums, each noise term's signature on the Allan
// deviation, the uncertainty model against Monte Carlo, the fit's recovery
// of simulated terms within their sigmas, and bad logs refused with the
// time. Logs come from the static-log simulator (src/sim/static_log.h) or,
// for a Gauss-Markov process, are made here; seeds are fixed first, the
// tolerances follow from the sample sizes stated beside them.
#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "src/base/error.h"
#include "src/base/statistics.h"
#include "src/model/earth.h"
#include "src/noise/allan.h"
#include "src/noise/noise_analysis.h"
#include "src/noise/noise_json.h"
#include "src/noise/noise_model.h"
#include "src/report/run_stats.h"
#include "src/sim/random.h"
#include "src/sim/static_log.h"
#include "tests/input_error.h"

namespace simucal {
namespace {

using ::testing::HasSubstr;

// The textbook overlapping Allan variance of y at cluster m with terms every
// `stride` samples: each cluster mean summed explicitly (IEEE 952 annex C).
double TextbookAvar(const std::vector<double>& y, int64_t m, int64_t stride, int64_t* terms) {
  const int64_t n = static_cast<int64_t>(y.size());
  double s = 0.0;
  *terms = 0;
  for (int64_t e = 2 * m; e <= n; e += stride) {
    double a = 0.0, b = 0.0;
    for (int64_t i = e - 2 * m; i < e - m; ++i) a += y[static_cast<size_t>(i)];
    for (int64_t i = e - m; i < e; ++i) b += y[static_cast<size_t>(i)];
    const double d = (b - a) / static_cast<double>(m);
    s += d * d;
    ++*terms;
  }
  return s / (2.0 * static_cast<double>(*terms));
}

std::vector<AllanPoint> Accumulate(const std::vector<ChannelValues>& y, const AllanOptions& o) {
  AllanAccumulator acc(o);
  for (const ChannelValues& v : y) acc.Add(v);
  return acc.Finish();
}

double Avar(const AllanPoint& p, int c) {
  return p.sum_sq[c] / (2.0 * static_cast<double>(p.m * p.m) * static_cast<double>(p.terms));
}

ImuLog Simulate(const StaticLogOptions& o) { return SimulateStaticLog(o); }

// Every point of ch from tau from_s on has want(tau) inside its interval,
// widened by the relative slack.
void ExpectInside(const ChannelNoise& ch, const std::function<double(double)>& want, double from_s, double slack,
                  int channel) {
  for (size_t i = 0; i < ch.tau_s.size(); ++i) {
    if (ch.tau_s[i] < from_s) continue;
    const double w = want(ch.tau_s[i]);
    EXPECT_GE(w * (1.0 + slack), ch.adev_low[i]) << channel << " tau " << ch.tau_s[i];
    EXPECT_LE(w * (1.0 - slack), ch.adev_high[i]) << channel << " tau " << ch.tau_s[i];
  }
}

StaticLogOptions OneTerm(int term, double value, double rate_hz, double duration_s, uint64_t seed) {
  StaticLogOptions o;
  o.rate_hz = rate_hz;
  o.duration_s = duration_s;
  o.seed = seed;
  for (NoiseCoefficients& c : o.noise) c[term] = value;
  return o;
}

// Slope of log(adev) against log(tau) over points with tau in [lo, hi].
double Slope(const ChannelNoise& ch, double lo, double hi) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (size_t i = 0; i < ch.tau_s.size(); ++i) {
    if (ch.tau_s[i] < lo || ch.tau_s[i] > hi) continue;
    const double x = std::log(ch.tau_s[i]), y = std::log(ch.adev[i]);
    sx += x, sy += y, sxx += x * x, sxy += x * y, ++n;
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

using testing_errors::ErrorOf;

// ------------------------------------------------------------ the estimator

// Every point of the streaming pyramid, at stride 1 and at the strides of
// the long clusters, equals the explicit sum of cluster means to 1e-12
// (the values have a bias of 10 noise sigmas; both sums are in double).
TEST(AllanTest, StreamingEqualsTextbook) {
  std::mt19937_64 rng(14);
  std::normal_distribution<double> normal;
  const size_t n = 5000;
  std::vector<ChannelValues> y(n);
  std::vector<std::vector<double>> column(kNoiseChannels, std::vector<double>(n));
  double walk = 0.0;
  for (size_t i = 0; i < n; ++i) {
    walk += 0.05 * normal(rng);
    for (int c = 0; c < kNoiseChannels; ++c) {
      y[i][c] = 10.0 * (c + 1) + normal(rng) + (c == 5 ? walk : 0.0);
      column[c][i] = y[i][c];
    }
  }
  for (const int exact : {8, 64}) {
    AllanOptions o;
    o.exact_clusters = exact;
    const std::vector<AllanPoint> points = Accumulate(y, o);
    ASSERT_GT(points.size(), 20u);
    EXPECT_EQ(points.front().m, 1);
    EXPECT_LE(points.back().m, static_cast<int64_t>(n / 9));
    EXPECT_GT(points.back().m, static_cast<int64_t>(n / 9 / 1.3)) << "the grid reaches a ninth of the log";
    bool strided = false;
    for (const AllanPoint& p : points) {
      strided |= p.stride > 1;
      EXPECT_EQ(p.m % p.stride, 0);
      if (p.stride > 1) {
        EXPECT_GE(p.m / p.stride, exact / 2);
        EXPECT_LE(p.m / p.stride, exact);
      }
      for (int c = 0; c < kNoiseChannels; ++c) {
        int64_t terms = 0;
        const double want = TextbookAvar(column[c], p.m, p.stride, &terms);
        EXPECT_EQ(p.terms, terms) << p.m;
        EXPECT_NEAR(Avar(p, c), want, 1e-12 * want) << "m " << p.m << " stride " << p.stride << " channel " << c;
      }
    }
    EXPECT_TRUE(strided);
  }
}

// A bias 1e6 times the noise over 3 M samples: the compensated sums of
// y - y_0 keep the Allan variance of the bias-free log to 1e-9.
TEST(AllanTest, LargeBiasKeepsPrecision) {
  std::mt19937_64 rng(15);
  std::normal_distribution<double> normal;
  AllanAccumulator with_bias, without;
  for (int i = 0; i < 3'000'000; ++i) {
    ChannelValues a, b;
    for (int c = 0; c < kNoiseChannels; ++c) {
      b[c] = 1e-6 * normal(rng);
      a[c] = 1.0 * (c + 1) + b[c];
    }
    with_bias.Add(a);
    without.Add(b);
  }
  const std::vector<AllanPoint> pa = with_bias.Finish(), pb = without.Finish();
  ASSERT_EQ(pa.size(), pb.size());
  for (size_t i = 0; i < pa.size(); ++i) {
    for (int c = 0; c < kNoiseChannels; ++c) {
      // The bias is rounded into every value (1 ulp of 6 is 9e-16, 1e-9 of
      // the noise): the two logs differ by that, at the level of 1e-9.
      EXPECT_NEAR(Avar(pa[i], c), Avar(pb[i], c), 2e-8 * Avar(pb[i], c)) << pa[i].m << " " << c;
    }
  }
}

// The same log written as rates and as increments gives the same deviations.
TEST(AllanTest, RatesAndIncrementsAgree) {
  StaticLogOptions o = OneTerm(kWhite, 1e-3, 200.0, 300.0, 3);
  for (NoiseCoefficients& c : o.noise) c[kRandomWalk] = 1e-4, c[kQuantization] = 1e-6;
  o.output = OutputKind::kIncrement;
  const NoiseResult inc = AnalyzeNoise(Simulate(o), NoiseOptions{}, "inc");
  o.output = OutputKind::kRate;
  const NoiseResult rate = AnalyzeNoise(Simulate(o), NoiseOptions{}, "rate");
  ASSERT_EQ(inc.channels[0].adev.size(), rate.channels[0].adev.size());
  for (int c = 0; c < kNoiseChannels; ++c) {
    for (size_t i = 0; i < inc.channels[c].adev.size(); ++i) {
      // Rates are increments / dt: a rounding apart.
      EXPECT_NEAR(rate.channels[c].adev[i], inc.channels[c].adev[i], 1e-9 * inc.channels[c].adev[i]);
    }
  }
}

// ------------------------------------------------------- the terms' shapes

// White noise of density N: N / sqrt(tau) inside the interval at every tau
// (3.3 sigma, 99.9 %: over the 47 correlated points about 1 in 25 logs
// would miss once), and the fit recovers N within 3 of its sigmas.
TEST(AllanTest, WhiteNoiseGivesNOverRootTau) {
  const double n_density = 2e-4;
  const StaticLogOptions o = OneTerm(kWhite, n_density, 100.0, 2000.0, 21);
  NoiseOptions options;
  options.confidence_z = 3.3;
  const NoiseResult r = AnalyzeNoise(Simulate(o), options, "white");
  for (int c = 0; c < kNoiseChannels; ++c) {
    const ChannelNoise& ch = r.channels[c];
    ExpectInside(ch, [&](double tau) { return n_density / std::sqrt(tau); }, 0.0, 0.0, c);
    const TermEstimate& w = ch.fit.terms[kWhite];
    ASSERT_TRUE(w.resolved);
    EXPECT_NEAR(w.value, n_density, 3.0 * w.sigma);
    EXPECT_LT(w.sigma, 0.01 * n_density) << "200 k samples: N to about 0.3 %";
  }
}

// A random walk of the rate: slope +1/2 and K sqrt(tau / 3).
TEST(AllanTest, RandomWalkGivesHalfSlope) {
  const double k = 1e-5;
  const NoiseResult r = AnalyzeNoise(Simulate(OneTerm(kRandomWalk, k, 50.0, 4000.0, 22)), NoiseOptions{}, "rw");
  for (int c = 0; c < kNoiseChannels; ++c) {
    const ChannelNoise& ch = r.channels[c];
    // Over 0.02 .. 40 s the estimates are tight (EDF above 100): slope to 0.02.
    EXPECT_NEAR(Slope(ch, 0.02, 40.0), 0.5, 0.02) << c;
    const TermEstimate& e = ch.fit.terms[kRandomWalk];
    ASSERT_TRUE(e.resolved);
    EXPECT_NEAR(e.value, k, 3.0 * e.sigma) << c;
  }
}

// Quantization: slope -1 and sqrt(3) Q / tau.
TEST(AllanTest, QuantizationGivesMinusOneSlope) {
  const double q = 1e-6;
  const NoiseResult r = AnalyzeNoise(Simulate(OneTerm(kQuantization, q, 100.0, 500.0, 23)), NoiseOptions{}, "q");
  for (int c = 0; c < kNoiseChannels; ++c) {
    const ChannelNoise& ch = r.channels[c];
    EXPECT_NEAR(Slope(ch, 0.01, 50.0), -1.0, 0.01) << c;
    const TermEstimate& e = ch.fit.terms[kQuantization];
    ASSERT_TRUE(e.resolved);
    EXPECT_NEAR(e.value, q, 3.0 * e.sigma) << c;
  }
}

// A first-order Gauss-Markov process of 1-sigma s and correlation time Tc
// peaks at 0.617 s near tau = 1.89 Tc (the closed form, GaussMarkovAvar),
// and a simulated one follows the closed form within its interval.
TEST(AllanTest, GaussMarkovPeak) {
  double x, peak;
  GaussMarkovPeak(&x, &peak);
  EXPECT_NEAR(x, 1.89, 0.01);
  EXPECT_NEAR(peak, 0.617, 0.001);
  const double s = 1e-4, tc = 2.0, rate = 100.0;
  ImuLog log;
  log.kind = OutputKind::kRate;
  NormalStream rng(MixSeed(24, 0, 0));
  const double phi = std::exp(-1.0 / (rate * tc)), q = std::sqrt(1.0 - phi * phi);
  ChannelValues state;
  for (double& v : state) v = s * rng.Normal();
  for (int k = 0; k <= 400000; ++k) {  // 4000 s: 2000 Tc
    log.t.push_back(k / rate);
    std::array<double, 6> v;
    for (int c = 0; c < kNoiseChannels; ++c) {
      v[c] = state[c];
      state[c] = phi * state[c] + q * s * rng.Normal();
    }
    v[5] += kStandardGravityMps2;  // at rest (the mean specific force is checked); a constant leaves the deviation
    log.v.push_back(v);
  }
  NoiseOptions options;
  options.confidence_z = 3.3;
  const NoiseResult r = AnalyzeNoise(log, options, "gm");
  for (int c = 0; c < kNoiseChannels; ++c) {
    const ChannelNoise& ch = r.channels[c];
    const size_t top = static_cast<size_t>(std::max_element(ch.adev.begin(), ch.adev.end()) - ch.adev.begin());
    // The peak is flat (within 2 % over 1.3 .. 2.8 Tc): the grid point of
    // the largest estimate lies there, and its value within 5 % (EDF ~ 2000
    // at 4 s: 2 % sigma) of 0.617 s.
    EXPECT_GE(ch.tau_s[top], 1.3 * tc) << c;
    EXPECT_LE(ch.tau_s[top], 2.8 * tc) << c;
    EXPECT_NEAR(ch.adev[top], 0.617 * s, 0.05 * 0.617 * s) << c;
    // From 0.05 s: the sampled process differs from the continuous one at a few samples.
    ExpectInside(ch, [&](double tau) { return std::sqrt(GaussMarkovAvar(s, tc, tau)); }, 0.05, 0.02, c);
  }
}

// Flicker-like bias instability B (a sum of Gauss-Markov processes, three a
// decade from tc_min to tc_max): the closed form of the approximation is
// 0.664 B to 2 % from 30 tc_min to tc_max / 30; simulated under white noise
// that hides the approximation's roll-off at short times, the floor is
// there within the 3.3-sigma interval and the fit finds B within 3 sigma
// plus those 2 %.
TEST(AllanTest, FlickerGivesFloor) {
  const double b = 1e-5;
  StaticLogOptions o = OneTerm(kBiasInstability, b, 20.0, 8000.0, 25);
  o.flicker_tc_min_s = 0.01;
  o.flicker_tc_max_s = 100000.0;
  std::vector<double> tc;
  double sigma_per_b;
  FlickerComponents(o, &tc, &sigma_per_b);
  for (double tau = 30.0 * o.flicker_tc_min_s; tau <= o.flicker_tc_max_s / 30.0; tau *= 1.5) {
    double avar = 0.0;
    for (double t : tc) avar += GaussMarkovAvar(sigma_per_b * b, t, tau);
    EXPECT_NEAR(std::sqrt(avar), 0.664 * b, 0.02 * 0.664 * b) << tau;
  }
  for (NoiseCoefficients& c : o.noise) c[kWhite] = 4.7e-6;  // crosses the floor at 0.5 s
  NoiseOptions options;
  options.confidence_z = 3.3;
  const NoiseResult r = AnalyzeNoise(Simulate(o), options, "flicker");
  for (int c = 0; c < kNoiseChannels; ++c) {
    const ChannelNoise& ch = r.channels[c];
    ExpectInside(ch, [&](double) { return 0.664 * b; }, 20.0, 0.02, c);  // white noise below 20 s
    const TermEstimate& e = ch.fit.terms[kBiasInstability];
    ASSERT_TRUE(e.resolved);
    EXPECT_NEAR(e.value, b, 3.0 * e.sigma + 0.02 * b) << c;
  }
}

// ---------------------------------------------------- the uncertainty model

// The model's variance of the estimate and the correlation of neighbouring
// points against 400 simulated logs of white noise plus a random walk:
// the sample variance of 400 has a relative sigma of 7 %, a correlation
// about 0.035.
TEST(AllanTest, CovarianceMatchesMonteCarlo) {
  const int trials = 400;
  StaticLogOptions o;
  o.rate_hz = 100.0;
  o.duration_s = 40.96;
  NoiseCoefficients model{};
  model[kWhite] = 1e-3;
  model[kRandomWalk] = 2e-4;
  model[kQuantization] = 2e-5;
  for (NoiseCoefficients& c : o.noise) c = model;
  std::vector<std::vector<double>> avar;  // trial x point (channel 0)
  std::vector<AllanPoint> points;
  for (int t = 0; t < trials; ++t) {
    o.seed = 1000 + t;
    StaticLogGenerator gen(o);
    AllanAccumulator acc;
    std::array<double, 6> v;
    gen.Next(&v);  // the first sample has no interval
    for (int64_t k = 1; k <= gen.intervals(); ++k) {
      gen.Next(&v);
      ChannelValues y;
      std::copy(v.begin(), v.end(), y.begin());
      acc.Add(y);
    }
    points = acc.Finish();
    std::vector<double> a;
    for (const AllanPoint& p : points) a.push_back(Avar(p, 0) / (0.01 * 0.01));
    avar.push_back(a);
  }
  const double tau0 = 0.01;
  for (size_t i = 0; i + 1 < points.size(); i += 3) {
    double mean = 0.0, mean2 = 0.0;
    for (const auto& a : avar) mean += a[i] / trials, mean2 += a[i + 1] / trials;
    double var = 0.0, var2 = 0.0, cov = 0.0;
    for (const auto& a : avar) {
      var += (a[i] - mean) * (a[i] - mean) / (trials - 1);
      var2 += (a[i + 1] - mean2) * (a[i + 1] - mean2) / (trials - 1);
      cov += (a[i] - mean) * (a[i + 1] - mean2) / (trials - 1);
    }
    const double tau = static_cast<double>(points[i].m) * tau0;
    EXPECT_NEAR(mean, ModelAvar(model, tau), 3.0 * std::sqrt(var / trials)) << points[i].m;
    const double predicted = AvarCovariance(points[i], points[i], tau0, model);
    EXPECT_NEAR(var / predicted, 1.0, 0.22) << "m " << points[i].m << " (3 sigma of a variance of 400)";
    const double rho = AvarCovariance(points[i], points[i + 1], tau0, model, false) /
                       std::sqrt(predicted * AvarCovariance(points[i + 1], points[i + 1], tau0, model));
    EXPECT_NEAR(cov / std::sqrt(var * var2), rho, 0.12) << "m " << points[i].m;
  }
}

// For white noise alone the EDF is that of Howe's approximation for the
// fully overlapping estimator, (3 (N - 1) / (2 m) - 2 (N - 2) / N) 4 m^2 /
// (4 m^2 + 5), within its stated accuracy of a few percent.
TEST(AllanTest, WhiteEdfMatchesHowe) {
  const int64_t n = 10000;
  NoiseCoefficients white{};
  white[kWhite] = 1.0;
  for (int64_t m : {1, 4, 16, 64, 256, 1000}) {
    AllanPoint p;
    p.m = m;
    p.stride = 1;
    p.terms = n - 2 * m + 1;
    const double howe = (3.0 * (n - 1) / (2.0 * m) - 2.0 * (n - 2) / n) * 4.0 * m * m / (4.0 * m * m + 5.0);
    EXPECT_NEAR(EquivalentDof(p, 0.01, white) / howe, 1.0, 0.03) << m;
  }
}

// Wilson-Hilferty's chi-square quantile against the exact upper tail.
TEST(AllanTest, ChiSquareQuantile) {
  for (int nu : {2, 3, 5, 10, 30, 100, 1000}) {
    for (double z : {-3.0, -1.0, 1.0, 3.0}) {
      const double p_upper = 0.5 * std::erfc(z / std::sqrt(2.0));
      EXPECT_NEAR(ChiSquareUpperTail(ChiSquareQuantileWh(nu, z), nu), p_upper, 0.005) << nu << " " << z;
    }
  }
}

// ----------------------------------------------------------------- the fit

// All five terms of a 2 h, 20 Hz log, each dominating a stretch of
// averaging times (quantization below 0.1 s, white noise to 1 s, the floor
// to 8 s, the random walk to 40 s, the ramp above), over three seeds:
// every estimate within 3 of its sigmas of the truth, resolved or not (the
// bias instability also within the 2 % of its Gauss-Markov approximation;
// an unresolved term's estimate and sigma are of its coefficient^2), the
// first four always resolved, the ramp in most channels. The Gauss-Markov
// sum starts at 5 ms, so its roll-off (under 2 % from 0.15 s) does not
// bias the white noise. (Over 12 seeds of a 2 h, 100 Hz log the z-scores
// of Q, N, B, K had means within 0.14 of 0 and standard deviations
// 0.83 .. 0.96.)
TEST(AllanTest, FitRecoversSimulatedTerms) {
  NoiseCoefficients truth{};
  truth[kQuantization] = 1.83e-5;
  truth[kWhite] = 1e-4;
  truth[kBiasInstability] = 1.505e-4;
  truth[kRandomWalk] = 6.1e-5;
  truth[kRamp] = 7.9e-6;
  int ramps = 0;
  for (uint64_t seed : {31, 32, 33}) {
    StaticLogOptions o;
    o.rate_hz = 20.0;
    o.duration_s = 7200.0;
    o.seed = seed;
    o.flicker_tc_min_s = 0.005;
    o.flicker_tc_max_s = 100000.0;
    for (NoiseCoefficients& c : o.noise) c = truth;
    const NoiseResult r = AnalyzeNoise(Simulate(o), NoiseOptions{}, "all");
    for (int c = 0; c < kNoiseChannels; ++c) {
      const NoiseFit& f = r.channels[c].fit;
      for (int t = 0; t < kNumNoiseTerms; ++t) {
        const TermEstimate& e = f.terms[t];
        const std::string what = std::string(NoiseTermName(t)) + " seed " + std::to_string(seed) + " channel " +
                                 std::to_string(c);
        if (t != kRamp) {
          EXPECT_TRUE(e.resolved) << what;
        }
        if (!e.resolved) {
          EXPECT_NEAR(e.estimate_sq, truth[t] * truth[t], 3.0 * e.estimate_sq_sigma) << what;
          continue;
        }
        ramps += t == kRamp;
        const double slack = t == kBiasInstability ? 0.02 * truth[t] : 0.0;
        EXPECT_NEAR(e.value, truth[t], 3.0 * e.sigma + slack) << what << ": " << e.value << " +- " << e.sigma;
      }
    }
  }
  EXPECT_GE(ramps, 12) << "the ramp is resolved in most of the 18 channels";
}

// ---------------------------------------------------------------- bad logs

ImuLog WhiteLog(double duration_s, uint64_t seed) {
  return Simulate(OneTerm(kWhite, 1e-4, 100.0, duration_s, seed));
}

// A static log whose accelerometers are in g, read as m/s^2: its noise
// figures would be 9.8 times too small with exit 0. At rest the mean
// specific force is 1 g, so it is refused, naming the unit to check.
TEST(AllanTest, ALogNotAtOneGIsInOtherUnits) {
  ImuLog log = WhiteLog(100.0, 45);
  EXPECT_NO_THROW(AnalyzeNoise(log, NoiseOptions{}, "si.csv"));
  for (auto& v : log.v) {
    for (int j = 3; j < 6; ++j) v[j] /= kStandardGravityMps2;
  }
  const std::string msg = ErrorOf([&] { AnalyzeNoise(log, NoiseOptions{}, "in_g.csv"); });
  EXPECT_THAT(msg, HasSubstr("in_g.csv: the mean specific force over the log is 1 m/s^2 in SI, not about g"));
  EXPECT_THAT(msg, HasSubstr("check --acc_unit"));
}

TEST(AllanTest, MotionIsRefusedWithItsTime) {
  ImuLog log = WhiteLog(300.0, 41);
  // A 90-degree turn about z over 2 s at t = 200 s: the gyro reads it, the
  // accelerometers see x and y turn.
  for (size_t i = 0; i < log.size(); ++i) {
    if (log.t[i] > 200.0 && log.t[i] <= 202.0) log.v[i][2] += (kPi / 2.0 / 2.0) * 0.01;
  }
  const std::string msg = ErrorOf([&] { AnalyzeNoise(log, NoiseOptions{}, "moving.csv"); });
  EXPECT_THAT(msg, HasSubstr("moving.csv:"));
  EXPECT_THAT(msg, HasSubstr("not static at t = 200.000 .. 201.000 s"));
  EXPECT_THAT(msg, HasSubstr("rotation rate changes"));
  EXPECT_THAT(msg, HasSubstr("static from t = 0.000 to 200.000 s"));
  // Restricted to the static part it is analysed.
  NoiseOptions before;
  before.to_s = 199.0;
  EXPECT_NO_THROW(AnalyzeNoise(log, before, "moving.csv"));
  // A step of the accelerometer bias (a bump of the unit) at t = 100.5 s.
  ImuLog step = WhiteLog(300.0, 42);
  for (size_t i = 0; i < step.size(); ++i) {
    if (step.t[i] > 100.5) step.v[i][4] += 1e-2 * 0.01;  // 1 mg
  }
  EXPECT_THAT(ErrorOf([&] { AnalyzeNoise(step, NoiseOptions{}, "step.csv"); }),
              HasSubstr("not static at t = 100.000 .. 101.000 s: the mean specific force changes"));
}

// A slow tilt of the mount, 2 deg over 600 s about x: no window differs
// from the one before beyond the noise, so the motion check passes it,
// yet the accelerometers' means move by 35 mg and their Allan deviation
// shows a ramp that is not the sensor's. The note names the angle: between
// the first and the last full block of 32 windows, (576 - 32) / 600 of the
// 2 deg, 1.81 deg. The same log held level has no note.
TEST(AllanTest, ASlowTiltIsNoted) {
  const ImuLog level = WhiteLog(600.0, 46);
  EXPECT_EQ(AnalyzeNoise(level, NoiseOptions{}, "level.csv").static_note, "");
  ImuLog tilted = level;
  for (size_t i = 0; i < tilted.size(); ++i) {
    const double angle = 2.0 * kPi / 180.0 * tilted.t[i] / 600.0;
    std::array<double, 6>& v = tilted.v[i];
    const double y = v[4], z = v[5];
    v[4] = y * std::cos(angle) - z * std::sin(angle);
    v[5] = y * std::sin(angle) + z * std::cos(angle);
  }
  const NoiseResult r = AnalyzeNoise(tilted, NoiseOptions{}, "tilted.csv");
  ASSERT_THAT(r.static_note, HasSubstr("the specific force turned by "));
  const double deg = std::stod(r.static_note.substr(std::string("the specific force turned by ").size()));
  EXPECT_NEAR(deg, 2.0 * (576.0 - 32.0) / 600.0, 0.02);
  EXPECT_THAT(r.static_note, HasSubstr("the mount tilted"));
  EXPECT_THAT(FormatNoiseTable(r), HasSubstr("note: the specific force turned by"));
  EXPECT_THAT(NoiseJson(r), HasSubstr("static_check_note"));
}

TEST(AllanTest, GapIsRefusedWithItsTime) {
  ImuLog log = WhiteLog(100.0, 43);
  for (size_t i = 5000; i < log.size(); ++i) log.t[i] += 0.05;  // 50 ms lost after t = 49.99 s
  const std::string msg = ErrorOf([&] { AnalyzeNoise(log, NoiseOptions{}, "gap.csv"); });
  EXPECT_THAT(msg, HasSubstr("gap.csv:" + std::to_string(log.line[5000]) + ": a gap: the interval (49.990000, 50.050000] s"));
  EXPECT_THAT(msg, HasSubstr("6 times the sample interval 0.01 s"));
  NoiseOptions after;
  after.from_s = 50.1;
  EXPECT_NO_THROW(AnalyzeNoise(log, after, "gap.csv"));
}

TEST(AllanTest, TooShortIsRefused) {
  const ImuLog log = WhiteLog(60.0, 44);
  NoiseOptions o;
  o.max_tau_s = 10.0;
  EXPECT_THAT(ErrorOf([&] { AnalyzeNoise(log, o, "short.csv"); }),
              HasSubstr("short.csv: too short for an averaging time of 10 s: the log is 60 s"));
  o.max_tau_s = 0.0;
  o.from_s = 10.0;
  o.to_s = 10.1;
  EXPECT_THAT(ErrorOf([&] { AnalyzeNoise(log, o, "short.csv"); }), HasSubstr("too short: 10 sample intervals"));
  o.max_tau_s = 6.0;
  o.from_s = -1e300;
  o.to_s = 1e300;
  const NoiseResult r = AnalyzeNoise(log, o, "short.csv");
  EXPECT_LE(r.channels[0].tau_s.back(), 6.0 + 1e-9);
}

}  // namespace
}  // namespace simucal
