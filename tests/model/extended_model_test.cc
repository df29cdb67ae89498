// The extended model (src/model/extended_model.h): its names, that zero is
// the paper's model, and that the inverse undoes the forward model on a
// smooth turn, instantiated with double and ceres::Jet.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include "src/model/earth.h"
#include "src/model/extended_model.h"
#include "src/model/frames.h"
#include "src/model/turn_profile.h"
#include "src/sim/random.h"

namespace simucal {
namespace {

Params RandomParams(NormalStream& rng, double size) {
  Params p;
  for (int i = 0; i < kNumParams; ++i) ParamRef(p, i) = size * rng.Normal();
  p.acc.misalign[kXY] = p.acc.misalign[kXZ] = p.acc.misalign[kYZ] = 0.0;
  return p;
}

// Every group on, MEMS-like magnitudes (imucal's g-sensitivity, 100 ug/g^2,
// 2 cm, 2 ms).
Extended AllTerms(NormalStream& rng) {
  Extended e;
  const double sigma[kNumExtGroups] = {1e-5, 1e-5, 0.02, 2e-3};
  for (ExtGroup g : kExtGroups) {
    for (int i = ExtGroupOffset(g); i < ExtGroupOffset(g) + ExtGroupSize(g); ++i) {
      e.At(i) = sigma[static_cast<int>(g)] * rng.Normal();
    }
  }
  e.modelled = kAllExtGroups;
  return e;
}

TEST(ExtendedParamsTest, NamesFollowTheContractAndTheFlatLayout) {
  const auto& t = ExtendedParamTable();
  EXPECT_STREQ(t[0].name, "gyro_gsens_xx");
  EXPECT_STREQ(t[1].name, "gyro_gsens_xy");  // gyro x, specific force y
  EXPECT_STREQ(t[5].name, "gyro_gsens_yz");
  EXPECT_STREQ(t[9].name, "acc_k2_x");
  EXPECT_STREQ(t[11].name, "acc_k2_z");
  EXPECT_STREQ(t[12].name, "acc_lever_x_m_x");
  EXPECT_STREQ(t[15].name, "acc_lever_y_m_x");  // accelerometer y, component x
  EXPECT_STREQ(t[20].name, "acc_lever_z_m_z");
  EXPECT_STREQ(t[21].name, "time_offset_s");
  Extended e;
  for (int i = 0; i < kNumExtParams; ++i) e.At(i) = i + 1.0;
  EXPECT_EQ(e.gyro_gsens(0, 1), 2.0);
  EXPECT_EQ(e.gyro_gsens(1, 2), 6.0);
  EXPECT_EQ(e.acc_k2[2], 12.0);
  EXPECT_EQ(e.acc_lever_m(1, 0), 16.0);
  EXPECT_EQ(e.time_offset_s, 22.0);
  for (ExtGroup g : kExtGroups) {
    for (int i = ExtGroupOffset(g); i < ExtGroupOffset(g) + ExtGroupSize(g); ++i) EXPECT_EQ(t[i].group, g);
  }
  double block[kNumExtParams];
  ExtendedToBlock(e, block);
  const Extended back = ExtendedFromBlock(block, kAllExtGroups);
  for (int i = 0; i < kNumExtParams; ++i) EXPECT_EQ(back.At(i), e.At(i));
}

TEST(ExtendedParamsTest, AGroupIsReadWholeOrNotAtAll) {
  std::string missing;
  const Extended none = ExtendedFromNames([](const char*) { return std::optional<double>(); }, &missing);
  EXPECT_FALSE(none.Any());
  EXPECT_TRUE(missing.empty());
  const Extended k2 = ExtendedFromNames(
      [](const char* name) {
        return std::string(name).rfind("acc_k2_", 0) == 0 ? std::optional<double>(3.0) : std::nullopt;
      },
      &missing);
  EXPECT_TRUE(missing.empty());
  EXPECT_EQ(k2.modelled, ExtGroupBit(ExtGroup::kAccK2));
  EXPECT_EQ(k2.acc_k2[1], 3.0);
  ExtendedFromNames(
      [](const char* name) { return std::string(name) == "gyro_gsens_xy" ? std::optional<double>(1.0) : std::nullopt; },
      &missing);
  EXPECT_EQ(missing, "gyro_gsens_xx");
}

// With every extended term zero the forward model is y = A x + b.
TEST(ExtendedModelTest, ZeroTermsAreThePapersModel) {
  NormalStream rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    const Params p = RandomParams(rng, 1e-3);
    Kinematics<double> x;
    x.omega_b = Vec3<double>(rng.Normal(), rng.Normal(), rng.Normal());
    x.alpha_b = Vec3<double>(rng.Normal(), rng.Normal(), rng.Normal());
    x.f_b = 9.8 * Vec3<double>(rng.Normal(), rng.Normal(), rng.Normal());
    const Extended zero;
    EXPECT_LT((MeasureAccExtended(p.acc, zero, x) - Measure(p.acc, x.f_b)).norm(), 1e-14 * x.f_b.norm());
    EXPECT_LT((MeasureGyroExtended(p.gyro, zero, x.omega_b, x.f_b) - Measure(p.gyro, x.omega_b)).norm(),
              1e-15 * x.omega_b.norm());
    // The inverse of a stretch: CorrectIncrement, to rounding.
    std::vector<double> dt = {0.01, 0.011, 0.009, 0.01};
    std::vector<Vec3<double>> dth, dv;
    for (double h : dt) {
      dth.push_back(Vec3<double>(rng.Normal(), rng.Normal(), rng.Normal()) * h);
      dv.push_back(Vec3<double>(rng.Normal(), rng.Normal(), rng.Normal()) * 9.8 * h);
    }
    std::vector<Vec3<double>> c(4), d(4);
    CorrectStretch(p, zero, 4, dt.data(), dth.data(), dv.data(), c.data(), d.data());
    for (int k = 0; k < 4; ++k) {
      EXPECT_LT((c[k] - CorrectIncrement(p.gyro, dth[k], dt[k])).norm(), 1e-15 * dth[k].norm() + 1e-300);
      EXPECT_LT((d[k] - CorrectIncrement(p.acc, dv[k], dt[k])).norm(), 1e-15 * dv[k].norm());
    }
  }
}

// The second-order scale's inverse: the root of the quadratic, per axis.
TEST(ExtendedModelTest, AccelerometerInverseUndoesTheForwardModelPerInstant) {
  NormalStream rng(4);
  for (int trial = 0; trial < 50; ++trial) {
    const Params p = RandomParams(rng, 1e-3);
    const Extended e = AllTerms(rng);
    Kinematics<double> x;
    x.omega_b = Vec3<double>(rng.Normal(), rng.Normal(), rng.Normal());
    x.alpha_b = Vec3<double>(rng.Normal(), rng.Normal(), rng.Normal());
    x.f_b = 9.8 * Vec3<double>(rng.Normal(), rng.Normal(), rng.Normal());
    const Vec3<double> y = MeasureAccExtended(p.acc, e, x);
    const Mat3<double> axes = AxisRows(p.acc.misalign);
    const Vec3<double> f = CorrectAccExtended(p.acc, axes, Mat3<double>(axes.inverse()), e, y, x.omega_b, x.alpha_b);
    EXPECT_LT((f - x.f_b).norm(), 1e-13 * x.f_b.norm());
  }
}

// A smooth turn (the table's profile) about a tilted axis, with rest
// before and after: the true kinematics at any instant.
struct SmoothTurn {
  Vec3<double> axis_n = Vec3<double>(0.3, 0.9, -0.2).normalized();
  double angle_rad = kPi;
  double start_s = 0.5, duration_s = 10.0;
  Mat3<double> l0 = ExpSO3<double>(Vec3<double>(0.2, -0.4, 0.7));
  Vec3<double> f_n = Vec3<double>(0.0, 9.81, 0.0);

