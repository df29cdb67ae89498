// The simulator against the physics it claims: statics measure the model
// of the truth within their noise, turns integrate to the realised
// attitudes, rate and increment outputs agree, seeds reproduce bytes.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "src/model/earth.h"
#include "src/base/error.h"
#include "src/model/frames.h"
#include "src/data/io/campaign_io.h"
#include "src/data/measurements.h"
#include "src/model/sensor_model.h"
#include "src/sim/random.h"
#include "src/sim/simulator.h"
#include "src/model/strapdown.h"

namespace simucal {
namespace {

namespace fs = std::filesystem;

// A short nav-grade campaign (short statics keep the test fast).
SimulatorOptions ShortOptions() {
  SimulatorOptions o;
  o.seed = 2024;
  o.static_s = 20.0;
  o.turn_s = 10.0;
  o.move_s = 4.0;
  o.rate_hz = 100.0;
  return o;
}

std::string ReadBytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

fs::path TempDir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("simucal_sim_test_" + std::to_string(getpid())) / name;
  fs::remove_all(p);
  fs::create_directories(p.parent_path());
  return p;
}

TEST(SimulatorTest, StaticMeansEqualTheModelOfTheTruthWithinFourSigma) {
  const SimulatorOptions o = ShortOptions();
  const SimulatedCampaign c = Simulate(o);
  const SimulatedRun& run = c.runs[0];
  const RunMeasurements m = ExtractMeasurements(run.log, run.segments, c.plan, "sim");
  ASSERT_EQ(m.statics.size(), 21u);
  const double arw = c.config.noise->arw_rad_sqrt_s();
  const double vrw = c.config.noise->vrw_mps_sqrt_s();
  ASSERT_GT(arw, 0.0);
  for (const StaticMeasurement& s : m.statics) {
    const Mat3<double>& l = run.truth.attitudes.at(s.id);
    const Vec3<double> gyro_model = Measure(run.truth.params.gyro, Vec3<double>(l.transpose() * c.site.EarthRate()));
    const Vec3<double> acc_model = Measure(run.truth.params.acc, Vec3<double>(l.transpose() * c.site.SpecificForce()));
    // White noise: the sigma of a mean over T seconds is (random walk) / sqrt(T).
    const double sigma_gyro = arw / std::sqrt(s.duration_s);
    const double sigma_acc = vrw / std::sqrt(s.duration_s);
    for (int j = 0; j < 3; ++j) {
      EXPECT_LT(std::abs(s.gyro_radps[j] - gyro_model[j]), 4.0 * sigma_gyro) << s.id << " gyro " << j;
      EXPECT_LT(std::abs(s.acc_mps2[j] - acc_model[j]), 4.0 * sigma_acc) << s.id << " acc " << j;
      // The single-sample scatter is the white noise at 100 Hz, within 20 %
      // (2000 samples: the relative sigma of a sample sigma is 1/sqrt(2N) = 1.6 %).
      EXPECT_NEAR(s.gyro_sample_sigma_radps[j], arw / std::sqrt(s.mean_dt_s), 0.2 * arw / std::sqrt(s.mean_dt_s));
    }
  }
}

TEST(SimulatorTest, NoiseFreeStaticsEqualTheModelExactly) {
  SimulatorOptions o = ShortOptions();
  o.noise = NoiseSpec{};
  const SimulatedCampaign c = Simulate(o);
  const SimulatedRun& run = c.runs[0];
  const RunMeasurements m = ExtractMeasurements(run.log, run.segments, c.plan, "sim");
  for (const StaticMeasurement& s : m.statics) {
    const Mat3<double>& l = run.truth.attitudes.at(s.id);
    const Vec3<double> gyro_model = Measure(run.truth.params.gyro, Vec3<double>(l.transpose() * c.site.EarthRate()));
    const Vec3<double> acc_model = Measure(run.truth.params.acc, Vec3<double>(l.transpose() * c.site.SpecificForce()));
    // Only rounding: 1e-12 relative to g and to Earth rate.
    EXPECT_LT((s.acc_mps2 - acc_model).norm(), 1e-11) << s.id;
    EXPECT_LT((s.gyro_radps - gyro_model).norm(), 1e-15) << s.id;
  }
}

// Integrates a turn with the true parameters from the realised attitude before it.
Mat3<double> IntegrateTurn(const TurnMeasurement& t, const Triad& gyro, const Mat3<double>& l_before,
                           const Site& site) {
  StrapdownIntegrator<double> integ;
  for (size_t i = 0; i < t.dtheta.size(); ++i) {
    integ.Add(CorrectIncrement(gyro, t.dtheta[i], t.dt_s[i]), t.dt_s[i]);
  }
  return integ.Attitude(l_before, site.EarthRate());
}

TEST(SimulatorTest, TurnsIntegratedWithTrueParametersLandOnTheRealisedAttitude) {
  for (bool noisy : {false, true}) {
    SimulatorOptions o = ShortOptions();
    o.roughness_deg = 2.0;
    if (!noisy) o.noise = NoiseSpec{};
    const SimulatedCampaign c = Simulate(o);
    const SimulatedRun& run = c.runs[0];
    const RunMeasurements m = ExtractMeasurements(run.log, run.segments, c.plan, "sim");
    ASSERT_EQ(m.turns.size(), 9u);
    const double arw = Preset("nav").noise.arw_rad_sqrt_s();
    for (const TurnMeasurement& t : m.turns) {
      const Mat3<double>& before = run.truth.attitudes.at(m.statics[t.static_before].id);
      const Mat3<double>& after = run.truth.attitudes.at(m.statics[t.static_after].id);
      const double err = AngleBetween(IntegrateTurn(t, run.truth.params.gyro, before, c.site), after);
      if (noisy) {
        // Angle random walk over the turn, three axes: 4 sigma of the norm.
        EXPECT_LT(err, 4.0 * std::sqrt(3.0) * arw * std::sqrt(t.duration_s)) << t.id;
      } else {
        // Noise-free: only the integrator's error (coning beyond second order
        // and rounding of 12-digit-free in-memory values), far below 1e-9 rad.
        EXPECT_LT(err, 1e-9) << t.id;
      }
    }
  }
}

TEST(SimulatorTest, SetUpErrorsHaveTheStatedSpreadAndTurnsCarryThem) {
  SimulatorOptions o = ShortOptions();
  o.static_s = 0.1;
  o.turn_s = 0.1;
  o.move_s = 0.1;
  o.pad_s = 0.0;
  o.rate_hz = 20.0;
  o.runs = 40;
  o.roughness_deg = 1.5;
  const SimulatedCampaign c = Simulate(o);
  double sum2 = 0.0;
  int n = 0;
  for (const SimulatedRun& run : c.runs) {
    for (size_t i = 0; i < c.plan.steps.size(); ++i) {
      const Step& st = c.plan.steps[i];
      if (!st.is_static()) continue;
      const Mat3<double>& l = run.truth.attitudes.at(st.id);
      EXPECT_LT((l * l.transpose() - Mat3<double>::Identity()).norm(), 1e-12);
      const Vec3<double> err_n = LogSO3(l * st.Attitude().transpose());
      if (c.plan.IsSetUp(static_cast<int>(i))) {
        sum2 += err_n.squaredNorm();
        n += 3;
      } else {
        // Reached by a turn: the static before, turned; within a few
        // turn-axis sigmas (0.5 deg) plus 0.2 % of 180 deg of the plan.
        EXPECT_LT(err_n.norm(), 15.0 * kDegToRad) << st.id;
      }
    }
  }
  // 40 runs x 12 set-ups x 3 axes = 1440 normal components: the sample
  // sigma is within 3/sqrt(2N) = 5.6 % of the truth.
  const double sigma = std::sqrt(sum2 / n) / kDegToRad;
  EXPECT_NEAR(sigma, 1.5, 1.5 * 3.0 / std::sqrt(2.0 * n));
}

TEST(SimulatorTest, ZeroSpreadGivesIdenticalRunsAndZeroRoughnessTheProgrammedAttitudes) {
  SimulatorOptions o = ShortOptions();
  o.runs = 3;
  o.spread_bias = 0.0;
  o.spread_other = 0.0;
  o.roughness_deg = 0.0;
  o.turn_angle_rel = 0.0;
  const SimulatedCampaign c = Simulate(o);
  for (int i = 0; i < kNumParams; ++i) {
    EXPECT_EQ(ParamValue(c.runs[1].truth.params, i), ParamValue(c.runs[0].truth.params, i));
    EXPECT_EQ(ParamValue(c.runs[2].truth.params, i), ParamValue(c.runs[0].truth.params, i));
  }
  for (const Step& st : c.plan.steps) {
    if (!st.is_static()) continue;
    EXPECT_LT(AngleBetween(c.runs[0].truth.attitudes.at(st.id), st.Attitude()), 1e-12) << st.id;
  }
  // With spread, runs differ around the same systematic values.
  o.spread_bias = 0.3;
  const SimulatedCampaign d = Simulate(o);
  EXPECT_NE(d.runs[0].truth.params.acc.bias[0], d.runs[1].truth.params.acc.bias[0]);
  EXPECT_EQ(d.runs[0].truth.params.acc.scale[0], d.runs[1].truth.params.acc.scale[0]);
}

TEST(SimulatorTest, TruthOnlyDrawsTheSameTruthTableAndTimelineWithoutSamples) {
  SimulatorOptions o = ShortOptions();
  o.runs = 2;
  const SimulatedCampaign full = Simulate(o);
  o.truth_only = true;
  const SimulatedCampaign bare = Simulate(o);
  ASSERT_EQ(bare.runs.size(), 2u);
  for (size_t r = 0; r < 2; ++r) {
    const SimulatedRun& a = full.runs[r];
    const SimulatedRun& b = bare.runs[r];
    EXPECT_EQ(b.log.size(), 0u);
    for (int i = 0; i < kNumParams; ++i) EXPECT_EQ(ParamValue(b.truth.params, i), ParamValue(a.truth.params, i));
    for (const auto& [id, l] : a.truth.attitudes) EXPECT_EQ(b.truth.attitudes.at(id), l) << id;
    ASSERT_EQ(b.segments.rows.size(), a.segments.rows.size());
    for (size_t k = 0; k < a.segments.rows.size(); ++k) {
      EXPECT_EQ(b.segments.rows[k].t_start, a.segments.rows[k].t_start);
      EXPECT_EQ(b.segments.rows[k].t_end, a.segments.rows[k].t_end);
    }
    EXPECT_EQ(b.t_first_s, a.log.t.front());
    EXPECT_EQ(b.t_last_s, a.log.t.back());
  }
  // The in-run mean of a bias walk needs the samples.
  o.bias_instability_gyro_radps = 1e-8;
  EXPECT_THROW(Simulate(o), InputError);
}

// The ziggurat draws the standard normal: over 2^21 draws the mean, the
// variance and the fractions beyond 1, 2 and the ziggurat's tail bound r
// (3.4426) agree with the normal's within 5 sigma of their sampling error
// (a fraction p of N draws: sqrt(p (1 - p) / N)); its draws are
// uncorrelated from one to the next within the same bound.
TEST(RandomTest, ZigguratDrawsTheStandardNormal) {
  NormalStream rng(99, NormalMethod::kZiggurat);
  constexpr int kN = 1 << 21;
  double sum = 0.0, sum2 = 0.0, lag = 0.0, prev = 0.0;
  const double bounds[3] = {1.0, 2.0, 3.442619855899};
  const double expected[3] = {std::erfc(1.0 / std::sqrt(2.0)), std::erfc(2.0 / std::sqrt(2.0)),
                              std::erfc(3.442619855899 / std::sqrt(2.0))};
  int beyond[3] = {0, 0, 0};
  for (int i = 0; i < kN; ++i) {
    const double x = rng.Normal();
    sum += x;
    sum2 += x * x;
    if (i > 0) lag += x * prev;
    prev = x;
    for (int k = 0; k < 3; ++k) beyond[k] += std::abs(x) > bounds[k];
  }
  const double n = kN;
  EXPECT_LT(std::abs(sum / n), 5.0 / std::sqrt(n));
  EXPECT_LT(std::abs(sum2 / n - 1.0), 5.0 * std::sqrt(2.0 / n));  // var of x^2 is 2
  EXPECT_LT(std::abs(lag / n), 5.0 / std::sqrt(n));
  for (int k = 0; k < 3; ++k) {
    const double p = expected[k];
    EXPECT_LT(std::abs(beyond[k] / n - p), 5.0 * std::sqrt(p * (1.0 - p) / n)) << "beyond " << bounds[k];
  }
}

// Consistency's runs (white noise by the ziggurat) have the truth, the
// table and the timeline of the written campaign of the same seed; only the
// white noise differs, and it has the same level: the scatter of a static's
// samples agrees within 5 sigma of its sampling error (n samples: a
// relative sigma error of 1/sqrt(2 (n - 1))).
TEST(SimulatorTest, ZigguratNoiseChangesOnlyTheWhiteNoiseDraws) {
  SimulatorOptions o = ShortOptions();
  const SimulatedCampaign box = Simulate(o);
  o.white_noise = NormalMethod::kZiggurat;
  const SimulatedCampaign zig = Simulate(o);
  const SimulatedRun& a = box.runs[0];
  const SimulatedRun& b = zig.runs[0];
  for (int i = 0; i < kNumParams; ++i) EXPECT_EQ(ParamValue(b.truth.params, i), ParamValue(a.truth.params, i));
  for (const auto& [id, l] : a.truth.attitudes) EXPECT_EQ(b.truth.attitudes.at(id), l) << id;
  ASSERT_EQ(a.log.size(), b.log.size());
  EXPECT_NE(a.log.v[10][0], b.log.v[10][0]);
  const RunMeasurements ma = ExtractMeasurements(a.log, a.segments, box.plan, "a");
  const RunMeasurements mb = ExtractMeasurements(b.log, b.segments, zig.plan, "b");
  ASSERT_EQ(ma.statics.size(), mb.statics.size());
  for (size_t s = 0; s < ma.statics.size(); ++s) {
    const double rel = 5.0 * std::sqrt(2.0) / std::sqrt(2.0 * (ma.statics[s].samples - 1));  // difference of two
    for (int j = 0; j < 3; ++j) {
      EXPECT_NEAR(mb.statics[s].gyro_sample_sigma_radps[j] / ma.statics[s].gyro_sample_sigma_radps[j], 1.0, rel);
      EXPECT_NEAR(mb.statics[s].acc_sample_sigma_mps2[j] / ma.statics[s].acc_sample_sigma_mps2[j], 1.0, rel);
    }
  }
}

// The trials' shared motion profile (consistency, issue 18), built from
// another seed's timeline: every increment is the per-sample quadrature's
// to rounding (the same Gauss-Legendre rule, its nodes' sines from one
// sincos and a series exact to 1e-20), 1e-9 of the white noise of a sample
// and less: the table makes the simulated campaign no less exact.
TEST(SimulatorTest, SharedMotionProfilesGiveTheSameIncrementsToRounding) {
  SimulatorOptions o = ShortOptions();
  o.white_noise = NormalMethod::kZiggurat;
  const SimulatedCampaign plain = Simulate(o);
  SimulatorOptions other = o;
  other.seed = 77;
  o.motion_profiles = MakeMotionProfiles(other);
  const SimulatedCampaign shared = Simulate(o);
  const ImuLog& a = plain.runs[0].log;
  const ImuLog& b = shared.runs[0].log;
  ASSERT_EQ(a.size(), b.size());
  const double dt = 1.0 / o.rate_hz;
  const double noise_gyro_rad = plain.config.noise->arw_rad_sqrt_s() * std::sqrt(dt);
  const double noise_acc_mps = plain.config.noise->vrw_mps_sqrt_s() * std::sqrt(dt);
  double worst_gyro = 0.0, worst_acc = 0.0;
  int differ = 0;
  for (size_t i = 1; i < a.size(); ++i) {
    ASSERT_EQ(a.t[i], b.t[i]);
    Vec3<double> ga, aa, gb, ab;
    a.Increment(i, &ga, &aa);
    b.Increment(i, &gb, &ab);
    if (ga != gb || aa != ab) ++differ;
    // Rounding of increments of up to 0.01 rad and 0.1 m/s.
    EXPECT_LT((ga - gb).norm(), 1e-15 * ga.norm() + 1e-20) << i;
    EXPECT_LT((aa - ab).norm(), 1e-15 * aa.norm() + 1e-20) << i;
    worst_gyro = std::max(worst_gyro, (ga - gb).norm());
    worst_acc = std::max(worst_acc, (aa - ab).norm());
  }
  EXPECT_GT(differ, 0);  // the motions did use the table
  EXPECT_LT(worst_gyro, 1e-9 * noise_gyro_rad);
  EXPECT_LT(worst_acc, 1e-9 * noise_acc_mps);
  std::printf("worst difference / white noise of a sample: gyro %.3g, acc %.3g\n", worst_gyro / noise_gyro_rad,
              worst_acc / noise_acc_mps);
  for (int i = 0; i < kNumParams; ++i) {
    EXPECT_EQ(ParamValue(shared.runs[0].truth.params, i), ParamValue(plain.runs[0].truth.params, i));
  }
}

TEST(SimulatorTest, RateAndIncrementOutputOfTheSameSeedAgree) {
  SimulatorOptions o = ShortOptions();
  o.output = OutputKind::kIncrement;
  const SimulatedCampaign inc = Simulate(o);
  o.output = OutputKind::kRate;
  const SimulatedCampaign rate = Simulate(o);
  const ImuLog& a = inc.runs[0].log;
  const ImuLog& b = rate.runs[0].log;
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 1; i < a.size(); ++i) {
    ASSERT_EQ(a.t[i], b.t[i]);
    Vec3<double> ga, aa, gb, ab;
    a.Increment(i, &ga, &aa);
    b.Increment(i, &gb, &ab);
    // rate = increment / dt exactly, back to an increment: rounding only.
    EXPECT_LT((ga - gb).norm(), 1e-15 * ga.norm() + 1e-22);
    EXPECT_LT((aa - ab).norm(), 1e-15 * aa.norm() + 1e-22);
  }
}

