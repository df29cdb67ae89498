#include "problems/thermal_joint.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include <ceres/ceres.h>
#include <Eigen/Dense>
#include <glog/logging.h>

#include "cost_functions/attitude_prior_cost.h"
#include "cost_functions/rotation.h"
#include "cost_functions/thermal_cost.h"
#include "cost_functions/turn_angle_prior_cost.h"
#include "cost_functions/turn_preintegration.h"
#include "problems/ceres_solve.h"
#include "problems/jacobian_covariance.h"
#include "problems/joint_whitening.h"
#include "src/base/error.h"
#include "src/base/format.h"
#include "src/base/statistics.h"
#include "src/model/frames.h"

namespace simucal {

namespace {

constexpr int kK = kMaxThermalDegree + 1;

// The first parameter (ParamTable() order) and the size of each group.
int GroupFirst(int g) {
  static constexpr int kFirst[kNumThermalGroups] = {0, 3, 6, 9, 12, 15};
  return kFirst[g];
}
int GroupSize(int g) { return g == static_cast<int>(ThermalGroup::kGyroMisalign) ? 6 : 3; }

// Every parameter block in one arena: per group its coefficients c_0 ..
// c_3, the rate term, per run its attitudes; the turns preintegrated at the
// current polynomials at each turn's temperature.
struct Layout {
  std::vector<double> arena;
  std::array<std::array<double*, kK>, kNumThermalGroups> coef{};
  double* tdot = nullptr;
  std::vector<std::vector<double*>> quat;
  std::vector<std::vector<PreintegratedTurn>> turns;

