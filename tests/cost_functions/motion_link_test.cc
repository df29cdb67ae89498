// The motion link (cost_functions/motion_preintegration.h,
// motion_link_cost.h): the functor's Jacobians, its whitening (unit
// variance on noisy campaigns at the truth), the preintegration's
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
#include "cost_functions/extended_static_cost.h"
#include "cost_functions/motion_link_cost.h"
#include "cost_functions/static_cost.h"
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

// Central differences of the cost (tests/jacobian_check.h): the
// GradientChecker's probe gets one column of the g-sensitivity a factor 5
// off on this 10-block functor, where ceres::NumericDiffCostFunction and
// these differences agree with the autodiff Jacobian.
TEST(MotionLinkCostTest, JacobiansAgreeWithNumericDifferentiation) {
  SimulatorOptions o = NoiseFreeShort(1.5, 7);
  o.extended_magnitudes = MemsTerms();
  const Case c = Make(o);
  const TurnMeasurement& turn = c.measurements.turns[1];
  const PreintegratedMotion m = AtTruth(c, turn);
  const Mat6 w = MotionLinkSqrtInformation(1.7e-4, 1.45e-6, m.duration_s, c.campaign.site.SpecificForce(), 1e-10,
                                           1e-8);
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
      double q[4], q_after[4];
      const Mat3<double> before = ExpSO3<double>(Vec3<double>(rng.Normal(), rng.Normal(), rng.Normal()) * angle_scale);
      AttitudeToQuaternion(before, q);
      // The attitude after: the integrated one, off by a small rotation.
      AttitudeToQuaternion(ExpSO3<double>(Vec3<double>(rng.Normal(), rng.Normal(), rng.Normal()) * 1e-3) * before * m.body,
                           q_after);
      double* a = p.data() + kMotionAccOffset;
      double* g = p.data() + kMotionGyroOffset;
      double* e = p.data() + kMotionExtOffset;
      ExpectJacobiansMatchCentral(
          MotionLinkCost::Create(m, c.campaign.site.EarthRate(), c.campaign.site.SpecificForce(), w),
          {a, a + kBiasBlockSize, g, g + kBiasBlockSize, e + ExtGroupOffset(ExtGroup::kGyroGSens),
           e + ExtGroupOffset(ExtGroup::kAccK2), e + ExtGroupOffset(ExtGroup::kAccLever),
           e + ExtGroupOffset(ExtGroup::kTimeOffset), q, q_after},
          {false, false, false, false, false, false, false, false, true, true});
    }
  }
}

// The residual is W (rotation link, velocity link), the rotation link that
// of the turn residual (cost_functions/turn_cost.h) with every parameter.
TEST(MotionLinkCostTest, ResidualIsTheWhitenedRotationAndVelocityLinks) {
  SimulatorOptions o = NoiseFreeShort(1.5, 8);
  o.extended_magnitudes = MemsTerms();
  const Case c = Make(o);
  const TurnMeasurement& turn = c.measurements.turns[0];
  const PreintegratedMotion m = AtTruth(c, turn);
  const Mat6 w = MotionLinkSqrtInformation(1.7e-4, 1.45e-6, m.duration_s, c.campaign.site.SpecificForce(), 0.0, 0.0);
  const Vec3<double> earth = c.campaign.site.EarthRate();
  ceres::CostFunction* cost = MotionLinkCost::Create(m, earth, c.campaign.site.SpecificForce(), w);
  MotionVector p = m.p0;
  p[kMotionExtOffset + ExtGroupOffset(ExtGroup::kTimeOffset)] += 1e-3;  // off the truth
  double q[4], q_after[4];
  const Mat3<double> before = AttitudeBefore(c, turn);
  const Mat3<double> after = c.campaign.runs[0].truth.attitudes.at(c.measurements.statics[turn.static_after].id);
  AttitudeToQuaternion(before, q);
  AttitudeToQuaternion(after, q_after);
  double* a = p.data() + kMotionAccOffset;
  double* g = p.data() + kMotionGyroOffset;
  double* e = p.data() + kMotionExtOffset;
  const double* blocks[] = {a, a + kBiasBlockSize, g, g + kBiasBlockSize, e, e + 9, e + 12, e + 21, q, q_after};
  double residual[6];
  ASSERT_TRUE(cost->Evaluate(blocks, residual, nullptr));
  Eigen::Matrix<double, 6, 1> link;
  link.head<3>() = LogSO3(ExpSO3<double>(-earth * m.duration_s) * before * m.body *
                          ExpSO3<double>(m.body_jacobian * (p - m.p0)) * after.transpose());
  link.tail<3>() = Predicted(c, m, turn, p - m.p0);
  const Eigen::Matrix<double, 6, 1> expected = w * link;
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(residual[i], expected[i], 1e-9 * expected.norm());
  EXPECT_GT(expected.norm(), 10.0);  // 1 ms of time offset: tens of sigma
  // W whitens: W C W^T = I for the covariance it was made from.
  const double t = m.duration_s, arw2 = 1.45e-6 * 1.45e-6, vrw2 = 1.7e-4 * 1.7e-4;
  const Mat3<double> f = -Skew(c.campaign.site.SpecificForce());
  Mat6 cov;
  cov << arw2 * t * Mat3<double>::Identity(), arw2 * t * t / 2 * f.transpose(), arw2 * t * t / 2 * f,
      arw2 * t * t * t / 3 * f * f.transpose() + vrw2 * t * Mat3<double>::Identity();
  EXPECT_LT((w * cov * w.transpose() - Mat6::Identity()).cwiseAbs().maxCoeff(), 1e-9);
  delete cost;
}

