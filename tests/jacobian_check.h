// Checks a Ceres cost function's Jacobians against numeric differentiation
// (the functor tests of tests/problems/ and tests/cost_functions/).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <ceres/gradient_checker.h>
#include <ceres/manifold.h>
#include <Eigen/Core>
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

// The same check by central differences of the cost itself, in the tangent
// space of the quaternion blocks, with the step of each block `step` times
// max(1, its largest entry). For functors whose GradientChecker probe
// disagrees with both this and ceres::NumericDiffCostFunction (seen on the
// motion link's 10 blocks: one column of the g-sensitivity off by a factor
// 5 in the checker only).
inline void ExpectJacobiansMatchCentral(ceres::CostFunction* cost, const std::vector<double*>& params,
                                        const std::vector<bool>& is_quaternion, double step = 1e-6) {
  ceres::QuaternionManifold quaternion;
  const std::vector<int32_t>& sizes = cost->parameter_block_sizes();
  const int nres = cost->num_residuals();
  ASSERT_EQ(sizes.size(), params.size());
  std::vector<std::vector<double>> jac(params.size());
  std::vector<double*> jac_ptr;
  for (size_t b = 0; b < params.size(); ++b) {
    jac[b].resize(nres * sizes[b]);
    jac_ptr.push_back(jac[b].data());
  }
  std::vector<double> res(nres), plus(nres), minus(nres);
  ASSERT_TRUE(cost->Evaluate(params.data(), res.data(), jac_ptr.data()));
  for (size_t b = 0; b < params.size(); ++b) {
    const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> global(
        jac[b].data(), nres, sizes[b]);
    Eigen::MatrixXd ana = global;
    const int tangent = is_quaternion[b] ? 3 : sizes[b];
    if (is_quaternion[b]) {
      Eigen::Matrix<double, 4, 3, Eigen::RowMajor> pj;
      quaternion.PlusJacobian(params[b], pj.data());
      ana = global * pj;
    }
    std::vector<double> saved(params[b], params[b] + sizes[b]);
    double size = 1.0;
    for (double x : saved) size = std::max(size, std::abs(x));
    const double h = is_quaternion[b] ? step : step * size;
    Eigen::MatrixXd num(nres, tangent);
    for (int k = 0; k < tangent; ++k) {
      for (int sign : {1, -1}) {
        if (is_quaternion[b]) {
          double delta[3] = {0.0, 0.0, 0.0};
          delta[k] = sign * h;
          quaternion.Plus(saved.data(), delta, params[b]);
        } else {
          std::copy(saved.begin(), saved.end(), params[b]);
          params[b][k] += sign * h;
        }
        ASSERT_TRUE(cost->Evaluate(params.data(), (sign > 0 ? plus : minus).data(), nullptr));
      }
      std::copy(saved.begin(), saved.end(), params[b]);
      for (int r = 0; r < nres; ++r) num(r, k) = (plus[r] - minus[r]) / (2.0 * h);
    }
    const double scale = std::max(ana.cwiseAbs().maxCoeff(), 1e-300);
    EXPECT_LT((ana - num).cwiseAbs().maxCoeff() / scale, 1e-6) << "block " << b << "\n"
                                                                << ana << "\nnumeric\n" << num;
  }
  delete cost;
}

}  // namespace simucal