  // The coefficient blocks of a triad (its three groups) then, for the
  // gyros, the rate term: ThermalTriadBlocks' layout.
  std::vector<double*> TriadBlocks(Sensor sensor) const {
    std::vector<double*> out;
    const int first = sensor == Sensor::kAcc ? 0 : 3;
    for (int g = first; g < first + 3; ++g) out.insert(out.end(), coef[g].begin(), coef[g].end());
    if (sensor == Sensor::kGyro) out.push_back(tdot);
    return out;
  }
  Triad GyroAt(double dt_c, double rate_c_per_s) const {
    const std::vector<double*> b = TriadBlocks(Sensor::kGyro);
    double bias[kBiasBlockSize], sm[kGyroScaleMisalignSize];
    ThermalTriadBlocks<Sensor::kGyro, double>(b.data(), dt_c, b.back(), rate_c_per_s, bias, sm);
    return TriadFromBlocks<Sensor::kGyro>(bias, sm);
  }
};

void LayOut(const std::vector<ThermalJointRun>& runs, const ThermalParams& start, Layout* l) {
  size_t size = 3;
  for (int g = 0; g < kNumThermalGroups; ++g) size += kK * GroupSize(g);
  for (const ThermalJointRun& r : runs) size += 4 * r.input.measurements->statics.size();
  l->arena.assign(size, 0.0);
  double* next = l->arena.data();
  for (int g = 0; g < kNumThermalGroups; ++g) {
    for (int k = 0; k < kK; ++k) {
      l->coef[g][k] = next;
      for (int j = 0; j < GroupSize(g); ++j) {
        const int i = GroupFirst(g) + j;
        next[j] = k == 0 ? ParamValue(start.p0, i) : (k <= start.degree ? ParamValue(start.tc[k - 1], i) : 0.0);
      }
      next += GroupSize(g);
    }
  }
  l->tdot = next;
  for (int a = 0; a < 3; ++a) l->tdot[a] = start.gyro_bias_tdot[a];
  next += 3;
  l->quat.resize(runs.size());
  l->turns.resize(runs.size());
  for (size_t r = 0; r < runs.size(); ++r) {
    const JointInput& in = runs[r].input;
    CHECK_EQ(in.initial_attitudes.size(), in.measurements->statics.size());
    for (size_t s = 0; s < in.measurements->statics.size(); ++s) {
      l->quat[r].push_back(next);
      AttitudeToQuaternion(in.initial_attitudes[s], next);
      next += 4;
    }
    l->turns[r].resize(in.measurements->turns.size());
  }
  CHECK_EQ(next, l->arena.data() + l->arena.size());
}

struct Built {
  std::unique_ptr<ceres::Problem> problem;
  int residuals = 0;
  // The static means' residual blocks with their temperature, for the
  // check of structure left over against temperature: per static the acc
  // block (dT of the accelerometers), then the gyro block.
  struct StaticBlock {
    ceres::ResidualBlockId id;
    bool gyro;
    double temp_c;
  };
  std::vector<StaticBlock> statics;
};

Built Build(const std::vector<ThermalJointRun>& runs, const ThermalJointSpec& spec, const JointOptions& opt,
            Layout& l) {
  static ceres::QuaternionManifold* const kQuaternion = new ceres::QuaternionManifold;
  Built out;
  ceres::Problem::Options po;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  out.problem = std::make_unique<ceres::Problem>(po);
  ceres::Problem& problem = *out.problem;
  auto make_loss = [&]() { return MakeJointLoss(opt); };
  const std::vector<double*> acc_blocks = l.TriadBlocks(Sensor::kAcc);
  const std::vector<double*> gyro_blocks = l.TriadBlocks(Sensor::kGyro);
  auto with = [](std::vector<double*> blocks, std::initializer_list<double*> more) {
    blocks.insert(blocks.end(), more);
    return blocks;
  };
  for (size_t r = 0; r < runs.size(); ++r) {
    const ThermalJointRun& run = runs[r];
    const JointInput& in = run.input;
    CHECK(in.plan != nullptr && in.model_earth_rate) << "the joint thermal problem is a turntable campaign's";
    const RunMeasurements& m = *in.measurements;
    const Vec3<double> f_n = in.site.SpecificForce();
    const Vec3<double> omega_n = in.site.EarthRate();
    const double prior_sigma = PriorSigmaRad(in.turntable_accuracy_deg, opt);
    for (size_t s = 0; s < m.statics.size(); ++s) {
      const StaticMeasurement& st = m.statics[s];
      const Vec3<double> sigma_acc = StaticAccSigma(in.noise, st.duration_s, opt);
      const Vec3<double> sigma_gyro = StaticGyroSigma(in.noise, st.duration_s, opt);
      const double dt_acc = run.static_acc_c[s] - spec.reference_c;
      const double dt_gyro = run.static_gyro_c[s] - spec.reference_c;
      double* q = l.quat[r][s];
      out.statics.push_back(
          {problem.AddResidualBlock(
               ThermalStaticCost<Sensor::kAcc>::Create(StaticAccCost(st.acc_mps2, sigma_acc, f_n), dt_acc, 0.0),
               make_loss(), with(acc_blocks, {q})),
           false, run.static_acc_c[s]});
      out.statics.push_back({problem.AddResidualBlock(ThermalStaticCost<Sensor::kGyro>::Create(
                                                          StaticGyroCost(st.gyro_radps, sigma_gyro, omega_n), dt_gyro,
                                                          run.static_rate_c_per_s[s]),
                                                      make_loss(), with(gyro_blocks, {q})),
                             true, run.static_gyro_c[s]});
      out.residuals += 6;
      problem.SetManifold(q, kQuaternion);
      if (st.step >= 0 && in.plan->IsSetUp(st.step)) {
        problem.AddResidualBlock(CreateTablePrior(in.plan->steps[st.step].Attitude(), prior_sigma), nullptr, q);
        out.residuals += 3;
      }
    }
    for (size_t t = 0; t < m.turns.size(); ++t) {
      const TurnMeasurement& tm = m.turns[t];
      const double sigma = TurnSigmaRad(in.noise, l.turns[r][t].duration_s, opt, tm.timing_sigma_rad);
      problem.AddResidualBlock(
          ThermalTurnCost::Create(TurnCost(l.turns[r][t], omega_n, sigma), run.turn_gyro_c[t] - spec.reference_c,
                                  run.turn_rate_c_per_s[t]),
          make_loss(), with(gyro_blocks, {l.quat[r][tm.static_before], l.quat[r][tm.static_after]}));
      out.residuals += 3;
      if (in.turn_angle_accuracy_deg && tm.step >= 0) {
        const Step& step = in.plan->steps[tm.step];
        const double angle_sigma = PriorSigmaRad(*in.turn_angle_accuracy_deg, opt);
        problem.AddResidualBlock(TurnAnglePriorCost::Create(GeoUnit(step.axis), step.Turn(), angle_sigma), nullptr,
                                 l.quat[r][tm.static_before], l.quat[r][tm.static_after]);
        out.residuals += 1;
      }
    }
  }
  // Coefficients above their group's degree, and the rate term when not
  // estimated, are held at zero.
  for (int g = 0; g < kNumThermalGroups; ++g) {
    for (int k = spec.group_degree[g] + 1; k < kK; ++k) {
      if (problem.HasParameterBlock(l.coef[g][k])) problem.SetParameterBlockConstant(l.coef[g][k]);
    }
  }
  if (!spec.gyro_bias_tdot && problem.HasParameterBlock(l.tdot)) problem.SetParameterBlockConstant(l.tdot);
  return out;
}

void Preintegrate(const std::vector<ThermalJointRun>& runs, const ThermalJointSpec& spec, Layout& l) {
  for (size_t r = 0; r < runs.size(); ++r) {
    const std::vector<TurnMeasurement>& turns = runs[r].input.measurements->turns;
    for (size_t t = 0; t < turns.size(); ++t) {
      l.turns[r][t] =
          Preintegrate(turns[t], l.GyroAt(runs[r].turn_gyro_c[t] - spec.reference_c, runs[r].turn_rate_c_per_s[t]));
    }
  }
}

double WorstCorrection(const std::vector<ThermalJointRun>& runs, const ThermalJointSpec& spec, const Layout& l) {
  double worst = 0.0;
  for (size_t r = 0; r < runs.size(); ++r) {
    for (size_t t = 0; t < l.turns[r].size(); ++t) {
      const Triad g = l.GyroAt(runs[r].turn_gyro_c[t] - spec.reference_c, runs[r].turn_rate_c_per_s[t]);
      double block[kGyroBlockSize];
      TriadToBlocks<Sensor::kGyro>(g, block, block + kBiasBlockSize);
      worst = std::max(worst, CorrectionAngle(l.turns[r][t], block));
    }
  }
  return worst;
}

// Structure left over against temperature: per static-mean component (acc
// x, y, z, gyro x, y, z) the whitened residuals regressed on (1, dT, dT^2)
// over the statics; the sum of squares the regression explains is about
// chi-square with 3 degrees of freedom when nothing is left (fewer: the
// coefficients took their share), so a p below kThermalStructureP is a
// note.
constexpr double kThermalStructureP = 1e-3;

void CheckResidualStructure(Built& built, double reference_c, ThermalReport* out) {
  for (int sensor = 0; sensor < 2; ++sensor) {
    std::vector<double> temps;
    std::vector<std::array<double, 3>> res;
    for (const Built::StaticBlock& b : built.statics) {
      if (b.gyro != (sensor == 1)) continue;
      double r[3];
      built.problem->EvaluateResidualBlock(b.id, false, nullptr, r, nullptr);
      temps.push_back(b.temp_c - reference_c);
      res.push_back({r[0], r[1], r[2]});
    }
    const int n = static_cast<int>(temps.size());
    if (n < 6) continue;
    Eigen::MatrixXd h(n, 3);
    for (int s = 0; s < n; ++s) h.row(s) << 1.0, temps[s], temps[s] * temps[s];
    const double span = *std::max_element(temps.begin(), temps.end()) - *std::min_element(temps.begin(), temps.end());
    if (!(span > 0.0)) continue;
    for (int a = 0; a < 3; ++a) {
      Eigen::VectorXd y(n);
      for (int s = 0; s < n; ++s) y[s] = res[s][a];
      const Eigen::VectorXd fit = h * h.colPivHouseholderQr().solve(y);
      const double explained = fit.squaredNorm();
      const double p = ChiSquareUpperTail(explained, 3);
      if (p < kThermalStructureP) {
        out->notes.push_back(std::string("the static ") + (sensor == 0 ? "accelerometer" : "gyro") + " " +
                             "xyz"[a] + " residuals follow temperature (a quadratic in dT explains chi-square " +
                             Num("%.1f", explained) + " for 3 degrees of freedom, p = " + Num("%.2g", p) +
                             "): structure left over, e.g. a higher degree or a thermometer lagging the sensor");
      }
    }
  }
}

}  // namespace

ThermalReport SolveThermalJoint(const std::vector<ThermalJointRun>& runs, const ThermalJointSpec& spec,
                                const ThermalParams& start_given, const JointOptions& opt) {
  CHECK(!runs.empty());
  const ThermalParams start = start_given.About(spec.reference_c);
  Layout l;
  LayOut(runs, start, &l);
  Built built;
  ceres::Solver::Summary last;
  bool cap_hit = false;
  for (int pass = 0;; ++pass) {
    Preintegrate(runs, spec, l);
    built = Build(runs, spec, opt, l);
    last = SolveJointCeres(*built.problem, opt, ceres::DENSE_SCHUR, "joint thermal solve");
    if (WorstCorrection(runs, spec, l) <= opt.relinearize_angle_rad) break;
    // Four times the joint problem's cap: the start (each run's constant
    // fit through its drift) is far from the solution on MEMS ramps, whose
    // re-integrations settle in about 12 passes (20 degC/min, the README's
    // example); some never settle (a correction of 0.1 rad stays at
    // 5 degC/min): the campaign then fails with the reason.
    if (pass >= 4 * opt.max_relinearizations) {
      cap_hit = true;
      break;
    }
  }

  ThermalReport out;
  out.converged = last.termination_type == ceres::CONVERGENCE;
  out.termination = ceres::TerminationTypeToString(last.termination_type);
  out.iterations = static_cast<int>(last.iterations.size()) - 1;
  out.relinearization_cap_hit = cap_hit;
  out.route = "joint";
  out.reference_c = spec.reference_c;
  out.degree = *std::max_element(spec.group_degree.begin(), spec.group_degree.end());
  // The free blocks in column order: coefficients (group, k), the rate
  // term, the attitudes.
  std::vector<double*> blocks;
  std::array<std::array<int, kK>, kNumThermalGroups> column{};
  int columns = 0;
  for (int g = 0; g < kNumThermalGroups; ++g) {
    for (int k = 0; k < kK; ++k) {
      column[g][k] = -1;
      if (k > spec.group_degree[g] || !built.problem->HasParameterBlock(l.coef[g][k])) continue;
      column[g][k] = columns;
      blocks.push_back(l.coef[g][k]);
      columns += GroupSize(g);
    }
  }
  int tdot_column = -1;
  if (spec.gyro_bias_tdot && built.problem->HasParameterBlock(l.tdot)) {
    tdot_column = columns;
    blocks.push_back(l.tdot);
    columns += 3;
  }
  int attitude_columns = 0;
  for (const auto& qs : l.quat) {
    for (double* q : qs) {
      blocks.push_back(q);
      attitude_columns += 3;
    }
  }
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = blocks;
  double cost = 0.0;
  ceres::CRSMatrix crs;
  built.problem->Evaluate(eo, &cost, nullptr, nullptr, &crs);
  Eigen::MatrixXd j = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int r = 0; r < crs.num_rows; ++r) {
    for (int k = crs.rows[r]; k < crs.rows[r + 1]; ++k) j(r, crs.cols[k]) = crs.values[k];
  }
  CHECK_EQ(j.cols(), columns + attitude_columns);
  const JacobianCovariance jc = CovarianceOfJacobian(j);
  out.chi_square = 2.0 * cost;
  const int determined = static_cast<int>(std::count(jc.deficient.begin(), jc.deficient.end(), false));
  out.degrees_of_freedom = crs.num_rows - determined;
  out.p_value = out.degrees_of_freedom > 0 ? ChiSquareUpperTail(out.chi_square, out.degrees_of_freedom) : 1.0;

