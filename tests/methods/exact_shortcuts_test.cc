// The faster routes of issue 18 give the same numbers as the plain
// formulas, bit for bit: A^-1 formed once for many readings
// (TriadCorrection), and stage 4's product with the sparse D(v).
#include <random>

#include <gtest/gtest.h>

#include "src/methods/closed_form.h"
#include "src/model/sensor_model.h"

namespace simucal {
namespace {

TriadParams<double> RandomTriad(std::mt19937_64* rng) {
  std::normal_distribution<double> n;
  TriadParams<double> p;
  for (int i = 0; i < 3; ++i) p.bias[i] = 1e-3 * n(*rng);
  for (int i = 0; i < 3; ++i) p.scale[i] = 1e-3 * n(*rng);
  for (int i = 0; i < 6; ++i) p.misalign[i] = 1e-3 * n(*rng);
  return p;
}

TEST(ExactShortcutsTest, TriadCorrectionIsTheFormula) {
  std::mt19937_64 rng(17);
  std::normal_distribution<double> n;
  for (int trial = 0; trial < 50; ++trial) {
    const TriadParams<double> p = RandomTriad(&rng);
    const TriadCorrection<double> c(p);
    for (int k = 0; k < 100; ++k) {
      const Vec3<double> y(n(rng), n(rng), 9.8 * n(rng));
      const double dt = 0.01 * (1.0 + 0.1 * n(rng));
      const Vec3<double> want_increment = SensorMatrix(p).inverse() * (y - p.bias * dt);
      const Vec3<double> want_reading = SensorMatrix(p).inverse() * (y - p.bias);
      for (int i = 0; i < 3; ++i) {
        ASSERT_EQ(c.Increment(y, dt)[i], want_increment[i]);
        ASSERT_EQ(CorrectIncrement(p, y, dt)[i], want_increment[i]);
        ASSERT_EQ(c.Reading(y)[i], want_reading[i]);
        ASSERT_EQ(Correct(p, y)[i], want_reading[i]);
      }
    }
  }
}

TEST(ExactShortcutsTest, SparseSensitivityProductIsTheProduct) {
  std::mt19937_64 rng(19);
  std::normal_distribution<double> n;
  Eigen::Matrix<double, 3, 9> dense = Eigen::Matrix<double, 3, 9>::Zero(), sparse = dense;
  for (int k = 0; k < 1000; ++k) {
    Mat3<double> m;
    for (int i = 0; i < 9; ++i) m(i / 3, i % 3) = n(rng);
    const Vec3<double> v = 1e-3 * Vec3<double>(n(rng), n(rng), n(rng));
    dense += m * GyroSensitivity(v);
    AddTimesGyroSensitivity(m, v, &sparse);
    for (int i = 0; i < 27; ++i) ASSERT_EQ(sparse(i / 9, i % 9), dense(i / 9, i % 9)) << k;
  }
}

}  // namespace
}  // namespace simucal
