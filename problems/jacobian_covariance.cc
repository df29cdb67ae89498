#include "problems/jacobian_covariance.h"

#include <algorithm>

#include <Eigen/SVD>

namespace simucal {

JacobianCovariance CovarianceOfJacobian(Eigen::MatrixXd j) {
  const Eigen::VectorXd scale = j.colwise().norm();
  Eigen::VectorXd inv_scale = Eigen::VectorXd::Zero(scale.size());
  for (int c = 0; c < scale.size(); ++c) {
    if (scale[c] > 0.0) {
      j.col(c) /= scale[c];
      inv_scale[c] = 1.0 / scale[c];
    }
  }
  Eigen::BDCSVD<Eigen::MatrixXd> svd(j, Eigen::ComputeThinV);
  const Eigen::VectorXd& s = svd.singularValues();
  const double limit = kSingularValueFloor * (s.size() ? s[0] : 0.0);
  const Eigen::MatrixXd& v = svd.matrixV();
  const int n = static_cast<int>(j.cols());
  JacobianCovariance out;
  out.deficient.assign(n, false);
  Eigen::VectorXd inv_s2 = Eigen::VectorXd::Zero(n);
  for (int k = 0; k < n; ++k) {
    if (k < s.size() && s[k] > limit) inv_s2[k] = 1.0 / (s[k] * s[k]);
  }
  for (int c = 0; c < n; ++c) {
    // A column of zeros is all null space. Fewer rows than columns: the
    // missing singular values are zero, their directions the complement of V's.
    double share = scale[c] > 0.0 ? 0.0 : 1.0;
    for (int k = 0; k < v.cols(); ++k) {
      if (inv_s2[k] == 0.0) share += v(c, k) * v(c, k);
    }
    if (v.cols() < n) share += std::max(0.0, 1.0 - v.row(c).squaredNorm());
    out.deficient[c] = share > kNullSpaceShareLimit;
  }
  const Eigen::MatrixXd w = v * inv_s2.head(v.cols()).cwiseSqrt().asDiagonal();
  out.covariance = inv_scale.asDiagonal() * (w * w.transpose()) * inv_scale.asDiagonal();
  return out;
}

}  // namespace simucal