  // Coefficient index -> its column (-1: not modelled).
  const int n = kNumParams * (out.degree + 1);
  std::vector<int> col(n, -1);
  out.coefficients.resize(n);
  for (int i = 0; i < kNumParams; ++i) {
    const int g = static_cast<int>(ThermalGroupOf(i));
    for (int k = 0; k <= out.degree; ++k) {
      ParamEstimate& e = out.coefficients[out.Index(i, k)];
      e.has_sigma = true;
      if (column[g][k] < 0) {
        e.value = 0.0;
        e.observable = false;
        e.reason = std::string("not modelled: group ") + ThermalGroupName(kThermalGroups[g]) + " at degree " +
                   std::to_string(spec.group_degree[g]);
        continue;
      }
      const int c = column[g][k] + i - GroupFirst(g);
      e.value = l.coef[g][k][i - GroupFirst(g)];
      if (jc.deficient[c]) {
        e.observable = false;
        e.reason = "not determined by the statics and turns at their temperatures";
      } else {
        e.sigma = std::sqrt(jc.covariance(c, c));
        col[out.Index(i, k)] = c;
      }
    }
  }
  out.correlation.assign(static_cast<size_t>(n) * n, std::nan(""));
  for (int a = 0; a < n; ++a) {
    for (int b = 0; b < n; ++b) {
      if (col[a] >= 0 && col[b] >= 0) {
        out.correlation[a * n + b] = jc.covariance(col[a], col[b]) / (*out.coefficients[a].sigma * *out.coefficients[b].sigma);
      }
    }
  }
  if (spec.gyro_bias_tdot) {
    for (int a = 0; a < 3; ++a) {
      ParamEstimate e;
      e.value = l.tdot[a];
      e.has_sigma = true;
      if (tdot_column < 0 || jc.deficient[tdot_column + a]) {
        e.observable = false;
        e.reason = "not determined: the statics' and turns' temperature rates do not separate it from the bias";
      } else {
        e.sigma = std::sqrt(jc.covariance(tdot_column + a, tdot_column + a));
      }
      out.gyro_bias_tdot.push_back(e);
    }
  }
  bool per_group = false;
  for (int g = 0; g < kNumThermalGroups; ++g) per_group = per_group || spec.group_degree[g] != out.degree;
  if (per_group) out.group_degree.assign(spec.group_degree.begin(), spec.group_degree.end());
  if (out.degrees_of_freedom > 0 && out.p_value < 1e-3) {
    out.notes.push_back("the joint thermal problem's residuals exceed their noise (chi-square " +
                        Num("%.1f", out.chi_square) + " for " + std::to_string(out.degrees_of_freedom) +
                        " degrees of freedom, p = " + Num("%.2g", out.p_value) +
                        "): a higher degree, run-to-run changes beyond the thermal model, or noise levels too low");
  }
  CheckResidualStructure(built, spec.reference_c, &out);
  return out;
}

}  // namespace simucal
