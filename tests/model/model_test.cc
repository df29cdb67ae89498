// The shared model: Earth, frames, the 21-parameter sensor model, its
// inverse and composition, instantiated with double and ceres::Jet.
#include <cmath>
#include <cstring>
#include <random>

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include "src/model/earth.h"
#include "src/model/frames.h"
#include "src/model/params.h"
#include "src/sim/random.h"
#include "src/model/sensor_model.h"

namespace simucal {
namespace {

// Random parameters of a given size per group (SI).
Params RandomParams(NormalStream& rng, double bias, double scale, double angle) {
  Params p;
  for (int i = 0; i < kNumParams; ++i) {
    const ParamInfo& info = ParamTable()[i];
    const double sigma = info.field == Field::kBias ? bias : info.field == Field::kScale ? scale : angle;
    ParamRef(p, i) = sigma * rng.Normal();
  }
  // The accelerometer triad defines b: its xy, xz, yz are zero.
  p.acc.misalign[kXY] = p.acc.misalign[kXZ] = p.acc.misalign[kYZ] = 0.0;
  return p;
}

TEST(EarthTest, NormalGravityMatchesWgs84AtEquatorAndPole) {
  // WGS-84 normal gravity: gamma_e = 9.7803253359, gamma_p = 9.8321849378.
  EXPECT_NEAR(NormalGravity(0.0, 0.0), 9.7803253359, 1e-10);
  EXPECT_NEAR(NormalGravity(kPi / 2, 0.0), 9.8321849378, 1e-9);
  EXPECT_NEAR(NormalGravity(-kPi / 2, 0.0), 9.8321849378, 1e-9);
  // Free-air term: -3.086e-6 per metre.
  EXPECT_NEAR(NormalGravity(0.3, 1000.0) - NormalGravity(0.3, 0.0), -3.086e-3, 1e-15);
}

// A given g is refused when no site at that latitude and height has it:
// beyond 500 mGal of normal gravity (free-air anomalies stay within a few
// hundred), and for height 0 (maybe left out) down to normal gravity 3000 m up.
TEST(EarthTest, ImplausibleGravityAllowsAnomaliesAndRefusesTypedConstants) {
  const double lat = 56.84 * kDegToRad, h = 270.0;
  const double normal = NormalGravity(lat, h);  // 9.81579 m/s^2
  EXPECT_EQ(ImplausibleGravity(normal, lat, h), "");
  // 499 mGal either way is an anomaly a site could have; 501 is not.
  EXPECT_EQ(ImplausibleGravity(normal + 499e-5, lat, h), "");
  EXPECT_EQ(ImplausibleGravity(normal - 499e-5, lat, h), "");
  EXPECT_NE(ImplausibleGravity(normal + 501e-5, lat, h), "");
  EXPECT_NE(ImplausibleGravity(normal - 501e-5, lat, h), "");
  // The constants labs type for the local g: 579 and 914 mGal below it here.
  EXPECT_EQ(ImplausibleGravity(9.81, lat, h).rfind("9.81 m/s^2 is 579 mGal below the WGS-84 normal gravity at "
                                                   "latitude 56.8400 deg and height 270 m (9.81579 m/s^2)", 0), 0u);
  EXPECT_NE(ImplausibleGravity(kStandardGravityMps2, lat, h), "");
  // A latitude typed in radians (0.992 for 56.84 deg) puts the site near the
  // equator, 3628 mGal below this g.
  EXPECT_NE(ImplausibleGravity(normal, 0.992 * kDegToRad, h), "");
  // Mexico City (19.43 deg, 2240 m): its g, about normal gravity there
  // (9.77913), passes with the height given and with height 0 (left out),
  // 684 mGal below normal gravity at sea level but above it 3000 m up less
  // 500 mGal; it is refused with a wrong height of 22400 m.
  const double mexico = 19.43 * kDegToRad;
  const double g_mexico = NormalGravity(mexico, 2240.0);
  EXPECT_EQ(ImplausibleGravity(g_mexico, mexico, 2240.0), "");
  EXPECT_EQ(ImplausibleGravity(g_mexico, mexico, 0.0), "");
  EXPECT_NE(ImplausibleGravity(g_mexico, mexico, 22400.0), "");
  // Height 0 widens the window downwards only.
  EXPECT_EQ(ImplausibleGravity(NormalGravity(mexico, 3000.0) - 499e-5, mexico, 0.0), "");
  EXPECT_NE(ImplausibleGravity(NormalGravity(mexico, 3000.0) - 501e-5, mexico, 0.0), "");
  EXPECT_NE(ImplausibleGravity(NormalGravity(mexico, 0.0) + 501e-5, mexico, 0.0), "");
  // No latitude (NaN): the window of every site, from the equator 3000 m up
  // less 500 mGal to the poles at sea level plus 500 mGal.
  const double unknown = std::nan("");
  const double lowest = NormalGravity(0.0, kMaxUnstatedHeightM) - kMaxGravityAnomalyMps2;  // 9.76607
  const double highest = NormalGravity(0.5 * kPi, 0.0) + kMaxGravityAnomalyMps2;         // 9.83685
  EXPECT_EQ(ImplausibleGravity(lowest + 1e-5, unknown, 0.0), "");
  EXPECT_EQ(ImplausibleGravity(highest - 1e-5, unknown, 0.0), "");
  EXPECT_NE(ImplausibleGravity(lowest - 1e-5, unknown, 0.0), "");
  EXPECT_NE(ImplausibleGravity(highest + 1e-5, unknown, 0.0), "");
  // 9.81 passes (some site has it); 9.7, 1 (g) and 32.17 (ft/s^2) do not.
  EXPECT_EQ(ImplausibleGravity(9.81, unknown, 0.0), "");
  EXPECT_EQ(ImplausibleGravity(9.7, unknown, 0.0).rfind("9.7 m/s^2 is a g no site on the Earth's surface has", 0), 0u);
  EXPECT_NE(ImplausibleGravity(1.0, unknown, 0.0), "");
  EXPECT_NE(ImplausibleGravity(32.17, unknown, 0.0), "");
}

TEST(EarthTest, EarthRateIsNorthAndUp) {
  const double lat = 56.84 * kDegToRad;
  const Vec3<double> w = EarthRateN(lat);
  EXPECT_NEAR(w.norm(), 7.292115e-5, 1e-18);
  EXPECT_NEAR(w[0], 7.292115e-5 * std::cos(lat), 1e-18);
  EXPECT_NEAR(w[1], 7.292115e-5 * std::sin(lat), 1e-18);
  EXPECT_EQ(w[2], 0.0);
}

TEST(FramesTest, AttitudeFromUpNorthIsOrthonormalRightHandedWithUpInRow2) {
  NormalStream rng(11);
  for (int trial = 0; trial < 200; ++trial) {
    const Vec3<double> up(rng.Normal(), rng.Normal(), rng.Normal());
    Vec3<double> north = up.unitOrthogonal() * 3.0 + up * 0.01 * rng.Normal();
    const Mat3<double> l = AttitudeFromUpNorth(up, north);
    EXPECT_LT((l * l.transpose() - Mat3<double>::Identity()).norm(), 1e-14);
    EXPECT_NEAR(l.determinant(), 1.0, 1e-14);
    EXPECT_LT((l.row(1).transpose() - up.normalized()).norm(), 1e-15);
    // v_n = L v_b: geographic up in b maps to (0, 1, 0).
    EXPECT_LT((l * up.normalized() - Vec3<double>(0, 1, 0)).norm(), 1e-14);
    // North keeps its direction apart from the Gram-Schmidt correction.
    EXPECT_GT(l.row(0).dot(north.normalized()), 0.999);
  }
}

TEST(FramesTest, PlanConventionNorthTimesUpIsEast) {
  // x' up, north along y': east = north x up = y x x = -z.
  const Mat3<double> l = AttitudeFromUpNorth<double>(Vec3<double>(1, 0, 0), Vec3<double>(0, 1, 0));
  EXPECT_LT((l.row(2).transpose() - Vec3<double>(0, 0, -1)).norm(), 1e-15);
}

TEST(FramesTest, ExpLogRoundTripIncludingNearPi) {
  NormalStream rng(5);
  for (double angle : {1e-12, 1e-6, 0.1, 1.0, 3.0, kPi - 1e-9, kPi}) {
    for (int trial = 0; trial < 20; ++trial) {
      const Vec3<double> axis = Vec3<double>(rng.Normal(), rng.Normal(), rng.Normal()).normalized();
      const Mat3<double> r = ExpSO3<double>(axis * angle);
      EXPECT_LT((r * r.transpose() - Mat3<double>::Identity()).norm(), 1e-14);
      const Mat3<double> back = ExpSO3<double>(LogSO3(r));
      EXPECT_LT((back - r).norm(), 1e-9) << "angle " << angle;
    }
  }
}

TEST(SensorModelTest, ForwardThenInverseReturnsTheInput) {
  NormalStream rng(42);
  for (int trial = 0; trial < 100; ++trial) {
    // Magnitudes far beyond a MEMS unit's, so the test is not trivially linear.
    const Params p = RandomParams(rng, 0.5, 0.05, 0.05);
    const Vec3<double> f(rng.Normal() * 9.8, rng.Normal() * 9.8, rng.Normal() * 9.8);
    const Vec3<double> w(rng.Normal(), rng.Normal(), rng.Normal());
    EXPECT_LT((Correct(p.acc, Measure(p.acc, f)) - f).norm(), 1e-12 * 9.8);
    EXPECT_LT((Correct(p.gyro, Measure(p.gyro, w)) - w).norm(), 1e-12);
    const double dt = 0.01;
    EXPECT_LT((CorrectIncrement(p.gyro, MeasureIncrement(p.gyro, Vec3<double>(w * dt), dt), dt) -
               w * dt).norm(), 1e-14);
  }
}

TEST(SensorModelTest, ModelRowsAreUnitVectorsScaledByOnePlusK) {
  NormalStream rng(3);
  const Params p = RandomParams(rng, 1e-3, 1e-2, 0.1);
  const Mat3<double> a = SensorMatrix(p.gyro);
  for (int r = 0; r < 3; ++r) EXPECT_NEAR(a.row(r).norm(), 1.0 + p.gyro.scale[r], 1e-15);
  // Angle convention: gam_xy > 0 tilts the x gyro toward +y.
  Triad t;
  t.misalign[kXY] = 0.01;
  EXPECT_NEAR(SensorMatrix(t)(0, 1), std::sin(0.01), 1e-16);
  EXPECT_GT(Measure(t, Vec3<double>(0, 1, 0))[0], 0.0);
}

TEST(SensorModelTest, FromMatrixInvertsSensorMatrix) {
  NormalStream rng(7);
  for (int trial = 0; trial < 100; ++trial) {
    const Params p = RandomParams(rng, 0.1, 0.05, 0.2);
    for (const Triad* t : {&p.acc, &p.gyro}) {
      const Triad back = FromMatrix<double>(SensorMatrix(*t), t->bias);
      EXPECT_LT((back.scale - t->scale).norm(), 1e-14);
      EXPECT_LT((back.misalign - t->misalign).norm(), 1e-14);
      EXPECT_EQ(back.bias, t->bias);
    }
  }
}

TEST(SensorModelTest, CompositionEqualsApplyingBothModels) {
  // y = A1 x1 + b1 with x1 = A2 x + b2 (the residual model of corrected data).
  NormalStream rng(9);
  for (int trial = 0; trial < 100; ++trial) {
    const Params first = RandomParams(rng, 0.05, 5e-3, 5e-3);
    const Params second = RandomParams(rng, 0.01, 1e-3, 1e-3);
    ASSERT_GT(first.gyro.misalign.cwiseAbs().minCoeff(), 0.0);
    const Params both = Compose(first, second);
    const Vec3<double> x(rng.Normal(), rng.Normal(), rng.Normal());
    EXPECT_LT((Measure(both.gyro, x) - Measure(first.gyro, Measure(second.gyro, x))).norm(), 1e-12);
    EXPECT_LT((Measure(both.acc, x) - Measure(first.acc, Measure(second.acc, x))).norm(), 1e-12);
    // Lower-triangular accelerometer matrices stay lower-triangular.
    EXPECT_NEAR(both.acc.misalign[kXY], 0.0, 1e-15);
    EXPECT_NEAR(both.acc.misalign[kXZ], 0.0, 1e-15);
    EXPECT_NEAR(both.acc.misalign[kYZ], 0.0, 1e-15);
  }
  // Per axis without angles: k = (1 + k1)(1 + k2) - 1, b = b1 + (1 + k1) b2.
  Triad a, b;
  a.scale << 1e-3, 2e-3, -1e-3;
  a.bias << 0.1, 0.2, 0.3;
  b.scale << 5e-4, -5e-4, 1e-4;
  b.bias << 0.01, -0.02, 0.03;
  const Triad ab = Compose(a, b);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(ab.scale[i], (1 + a.scale[i]) * (1 + b.scale[i]) - 1, 1e-15);
    EXPECT_NEAR(ab.bias[i], a.bias[i] + (1 + a.scale[i]) * b.bias[i], 1e-15);
  }
}

TEST(SensorModelTest, NonLinearRowsReduceToFirstOrderForSmallAngles) {
  // e_p = E_p + sum_q a_pq E_q + O(a^2): the remainder shrinks as the square.
  NormalStream rng(13);
  Eigen::Matrix<double, 6, 1> dir;
  for (int i = 0; i < 6; ++i) dir[i] = rng.Normal();
  for (double eps : {1e-2, 1e-3, 1e-4, 1e-5}) {
    const Eigen::Matrix<double, 6, 1> a = dir * eps;
    Mat3<double> first;
    first << 1, a[kXY], a[kXZ], a[kYX], 1, a[kYZ], a[kZX], a[kZY], 1;
    const double rest = (AxisRows(a) - first).cwiseAbs().maxCoeff();
    EXPECT_LT(rest, 2.0 * dir.squaredNorm() * eps * eps) << eps;
  }
}

TEST(SensorModelTest, JetInstantiationMatchesDoubleAndNumericDerivative) {
  using J = ceres::Jet<double, 12>;
  NormalStream rng(17);
  const Params p = RandomParams(rng, 1e-3, 1e-3, 1e-3);
  double block[kGyroBlockSize];
  TriadToBlock<Sensor::kGyro>(p.gyro, block);
  J jblock[kGyroBlockSize];
  for (int i = 0; i < kGyroBlockSize; ++i) jblock[i] = J(block[i], i);
  const Vec3<double> w(0.3, -0.2, 0.9);
  const Vec3<J> y = Measure(TriadFromBlock<Sensor::kGyro>(jblock), Vec3<J>(w.cast<J>()));
  const Vec3<double> y0 = Measure(TriadFromBlock<Sensor::kGyro>(block), w);
  for (int r = 0; r < 3; ++r) {
    EXPECT_NEAR(y[r].a, y0[r], 1e-15);
    for (int i = 0; i < kGyroBlockSize; ++i) {
      double plus[kGyroBlockSize], minus[kGyroBlockSize];
      std::copy(block, block + kGyroBlockSize, plus);
      std::copy(block, block + kGyroBlockSize, minus);
      const double h = 1e-6;
      plus[i] += h;
      minus[i] -= h;
      const double numeric =
          (Measure(TriadFromBlock<Sensor::kGyro>(plus), w)[r] - Measure(TriadFromBlock<Sensor::kGyro>(minus), w)[r]) / (2 * h);
      EXPECT_NEAR(y[r].v[i], numeric, 1e-8) << "row " << r << " param " << i;
    }
  }
  // Exp with Jets at exactly zero takes the Taylor branch: finite derivatives.
  const Vec3<J> zero(J(0.0, 0), J(0.0, 1), J(0.0, 2));
  const Mat3<J> r = ExpSO3(zero);
  EXPECT_TRUE(std::isfinite(r(0, 1).v[2]));
  EXPECT_NEAR(r(0, 1).v[2], -1.0, 1e-15);  // d/dphi_z of [phi x](0, 1) = -phi_z
}

TEST(ParamsTest, BlocksHoldTheParametersInTableOrderAndRoundTrip) {
  NormalStream rng(19);
  const Params p = RandomParams(rng, 1.0, 1.0, 1.0);
  // The accelerometer block then the gyro block is ParamTable() order: the
  // covariance reads its 21 columns in that order (problems/joint_problem.cc).
  double block[kNumParams];
  TriadToBlock<Sensor::kAcc>(p.acc, block);
  TriadToBlock<Sensor::kGyro>(p.gyro, block + kAccBlockSize);
  for (int i = 0; i < kNumParams; ++i) EXPECT_EQ(block[i], ParamValue(p, i)) << ParamTable()[i].name;
  // The contract's names, in its order.
  const char* const contract[kNumParams] = {
      "acc_bias_x",       "acc_bias_y",       "acc_bias_z",       "acc_scale_x",      "acc_scale_y",
      "acc_scale_z",      "acc_misalign_yx",  "acc_misalign_zx",  "acc_misalign_zy",  "gyro_bias_x",
      "gyro_bias_y",      "gyro_bias_z",      "gyro_scale_x",     "gyro_scale_y",     "gyro_scale_z",
      "gyro_misalign_xy", "gyro_misalign_xz", "gyro_misalign_yx", "gyro_misalign_yz", "gyro_misalign_zx",
      "gyro_misalign_zy"};
  for (int i = 0; i < kNumParams; ++i) EXPECT_STREQ(ParamTable()[i].name, contract[i]);
  const Triad a = TriadFromBlock<Sensor::kAcc>(block), g = TriadFromBlock<Sensor::kGyro>(block + kAccBlockSize);
  EXPECT_EQ(a.bias, p.acc.bias);
  EXPECT_EQ(a.scale, p.acc.scale);
  EXPECT_EQ(a.misalign, p.acc.misalign);  // xy, xz, yz zero on both sides
  EXPECT_EQ(g.misalign, p.gyro.misalign);
  // Split into bias and scale-and-misalignment blocks: the same numbers.
  double bias[kBiasBlockSize], scale_misalign[kGyroScaleMisalignSize];
  TriadToBlocks<Sensor::kGyro>(p.gyro, bias, scale_misalign);
  EXPECT_EQ(TriadFromBlocks<Sensor::kGyro>(bias, scale_misalign).misalign, p.gyro.misalign);
  for (int i = 0; i < kGyroScaleMisalignSize; ++i) EXPECT_EQ(scale_misalign[i], block[kAccBlockSize + 3 + i]);
}

// ExpSO3<double> writes RodriguesExpSO3's operations out: the same bits for
// every input, angles from 1e-12 to 3 rad (both branches), components
// +0, -0, subnormal or of mixed magnitudes.
TEST(FramesTest, ExpSO3IsRodriguesBitForBit) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_int_distribution<int> kind(0, 7);
  const auto component = [&](double scale) {
    switch (kind(rng)) {
      case 0: return 0.0;
      case 1: return -0.0;
      case 2: return 4e-320 * u(rng);  // subnormal
      default: return scale * u(rng);
    }
  };
  int mismatches = 0;
  for (int n = 0; n < 200000; ++n) {
    const double scale = std::pow(10.0, -12.0 + 12.5 * (n % 101) / 100.0);
    const Vec3<double> phi(component(scale), component(scale * (n % 3 == 0 ? 1e-3 : 1.0)), component(scale));
    const Mat3<double> fast = ExpSO3<double>(phi);
    const Mat3<double> reference = RodriguesExpSO3<double>(phi);
    if (std::memcmp(fast.data(), reference.data(), sizeof(double) * 9) != 0 && ++mismatches <= 3) {
      ADD_FAILURE() << "phi " << phi.transpose() << "\n" << fast << "\n" << reference;
    }
  }
  EXPECT_EQ(mismatches, 0);
  for (const Vec3<double>& phi : {Vec3<double>(0.0, 0.0, 0.0), Vec3<double>(-0.0, -0.0, -0.0),
                                  Vec3<double>(0.0, -0.0, 1e-9), Vec3<double>(3.0, 0.0, -0.0)}) {
    const Mat3<double> fast = ExpSO3<double>(phi), reference = RodriguesExpSO3<double>(phi);
    EXPECT_EQ(std::memcmp(fast.data(), reference.data(), sizeof(double) * 9), 0) << phi.transpose();
  }
}