TEST(SimulatorTest, SameSeedGivesByteIdenticalFilesAndAnotherSeedDoesNot) {
  SimulatorOptions o = ShortOptions();
  o.static_s = 2.0;
  o.turn_s = 2.0;
  o.move_s = 1.0;
  o.runs = 2;
  const fs::path a = TempDir("a"), b = TempDir("b"), z = TempDir("z");
  WriteSimulatedCampaign(Simulate(o), a.string(), /*gzip=*/true);
  WriteSimulatedCampaign(Simulate(o), b.string(), /*gzip=*/true);
  for (const char* f : {"campaign.yaml", "plan.yaml", "truth.json", "run01/imu.csv.gz",
                        "run02/imu.csv.gz", "run01/segments.csv"}) {
    const std::string x = ReadBytes(a / f);
    ASSERT_FALSE(x.empty()) << f;
    EXPECT_EQ(x, ReadBytes(b / f)) << f;
  }
  o.seed += 1;
  WriteSimulatedCampaign(Simulate(o), z.string(), /*gzip=*/true);
  EXPECT_NE(ReadBytes(a / "run01/imu.csv.gz"), ReadBytes(z / "run01/imu.csv.gz"));
  // A campaign is never written over.
  EXPECT_THROW(WriteSimulatedCampaign(Simulate(o), a.string(), true), InputError);
}

