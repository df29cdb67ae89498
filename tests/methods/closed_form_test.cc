// The paper's closed-form methods against simulated truth.
#include <cmath>
#include <cstdio>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "src/methods/closed_form.h"
#include "src/base/error.h"
#include "src/model/sensor_model.h"
#include "src/sim/simulator.h"
#include "tests/test_campaigns.h"

namespace simucal {
namespace {

// An exact table (roughness 0) also has exact turn angles.
SimulatorOptions NoiseFree(double roughness_deg, uint64_t seed) {
  SimulatorOptions o = NoiseFreeShort(roughness_deg, seed);
  if (roughness_deg == 0.0) o.turn_angle_rel = 0.0;
  return o;
}

// 1-sigma noise of each parameter on the default navigation-grade campaign
// (ARW 0.005 deg/sqrt(h), VRW 0.01 m/s/sqrt(h), 60 s statics, 20 s turns),
// by first-order propagation: a bias from the mean of an up and a down
// static, a scale factor that over g, an angle from one static over g;
// gyro bias from two statics; gyro scale and angles from the angle random
// walk of a 20 s turn spread over a 180-degree turn.
double NavNoiseSigma(int i) {
  const ParamInfo& info = ParamTable()[i];
  const GradePreset nav = Preset("nav");
  const double vrw = nav.noise.vrw_mps_sqrt_s(), arw = nav.noise.arw_rad_sqrt_s();
  const double g = 9.81, t_static = 60.0, t_turn = 20.0;
  if (info.sensor == Sensor::kAcc) {
    if (info.field == Field::kBias) return vrw / std::sqrt(2.0 * t_static);
    if (info.field == Field::kScale) return vrw / (g * std::sqrt(2.0 * t_static));
    return vrw / (g * std::sqrt(t_static));
  }
  if (info.field == Field::kBias) return arw / std::sqrt(2.0 * t_static);
  return arw * std::sqrt(t_turn) / kPi;
}

// RMS over the parameters of a group (bias, scale, angle) of a triad.
double GroupRms(const Params& p, Sensor sensor, Field field) {
  double s = 0.0;
  int n = 0;
  for (int i = 0; i < kNumParams; ++i) {
    const ParamInfo& info = ParamTable()[i];
    if (info.sensor != sensor || info.field != field) continue;
    s += ParamValue(p, i) * ParamValue(p, i);
    ++n;
  }
  return std::sqrt(s / n);
}

TEST(ClosedFormTest, ExactTableRecoversTheTruthToTheLinearisation) {
  const Case c = Make(NoiseFree(0.0, 31));
  for (auto method : {ClosedFormMethod::kSequential, ClosedFormMethod::kScalar}) {
    ClosedFormOptions one;
    one.iterations = 1;
    const ClosedFormResult first = CalibrateClosedForm(method, c.measurements, c.campaign.plan, c.campaign.site, one);
    ClosedFormOptions two;
    const ClosedFormResult second = CalibrateClosedForm(method, c.measurements, c.campaign.plan, c.campaign.site, two);
    for (int i = 0; i < kNumParams; ++i) {
      const double truth = ParamValue(c.truth(), i);
      const double mag = Preset("nav").magnitudes.ForParam(i);
      // One iteration: first-order methods on parameters of size ~1e-4 leave
      // second-order errors (products of parameters, ~1e-4 of the magnitude
      // here); each further iteration multiplies the error by about that
      // factor again, so two iterations stay below 1e-5 of the magnitude
      // (the turn integration at 50 Hz floors the gyro angles near 3e-7).
      EXPECT_LT(std::abs(ParamValue(first.parameters, i) - truth), 1e-2 * mag)
          << ClosedFormMethodName(method) << " " << ParamTable()[i].name;
      EXPECT_LT(std::abs(ParamValue(second.parameters, i) - truth), 1e-5 * mag)
          << ClosedFormMethodName(method) << " " << ParamTable()[i].name;
    }
  }
}

TEST(ClosedFormTest, IteratingOnARoughTableConvergesFarBelowTheNoise) {
  // 3 deg per-axis set-up errors, turn axes 1 deg, turn angles 0.2 %.
  const Case c = Make(NoiseFree(3.0, 32));
  for (auto method : {ClosedFormMethod::kSequential, ClosedFormMethod::kScalar}) {
    ClosedFormOptions opt;
    opt.iterations = 6;
    const ClosedFormResult r = CalibrateClosedForm(method, c.measurements, c.campaign.plan, c.campaign.site, opt);
    for (int i = 0; i < kNumParams; ++i) {
      // The paper's iterations converge; at convergence only the turn
      // integration (coning beyond second order, ~1e-12 rad) and rounding
      // remain, far below 1/100 of the navigation-grade noise.
      EXPECT_LT(std::abs(ParamValue(r.parameters, i) - ParamValue(c.truth(), i)), NavNoiseSigma(i) / 100.0)
          << ClosedFormMethodName(method) << " " << ParamTable()[i].name;
    }
  }
}

// The consistency trials' rotations (ExpSO3Small, issue 18): on a noisy
// navigation-grade campaign every iteration's estimate is the ExpSO3 one's
// to 1e-6 of its noise sigma (rounding of the turns' increments, 1e-16 of
// them, through a solve whose condition is about 1e3).
TEST(ClosedFormTest, SeriesRotationsGiveTheSameEstimatesToRounding) {
  SimulatorOptions so = NoiseFree(1.5, 35);
  so.noise.reset();  // the nav preset's
  so.rate_hz = 100.0;  // the trials' turns: 20 s at 100 Hz
  so.turn_s = 20.0;
  so.static_s = 10.0;
  so.move_s = 5.0;
  const Case c = Make(so);
  for (auto method : {ClosedFormMethod::kSequential, ClosedFormMethod::kScalar}) {
    ClosedFormOptions exact;
    exact.iterations = 4;
    ClosedFormOptions series = exact;
    series.series_rotations = true;
    const ClosedFormResult a = CalibrateClosedForm(method, c.measurements, c.campaign.plan, c.campaign.site, exact);
    const ClosedFormResult b = CalibrateClosedForm(method, c.measurements, c.campaign.plan, c.campaign.site, series);
    ASSERT_EQ(a.iterations.size(), b.iterations.size());
    for (size_t k = 0; k < a.iterations.size(); ++k) {
      for (int i = 0; i < kNumParams; ++i) {
        EXPECT_NEAR(ParamValue(b.iterations[k], i), ParamValue(a.iterations[k], i), 1e-6 * NavNoiseSigma(i))
            << ClosedFormMethodName(method) << " iteration " << k + 1 << " " << ParamTable()[i].name;
      }
    }
  }
}

TEST(ClosedFormTest, PapersClaimsOnASeededMonteCarlo) {
  // 1 deg per-axis table (the paper's "1-2 deg" maximum deviation is about
  // 2-3 sigma), 30 noise-free campaigns. Relative error = RMS error over the
  // Monte Carlo / RMS truth (method.md section 1), per parameter group.
  constexpr int kTrials = 30;
  const Sensor sensors[6] = {Sensor::kAcc, Sensor::kAcc, Sensor::kAcc, Sensor::kGyro, Sensor::kGyro, Sensor::kGyro};
  const Field fields[6] = {Field::kBias, Field::kScale, Field::kMisalign, Field::kBias, Field::kScale, Field::kMisalign};
  for (auto method : {ClosedFormMethod::kSequential, ClosedFormMethod::kScalar}) {
    double err2[2][6] = {}, truth2[6] = {}, change_ratio_log = 0.0;
    for (int trial = 0; trial < kTrials; ++trial) {
      const Case c = Make(NoiseFree(1.0, 1000 + trial));
      ClosedFormOptions opt;
      const ClosedFormResult r = CalibrateClosedForm(method, c.measurements, c.campaign.plan, c.campaign.site, opt);
      Params err1, err2p;
      for (int i = 0; i < kNumParams; ++i) {
        ParamRef(err1, i) = ParamValue(r.iterations[0], i) - ParamValue(c.truth(), i);
        ParamRef(err2p, i) = ParamValue(r.parameters, i) - ParamValue(c.truth(), i);
      }
      for (int g = 0; g < 6; ++g) {
        err2[0][g] += std::pow(GroupRms(err1, sensors[g], fields[g]), 2);
        err2[1][g] += std::pow(GroupRms(err2p, sensors[g], fields[g]), 2);
        truth2[g] += std::pow(GroupRms(c.truth(), sensors[g], fields[g]), 2);
      }
      // How much less the second iteration changes the estimate than the first.
      double n1 = 0.0, n2 = 0.0;
      for (int i = 0; i < kNumParams; ++i) {
        const double m = Preset("nav").magnitudes.ForParam(i);
        n1 += std::pow(ParamValue(r.iterations[0], i) / m, 2);
        n2 += std::pow(ParamValue(r.iterations[1], i) / m, 2);
      }
      change_ratio_log += std::log10(std::sqrt(n2 / n1)) / kTrials;
    }
    const char* names[6] = {"acc bias", "acc scale", "acc angles", "gyro bias", "gyro scale", "gyro angles"};
    for (int g = 0; g < 6; ++g) {
      const double rel1 = std::sqrt(err2[0][g] / truth2[g]);
      const double rel2 = std::sqrt(err2[1][g] / truth2[g]);
      std::printf("%-10s %-12s iteration 1: %6.3f %%  iteration 2: %8.5f %%\n", ClosedFormMethodName(method),
                  names[g], 100 * rel1, 100 * rel2);
      // The paper: first iteration within 10 % (angles) and 7-8 % (gyro
      // indirect) at 1-2 deg; second iteration below 1-2 %.
      EXPECT_LT(rel1, 0.10) << names[g];
      EXPECT_LT(rel2, 0.01) << names[g];
    }
    std::printf("%-10s log10(second-iteration change / first) = %.2f\n", ClosedFormMethodName(method),
                change_ratio_log);
    // The paper: the second iteration changes scalar estimates 3-4 orders of
    // magnitude less than the first, sequential ones 1-3 orders.
    if (method == ClosedFormMethod::kScalar) {
      EXPECT_LT(change_ratio_log, -2.5);
    } else {
      EXPECT_LT(change_ratio_log, -1.0);
    }
  }
}

TEST(ClosedFormTest, APlanWithoutSymmetricPairsCannotGiveTheAccelerometerAngles) {
  SimulatorOptions o = NoiseFree(0.5, 33);
  Plan plan;
  for (const Step& s : o.plan.steps) {
    if (s.id != "A7" && s.id != "A8" && s.id != "A9") plan.steps.push_back(s);
  }
  o.plan = plan;
  const Case c = Make(o);
  try {
    CalibrateClosedForm(ClosedFormMethod::kSequential, c.measurements, plan, c.campaign.site, {});
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("stage 2 needs the symmetric-pair statics of x' and y', x' and z', y' and z'"));
  }
}

}  // namespace
}  // namespace simucal
