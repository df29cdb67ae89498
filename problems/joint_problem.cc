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
#include "src/base/error.h"
#include "src/base/statistics.h"
#include "src/model/frames.h"
#include "src/model/sensor_model.h"
#include "cost_functions/turn_preintegration.h"

namespace simucal {

namespace {

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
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

// Covariance and rank analysis from one SVD of the whitened Jacobian in the
// tangent space, columns scaled to unit norm: C = D^-1 V S^-2 V^T D^-1 over
// the singular values above 1e-9 of the largest, and a column (parameter)
// is not observable when the null space (the values below) has a component
// on it. One bidiagonal divide-and-conquer SVD instead of ceres::Covariance's
// dense SVD plus a second one for the rank: 10 times faster for a pooled
// fit of 7 runs (500 columns), the same numbers to rounding.
struct JacobianCovariance {
  Eigen::MatrixXd covariance;   // of all columns, tangent space
  std::vector<bool> deficient;  // per column
};

JacobianCovariance CovarianceOfColumns(ceres::Problem& problem, const std::vector<double*>& blocks) {
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = blocks;
  ceres::CRSMatrix crs;
  problem.Evaluate(eo, nullptr, nullptr, nullptr, &crs);
  Eigen::MatrixXd j = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int r = 0; r < crs.num_rows; ++r) {
    for (int k = crs.rows[r]; k < crs.rows[r + 1]; ++k) j(r, crs.cols[k]) = crs.values[k];
  }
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
  const double limit = 1e-9 * (s.size() ? s[0] : 0.0);
  const Eigen::MatrixXd& v = svd.matrixV();
  const int n = static_cast<int>(j.cols());
  JacobianCovariance out;
  out.deficient.assign(n, false);
  Eigen::VectorXd inv_s2 = Eigen::VectorXd::Zero(n);
  for (int k = 0; k < n; ++k) {
    if (k < s.size() && s[k] > limit) inv_s2[k] = 1.0 / (s[k] * s[k]);
  }
  for (int c = 0; c < n; ++c) {
    // Fewer rows than columns: the missing singular values are zero.
    double weight = scale[c] > 0.0 ? 0.0 : 1.0;
    for (int k = 0; k < v.cols(); ++k) {
      if (inv_s2[k] == 0.0) weight += v(c, k) * v(c, k);
    }
    if (v.cols() < n) weight += std::max(0.0, 1.0 - v.row(c).squaredNorm());
    out.deficient[c] = weight > 1e-2;
  }
  const Eigen::MatrixXd w = v * inv_s2.head(v.cols()).cwiseSqrt().asDiagonal();
  out.covariance = inv_scale.asDiagonal() * (w * w.transpose()) * inv_scale.asDiagonal();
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

namespace {

// One run's parameter blocks: pointers into one arena allocated once for
// the whole problem (Ceres BALProblem style), in a fixed layout.
struct RunBlocks {
  double* acc_bias = nullptr;
  double* gyro_bias = nullptr;
  double* acc_rest = nullptr;
  double* gyro_rest = nullptr;
  std::vector<double*> quat;
  std::vector<PreintegratedTurn> turns;