TEST(SimulatorTest, WrittenCampaignReadsBackWithTheSameSamplesAndTruth) {
  SimulatorOptions o = ShortOptions();
  o.static_s = 3.0;
  o.turn_s = 3.0;
  o.move_s = 1.0;
  const SimulatedCampaign c = Simulate(o);
  const fs::path dir = TempDir("rt");
  WriteSimulatedCampaign(c, dir.string(), /*gzip=*/false);
  const Campaign back = LoadCampaign(dir.string());
  ASSERT_EQ(back.runs.size(), 1u);
  EXPECT_EQ(back.config.output, OutputKind::kIncrement);
  EXPECT_NEAR(back.site.gravity_mps2, c.site.gravity_mps2, 1e-12);
  EXPECT_EQ(back.config.turntable_accuracy_deg, o.roughness_deg);
  const ImuLog& log = back.runs[0].log;
  ASSERT_EQ(log.size(), c.runs[0].log.size());
  for (size_t i = 0; i < log.size(); i += 97) {
    EXPECT_EQ(log.t[i], c.runs[0].log.t[i]);  // microsecond grid, printed exactly
    for (int j = 0; j < 6; ++j) {
      EXPECT_NEAR(log.v[i][j], c.runs[0].log.v[i][j], 1e-11 * std::abs(c.runs[0].log.v[i][j]));
    }
  }
  ASSERT_TRUE(back.truth.has_value());
  const Params& p = back.truth->runs.at("run01").params;
  for (int i = 0; i < kNumParams; ++i) EXPECT_EQ(ParamValue(p, i), ParamValue(c.runs[0].truth.params, i));
}

