// The velocity link (cost_functions/motion_preintegration.h,
// velocity_link_cost.h): the functor's Jacobians, the preintegration's
// first-order accuracy against a fresh integration, that the link sees the
// lever arms and the time offset during motion only, and, on noise-free
// campaigns with every extended term, that it vanishes at the truth and
// moves by the predicted amount when a term is left out.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <vector>

#include <gtest/gtest.h>
#include <unistd.h>

#include "cost_functions/motion_preintegration.h"
#include "cost_functions/velocity_link_cost.h"
#include "src/data/io/campaign_io.h"
#include "src/model/frames.h"
#include "src/model/turn_profile.h"
#include "src/sim/random.h"
#include "tests/jacobian_check.h"
#include "tests/test_campaigns.h"

namespace simucal {
namespace {

// 1-sigma magnitudes of the extended terms, MEMS-like: imucal's
// g-sensitivity (1e-5 rad/s per m/s^2), 100 ug/g^2, 2 cm, 2 ms.
constexpr double kExtSigma[kNumExtGroups] = {1e-5, 1e-5, 0.02, 2e-3};

ExtendedTermMagnitudes MemsTerms() {
  ExtendedTermMagnitudes m;
  m.gsens_radps_per_mps2 = kExtSigma[0];
  m.acc_k2_per_mps2 = kExtSigma[1];
  m.acc_lever_m = kExtSigma[2];
  m.time_offset_s = kExtSigma[3];
  return m;
}

const Extended& TruthExt(const Case& c) { return c.campaign.runs[0].truth.extended; }

Mat3<double> AttitudeBefore(const Case& c, const TurnMeasurement& turn) {
  return c.campaign.runs[0].truth.attitudes.at(c.measurements.statics[turn.static_before].id);
}

PreintegratedMotion AtTruth(const Case& c, const TurnMeasurement& turn) {
  return PreintegrateMotion(turn, c.truth(), TruthExt(c), c.campaign.site.EarthRate());
}

// The link's value for the motion preintegrated at p (no correction).
Vec3<double> LinkAt(const Case& c, const TurnMeasurement& turn, const MotionVector& p) {
  Params params;
  params.acc = TriadFromBlock<Sensor::kAcc>(p.data() + kMotionAccOffset);
  params.gyro = TriadFromBlock<Sensor::kGyro>(p.data() + kMotionGyroOffset);
  const Extended e = ExtendedFromBlock(p.data() + kMotionExtOffset, kAllExtGroups);
  const PreintegratedMotion m = PreintegrateMotion(turn, params, e, c.campaign.site.EarthRate());
  return VelocityChange<double>(m, AttitudeBefore(c, turn), MotionVector::Zero(), c.campaign.site.SpecificForce());
}

// The link's first-order change for dp, from the summaries.
Vec3<double> Predicted(const Case& c, const PreintegratedMotion& m, const TurnMeasurement& turn, const MotionVector& dp) {
  return VelocityChange<double>(m, AttitudeBefore(c, turn), dp, c.campaign.site.SpecificForce());
}

// A static's samples as a "motion" (the link over a rest).
TurnMeasurement StaticAsMotion(const Case& c, const std::string& id) {
  const SimulatedRun& run = c.campaign.runs[0];
  const Segment* seg = run.segments.Find(id);
  TurnMeasurement m;
  for (size_t i = 1; i < run.log.size(); ++i) {
    if (run.log.t[i] <= seg->t_start || run.log.t[i] > seg->t_end) continue;
    Vec3<double> dth, dv;
    run.log.Increment(i, &dth, &dv);
    m.dtheta.push_back(dth);
    m.dv.push_back(dv);
    m.dt_s.push_back(run.log.t[i] - run.log.t[i - 1]);
  }
  return m;
}

TEST(VelocityLinkCostTest, JacobiansAgreeWithNumericDifferentiation) {
  SimulatorOptions o = NoiseFreeShort(1.5, 7);
  o.extended_magnitudes = MemsTerms();
  const Case c = Make(o);
  const TurnMeasurement& turn = c.measurements.turns[1];
  const PreintegratedMotion m = AtTruth(c, turn);
  const Vec3<double> sigma = VelocityLinkSigma(1.7e-4, 1.45e-6, m.duration_s, c.campaign.site.gravity_mps2);
  NormalStream rng(78);
  for (bool zero : {true, false}) {
    for (double angle_scale : {0.0, 1e-8, 0.3}) {
      MotionVector p = MotionVector::Zero();
      if (!zero) {
        for (int j = 0; j < kMotionExtOffset; ++j) p[j] = 1e-3 * rng.Normal();
        for (int j = 0; j < kNumExtParams; ++j) {
          p[kMotionExtOffset + j] = kExtSigma[static_cast<int>(ExtendedParamTable()[j].group)] * rng.Normal();
        }
      }
      double q[4];
      AttitudeToQuaternion(ExpSO3<double>(Vec3<double>(rng.Normal(), rng.Normal(), rng.Normal()) * angle_scale), q);
      double* a = p.data() + kMotionAccOffset;
      double* g = p.data() + kMotionGyroOffset;
      double* e = p.data() + kMotionExtOffset;
      ExpectJacobiansMatch(VelocityLinkCost::Create(m, c.campaign.site.SpecificForce(), sigma),
                           {a, a + kBiasBlockSize, g, g + kBiasBlockSize, e + ExtGroupOffset(ExtGroup::kGyroGSens),
                            e + ExtGroupOffset(ExtGroup::kAccK2), e + ExtGroupOffset(ExtGroup::kAccLever),
                            e + ExtGroupOffset(ExtGroup::kTimeOffset), q},
                           {false, false, false, false, false, false, false, false, true});
    }
  }
}

TEST(VelocityLinkCostTest, ResidualIsTheLinkOverItsSigma) {
  SimulatorOptions o = NoiseFreeShort(1.5, 8);
  o.extended_magnitudes = MemsTerms();
  const Case c = Make(o);
  const TurnMeasurement& turn = c.measurements.turns[0];
  const PreintegratedMotion m = AtTruth(c, turn);
  const Vec3<double> sigma(1e-3, 2e-3, 3e-3);
  ceres::CostFunction* cost = VelocityLinkCost::Create(m, c.campaign.site.SpecificForce(), sigma);
  MotionVector p = m.p0;
  p[kMotionExtOffset + ExtGroupOffset(ExtGroup::kTimeOffset)] += 1e-3;  // off the truth
  double q[4];
  AttitudeToQuaternion(AttitudeBefore(c, turn), q);
  double* a = p.data() + kMotionAccOffset;
  double* g = p.data() + kMotionGyroOffset;
  double* e = p.data() + kMotionExtOffset;
  const double* blocks[] = {a, a + kBiasBlockSize, g, g + kBiasBlockSize, e, e + 9, e + 12, e + 21, q};
  double residual[3];
  ASSERT_TRUE(cost->Evaluate(blocks, residual, nullptr));
  const Vec3<double> expected = Predicted(c, m, turn, p - m.p0).cwiseQuotient(sigma);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(residual[i], expected[i], 1e-9 * expected.norm());
  EXPECT_GT(expected.norm(), 10.0);  // 1 ms of time offset: tens of sigma
  delete cost;
}

// A direction of the 43 parameters with each entry at its 1-sigma size.
MotionVector RandomDirection(NormalStream& rng, const ExpectedMagnitudes& size) {
  MotionVector d;
  for (int i = 0; i < kNumParams; ++i) d[i] = size.ForParam(i) * rng.Normal();  // ParamTable() is block order
  for (int j = 0; j < kNumExtParams; ++j) {
    d[kMotionExtOffset + j] = kExtSigma[static_cast<int>(ExtendedParamTable()[j].group)] * rng.Normal();
  }
  return d;
}

// The first-order correction of the link against a fresh integration at
// p0 + dp, on every turn of a seeded noise-free run per grade with every
// extended term (p0 the truth, dp drawn with the 1-sigma sizes, 2
// directions a turn, each scaled to |D dp| = step). Measured: err/step^2 at
// most 0.13 (1/(m/s)) at each of the steps 1e-4, 1e-3, 1e-2 m/s: second
// order, and at a step of 1e-3 m/s (a nav turn's sigma) the neglected part
// is 1.3e-7 m/s.
TEST(MotionPreintegrationTest, FirstOrderCorrectionIsSecondOrderAccurate) {
  const double steps[] = {1e-4, 1e-3, 1e-2};
  double worst[3] = {0.0, 0.0, 0.0};
  double worst_rotation = 0.0;
  for (const char* grade : {"nav", "mems"}) {
    const ExpectedMagnitudes size = Preset(grade).magnitudes;
    for (uint64_t seed : {1}) {
      SimulatorOptions o = NoiseFreeShort(1.5, seed);
      o.preset = grade;
      o.extended_magnitudes = MemsTerms();
      const Case c = Make(o);
      NormalStream rng(seed + 100);
      for (const TurnMeasurement& turn : c.measurements.turns) {
        const PreintegratedMotion m = AtTruth(c, turn);
        const Vec3<double> base = Predicted(c, m, turn, MotionVector::Zero());
        for (int d = 0; d < 2; ++d) {
          const MotionVector dir = RandomDirection(rng, size);
          const double unit = (Predicted(c, m, turn, dir) - base).norm();
          for (int s = 0; s < 3; ++s) {
            const MotionVector dp = dir * (steps[s] / unit);
            const double err = (Predicted(c, m, turn, dp) - LinkAt(c, turn, m.p0 + dp)).norm();
            worst[s] = std::max(worst[s], err / (steps[s] * steps[s]));
          }
          // The rotation part with every parameter, at a 1e-5 rad step.
          const MotionVector dp = dir * (1e-5 / (m.body_jacobian * dir).norm());
          Params params;
          const MotionVector p = m.p0 + dp;
          params.acc = TriadFromBlock<Sensor::kAcc>(p.data() + kMotionAccOffset);
          params.gyro = TriadFromBlock<Sensor::kGyro>(p.data() + kMotionGyroOffset);
          const Extended e = ExtendedFromBlock(p.data() + kMotionExtOffset, kAllExtGroups);
          const Mat3<double> fresh = PreintegrateMotion(turn, params, e, c.campaign.site.EarthRate()).body;
          const Mat3<double> predicted = m.body * ExpSO3<double>(m.body_jacobian * dp);
          worst_rotation = std::max(worst_rotation, AngleBetween(predicted, fresh) / 1e-10);
        }
      }
    }
  }
  std::printf("velocity err/step^2: max %.3g %.3g %.3g at steps 1e-4 1e-3 1e-2 m/s; rotation err/step^2 %.3g\n",
              worst[0], worst[1], worst[2], worst_rotation);
  // Second order: over a hundredfold range of step err/step^2 stays within
  // a factor 2 (a first-order error would change it a hundredfold).
  EXPECT_LT(worst[0] / worst[2], 2.0);
  EXPECT_LT(worst[2] / worst[0], 2.0);
  EXPECT_LT(worst[1], 10.0);
  EXPECT_LT(worst_rotation, 100.0);
}

// The lever arms and the time offset act only during motion: over a turn
// the link's Jacobian columns agree with central differences of fresh
// integrations and move the link by many sigmas at their 1-sigma sizes;
// over a static both vanish.
TEST(MotionPreintegrationTest, LinkSeesLeverArmsAndTimeOffsetDuringMotionOnly) {
  SimulatorOptions o = NoiseFreeShort(1.5, 9);
  o.extended_magnitudes = MemsTerms();
  const Case c = Make(o);
  const double g = c.campaign.site.gravity_mps2;
  const int first = kMotionExtOffset + ExtGroupOffset(ExtGroup::kAccLever);
  const int last = kMotionExtOffset + ExtGroupOffset(ExtGroup::kTimeOffset);
  for (const TurnMeasurement& turn : c.measurements.turns) {
    const PreintegratedMotion m = AtTruth(c, turn);
    const Vec3<double> sigma = VelocityLinkSigma(1.7e-4, 1.45e-6, m.duration_s, g);  // nav noise
    double most_visible = 0.0;
    for (int col = first; col <= last; ++col) {
      const double h = col == last ? 1e-5 : 1e-4;
      MotionVector e = MotionVector::Zero();
      e[col] = 1.0;
      const Vec3<double> analytic = Predicted(c, m, turn, e) - Predicted(c, m, turn, MotionVector::Zero());
      const Vec3<double> numeric = (LinkAt(c, turn, m.p0 + h * e) - LinkAt(c, turn, m.p0 - h * e)) / (2 * h);
      EXPECT_LT((analytic - numeric).norm(), 1e-4 * analytic.norm() + 1e-9)
          << turn.id << " " << ExtendedParamTable()[col - kMotionExtOffset].name;
      const double size = col == last ? kExtSigma[3] : kExtSigma[2];
      most_visible = std::max(most_visible, analytic.cwiseQuotient(sigma).norm() * size);
    }
    EXPECT_GT(most_visible, 10.0) << turn.id;  // in nav-grade sigmas
  }
  const TurnMeasurement rest = StaticAsMotion(c, "A1");
  const PreintegratedMotion m = PreintegrateMotion(rest, c.truth(), TruthExt(c), c.campaign.site.EarthRate());
  for (int col = first; col <= last; ++col) {
    // At rest only Earth rate turns the unit: omega^2 r and alpha r vanish,
    // and a time shift of constant rates changes nothing.
    const double size = col == last ? kExtSigma[3] : kExtSigma[2];
    EXPECT_LT((m.velocity_jacobian[0].col(col) * size).norm(), 1e-9)
        << ExtendedParamTable()[col - kMotionExtOffset].name;
  }
}

// The profile integrals (A^2 / T) integral_0^1 (1 - cos 2 pi tau)^2 w(theta)
// dtau for w = 1, cos, sin: an independent composite Simpson rule.
Vec3<double> ProfileIntegrals(double angle_rad, double duration_s) {
  const int n = 20000;
  Vec3<double> sum = Vec3<double>::Zero();
  for (int i = 0; i <= n; ++i) {
    const double tau = static_cast<double>(i) / n;
    const double w = (i == 0 || i == n) ? 1.0 : (i % 2 == 1 ? 4.0 : 2.0);
    const double b = 1.0 - std::cos(2.0 * kPi * tau);
    const double th = TurnProfileAngle(angle_rad, tau);
    sum += w * b * b * Vec3<double>(1.0, std::cos(th), std::sin(th));
  }
  return sum / (3.0 * n) * angle_rad * angle_rad / duration_s;
}

// Every extended term on, no noise, exact turns: the link at the truth (and
// the true attitudes, through truth.json) is zero to the integration
// accuracy; leaving any one group out moves it far above that, and for two
// groups by the amount predicted in closed form:
// - the time offset: the gyros integrated without the shift give the
//   attitude tau later, L(t + tau), so the link moves by
//   integral (L(t + tau) - L(t)) f_b dt = tau A a x f_n + tau^2/2 (3 A^2 /
//   2 T) a x (a x f_n) + O(tau^3) for a turn by A about a (L' f_b = theta'
//   a x f_n; the theta'' part integrates to zero);
// - one lever arm, accelerometer x at rho E_x: left out, the accelerometer
//   x reads its centripetal specific force -rho (|omega|^2 - omega_x^2) =
//   -rho theta'^2 (1 - (a.x0)^2) as if at the origin (the tangential part
//   is across its axis), x0 = L_before E_x, so the link moves by
//   -rho (1 - (a.x0)^2) integral theta'^2 R(a, theta) x0 dt, the profile
//   integrals above times (a.x0) a, x0 - (a.x0) a and a x x0.
TEST(VelocityLinkNoiseFreeTest, ZeroAtTheTruthAndThePredictedAmountWithATermLeftOut) {
  const double rho = 0.03;
  SimulatorOptions o = NoiseFreeShort(1.5, 10);
  o.rate_hz = 100.0;
  o.turn_s = 10.0;
  o.turn_axis_roughness_deg = 0.0;
  o.turn_angle_rel = 0.0;
  NormalStream rng(10);
  Extended ext;
  for (int j = 0; j < kNumExtParams; ++j) ext.At(j) = kExtSigma[static_cast<int>(ExtendedParamTable()[j].group)] * rng.Normal();
  ext.acc_lever_m = Mat3<double>::Zero();
  ext.acc_lever_m(0, 0) = rho;
  ext.modelled = kAllExtGroups;
  o.extended = ext;
  const Case c = Make(o);
  // The truth as truth.json holds it.
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("simucal_velocity_link_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  WriteTruthJson(c.campaign.MakeTruth(), (dir / "truth.json").string());
  const RunTruth truth = ReadTruthJson((dir / "truth.json").string()).runs.at("run01");
  std::filesystem::remove_all(dir);
  ASSERT_EQ(truth.extended.modelled, kAllExtGroups);
  const Vec3<double> f_n = c.campaign.site.SpecificForce();
  const Vec3<double> earth = c.campaign.site.EarthRate();
  double worst_truth = 0.0, worst_paper_truth = 0.0;
  double least_dropped[kNumExtGroups] = {1e9, 1e9, 1e9, 1e9}, most_dropped[kNumExtGroups] = {0, 0, 0, 0};
  double worst_tau_rel = 0.0, worst_lever_rel = 0.0;
  // The same campaign without the extended terms: the integration accuracy
  // of the paper's model, for comparison.
  SimulatorOptions paper = o;
  paper.extended.reset();
  const Case cp = Make(paper);
  for (size_t t = 0; t < c.measurements.turns.size(); ++t) {
    const TurnMeasurement& turn = c.measurements.turns[t];
    const Mat3<double> l0 = truth.attitudes.at(c.measurements.statics[turn.static_before].id);
    auto link = [&](const Extended& e) {
      return VelocityChange<double>(PreintegrateMotion(turn, truth.params, e, earth), l0, MotionVector::Zero(), f_n);
    };
    worst_truth = std::max(worst_truth, link(truth.extended).norm());
    {
      const TurnMeasurement& tp = cp.measurements.turns[t];
      const PreintegratedMotion m = PreintegrateMotion(tp, cp.truth(), Extended{}, earth);
      worst_paper_truth = std::max(worst_paper_truth, VelocityChange<double>(m, l0, MotionVector::Zero(), f_n).norm());
    }
    Vec3<double> dropped[kNumExtGroups];
    for (ExtGroup g : kExtGroups) {
      Extended e = truth.extended;
      for (int j = ExtGroupOffset(g); j < ExtGroupOffset(g) + ExtGroupSize(g); ++j) e.At(j) = 0.0;
      e.modelled &= ~ExtGroupBit(g);
      dropped[static_cast<int>(g)] = link(e);
      least_dropped[static_cast<int>(g)] = std::min(least_dropped[static_cast<int>(g)], dropped[static_cast<int>(g)].norm());
      most_dropped[static_cast<int>(g)] = std::max(most_dropped[static_cast<int>(g)], dropped[static_cast<int>(g)].norm());
    }
    const Step& step = c.campaign.plan.steps[turn.step];
    const Vec3<double> a = GeoUnit(step.axis);
    const double angle = step.angle_rad, span = o.turn_s;
    const double tau = truth.extended.time_offset_s;
    const Vec3<double> tau_pred =
        tau * angle * a.cross(f_n) + 0.5 * tau * tau * (1.5 * angle * angle / span) * a.cross(a.cross(f_n));
    const Vec3<double>& tau_got = dropped[static_cast<int>(ExtGroup::kTimeOffset)];
    if (tau_pred.norm() > 1e-3) {  // a turn about up: a x f_n = 0, nothing to first order
      worst_tau_rel = std::max(worst_tau_rel, (tau_got - tau_pred).norm() / tau_pred.norm());
    }
    const Vec3<double> x0 = l0.col(0);
    const double ax = a.dot(x0);
    const Vec3<double> w = ProfileIntegrals(angle, span);
    const Vec3<double> lever_pred =
        -rho * (1.0 - ax * ax) * (w[0] * ax * a + w[1] * (x0 - ax * a) + w[2] * a.cross(x0));
    const Vec3<double>& lever_got = dropped[static_cast<int>(ExtGroup::kAccLever)];
    if (lever_pred.norm() > 1e-3) {
      worst_lever_rel = std::max(worst_lever_rel, (lever_got - lever_pred).norm() / lever_pred.norm());
    }
    std::printf("%-5s about %-5s |link| at truth %.2e; left out: g-sens %.2e k2 %.2e lever %.2e (predicted %.2e) "
                "time offset %.2e (predicted %.2e) m/s\n",
                turn.id.c_str(), GeoAxisName(step.axis), link(truth.extended).norm(),
                dropped[0].norm(), dropped[1].norm(), lever_got.norm(), lever_pred.norm(), tau_got.norm(),
                tau_pred.norm());
  }
  std::printf("worst |link| at the truth %.2e m/s (paper's model alone %.2e); predictions within %.2e (time offset), "
              "%.2e (lever arm) relative\n",
              worst_truth, worst_paper_truth, worst_tau_rel, worst_lever_rel);
  // Integration accuracy: the extended inverse's error at the turns' ends,
  // where the angular acceleration has a kink and the size effect comes
  // from differences of rates (tests/model/extended_model_test.cc), 1.3e-7
  // m/s at 100 Hz, 4e3 times below a nav turn's link sigma (5e-4 m/s).
  EXPECT_LT(worst_truth, 1e-6);
  for (ExtGroup g : kExtGroups) {
    // Turns about x see no lever arm of x, turns about up no time offset.
    if (g == ExtGroup::kAccLever || g == ExtGroup::kTimeOffset) continue;
    EXPECT_GT(least_dropped[static_cast<int>(g)], 1e3 * worst_truth) << ExtGroupName(g);
  }
  EXPECT_GT(most_dropped[static_cast<int>(ExtGroup::kAccLever)], 1e3 * worst_truth);
  EXPECT_GT(most_dropped[static_cast<int>(ExtGroup::kTimeOffset)], 1e3 * worst_truth);
  // The closed forms leave out Earth rate (2e-4 relative), the third order
  // in tau and, for the time offset, the lever arms' size effect corrected
  // at the unshifted rates (of order tau omega^2 r A, 1e-4 m/s).
  EXPECT_LT(worst_tau_rel, 2e-3);
  EXPECT_LT(worst_lever_rel, 2e-3);
}

}  // namespace
}  // namespace simucal
