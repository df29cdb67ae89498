#include "problems/joint_problem.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>

#include <ceres/ceres.h>
#include <Eigen/Dense>

#include "cost_functions/attitude_prior_cost.h"
#include "cost_functions/rotation.h"
#include "cost_functions/static_cost.h"
#include "cost_functions/turn_cost.h"
#include "src/error.h"
#include "src/frames.h"
#include "src/sensor_model.h"
#include "src/turn_preintegration.h"

namespace simucal {

namespace {

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// What a campaign must add to observe a parameter, by group.
std::string MissingMeasurement(const ParamInfo& info) {
  if (info.sensor == Sensor::kGyro && info.field != Field::kBias) {
    return "needs turns of the rotation series (about horizontal and vertical axes); "
           "Earth rate in the statics alone barely observes it";
  }
  if (info.sensor == Sensor::kGyro) return "needs statics with this gyro in different directions";
  if (info.field == Field::kMisalign) {
    return "needs statics with both accelerometers of the pair off the vertical (symmetric pairs)";
  }
  return "needs statics with this accelerometer up and down";
}

// Rank analysis of the whitened Jacobian in the tangent space: a parameter
// is not observable when the null space of the column-scaled Jacobian
// has a component on it.
std::array<bool, kNumParams> RankDeficient(ceres::Problem& problem,
                                           const std::vector<double*>& blocks) {
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = blocks;
  ceres::CRSMatrix crs;
  problem.Evaluate(eo, nullptr, nullptr, nullptr, &crs);
  Eigen::MatrixXd j = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int r = 0; r < crs.num_rows; ++r) {
    for (int k = crs.rows[r]; k < crs.rows[r + 1]; ++k) j(r, crs.cols[k]) = crs.values[k];
  }
  Eigen::VectorXd scale = j.colwise().norm();
  for (int c = 0; c < scale.size(); ++c) {
    if (scale[c] > 0.0) j.col(c) /= scale[c];
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(j, Eigen::ComputeFullV);
  const Eigen::VectorXd& s = svd.singularValues();
  const double limit = 1e-9 * (s.size() ? s[0] : 0.0);
  std::array<bool, kNumParams> out{};
  for (int c = 0; c < j.cols(); ++c) {
    if (c >= kNumParams) break;
    double weight = scale[c] > 0.0 ? 0.0 : 1.0;
    for (int k = 0; k < j.cols(); ++k) {
      const double sk = k < s.size() ? s[k] : 0.0;
      if (sk <= limit) weight += svd.matrixV()(c, k) * svd.matrixV()(c, k);
    }
    out[c] = weight > 1e-2;
  }
  return out;
}

}  // namespace

NoiseLevels ResolveNoise(const std::optional<NoiseSpec>& given, const RunMeasurements& m) {
  NoiseLevels n;
  if (given) {
    n.arw_rad_sqrt_s = given->arw_rad_sqrt_s();
    n.vrw_mps_sqrt_s = given->vrw_mps_sqrt_s();
    return n;
  }
  std::vector<double> arw, vrw;
  for (const StaticMeasurement& s : m.statics) {
    for (int j = 0; j < 3; ++j) {
      arw.push_back(s.gyro_sample_sigma_radps[j] * std::sqrt(s.mean_dt_s));
      vrw.push_back(s.acc_sample_sigma_mps2[j] * std::sqrt(s.mean_dt_s));
    }
  }
  n.arw_rad_sqrt_s = Median(arw);
  n.vrw_mps_sqrt_s = Median(vrw);
  n.measured = true;
  return n;
}

std::vector<Mat3<double>> InitialAttitudes(const RunMeasurements& m, const Plan* plan, const Params& calib,
                                           bool gyro_north) {
  std::vector<Mat3<double>> out;
  for (const StaticMeasurement& s : m.statics) {
    const Vec3<double> f = Correct(calib.acc, s.acc_mps2);
    Vec3<double> north = Correct(calib.gyro, s.gyro_radps);
    if ((!gyro_north || north.cross(f).norm() < 1e-12) && plan != nullptr && s.step >= 0) {
      north = plan->steps[s.step].Attitude().row(0).transpose();
    }
    if (north.cross(f).norm() < 1e-12 * north.norm() * f.norm()) north = f.unitOrthogonal();
    out.push_back(AttitudeFromUpNorth(f, north));
  }
  return out;
}

JointResult SolveJoint(const JointInput& in, const JointOptions& opt) {
  CHECK(in.measurements != nullptr);
  const RunMeasurements& m = *in.measurements;
  CHECK_EQ(in.initial_attitudes.size(), m.statics.size());
  const Vec3<double> f_n = in.site.SpecificForce();
  const Vec3<double> omega_n = in.site.EarthRate();

  // Stable storage for every parameter block (Ceres BALProblem style).
  double acc[kAccBlockSize], gyro[kGyroBlockSize];
  AccToBlock(in.initial.acc, acc);
  GyroToBlock(in.initial.gyro, gyro);
  std::vector<std::array<double, 4>> quat(m.statics.size());
  for (size_t s = 0; s < m.statics.size(); ++s) AttitudeToQuaternion(in.initial_attitudes[s], quat[s].data());

  JointResult result;
  const double prior_sigma = std::max(in.turntable_accuracy_deg * kDegToRad, opt.floor_prior_rad);
  std::unique_ptr<ceres::Problem> problem;
  std::vector<PreintegratedTurn> turns(m.turns.size());
  for (int pass = 0;; ++pass) {
    const auto pre_start = std::chrono::steady_clock::now();
    const Triad gyro_now = GyroFromBlock(gyro);
    for (size_t t = 0; t < m.turns.size(); ++t) turns[t] = Preintegrate(m.turns[t], gyro_now);
    result.preintegration_s += SecondsSince(pre_start);
    const auto solve_start = std::chrono::steady_clock::now();

    ceres::Problem::Options po;
    po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    problem = std::make_unique<ceres::Problem>(po);
    static ceres::QuaternionManifold* const kQuaternion = new ceres::QuaternionManifold;
    auto make_loss = [&]() -> ceres::LossFunction* {
      return opt.robust_loss_scale > 0.0 ? new ceres::HuberLoss(opt.robust_loss_scale) : nullptr;
    };
    result.residuals = 0;
    for (size_t s = 0; s < m.statics.size(); ++s) {
      const StaticMeasurement& st = m.statics[s];
      const double t = st.duration_s;
      const Vec3<double> sigma_acc =
          Vec3<double>::Constant(std::max(in.noise.vrw_mps_sqrt_s / std::sqrt(t), opt.floor_acc_mps2));
      const Vec3<double> sigma_gyro =
          Vec3<double>::Constant(std::max(in.noise.arw_rad_sqrt_s / std::sqrt(t), opt.floor_gyro_radps));
      problem->AddResidualBlock(StaticAccCost::Create(st.acc_mps2, sigma_acc, f_n), make_loss(), acc,
                                quat[s].data());
      problem->AddResidualBlock(StaticGyroCost::Create(st.gyro_radps, sigma_gyro, omega_n), make_loss(),
                                gyro, quat[s].data());
      result.residuals += 6;
      problem->SetManifold(quat[s].data(), kQuaternion);
      if (in.plan != nullptr && st.step >= 0 && in.plan->IsSetUp(st.step)) {
        problem->AddResidualBlock(AttitudePriorCost::Create(in.plan->steps[st.step].Attitude(), prior_sigma),
                                  nullptr, quat[s].data());
        result.residuals += 3;
      }
    }
    for (size_t t = 0; t < m.turns.size(); ++t) {
      const TurnMeasurement& tm = m.turns[t];
      const double sigma = std::max(in.noise.arw_rad_sqrt_s * std::sqrt(turns[t].duration_s), opt.floor_turn_rad);
      problem->AddResidualBlock(TurnCost::Create(turns[t], omega_n, sigma), make_loss(), gyro,
                                quat[tm.static_before].data(), quat[tm.static_after].data());
      result.residuals += 3;
    }

    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_QR;
    so.max_num_iterations = opt.max_iterations;
    so.function_tolerance = 1e-16;
    so.gradient_tolerance = 1e-16;
    so.parameter_tolerance = 1e-15;
    so.num_threads = 1;
    so.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(so, problem.get(), &summary);
    result.solve_s += SecondsSince(solve_start);
    if (!summary.IsSolutionUsable()) {
      throw InputError("joint solve failed: " + summary.message);
    }
    result.solver_iterations += static_cast<int>(summary.iterations.size());
    result.final_cost = summary.final_cost;
    result.solver_report = summary.BriefReport();
    double worst = 0.0;
    for (const PreintegratedTurn& t : turns) worst = std::max(worst, CorrectionAngle(t, gyro));
    if (worst <= opt.relinearize_angle_rad || pass >= opt.max_relinearizations) break;
    ++result.relinearizations;
  }

  // Covariance of the 21 parameters (and attitudes on request).
  const auto cov_start = std::chrono::steady_clock::now();
  std::vector<double*> blocks = {acc, gyro};
  for (auto& q : quat) blocks.push_back(q.data());
  const std::array<bool, kNumParams> deficient = RankDeficient(*problem, blocks);
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.null_space_rank = -1;
  co.min_reciprocal_condition_number = 1e-20;
  ceres::Covariance cov(co);
  std::vector<std::pair<const double*, const double*>> pairs = {{acc, acc}, {acc, gyro}, {gyro, gyro}};
  if (opt.attitude_covariance) {
    for (auto& q : quat) pairs.emplace_back(q.data(), q.data());
  }
  if (!cov.Compute(pairs, problem.get())) throw InputError("joint covariance could not be computed");
  Eigen::Matrix<double, 21, 21, Eigen::RowMajor> full;
  Eigen::Matrix<double, 9, 9, Eigen::RowMajor> caa;
  Eigen::Matrix<double, 9, 12, Eigen::RowMajor> cag;
  Eigen::Matrix<double, 12, 12, Eigen::RowMajor> cgg;
  cov.GetCovarianceBlock(acc, acc, caa.data());
  cov.GetCovarianceBlock(acc, gyro, cag.data());
  cov.GetCovarianceBlock(gyro, gyro, cgg.data());
  full.topLeftCorner<9, 9>() = caa;
  full.topRightCorner<9, 12>() = cag;
  full.bottomLeftCorner<12, 9>() = cag.transpose();
  full.bottomRightCorner<12, 12>() = cgg;
  // The [acc block, gyro block] layout is ParamTable() order (src/params.h).
  result.covariance = full;
  result.params.acc = AccFromBlock(acc);
  result.params.gyro = GyroFromBlock(gyro);
  for (int i = 0; i < kNumParams; ++i) {
    const ParamInfo& info = ParamTable()[i];
    result.observable[i] = true;
    result.sigma[i] = std::sqrt(std::max(result.covariance(i, i), 0.0));
    if (deficient[i]) {
      result.sigma[i] = std::numeric_limits<double>::quiet_NaN();
      result.observable[i] = false;
      result.reason[i] = "rank-deficient: the campaign does not determine it; " + MissingMeasurement(info);
    } else if (in.expected && result.sigma[i] > in.expected->ForParam(i)) {
      char buf[160];
      std::snprintf(buf, sizeof(buf), "sigma %.3g exceeds the expected magnitude %.3g (SI); ", result.sigma[i],
                    in.expected->ForParam(i));
      result.observable[i] = false;
      result.reason[i] = buf + MissingMeasurement(info);
    }
  }
  for (size_t s = 0; s < quat.size(); ++s) {
    result.attitudes.push_back(QuaternionToAttitude(quat[s].data()));
    if (opt.attitude_covariance) {
      Eigen::Matrix<double, 3, 3, Eigen::RowMajor> c;
      cov.GetCovarianceBlockInTangentSpace(quat[s].data(), quat[s].data(), c.data());
      result.attitude_sigma_rad.push_back(c.diagonal().cwiseMax(0.0).cwiseSqrt());
    }
  }
  result.covariance_s = SecondsSince(cov_start);
  const int free_params = kAccBlockSize + kGyroBlockSize + 3 * static_cast<int>(quat.size());
  result.degrees_of_freedom = result.residuals - free_params;
  return result;
}

}  // namespace simucal