// The campaign states what was simulated: the bias instability (so that
// calibrate's sigmas include it) and, for a perfect table, a small positive
// accuracy (campaign.yaml refuses 0).
TEST(SimulatorTest, WrittenCampaignStatesItsBiasInstabilityAndAPositiveAccuracy) {
  SimulatorOptions o = ShortOptions();
  o.static_s = 2.0;
  o.turn_s = 2.0;
  o.move_s = 1.0;
  o.rate_hz = 20.0;
  o.roughness_deg = 0.0;
  o.bias_instability_acc_mps2 = 2e-6 * kStandardGravityMps2;
  o.bias_instability_gyro_radps = 0.005 * kDegToRad / 3600.0;
  o.bias_tau_s = 300.0;
  const fs::path dir = TempDir("instability");
  WriteSimulatedCampaign(Simulate(o), dir.string(), /*gzip=*/false);
  const Campaign back = LoadCampaign(dir.string());
  EXPECT_EQ(back.config.turntable_accuracy_deg, kPerfectTableAccuracyDeg);
  ASSERT_TRUE(back.config.bias_instability.has_value());
  EXPECT_NEAR(back.config.bias_instability->acc_ug, 2.0, 1e-12);
  EXPECT_NEAR(back.config.bias_instability->gyro_deg_h, 0.005, 1e-15);
  EXPECT_EQ(back.config.bias_instability->tau_s, 300.0);
}

}  // namespace
}  // namespace simucal