// ExpAndRightJacobianSO3 gives ExpSO3<double> and RightJacobianSO3<double>
// bit for bit, on both sides of both branches (1e-16 and 1e-12 in theta^2)
// and with signed zeros.
TEST(FramesTest, ExpAndRightJacobianAreTheTwoBitForBit) {
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_int_distribution<int> kind(0, 7);
  int mismatches = 0;
  for (int n = 0; n < 200000; ++n) {
    const double scale = std::pow(10.0, -10.0 + 10.5 * (n % 101) / 100.0);
    Vec3<double> phi;
    for (int j = 0; j < 3; ++j) {
      const int k = kind(rng);
      phi[j] = k == 0 ? 0.0 : k == 1 ? -0.0 : scale * u(rng);
    }
    Mat3<double> e, jr;
    ExpAndRightJacobianSO3(phi, &e, &jr);
    const Mat3<double> e_ref = ExpSO3<double>(phi), jr_ref = RightJacobianSO3<double>(phi);
    const bool same = std::memcmp(e.data(), e_ref.data(), sizeof(double) * 9) == 0 &&
                      std::memcmp(jr.data(), jr_ref.data(), sizeof(double) * 9) == 0;
    if (!same && ++mismatches <= 3) ADD_FAILURE() << "phi " << phi.transpose() << "\n" << jr << "\n" << jr_ref;
  }
  EXPECT_EQ(mismatches, 0);
}

// ExpSO3Small (a sample's increment, |phi| <= 0.02 rad) is ExpSO3 to
// rounding: 1e-16 on the entries of a rotation; above 0.02 rad it is ExpSO3.
TEST(FramesTest, ExpSO3SmallIsExpSO3ToRounding) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int n = 0; n < 2000; ++n) {
    const Vec3<double> dir = Vec3<double>(u(rng), u(rng), u(rng)).normalized();
    const double angle = 0.0201 * std::abs(u(rng)) * (n % 4 == 0 ? 1e-6 : 1.0);
    const Vec3<double> phi = dir * angle;
    EXPECT_LT((ExpSO3Small(phi) - ExpSO3<double>(phi)).cwiseAbs().maxCoeff(), 4e-16) << angle;
  }
  const Vec3<double> big(0.03, -0.01, 0.02);
  EXPECT_EQ(ExpSO3Small(big), ExpSO3<double>(big));
}
}  // namespace
}  // namespace simucal