// The extended static functors: their Jacobians, and with zero extended
// terms the paper's static residuals.
TEST(StaticExtendedCostTest, JacobiansAgreeAndZeroTermsAreThePapersStatics) {
  NormalStream rng(79);
  const Vec3<double> f_n(0.0, 9.81, 0.0), omega_n(4e-5, 6e-5, 0.0);
  for (double angle_scale : {0.0, 1e-8, 0.3}) {
    double acc[9], gyro[12], k2[3], lever[9], gsens[9], q[4];
    for (double& x : acc) x = 1e-3 * rng.Normal();
    for (double& x : gyro) x = 1e-3 * rng.Normal();
    for (double& x : k2) x = 1e-5 * rng.Normal();
    for (double& x : lever) x = 0.02 * rng.Normal();
    for (double& x : gsens) x = 1e-5 * rng.Normal();
    AttitudeToQuaternion(ExpSO3<double>(Vec3<double>(rng.Normal(), rng.Normal(), rng.Normal()) * angle_scale), q);
    const Vec3<double> mean(0.1, 9.8, -0.2), sigma(1e-4, 2e-4, 3e-4);
    // At a rate of 0.6 rad/s for the accelerometers' functor: at Earth rate
    // its lever-arm column (omega^2 r, 1e-10 m/s^2) is below what
    // differences of the residual resolve.
    ExpectJacobiansMatch(StaticAccExtendedCost::Create(mean, sigma, f_n, Vec3<double>(0.3, 0.5, -0.2)),
                         {acc, acc + 3, k2, lever, q}, {false, false, false, false, true});
    ExpectJacobiansMatch(StaticGyroExtendedCost::Create(mean * 1e-5, sigma * 1e-6, omega_n, f_n),
                         {gyro, gyro + 3, gsens, q}, {false, false, false, true});
    // Zero terms: the paper's functors' residuals, to rounding.
    const double zero[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
    double r_ext[3], r_paper[3];
    ceres::CostFunction* ext = StaticAccExtendedCost::Create(mean, sigma, f_n, omega_n);
    ceres::CostFunction* paper = StaticAccCost::Create(mean, sigma, f_n);
    const double* be[] = {acc, acc + 3, zero, zero, q};
    const double* bp[] = {acc, acc + 3, q};
    ext->Evaluate(be, r_ext, nullptr);
    paper->Evaluate(bp, r_paper, nullptr);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(r_ext[i], r_paper[i], 1e-9 * std::abs(r_paper[i]) + 1e-9);
    delete ext;
    delete paper;
  }
}

// Monte Carlo of the whitening: on noisy campaigns (nav and MEMS noise, no
// extended term) every motion link at the true parameters and attitudes
// has whitened residuals of unit variance, the velocity ones (which carry
// the gyros' tilt, correlated with the rotation link) included. 10 seeds x
// 9 turns per grade: 270 values per part, the RMS within 1 +- 0.13 (3
// sigma of an RMS of 270 normals). (A diagonal whitening also gives the
// marginal RMS 0.94-0.95 here: what it gets wrong is the correlation, so
// the tilt would count twice, in the rotation link and in the velocity
// link; the whitened velocity residual here is the one given the rotation.)
TEST(MotionLinkCostTest, WhitenedResidualsHaveUnitVarianceOnNoisyCampaigns) {
  for (const char* grade : {"nav", "mems"}) {
    double sum[2] = {0.0, 0.0};
    int n = 0;
    for (uint64_t seed = 1; seed <= 10; ++seed) {
      SimulatorOptions o = NoiseFreeShort(1.5, 300 + seed);
      o.preset = grade;
      o.noise.reset();  // the grade's noise
      o.turn_s = 10.0;
      const Case c = Make(o);
      const NoiseSpec& noise = *c.campaign.config.noise;
      for (const TurnMeasurement& turn : c.measurements.turns) {
        const PreintegratedMotion m = AtTruth(c, turn);
        const Mat6 w = MotionLinkSqrtInformation(noise.vrw_mps_sqrt_s(), noise.arw_rad_sqrt_s(), m.duration_s,
                                                 c.campaign.site.SpecificForce(), 0.0, 0.0);
        const Mat3<double> before = AttitudeBefore(c, turn);
        const Mat3<double> after =
            c.campaign.runs[0].truth.attitudes.at(c.measurements.statics[turn.static_after].id);
        Eigen::Matrix<double, 6, 1> link;
        link.head<3>() =
            LogSO3(ExpSO3<double>(-c.campaign.site.EarthRate() * m.duration_s) * before * m.body * after.transpose());
        link.tail<3>() = Predicted(c, m, turn, MotionVector::Zero());
        const Eigen::Matrix<double, 6, 1> r = w * link;
        sum[0] += r.head<3>().squaredNorm();
        sum[1] += r.tail<3>().squaredNorm();
        n += 3;
      }
    }
    const double rms_rot = std::sqrt(sum[0] / n), rms_vel = std::sqrt(sum[1] / n);
    std::printf("%s: whitened RMS over %d values: rotation links %.3f, velocity links %.3f\n", grade, n, rms_rot,
                rms_vel);
    EXPECT_NEAR(rms_rot, 1.0, 0.13) << grade;
    EXPECT_NEAR(rms_vel, 1.0, 0.13) << grade;
  }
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
