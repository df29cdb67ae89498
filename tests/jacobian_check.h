// Checks a Ceres cost function's Jacobians against numeric differentiation
// (the functor tests of tests/problems/ and tests/cost_functions/).
#pragma once

#include <algorithm>
#include <vector>

#include <ceres/gradient_checker.h>
#include <ceres/manifold.h>
#include <gtest/gtest.h>

namespace simucal {

// Checks a cost function's Jacobians against numeric differentiation, with
// the quaternion manifold on the attitude blocks.
inline void ExpectJacobiansMatch(ceres::CostFunction* cost, const std::vector<double*>& params,
                          const std::vector<bool>& is_quaternion) {
  ceres::QuaternionManifold quaternion;
  std::vector<const ceres::Manifold*> manifolds;
  for (bool q : is_quaternion) manifolds.push_back(q ? &quaternion : nullptr);
  ceres::NumericDiffOptions nd;
  nd.relative_step_size = 1e-7;
  ceres::GradientChecker checker(cost, &manifolds, nd);
  ceres::GradientChecker::ProbeResults results;
  checker.Probe(params.data(), 1e-6, &results);
  ASSERT_TRUE(results.return_value);
  // Entry-wise relative errors are meaningless for entries 1e-17 of the
  // block's scale: compare each block's error to its largest entry. Central
  // differences with a 1e-7 relative step are good to about 1e-7 of it.
  for (size_t b = 0; b < params.size(); ++b) {
    const Eigen::MatrixXd& ana = results.local_jacobians[b];
    const Eigen::MatrixXd& num = results.local_numeric_jacobians[b];
    const double scale = std::max(ana.cwiseAbs().maxCoeff(), 1e-300);
    EXPECT_LT((ana - num).cwiseAbs().maxCoeff() / scale, 1e-6) << "block " << b << "\n"
                                                                << ana << "\nnumeric\n" << num;
  }
  delete cost;
}

}  // namespace simucal