  Kinematics<double> At(double t) const {
    const double tau = std::clamp((t - start_s) / duration_s, 0.0, 1.0);
    const double rate = TurnProfileRate(angle_rad, duration_s, tau);
    const double acc = TurnProfileAcceleration(angle_rad, duration_s, tau);
    const Mat3<double> lt = (RotationAbout<double>(axis_n, TurnProfileAngle(angle_rad, tau)) * l0).transpose();
    Kinematics<double> x;  // Earth rate left out: the model does not care
    x.omega_b = lt * axis_n * rate;
    x.alpha_b = lt * axis_n * acc;
    x.f_b = lt * f_n;
    return x;
  }

  // Integral of reading(At(t)) over (a, b]: Gauss-Legendre on 8 panels.
  template <typename F>
  Vec3<double> Integrate(double a, double b, const F& reading) const {
    Vec3<double> sum = Vec3<double>::Zero();
    const int panels = 8;
    const double h = (b - a) / panels;
    for (int j = 0; j < panels; ++j) {
      for (int q = 0; q < GaussLegendre5::kPoints; ++q) {
        const double t = a + (j + 0.5) * h + 0.5 * h * GaussLegendre5::kNodes[q];
        sum += reading(At(t)) * (0.5 * h * GaussLegendre5::kWeights[q]);
      }
    }
    return sum;
  }
};

struct Samples {
  std::vector<double> dt;
  std::vector<Vec3<double>> dtheta, dv;            // readings
  std::vector<Vec3<double>> true_dtheta, true_dv;  // true integrals
};

Samples SampleTurn(const SmoothTurn& turn, const Params& p, const Extended& e, double rate_hz) {
  Samples s;
  const int n = static_cast<int>(std::llround((turn.start_s * 2 + turn.duration_s) * rate_hz));
  for (int k = 1; k <= n; ++k) {
    const double ta = (k - 1) / rate_hz, tb = k / rate_hz;
    s.dt.push_back(tb - ta);
    s.dtheta.push_back(turn.Integrate(GyroTime(ta, e), GyroTime(tb, e), [&](const Kinematics<double>& x) {
      return MeasureGyroExtended(p.gyro, e, x.omega_b, x.f_b);
    }));
    s.dv.push_back(turn.Integrate(ta, tb, [&](const Kinematics<double>& x) { return MeasureAccExtended(p.acc, e, x); }));
    s.true_dtheta.push_back(turn.Integrate(ta, tb, [](const Kinematics<double>& x) { return x.omega_b; }));
    s.true_dv.push_back(turn.Integrate(ta, tb, [](const Kinematics<double>& x) { return x.f_b; }));
  }
  return s;
}

// The inverse's approximations (a sample's mean square for the mean of the
// square, angular acceleration from differences of rates, the cubic of the
// time shift) against the exact integrals of a 10 s half turn at 100 Hz,
// peak rate 0.63 rad/s, every term on. The worst samples are at the turn's
// ends, where the profile's third derivative jumps (the angular
// acceleration has a kink): there the differences of rates (size effect)
// and the cubic through the knots (time shift) are second order in dt, not
// fourth (measured at 50, 100, 200 Hz: 7.8e-8, 2.0e-8, 4.9e-9 m/s and
// 1.7e-9, 4.4e-10, 1.2e-10 rad). Measured at 100 Hz: 4.4e-10 rad and 2.0e-8
// m/s at worst, against a nav unit's noise of 1.5e-7 rad and 1.7e-5 m/s per
// 0.01 s sample: the bound is 1 % of it.
TEST(ExtendedModelTest, StretchInverseRecoversTheTrueIncrementsOfASmoothTurn) {
  NormalStream rng(5);
  const SmoothTurn turn;
  const Params p = RandomParams(rng, 3e-4);
  const Extended e = AllTerms(rng);
  const Samples s = SampleTurn(turn, p, e, 100.0);
  const int n = static_cast<int>(s.dt.size());
  std::vector<Vec3<double>> c(n), d(n);
  CorrectStretch(p, e, n, s.dt.data(), s.dtheta.data(), s.dv.data(), c.data(), d.data());
  double worst_gyro = 0.0, worst_acc = 0.0, worst_gyro_raw = 0.0;
  for (int k = 0; k < n; ++k) {
    worst_gyro = std::max(worst_gyro, (c[k] - s.true_dtheta[k]).norm());
    worst_acc = std::max(worst_acc, (d[k] - s.true_dv[k]).norm());
    worst_gyro_raw = std::max(worst_gyro_raw, (s.dtheta[k] - s.true_dtheta[k]).norm());
  }
  std::printf("worst per-sample error: gyro %.2e rad, acc %.2e m/s (uncorrected gyro %.2e rad)\n", worst_gyro,
              worst_acc, worst_gyro_raw);
  EXPECT_LT(worst_gyro, 1.5e-9);
  EXPECT_LT(worst_acc, 1.7e-7);
  EXPECT_GT(worst_gyro_raw, 1e3 * worst_gyro);  // the terms are there to be undone
}

// The time shift alone: exact at tau = 0; otherwise the cubic's error,
// fourth order in dt where the profile is smooth (halving dt divides it by
// about 16), second order within a few samples of the turn's ends, where
// the profile's third derivative jumps (by about 4): at 100 Hz and 3.7 ms
// 2.6e-9 rad, below 3 % of a nav unit's noise per sample (1.5e-7 rad). The
// shifted increments telescope (differences of one interpolated cumulative
// angle), so that error moves rotation between neighbouring samples and
// never accumulates: over the whole stretch, at rest at both ends, they sum
// to the true total.
TEST(ExtendedModelTest, TimeShiftIsExactAtZeroAndFourthOrderWhereSmooth) {
  const SmoothTurn turn;
  Params p;
  double smooth[2] = {0.0, 0.0}, ends[2] = {0.0, 0.0};
  for (int r = 0; r < 2; ++r) {
    const double rate_hz = r == 0 ? 50.0 : 100.0;
    Extended e;
    e.time_offset_s = 3.7e-3;
    e.modelled = ExtGroupBit(ExtGroup::kTimeOffset);
    const Samples s = SampleTurn(turn, p, e, rate_hz);
    const int n = static_cast<int>(s.dt.size());
    Vec3<double> total = Vec3<double>::Zero(), true_total = Vec3<double>::Zero();
    for (int k = 0; k < n; ++k) {
      EXPECT_EQ(TimeShiftedGyroIncrement(n, s.dt.data(), s.dtheta.data(), k, 0.0), s.dtheta[k]);
      total += TimeShiftedGyroIncrement(n, s.dt.data(), s.dtheta.data(), k, e.time_offset_s);
      true_total += s.true_dtheta[k];
      const Vec3<double> shifted = TimeShiftedGyroIncrement(n, s.dt.data(), s.dtheta.data(), k, e.time_offset_s);
      const double err = (shifted - s.true_dtheta[k]).norm();
      // The cubic of sample k uses the knots within two samples of it.
      const double t = (k + 0.5) / rate_hz;
      const bool near_end = std::min(std::abs(t - turn.start_s), std::abs(t - turn.start_s - turn.duration_s)) <
                            3.0 / rate_hz;
      double& worst = near_end ? ends[r] : smooth[r];
      worst = std::max(worst, err);
    }
    EXPECT_LT((total - true_total).norm(), 1e-12 * true_total.norm());
  }
  std::printf("time shift error: smooth %.2e rad at 50 Hz, %.2e at 100 Hz (ratio %.1f); at the ends %.2e, %.2e "
              "(ratio %.1f)\n",
              smooth[0], smooth[1], smooth[0] / smooth[1], ends[0], ends[1], ends[0] / ends[1]);
  EXPECT_GT(smooth[0] / smooth[1], 10.0);
  EXPECT_GT(ends[0] / ends[1], 3.0);
  EXPECT_LT(std::max(smooth[1], ends[1]), 4.5e-9);
}

// The Jet instantiation gives the double's values and, for its derivatives,
// what central differences of the double version give.
TEST(ExtendedModelTest, JetStretchMatchesDoubleAndNumericDerivatives) {
  using J = ceres::Jet<double, 4>;
  NormalStream rng(6);
  const SmoothTurn turn;
  const Params p = RandomParams(rng, 3e-4);
  const Extended e = AllTerms(rng);
  const Samples s = SampleTurn(turn, p, e, 50.0);
  const int n = static_cast<int>(s.dt.size());
  // Derivatives with respect to G_xy, k2_y, r_z (x component) and tau.
  const int which[4] = {1, 10, 18, 21};
  ImuParams<J> pj;
  pj.acc = p.acc.Cast<J>();
  pj.gyro = p.gyro.Cast<J>();
  ExtendedParams<J> ej = e.Cast<J>();
  for (int i = 0; i < 4; ++i) ej.At(which[i]).v[i] = 1.0;
  std::vector<Vec3<J>> cj(n), dj(n);
  CorrectStretch(pj, ej, n, s.dt.data(), s.dtheta.data(), s.dv.data(), cj.data(), dj.data());
  std::vector<Vec3<double>> c(n), d(n), cp(n), dp(n), cm(n), dm(n);
  CorrectStretch(p, e, n, s.dt.data(), s.dtheta.data(), s.dv.data(), c.data(), d.data());
  // The values to rounding (Eigen vectorises double and Jet products
  // differently): relative to the size of each sample's reading.
  for (int k = 0; k < n; ++k) {
    for (int r = 0; r < 3; ++r) {
      EXPECT_NEAR(cj[k][r].a, c[k][r], 1e-14 * s.dtheta[k].norm());
      EXPECT_NEAR(dj[k][r].a, d[k][r], 1e-14 * s.dv[k].norm());
    }
  }
  const double steps[4] = {1e-7, 1e-7, 1e-5, 1e-6};
  for (int i = 0; i < 4; ++i) {
    Extended plus = e, minus = e;
    plus.At(which[i]) += steps[i];
    minus.At(which[i]) -= steps[i];
    CorrectStretch(p, plus, n, s.dt.data(), s.dtheta.data(), s.dv.data(), cp.data(), dp.data());
    CorrectStretch(p, minus, n, s.dt.data(), s.dtheta.data(), s.dv.data(), cm.data(), dm.data());
    double scale = 0.0, err = 0.0;
    for (int k = 0; k < n; ++k) {
      for (int r = 0; r < 3; ++r) {
        const double num_c = (cp[k][r] - cm[k][r]) / (2 * steps[i]), num_d = (dp[k][r] - dm[k][r]) / (2 * steps[i]);
        scale = std::max({scale, std::abs(cj[k][r].v[i]), std::abs(dj[k][r].v[i])});
        err = std::max({err, std::abs(num_c - cj[k][r].v[i]), std::abs(num_d - dj[k][r].v[i])});
      }
    }
    EXPECT_GT(scale, 0.0) << ExtendedParamTable()[which[i]].name;
    EXPECT_LT(err, 1e-6 * scale) << ExtendedParamTable()[which[i]].name;
  }
}

}  // namespace
}  // namespace simucal
