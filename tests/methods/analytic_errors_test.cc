// The analytic error relations (issue 3, item 4) against noise-free
// simulation, campaign by campaign: 40 seeded campaigns of the paper's plan
// on a rough table (every set-up attitude off by 1 deg 1-sigma per axis,
// turn axes by 1/3 deg, turn angles by 0.2 %), navigation-grade parameters.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "src/base/error.h"
#include "src/methods/analytic_errors.h"
#include "src/methods/closed_form.h"
#include "src/model/sensor_model.h"
#include "src/sim/simulator.h"
#include "tests/test_campaigns.h"

namespace simucal {
namespace {

constexpr int kCampaigns = 40;


struct Campaign {
  SimulatedCampaign sim;
  RunMeasurements measurements;
  AnalyticScene scene;
  const Params& truth() const { return sim.runs[0].truth.params; }
};

// The campaigns of one roughness, simulated once.
const std::vector<Campaign>& Campaigns(double roughness_deg) {
  static std::map<double, std::vector<Campaign>> cache;
  std::vector<Campaign>& out = cache[roughness_deg];
  if (out.empty()) {
    for (int i = 0; i < kCampaigns; ++i) {
      const SimulatorOptions o = NoiseFreeShort(roughness_deg, 5000 + i);
      Campaign c;
      c.sim = Simulate(o);
      const SimulatedRun& run = c.sim.runs[0];
      c.measurements = ExtractMeasurements(run.log, run.segments, c.sim.plan, "sim");
      c.scene = MakeAnalyticScene(c.sim.plan, c.sim.site, run.truth, o.turn_s);
      out.push_back(std::move(c));
    }
  }
  return out;
}

// Simulated and predicted calibrations after each iteration, per campaign.
struct Outcome {
  const std::vector<Campaign>* campaigns = nullptr;
  std::vector<std::vector<Params>> simulated, predicted;  // [campaign][iteration]
  std::vector<AnalyticPrediction> prediction;
};

Outcome RunMethod(ClosedFormMethod method, const ClosedFormOptions& options, double roughness_deg = 1.0) {
  Outcome out;
  out.campaigns = &Campaigns(roughness_deg);
  for (const Campaign& c : *out.campaigns) {
    const ClosedFormResult r = CalibrateClosedForm(method, c.measurements, c.sim.plan, c.sim.site, options);
    out.simulated.push_back(ComposeIterations(r.iterations));
    out.prediction.push_back(PredictClosedForm(method, c.truth(), c.scene, options));
    out.predicted.push_back(out.prediction.back().composed);
  }
  return out;
}

struct Group {
  const char* name;
  Sensor sensor;
  Field field;
  bool Has(int i) const { return ParamTable()[i].sensor == sensor && ParamTable()[i].field == field; }
};
const Group kAccBias{"acc bias", Sensor::kAcc, Field::kBias};
const Group kAccScale{"acc scale", Sensor::kAcc, Field::kScale};
const Group kAccAngles{"acc angles", Sensor::kAcc, Field::kMisalign};
const Group kGyroBias{"gyro bias", Sensor::kGyro, Field::kBias};
const Group kGyroScale{"gyro scale", Sensor::kGyro, Field::kScale};
const Group kGyroAngles{"gyro angles", Sensor::kGyro, Field::kMisalign};
const Group kAllGroups[6] = {kAccBias, kAccScale, kAccAngles, kGyroBias, kGyroScale, kGyroAngles};

// RMS over the campaigns and the group's parameters after iteration k
// (0-based) of: predicted - simulated, simulated - truth, truth.
struct Agreement {
  double disagreement = 0.0, error = 0.0, truth = 0.0;
  double Relative() const { return disagreement / error; }
};

Agreement Compare(const Outcome& o, int k, const Group& group) {
  Agreement a;
  int n = 0;
  for (size_t c = 0; c < o.simulated.size(); ++c) {
    for (int i = 0; i < kNumParams; ++i) {
      if (!group.Has(i)) continue;
      const double sim = ParamValue(o.simulated[c][k], i), pred = ParamValue(o.predicted[c][k], i);
      const double truth = ParamValue((*o.campaigns)[c].truth(), i);
      a.disagreement += (pred - sim) * (pred - sim);
      a.error += (sim - truth) * (sim - truth);
      a.truth += truth * truth;
      ++n;
    }
  }
  a.disagreement = std::sqrt(a.disagreement / n);
  a.error = std::sqrt(a.error / n);
  a.truth = std::sqrt(a.truth / n);
  return a;
}

Agreement Report(const char* method, const Outcome& o, int k, const Group& group) {
  const Agreement a = Compare(o, k, group);
  std::printf("%-18s iteration %d %-11s relative error %8.4f %%, RMS(predicted - simulated) / RMS(simulated "
              "error) %.2e\n",
              method, k + 1, group.name, 100 * a.error / a.truth, a.Relative());
  return a;
}

TEST(AnalyticErrorsTest, SequentialStagesOneToThreeAgreeToThreeDigitsAndMore) {
  const Outcome o = RunMethod(ClosedFormMethod::kSequential, ClosedFormOptions{});
  for (const Group& g : {kAccBias, kAccScale, kAccAngles, kGyroBias}) {
    // Stage 1 neglects dc^2 / (c_1 - c_2)^2 (dc ~ tilt x parameters ~ 1e-5:
    // ~1e-5 relative), stage 2 the square of the normalised reading errors
    // (same order), stage 3 the square of the leveling angle and its
    // coupling with the programmed north's tilt (~1e-2 x 1e-6). The paper
    // claims three significant digits for the vector method: 1e-3.
    EXPECT_LT(Report("sequential", o, 0, g).Relative(), 1e-3) << g.name;
  }
}

TEST(AnalyticErrorsTest, Stage2OutOfPlaneTermsAreNeeded) {
  // theta_x'y' = pi/2 - a_yx and theta_x'z' = pi/2 - a_zx exactly, so the
  // simulated error of theta is minus the simulated angle error.
  const Outcome o = RunMethod(ClosedFormMethod::kSequential, ClosedFormOptions{});
  double full = 0.0, in_plane = 0.0, err = 0.0;
  for (size_t c = 0; c < o.simulated.size(); ++c) {
    const Stage2Terms& t = o.prediction[c].iterations[0].stage2;
    const Triad& truth = (*o.campaigns)[c].truth().acc;
    const Triad& sim = o.simulated[c][0].acc;
    const double sim_theta[2] = {-(sim.misalign[kYX] - truth.misalign[kYX]), -(sim.misalign[kZX] - truth.misalign[kZX])};
    for (int k = 0; k < 2; ++k) {
      full += std::pow(t.in_plane_rad[k] + t.out_of_plane_rad[k] - sim_theta[k], 2);
      in_plane += std::pow(t.in_plane_rad[k] - sim_theta[k], 2);
      err += sim_theta[k] * sim_theta[k];
    }
  }
  std::printf("stage 2, theta of x'y' and x'z': (P11) in full %.2e, in-plane part (P9) alone %.2e of the error\n",
              std::sqrt(full / err), std::sqrt(in_plane / err));
  EXPECT_LT(std::sqrt(full / err), 1e-3);
  // The plane's tilt (~1 deg) times the third accelerometer's bias and
  // angles is of the same order as the stage-1 residuals in the pair:
  // without it the relation misses a large share of the error.
  EXPECT_GT(std::sqrt(in_plane / err), 0.1);
}

TEST(AnalyticErrorsTest, Stage4FirstOrderPropagationLeavesOnlyTheTableIndependentFloor) {
  const Outcome o = RunMethod(ClosedFormMethod::kSequential, ClosedFormOptions{});
  const Outcome exact = RunMethod(ClosedFormMethod::kSequential, ClosedFormOptions{}, 0.0);
  for (const Group& g : {kGyroScale, kGyroAngles}) {
    const Agreement a = Report("sequential", o, 0, g);
    const Agreement a0 = Report("sequential, 0 deg", exact, 0, g);
    // Neglected: the stage's own linearisation, the second order of the gyro
    // errors over a 180-degree turn ((pi k)^2 against pi k) and of the
    // attitude error in the measured specific force: ~pi |k| ~ 3e-4 of the
    // parameters, not multiplied by the table's error. The same campaigns on
    // an exact table (set-ups exact, turn angles still 0.2 % off) measure
    // that floor; on the 1 deg table the relation must account for the rest
    // of the error to three digits (the floor grows by ~3 % with the table).
    EXPECT_LT(a0.disagreement, 1e-3 * a0.truth) << g.name;
    EXPECT_LT(a.disagreement, 1.1 * a0.disagreement + 1e-3 * a.error) << g.name;
  }
}

TEST(AnalyticErrorsTest, TheSecondIterationFollowsFromTheResidualModel) {
  const Outcome o = RunMethod(ClosedFormMethod::kSequential, ClosedFormOptions{});
  for (const Group& g : kAllGroups) {
    // The model of iteration 2 is the residual left by the predicted
    // iteration 1, so it inherits stage 4's second-order floor (~2.5e-4 of
    // the gyro parameters), which reaches iteration 2's gyro terms reduced
    // by the table's effect (~1e-2): at most a few 1e-3 of iteration 2's
    // error, and far less for the accelerometers.
    EXPECT_LT(Report("sequential", o, 1, g).Relative(), 1e-2) << g.name;
  }
}

TEST(AnalyticErrorsTest, ScalarMethodWithProgrammedCoefficientsFollowsP14) {
  ClosedFormOptions options;
  options.scalar_programmed = true;
  const Outcome o = RunMethod(ClosedFormMethod::kScalar, options);
  const Outcome exact = RunMethod(ClosedFormMethod::kScalar, options, 0.0);
  for (const Group& g : {kAccBias, kAccScale, kAccAngles}) {
    const Agreement a = Report("scalar programmed", o, 0, g);
    const Agreement a0 = Report("scalar programmed, 0 deg", exact, 0, g);
    // (P14) neglects H^+ q, q the second-order part of the row (P12)
    // (|eps|^2/2 and the second order of A, eps ~ 3e-4): ~3e-4 of the
    // parameters whatever the table. On the exact table dH = 0 and the
    // whole error is that floor; on the 1 deg table (P14) must account for
    // the rest to two digits. Against the first-iteration errors at 1 deg
    // the floor alone is 1e-2 (biases) to 3e-2 (scale factors, 1 % error).
    EXPECT_LT(a0.disagreement, 1e-3 * a0.truth) << g.name;
    EXPECT_LT(a.disagreement, 1.1 * a0.disagreement + 1e-2 * a.error) << g.name;
  }
  // Stage 3 on the scalar method's accelerometers, as for the sequential.
  EXPECT_LT(Report("scalar programmed", o, 0, kGyroBias).Relative(), 1e-3);
}

TEST(AnalyticErrorsTest, ScalarMethodWithTheMeasuredDirectionStaysWithinTheSecondOrderBound) {
  const Outcome o = RunMethod(ClosedFormMethod::kScalar, ClosedFormOptions{});
  ClosedFormOptions programmed;
  programmed.scalar_programmed = true;
  const Outcome p = RunMethod(ClosedFormMethod::kScalar, programmed);
  for (const Group& g : {kAccBias, kAccScale, kAccAngles}) {
    double bound2 = 0.0, err2 = 0.0;
    for (size_t c = 0; c < o.simulated.size(); ++c) {
      const PredictedIteration& it = o.prediction[c].iterations[0];
      for (int i = 0; i < kNumParams; ++i) {
        if (!g.Has(i)) continue;
        ASSERT_EQ(it.relation[i], Relation::kBound);
        const double err = std::abs(ParamValue(o.simulated[c][0], i) - ParamValue((*o.campaigns)[c].truth(), i));
        EXPECT_LE(err, ParamValue(it.bound, i)) << "campaign " << c << " " << ParamTable()[i].name;
        bound2 += std::pow(ParamValue(it.bound, i), 2);
        err2 += err * err;
      }
    }
    const Agreement a = Compare(o, 0, g), ap = Compare(p, 0, g);
    const double bound_rel = std::sqrt(bound2 / err2) * a.error / a.truth;
    std::printf("scalar measured %-11s relative error %.4f %%, RMS bound %.3f %%, programmed coefficients %.3f %%\n",
                g.name, 100 * a.error / a.truth, 100 * bound_rel, 100 * ap.error / ap.truth);
    // A worst case over signs and statics, so loose (tens of times the
    // error), but of second order: e ~ 7e-4 gives r_max ~ 1e-6 against
    // the parameters' ~1e-4, while programmed coefficients on a 1 deg
    // table leave first-order errors of the table's deviation times the
    // parameters. The bound alone shows the measured direction better.
    EXPECT_LT(std::sqrt(bound2 / err2), 300.0) << g.name;
    EXPECT_LT(bound_rel, ap.error / ap.truth) << g.name;
  }
  // Stage 3 with the accelerometer errors taken as zero: they are of second
  // order and enter the gyro bias only through the leveling (P18), ~1e-3
  // of its error.
  EXPECT_LT(Report("scalar measured", o, 0, kGyroBias).Relative(), 5e-3);
}

TEST(AnalyticErrorsTest, P7GivesTheOrderOfTheStageOneErrors) {
  const double roughness_rad = 1.0 * kDegToRad;
  const Outcome o = RunMethod(ClosedFormMethod::kSequential, ClosedFormOptions{});
  double sim_bias = 0.0, p7_bias = 0.0, sim_scale = 0.0, p7_scale = 0.0;
  for (size_t c = 0; c < o.simulated.size(); ++c) {
    const Campaign& camp = (*o.campaigns)[c];
    const Triad p7 = Stage1ErrorScale(camp.truth().acc, camp.sim.site.gravity_mps2, roughness_rad);
    for (int p = 0; p < 3; ++p) {
      sim_bias += std::pow(o.simulated[c][0].acc.bias[p] - camp.truth().acc.bias[p], 2);
      sim_scale += std::pow(o.simulated[c][0].acc.scale[p] - camp.truth().acc.scale[p], 2);
      p7_bias += p7.bias[p] * p7.bias[p];
      p7_scale += p7.scale[p] * p7.scale[p];
    }
  }
  const double bias_ratio = std::sqrt(sim_bias / p7_bias), scale_ratio = std::sqrt(sim_scale / p7_scale);
  std::printf("stage 1, simulated RMS / (P7): bias %.3f, scale %.3f\n", bias_ratio, scale_ratio);
  // (P7) is an expectation over the tilts to first order in them; 120
  // samples of a near-Gaussian error scatter their RMS by ~7 %, so an order
  // of magnitude claim checked as a factor of 1.5.
  EXPECT_GT(bias_ratio, 1 / 1.5);
  EXPECT_LT(bias_ratio, 1.5);
  EXPECT_GT(scale_ratio, 1 / 1.5);
  EXPECT_LT(scale_ratio, 1.5);
}

TEST(AnalyticErrorsTest, RelationKindsFollowTheOptions) {
  const Campaign& c = Campaigns(1.0)[0];
  ClosedFormOptions programmed_azimuth;
  programmed_azimuth.programmed_azimuth = true;
  const AnalyticPrediction p = PredictClosedForm(ClosedFormMethod::kSequential, c.truth(), c.scene, programmed_azimuth);
  const AnalyticPrediction s = PredictClosedForm(ClosedFormMethod::kScalar, c.truth(), c.scene, ClosedFormOptions{});
  for (int i = 0; i < kNumParams; ++i) {
    const ParamInfo& info = ParamTable()[i];
    const bool gyro_stage4 = info.sensor == Sensor::kGyro && info.field != Field::kBias;
    EXPECT_EQ(p.iterations[0].relation[i], gyro_stage4 ? Relation::kNone : Relation::kFirstOrder) << info.name;
    const Relation scalar = info.sensor == Sensor::kAcc ? Relation::kBound
                            : gyro_stage4               ? Relation::kNone
                                                        : Relation::kFirstOrder;
    EXPECT_EQ(s.iterations[0].relation[i], scalar) << info.name;
    EXPECT_EQ(p.iterations[1].relation[i], Relation::kNone) << info.name;
    EXPECT_EQ(s.iterations[1].relation[i], Relation::kNone) << info.name;
  }
}

TEST(AnalyticErrorsTest, AnAccelerometerTooFarFromNominalForTheBoundIsAnInputError) {
  // A scale factor of 1.2 puts ||A - I|| above 1, where the scalar method's
  // second-order bound does not exist: the truth comes from the user's
  // files, so the answer is a message, not an abort.
  const SimulatorOptions o = NoiseFreeShort(1.0, 5000);
  const SimulatedCampaign sim = Simulate(o);
  const AnalyticScene scene = MakeAnalyticScene(sim.plan, sim.site, sim.runs[0].truth, o.turn_s);
  Params truth = sim.runs[0].truth.params;
  truth.acc.scale[0] = 1.2;
  try {
    PredictClosedForm(ClosedFormMethod::kScalar, truth, scene, ClosedFormOptions{});
    FAIL() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("accelerometer errors are too large for the scalar method's "
                                               "bound: ||A - I|| + |b|/g = 1.2"));
  }
}

TEST(AnalyticErrorsTest, ResidualModelComposesBackToTheTruth) {
  const Params& truth = Campaigns(1.0)[0].truth();
  Params calibration = truth;
  for (int i = 0; i < kNumParams; ++i) ParamRef(calibration, i) *= 0.97;
  const Params back = Compose(calibration, ResidualModel(truth, calibration));
  for (int i = 0; i < kNumParams; ++i) {
    EXPECT_NEAR(ParamValue(back, i), ParamValue(truth, i), 1e-15) << ParamTable()[i].name;
  }
}

}  // namespace
}  // namespace simucal