namespace simucal {
namespace {

TEST(MeasurementsTest, SaturatedSamplesAndGapsInsideAStepAreErrors) {
  SimulatorOptions o = ShortOptions();
  o.static_s = 5.0;
  o.turn_s = 5.0;
  o.move_s = 2.0;
  SimulatedCampaign c = Simulate(o);
  SimulatedRun& run = c.runs[0];
  // Noise-free logs are flat at rest in every channel: not saturation.
  SimulatorOptions quiet = o;
  quiet.noise = NoiseSpec{};
  const SimulatedCampaign q = Simulate(quiet);
  EXPECT_NO_THROW(ExtractMeasurements(q.runs[0].log, q.runs[0].segments, q.plan, "imu.csv"));
  // Clip the x gyro inside A5 at a new extreme for eight samples.
  ImuLog clipped = run.log;
  const Segment* a5 = run.segments.Find("A5");
  double top = 0.0;
  for (const auto& v : clipped.v) top = std::max(top, v[0]);
  int n = 0;
  for (size_t i = 1; i < clipped.size() && n < 8; ++i) {
    if (clipped.t[i] > a5->t_start + 1.0) clipped.v[i][0] = top + 1.0, ++n;
  }
  try {
    ExtractMeasurements(clipped, run.segments, c.plan, "imu.csv");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("saturated samples in step 'A5': gyro x flat at"), std::string::npos)
        << e.what();
    EXPECT_EQ(std::string(e.what()).rfind("imu.csv:", 0), 0u);
  }
  // A dead accelerometer channel (y reads 0 throughout) while the others
  // change: refused, where the noise-free log above, whose every channel
  // changes with the attitudes and turns, is not.
  ImuLog dead = run.log;
  for (auto& v : dead.v) v[4] = 0.0;
  try {
    ExtractMeasurements(dead, run.segments, c.plan, "imu.csv");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("holds 0 in all " + std::to_string(dead.size() - 1) +
                                         " samples while the others change: a dead or unconnected accelerometer "
                                         "channel"),
              std::string::npos)
        << e.what();
  }
  // A gap inside a static (drop 10 samples) longer than the tolerance:
  // named with its time and the flag that tolerates it.
  ImuLog gap = run.log;
  const Segment* a2 = run.segments.Find("A2");
  size_t k = 1;
  while (gap.t[k] <= a2->t_start + 2.0) ++k;
  gap.t.erase(gap.t.begin() + k, gap.t.begin() + k + 10);
  gap.v.erase(gap.v.begin() + k, gap.v.begin() + k + 10);
  gap.line.erase(gap.line.begin() + k, gap.line.begin() + k + 10);
  MeasurementOptions strict;
  strict.max_static_gap_samples = 5;
  try {
    ExtractMeasurements(gap, run.segments, c.plan, "imu.csv", strict);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("time gap of 0.110000 s"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("inside step 'A2'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("up to 5 missing samples are tolerated inside a static "
                                         "(--max_static_gap_samples)"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace simucal