  Triad Gyro() const { return TriadFromBlocks<double, kGyroRestSize>(gyro_bias, gyro_rest); }
  Triad Acc() const { return TriadFromBlocks<double, kAccRestSize>(acc_bias, acc_rest); }
};

void SplitBlocks(const Triad& t, int rest_size, double* bias, double* rest) {
  double full[kGyroBlockSize];
  if (rest_size == kAccRestSize) {
    AccToBlock(t, full);
  } else {
    GyroToBlock(t, full);
  }
  for (int i = 0; i < kBiasBlockSize; ++i) bias[i] = full[i];
  for (int i = 0; i < rest_size; ++i) rest[i] = full[kBiasBlockSize + i];
}

}  // namespace

std::vector<JointResult> SolveJointPooled(const PooledInput& pin, const JointOptions& opt) {
  const size_t n_runs = pin.runs.size();
  CHECK_GT(n_runs, 0u);
  const Vec3<double> f_n = pin.runs[0].site.SpecificForce();
  const bool shared = pin.share_scale_and_angles && n_runs > 1;

  const int rest_size = kAccRestSize + kGyroRestSize;
  size_t arena_size = shared ? rest_size : 0;
  for (const JointInput& in : pin.runs) {
    CHECK(in.measurements != nullptr);
    CHECK_EQ(in.initial_attitudes.size(), in.measurements->statics.size());
    arena_size += 2 * kBiasBlockSize + (shared ? 0 : rest_size) + 4 * in.measurements->statics.size();
  }
  std::vector<double> arena(arena_size, 0.0);
  double* next = arena.data();
  auto take = [&](int n) {
    double* p = next;
    next += n;
    return p;
  };
  double* const shared_acc_rest = shared ? take(kAccRestSize) : nullptr;
  double* const shared_gyro_rest = shared ? take(kGyroRestSize) : nullptr;
  std::vector<RunBlocks> blocks(n_runs);
  double scratch[kGyroRestSize];
  for (size_t r = 0; r < n_runs; ++r) {
    const JointInput& in = pin.runs[r];
    RunBlocks& b = blocks[r];
    b.acc_bias = take(kBiasBlockSize);
    b.gyro_bias = take(kBiasBlockSize);
    b.acc_rest = shared ? shared_acc_rest : take(kAccRestSize);
    b.gyro_rest = shared ? shared_gyro_rest : take(kGyroRestSize);
    // Shared blocks start from the first run's closed-form values.
    SplitBlocks(in.initial.acc, kAccRestSize, b.acc_bias, shared && r > 0 ? scratch : b.acc_rest);
    SplitBlocks(in.initial.gyro, kGyroRestSize, b.gyro_bias, shared && r > 0 ? scratch : b.gyro_rest);
    for (size_t s = 0; s < in.measurements->statics.size(); ++s) {
      b.quat.push_back(take(4));
      AttitudeToQuaternion(in.initial_attitudes[s], b.quat.back());
    }
    b.turns.resize(in.measurements->turns.size());
  }
  CHECK_EQ(next, arena.data() + arena.size());

  JointResult stats;  // fit statistics of the whole problem
  std::unique_ptr<ceres::Problem> problem;
  // The static and turn residual blocks of the last pass, what each is.
  struct Labelled {
    ceres::ResidualBlockId id;
    std::string label;  // for the outlier note
    size_t run;
    JointResult::MeasurementResidual what;
  };
  std::vector<Labelled> labels;
  static ceres::QuaternionManifold* const kQuaternion = new ceres::QuaternionManifold;
  for (int pass = 0;; ++pass) {
    const auto pre_start = std::chrono::steady_clock::now();
    for (size_t r = 0; r < n_runs; ++r) {
      const Triad gyro_now = blocks[r].Gyro();
      const std::vector<TurnMeasurement>& turns = pin.runs[r].measurements->turns;
      for (size_t t = 0; t < turns.size(); ++t) blocks[r].turns[t] = Preintegrate(turns[t], gyro_now);
    }
    stats.preintegration_s += SecondsSince(pre_start);
    const auto solve_start = std::chrono::steady_clock::now();

    ceres::Problem::Options po;
    po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    problem = std::make_unique<ceres::Problem>(po);
    auto make_loss = [&]() -> ceres::LossFunction* {
      return opt.robust_loss_scale > 0.0 ? new ceres::HuberLoss(opt.robust_loss_scale) : nullptr;
    };
    stats.residuals = 0;
    // Residual blocks by type, for the residual statistics, and what each is.
    std::vector<ceres::ResidualBlockId> ids[4];
    labels.clear();
    for (size_t r = 0; r < n_runs; ++r) {
      const JointInput& in = pin.runs[r];
      const RunMeasurements& m = *in.measurements;
      RunBlocks& b = blocks[r];
      const double prior_sigma = std::max(in.turntable_accuracy_deg * kDegToRad, opt.floor_prior_rad);
      const Vec3<double> omega_n = in.model_earth_rate ? in.site.EarthRate() : Vec3<double>::Zero();
      if (!in.model_earth_rate && !m.statics.empty()) {
        problem->AddResidualBlock(CreateYawGauge(in.initial_attitudes[0], 1e-3), nullptr, b.quat[0]);
        stats.residuals += 1;
      }
      for (size_t s = 0; s < m.statics.size(); ++s) {
        const StaticMeasurement& st = m.statics[s];
        const double t = st.duration_s;
        const Vec3<double> sigma_acc =
            Vec3<double>::Constant(std::max(in.noise.vrw_mps_sqrt_s / std::sqrt(t), opt.floor_acc_mps2));
        const Vec3<double> sigma_gyro =
            Vec3<double>::Constant(std::max(in.noise.arw_rad_sqrt_s / std::sqrt(t), opt.floor_gyro_radps));
        ids[0].push_back(problem->AddResidualBlock(StaticAccCost::Create(st.acc_mps2, sigma_acc, f_n), make_loss(),
                                                   b.acc_bias, b.acc_rest, b.quat[s]));
        labels.push_back({ids[0].back(), "run " + std::to_string(r + 1) + " static '" + st.id + "' accelerometers", r,
                          {st.id, "static accelerometers"}});
        ids[1].push_back(problem->AddResidualBlock(StaticGyroCost::Create(st.gyro_radps, sigma_gyro, omega_n),
                                                   make_loss(), b.gyro_bias, b.gyro_rest, b.quat[s]));
        labels.push_back({ids[1].back(), "run " + std::to_string(r + 1) + " static '" + st.id + "' gyros", r,
                          {st.id, "static gyros"}});
        stats.residuals += 6;
        problem->SetManifold(b.quat[s], kQuaternion);
        if (in.plan != nullptr && st.step >= 0 && in.plan->IsSetUp(st.step)) {
          ids[3].push_back(problem->AddResidualBlock(
              CreateTablePrior(in.plan->steps[st.step].Attitude(), prior_sigma), nullptr, b.quat[s]));
          stats.residuals += 3;
        }
      }
      for (size_t t = 0; t < m.turns.size(); ++t) {
        const TurnMeasurement& tm = m.turns[t];
        const double sigma =
            std::max(in.noise.arw_rad_sqrt_s * std::sqrt(b.turns[t].duration_s), opt.floor_turn_rad);
        ids[2].push_back(problem->AddResidualBlock(TurnCost::Create(b.turns[t], omega_n, sigma), make_loss(),
                                                   b.gyro_bias, b.gyro_rest, b.quat[tm.static_before],
                                                   b.quat[tm.static_after]));
        labels.push_back({ids[2].back(), "run " + std::to_string(r + 1) + " turn '" + tm.id + "'", r, {tm.id, "turn"}});
        stats.residuals += 3;
      }
    }

    ceres::Solver::Options so;
    so.linear_solver_type = n_runs > 1 ? ceres::DENSE_SCHUR : ceres::DENSE_QR;
    so.max_num_iterations = opt.max_iterations;
    so.function_tolerance = 1e-16;
    so.gradient_tolerance = 1e-16;
    so.parameter_tolerance = 1e-15;
    so.num_threads = 1;
    so.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(so, problem.get(), &summary);
    stats.solve_s += SecondsSince(solve_start);
    if (!summary.IsSolutionUsable()) throw InputError("joint solve failed: " + summary.message);
    stats.solver_iterations += static_cast<int>(summary.iterations.size());
    stats.final_cost = summary.final_cost;
    stats.solver_report = summary.BriefReport();
    const char* const type_names[4] = {"static accelerometer means", "static gyro means", "turns",
                                       "attitude priors"};
    stats.by_type.clear();
    for (int k = 0; k < 4; ++k) {
      if (ids[k].empty()) continue;
      ceres::Problem::EvaluateOptions eo;
      eo.residual_blocks = ids[k];
      double cost = 0.0;
      problem->Evaluate(eo, &cost, nullptr, nullptr, nullptr);
      stats.by_type.push_back({type_names[k], 2.0 * cost, 3 * static_cast<int>(ids[k].size())});
    }
    stats.outliers.clear();
    for (auto& [id, label, run, what] : labels) {
      double* res = what.whitened;
      double cost = 0.0;
      problem->EvaluateResidualBlock(id, /*apply_loss_function=*/false, &cost, res, nullptr);
      const double rms = std::sqrt((res[0] * res[0] + res[1] * res[1] + res[2] * res[2]) / 3.0);
      if (rms > 4.0) {
        char buf[64];
        std::snprintf(buf, sizeof(buf), ": residual %.1f sigma (RMS per component)", rms);
        stats.outliers.push_back(label + buf);
      }
    }
    double worst = 0.0;
    for (const RunBlocks& b : blocks) {
      double gyro_full[kGyroBlockSize];
      GyroToBlock(b.Gyro(), gyro_full);
      for (const PreintegratedTurn& t : b.turns) worst = std::max(worst, CorrectionAngle(t, gyro_full));
    }
    if (worst <= opt.relinearize_angle_rad || pass >= opt.max_relinearizations) break;
    ++stats.relinearizations;
  }

  // Covariance of each run's 21 parameters (and attitudes on request), in
  // the block order [acc bias, acc rest, gyro bias, gyro rest] that is
  // ParamTable() order (src/model/params.h).
  const auto cov_start = std::chrono::steady_clock::now();
  std::vector<double*> all_blocks;
  std::vector<int> first_column(n_runs);  // column of each run's acc bias in the Jacobian
  if (shared) {
    all_blocks.push_back(shared_acc_rest);
    all_blocks.push_back(shared_gyro_rest);
  }
  int column = shared ? kAccRestSize + kGyroRestSize : 0;
  for (size_t r = 0; r < n_runs; ++r) {
    RunBlocks& b = blocks[r];
    first_column[r] = column;
    all_blocks.push_back(b.acc_bias);
    all_blocks.push_back(b.gyro_bias);
    column += 2 * kBiasBlockSize;
    if (!shared) {
      all_blocks.push_back(b.acc_rest);
      all_blocks.push_back(b.gyro_rest);
      column += kAccRestSize + kGyroRestSize;
    }
  }
  std::vector<int> quat_column(n_runs);  // column of each run's first attitude
  int next_column = column;
  for (size_t r = 0; r < n_runs; ++r) {
    quat_column[r] = next_column;
    for (double* q : blocks[r].quat) all_blocks.push_back(q);
    next_column += 3 * static_cast<int>(blocks[r].quat.size());
  }
  const JacobianCovariance jc =
      opt.covariance ? CovarianceOfColumns(*problem, all_blocks) : JacobianCovariance{};
  const std::vector<bool>& deficient_column = jc.deficient;
  std::vector<JointResult> results(n_runs, stats);
  for (JointResult& res : results) res.residual_list.clear();
  for (const Labelled& l : labels) results[l.run].residual_list.push_back(l.what);
  int free_params = column;  // every bias and rest column
  for (const RunBlocks& b : blocks) free_params += 3 * static_cast<int>(b.quat.size());
  for (size_t r = 0; r < n_runs; ++r) {
    RunBlocks& b = blocks[r];
    JointResult& res = results[r];
    const JointInput& in = pin.runs[r];
    res.params.acc = b.Acc();
    res.params.gyro = b.Gyro();
    res.degrees_of_freedom = stats.residuals - free_params;
    if (!opt.covariance) {
      res.covariance.setConstant(std::numeric_limits<double>::quiet_NaN());
      res.sigma.fill(std::numeric_limits<double>::quiet_NaN());
      res.observable.fill(false);
      for (double* q : b.quat) res.attitudes.push_back(QuaternionToAttitude(q));
      continue;
    }
    // Jacobian column of each of the 21 parameters of this run.
    auto column_of = [&](int i) {
      const int own = first_column[r];
      if (i < kBiasBlockSize) return own + i;                                    // acc bias
      if (i < kAccBlockSize) {                                                   // acc rest
        return shared ? i - kBiasBlockSize : own + 2 * kBiasBlockSize + (i - kBiasBlockSize);
      }
      if (i < kAccBlockSize + kBiasBlockSize) return own + kBiasBlockSize + (i - kAccBlockSize);  // gyro bias
      const int g = i - kAccBlockSize - kBiasBlockSize;                          // gyro rest
      return shared ? kAccRestSize + g : own + 2 * kBiasBlockSize + kAccRestSize + g;
    };
    for (int i = 0; i < kNumParams; ++i) {
      for (int k = 0; k < kNumParams; ++k) res.covariance(i, k) = jc.covariance(column_of(i), column_of(k));
    }
    for (int i = 0; i < kNumParams; ++i) {
      const ParamInfo& info = ParamTable()[i];
      res.observable[i] = true;
      res.sigma[i] = std::sqrt(std::max(res.covariance(i, i), 0.0));
      if (deficient_column[column_of(i)]) {
        res.sigma[i] = std::numeric_limits<double>::quiet_NaN();
        res.observable[i] = false;
        res.reason[i] = "rank-deficient: the campaign does not determine it; " + MissingMeasurement(info);
      } else if (in.expected && res.sigma[i] > in.expected->ForParam(i)) {
        char buf[160];
        std::snprintf(buf, sizeof(buf), "sigma %.3g exceeds the expected magnitude %.3g (SI); ", res.sigma[i],
                      in.expected->ForParam(i));
        res.observable[i] = false;
        res.reason[i] = buf + MissingMeasurement(info);
      }
    }
    for (size_t a = 0; a < b.quat.size(); ++a) {
      res.attitudes.push_back(QuaternionToAttitude(b.quat[a]));
      if (opt.attitude_covariance) {
        const int q = quat_column[r] + 3 * static_cast<int>(a);  // tangent space, delta in n
        res.attitude_sigma_rad.push_back(jc.covariance.block<3, 3>(q, q).diagonal().cwiseMax(0.0).cwiseSqrt());
      }
    }
  }
  const double cov_s = SecondsSince(cov_start);
  for (JointResult& res : results) res.covariance_s = cov_s;
  return results;
}

JointResult SolveJoint(const JointInput& in, const JointOptions& opt) {
  PooledInput pin;
  pin.runs = {in};
  pin.share_scale_and_angles = false;
  return SolveJointPooled(pin, opt)[0];
}

}  // namespace simucal
