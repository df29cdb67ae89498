// Covariance and rank of a whitened least-squares problem from its Jacobian
// at the solution (tangent space), by one SVD: the pseudo-inverse of the
// information over the directions the data determine, and per column
// whether the undetermined directions (the null space) touch it.
//
// The columns are scaled to unit norm first, so the singular values measure
// how independent the columns are, not their units (a bias in m/s^2 and an
// angle in rad): C = D^-1 V S^-2 V^T D^-1 over the singular values above
// kSingularValueFloor of the largest. One bidiagonal divide-and-conquer SVD
// instead of ceres::Covariance's dense SVD plus a second one for the rank:
// 10 times faster for a pooled fit of 7 runs (500 columns), the same numbers
// to rounding.
#pragma once

#include <vector>

#include <Eigen/Core>

namespace simucal {

// A singular value of the column-scaled Jacobian below this fraction of the
// largest is a null direction. The Jacobian is exact to rounding (autodiff,
// relative 1e-16), and the SVD's error on a singular value is a few eps
// times the largest: an exactly undetermined direction shows between 1e-16
// and 1e-13 of it (measured: JacobianCovarianceTest in
// tests/problems/trust_test.cc, 7e-15; the five-statics plan without its
// priors, 1e-15 to 3e-14). The weakest
// determined direction of a working campaign stays far above: 1e-5 of the
// largest on the bundled runs, 5e-6 on a MEMS simulation, 2e-6 on the Xsens
// handheld log (most of it attitude against bias: tilt is a bias divided by
// g). 1e-9 sits three orders of magnitude from both; a direction that weak
// would carry a variance 1e18 times that of the best-determined one, which
// no campaign is run for.
constexpr double kSingularValueFloor = 1e-9;

// A column is deficient when the null space holds more than this share of
// its unit vector: the squared norm of its projection onto the null space,
// sum over null directions k of V(c, k)^2, which is 0 for a determined
// column and 1 for one that nothing determines. A null direction shared
// evenly by m columns gives each 1/m: the attitudes' free rotations spread
// over 3 columns per static, but a parameter caught in such a direction
// takes a share of at least a few percent (measured 0.05 to 1 on the
// five-statics plan without priors), while rounding leaves 1e-20 to 1e-12 on
// determined columns. A share of 1e-2, a projection of 0.1 of the unit
// vector, is far from both; below it a parameter's sigma from the
// determined directions stands.
constexpr double kNullSpaceShareLimit = 1e-2;

struct JacobianCovariance {
  Eigen::MatrixXd covariance;   // of all columns, NaN-free (pseudo-inverse)
  std::vector<bool> deficient;  // per column
};

// j: rows the whitened residuals, columns the parameters (tangent space).
JacobianCovariance CovarianceOfJacobian(Eigen::MatrixXd j);

}  // namespace simucal
