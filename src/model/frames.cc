#include "src/model/frames.h"

#include <algorithm>

#include <Eigen/SVD>

namespace simucal {

Vec3<double> LogSO3(const Mat3<double>& r) {
  // w = 2 sin(theta) a; theta by atan2, accurate at every angle.
  const Vec3<double> w(r(2, 1) - r(1, 2), r(0, 2) - r(2, 0), r(1, 0) - r(0, 1));
  const double c = 0.5 * (r.trace() - 1.0);
  const double theta = std::atan2(0.5 * w.norm(), c);
  if (theta < 1e-8) return 0.5 * w;
  if (theta < 3.0) return (theta / (2.0 * std::sin(theta))) * w;
  // Near pi the antisymmetric part vanishes: the axis comes from the
  // symmetric part, (R + R^T)/2 - cos(theta) I = (1 - cos(theta)) a a^T.
  const Mat3<double> s = 0.5 * (r + r.transpose()) - c * Mat3<double>::Identity();
  int k = 0;
  s.diagonal().maxCoeff(&k);
  Vec3<double> axis = s.col(k).normalized();
  if (axis.dot(w) < 0.0) axis = -axis;
  return theta * axis;
}

double AngleBetween(const Mat3<double>& l1, const Mat3<double>& l2) {
  return LogSO3(l2 * l1.transpose()).norm();
}

Mat3<double> Orthonormalize(const Mat3<double>& r) {
  Eigen::JacobiSVD<Mat3<double>> svd(r, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3<double> q = svd.matrixU() * svd.matrixV().transpose();
  if (q.determinant() < 0.0) {
    Mat3<double> u = svd.matrixU();
    u.col(2) *= -1.0;
    q = u * svd.matrixV().transpose();
  }
  return q;
}

}  // namespace simucal
