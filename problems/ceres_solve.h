// One Ceres solve with the joint problems' settings, shared by the joint
// problem (problems/joint_problem.cc) and the joint thermal problem
// (problems/thermal_joint.cc): dense Schur or QR, the tolerances of
// JointOptions, one thread, silent.
#pragma once

#include <string>

#include <ceres/problem.h>
#include <ceres/solver.h>

#include "problems/joint_problem.h"
#include "src/base/error.h"

namespace simucal {

// A NumericalError "<what> failed: <Ceres's message>" when the solution is
// not usable.
inline ceres::Solver::Summary SolveJointCeres(ceres::Problem& problem, const JointOptions& opt,
                                              ceres::LinearSolverType linear_solver, const std::string& what) {
  ceres::Solver::Options so;
  so.linear_solver_type = linear_solver;
  so.max_num_iterations = opt.max_iterations;
  so.function_tolerance = opt.function_tolerance;
  so.gradient_tolerance = 1e-16;
  so.parameter_tolerance = opt.parameter_tolerance;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  if (!summary.IsSolutionUsable()) throw NumericalError(what + " failed: " + summary.message);
  return summary;
}

}  // namespace simucal
