#include "problems/joint_problem.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <utility>

#include <ceres/ceres.h>
#include <Eigen/Dense>

#include "cost_functions/attitude_prior_cost.h"
#include "cost_functions/extended_static_cost.h"
#include "cost_functions/motion_link_cost.h"
#include "cost_functions/motion_preintegration.h"
#include "cost_functions/rotation.h"
#include "cost_functions/static_cost.h"
#include "cost_functions/turn_angle_prior_cost.h"
#include "cost_functions/turn_cost.h"
#include "problems/ceres_solve.h"
#include "problems/jacobian_covariance.h"
#include "problems/joint_whitening.h"
#include "src/base/cpu_time.h"
#include "src/base/error.h"
#include "src/base/statistics.h"
#include "src/model/frames.h"
#include "src/model/sensor_model.h"
#include "cost_functions/turn_preintegration.h"

namespace simucal {

namespace {

// CPU time of the thread (the stage profile's clock).
double SecondsSince(ThreadCpuClock::time_point start) { return CpuSecondsSince(start); }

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

// The whitened Jacobian at the current blocks (tangent space), dense: the
// rows of residual_blocks in that order, or (empty) of every residual block
// in the order they were added.
Eigen::MatrixXd JacobianOf(ceres::Problem& problem, const std::vector<double*>& blocks,
                           const std::vector<ceres::ResidualBlockId>& residual_blocks = {}) {
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = blocks;
  eo.residual_blocks = residual_blocks;
  ceres::CRSMatrix crs;
  problem.Evaluate(eo, nullptr, nullptr, nullptr, &crs);
  Eigen::MatrixXd j = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int r = 0; r < crs.num_rows; ++r) {
    for (int k = crs.rows[r]; k < crs.rows[r + 1]; ++k) j(r, crs.cols[k]) = crs.values[k];
  }
  return j;
}

// The median of chi-square(k) / k (Wilson-Hilferty): a variance estimate
// with k degrees of freedom has this median over its true value.
// What a campaign must add to observe an extended term, by group.
std::string MissingExtendedMeasurement(ExtGroup g) {
  switch (g) {
    case ExtGroup::kGyroGSens:
      return "needs statics with every axis up and down (the specific force along each axis, both signs), "
             "so that G f separates from the gyro biases";
    case ExtGroup::kAccK2:
      return "needs statics with this accelerometer up, down and horizontal whose tilts are tied together by "
             "turns (the rotation series): on set-up statics alone k2 g^2 is not told apart from the bias";
    case ExtGroup::kAccLever:
      return "needs turns at rate about axes across the accelerometer, with samples during the rotation (the "
             "velocity link of each turn): turns about at least two axes, each accelerometer off the axis";
    case ExtGroup::kTimeOffset:
      return "needs turns about horizontal axes (a delay of the gyros tilts the rest reaction during the turn)";
  }
  return "";
}

double ChiSquareMedianOverDof(int k) {
  const double c = 1.0 - 2.0 / (9.0 * k);
  return c * c * c;
}

}  // namespace

NoiseLevels ResolveNoise(const std::optional<NoiseSpec>& given, const RunMeasurements& m) {
  NoiseLevels n;
  if (given) {
    n.arw_rad_sqrt_s = given->arw_rad_sqrt_s();
    n.vrw_mps_sqrt_s = given->vrw_mps_sqrt_s();
    return n;
  }
  n.measured = true;
  Vec3<double> arw, vrw;
  for (int j = 0; j < 3; ++j) {
    std::vector<double> gyro2, acc2;
    for (const StaticMeasurement& s : m.statics) {
      if (s.noise_blocks < kMinNoiseBlocks) continue;
      const double unbias = ChiSquareMedianOverDof(s.noise_blocks - 1);
      gyro2.push_back(s.gyro_density_rad_sqrt_s[j] * s.gyro_density_rad_sqrt_s[j] / unbias);
      acc2.push_back(s.acc_density_mps_sqrt_s[j] * s.acc_density_mps_sqrt_s[j] / unbias);
    }
    if (gyro2.empty()) {
      // No static long enough for blocks: the single samples' scatter.
      std::vector<double> a, v;
      for (const StaticMeasurement& s : m.statics) {
        for (int k = 0; k < 3; ++k) {
          a.push_back(s.gyro_sample_sigma_radps[k] * std::sqrt(s.mean_dt_s));
          v.push_back(s.acc_sample_sigma_mps2[k] * std::sqrt(s.mean_dt_s));
        }
      }
      n.arw_rad_sqrt_s = Median(a);
      n.vrw_mps_sqrt_s = Median(v);
      return n;
    }
    arw[j] = std::sqrt(Median(gyro2));
    vrw[j] = std::sqrt(Median(acc2));
  }
  n.arw_axes_rad_sqrt_s = arw;
  n.vrw_axes_mps_sqrt_s = vrw;
  n.arw_rad_sqrt_s = std::sqrt(arw.squaredNorm() / 3.0);
  n.vrw_mps_sqrt_s = std::sqrt(vrw.squaredNorm() / 3.0);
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

// ---------------------------------------------------------------------------
// Parameter layout.

// One run's parameter blocks: pointers into the arena of the problem's
// BlockLayout. The scale-and-misalignment blocks are those of every run
// when the runs share them.
struct RunBlocks {
  double* acc_bias = nullptr;
  double* gyro_bias = nullptr;
  double* acc_scale_misalign = nullptr;
  double* gyro_scale_misalign = nullptr;
  std::vector<double*> quat;               // one attitude per static, [w, x, y, z]
  std::vector<PreintegratedTurn> turns;    // at the gyro parameters of the current pass
  // The extended model (JointInput::extended active): the 22 terms in the
  // flat layout, group g at ext + ExtGroupOffset(g), and the motions
  // preintegrated at the current parameters (instead of `turns`).
  double* ext = nullptr;
  unsigned ext_groups = 0;
  std::vector<PreintegratedMotion> motions;

  Triad Gyro() const { return TriadFromBlocks<Sensor::kGyro>(gyro_bias, gyro_scale_misalign); }
  Triad Acc() const { return TriadFromBlocks<Sensor::kAcc>(acc_bias, acc_scale_misalign); }
  Extended Ext() const { return ExtendedFromBlock(ext, ext_groups); }
  double* Group(ExtGroup g) const { return ext + ExtGroupOffset(g); }
};

// Every parameter block of the problem in one arena allocated once (Ceres
// BALProblem style), in a fixed layout: the shared scale-and-misalignment
// blocks first (pooled), then per run its biases, its own
// scale-and-misalignment blocks (not pooled) and its attitudes. Not
// copyable: the blocks point into the arena.
struct BlockLayout {
  std::vector<double> arena;
  bool shared = false;  // the runs share the scale-and-misalignment blocks
  std::vector<RunBlocks> runs;

  BlockLayout() = default;
  BlockLayout(const BlockLayout&) = delete;
  BlockLayout& operator=(const BlockLayout&) = delete;
  BlockLayout(BlockLayout&&) = default;
};

// The blocks at the start: each run's closed-form values and attitudes;
// shared blocks start from the first run's values.
BlockLayout LayOutBlocks(const PooledInput& pin) {
  constexpr int kScaleMisalign = kAccScaleMisalignSize + kGyroScaleMisalignSize;
  BlockLayout out;
  out.shared = pin.share_scale_and_angles && pin.runs.size() > 1;
  size_t arena_size = out.shared ? kScaleMisalign : 0;
  for (const JointInput& in : pin.runs) {
    CHECK(in.measurements != nullptr);
    CHECK_EQ(in.initial_attitudes.size(), in.measurements->statics.size());
    arena_size += 2 * kBiasBlockSize + (out.shared ? 0 : kScaleMisalign) + 4 * in.measurements->statics.size();
    if (in.extended.active) arena_size += kNumExtParams;
  }
  out.arena.assign(arena_size, 0.0);
  double* next = out.arena.data();
  auto take = [&](int n) {
    double* p = next;
    next += n;
    return p;
  };
  double* const shared_acc = out.shared ? take(kAccScaleMisalignSize) : nullptr;
  double* const shared_gyro = out.shared ? take(kGyroScaleMisalignSize) : nullptr;
  double scratch[kGyroScaleMisalignSize];  // later runs' start values of shared blocks
  out.runs.resize(pin.runs.size());
  for (size_t r = 0; r < pin.runs.size(); ++r) {
    const JointInput& in = pin.runs[r];
    RunBlocks& b = out.runs[r];
    b.acc_bias = take(kBiasBlockSize);
    b.gyro_bias = take(kBiasBlockSize);
    b.acc_scale_misalign = out.shared ? shared_acc : take(kAccScaleMisalignSize);
    b.gyro_scale_misalign = out.shared ? shared_gyro : take(kGyroScaleMisalignSize);
    const bool own_start = !out.shared || r == 0;
    TriadToBlocks<Sensor::kAcc>(in.initial.acc, b.acc_bias, own_start ? b.acc_scale_misalign : scratch);
    TriadToBlocks<Sensor::kGyro>(in.initial.gyro, b.gyro_bias, own_start ? b.gyro_scale_misalign : scratch);
    for (size_t s = 0; s < in.measurements->statics.size(); ++s) {
      b.quat.push_back(take(4));
      AttitudeToQuaternion(in.initial_attitudes[s], b.quat.back());
    }
    b.turns.resize(in.measurements->turns.size());
    if (in.extended.active) {
      b.ext = take(kNumExtParams);
      b.ext_groups = in.extended.groups;
      ExtendedToBlock(in.extended.initial, b.ext);
      b.motions.resize(in.measurements->turns.size());
    }
  }
  CHECK_EQ(next, out.arena.data() + out.arena.size());
  return out;
}

// The Jacobian columns (tangent space) of the blocks, in the order of
// `blocks`: shared scale-and-misalignment blocks, then per run [acc bias,
// gyro bias(, acc and gyro scale-and-misalignment)], then every run's
// attitudes (3 columns each).
struct Columns {
  std::vector<double*> blocks;
  bool shared = false;
  std::vector<int> first_column;  // of each run's acc bias
  std::vector<int> quat_column;   // of each run's first attitude
  // Extended model: per run the first column of each estimated group (-1:
  // not a column); the lever arms have 6 (accelerometers y' and z', x' the
  // origin).
  std::vector<std::array<int, kNumExtGroups>> ext_column;
  int total = 0;                  // every column: the free parameters

  // Column of extended term i (flat layout) of run r; -1 when it has none.
  int OfExtended(size_t r, int i) const {
    if (ext_column.empty()) return -1;
    const ExtGroup g = ExtendedParamTable()[i].group;
    const int first = ext_column[r][static_cast<int>(g)];
    if (first < 0) return -1;
    const int k = i - ExtGroupOffset(g);
    if (g != ExtGroup::kAccLever) return first + k;
    return k < 3 ? -1 : first + k - 3;
  }

  // Column of parameter i (ParamTable() order) of run r: the blocks
  // [acc bias, acc scale-and-misalignment, gyro bias, gyro ...] in that order
  // hold the 21 parameters in ParamTable() order (src/model/params.h).
  int Of(size_t r, int i) const {
    const int own = first_column[r];
    const int own_scale_misalign = own + 2 * kBiasBlockSize;
    if (i < kBiasBlockSize) return own + i;  // acc bias
    if (i < kAccBlockSize) {                 // acc scale and angles
      const int k = i - kBiasBlockSize;
      return shared ? k : own_scale_misalign + k;
    }
    const int g = i - kAccBlockSize;
    if (g < kBiasBlockSize) return own + kBiasBlockSize + g;  // gyro bias
    const int k = g - kBiasBlockSize;                         // gyro scale and angles
    return shared ? kAccScaleMisalignSize + k : own_scale_misalign + kAccScaleMisalignSize + k;
  }
};

// The tangent size of an estimated extended group's block (the lever
// arms' gauge: accelerometer x' held, kLeverGauge).
int ExtendedTangentSize(ExtGroup g) { return g == ExtGroup::kAccLever ? 6 : ExtGroupSize(g); }

// `problem` (when given) tells which extended blocks the problem holds: a
// group no measurement uses (the time offset without motions) has no column.
Columns ColumnsOf(const BlockLayout& layout, const ceres::Problem* problem = nullptr) {
  Columns c;
  c.shared = layout.shared;
  const size_t n_runs = layout.runs.size();
  if (c.shared) {
    c.blocks.push_back(layout.runs[0].acc_scale_misalign);
    c.blocks.push_back(layout.runs[0].gyro_scale_misalign);
  }
  int column = c.shared ? kAccScaleMisalignSize + kGyroScaleMisalignSize : 0;
  c.first_column.resize(n_runs);
  for (size_t r = 0; r < n_runs; ++r) {
    const RunBlocks& b = layout.runs[r];
    c.first_column[r] = column;
    c.blocks.push_back(b.acc_bias);
    c.blocks.push_back(b.gyro_bias);
    column += 2 * kBiasBlockSize;
    if (!c.shared) {
      c.blocks.push_back(b.acc_scale_misalign);
      c.blocks.push_back(b.gyro_scale_misalign);
      column += kAccScaleMisalignSize + kGyroScaleMisalignSize;
    }
  }
  c.quat_column.resize(n_runs);
  for (size_t r = 0; r < n_runs; ++r) {
    c.quat_column[r] = column;
    for (double* q : layout.runs[r].quat) c.blocks.push_back(q);
    column += 3 * static_cast<int>(layout.runs[r].quat.size());
  }
  for (size_t r = 0; r < n_runs; ++r) {
    const RunBlocks& b = layout.runs[r];
    if (b.ext == nullptr) continue;
    c.ext_column.resize(n_runs, {-1, -1, -1, -1});
    for (ExtGroup g : kExtGroups) {
      if (!(b.ext_groups & ExtGroupBit(g))) continue;
      if (problem != nullptr && !problem->HasParameterBlock(b.Group(g))) continue;
      c.ext_column[r][static_cast<int>(g)] = column;
      c.blocks.push_back(b.Group(g));
      column += ExtendedTangentSize(g);
    }
  }
  c.total = column;
  return c;
}

// ---------------------------------------------------------------------------
// Residuals.

// The measurement types of the problem (the yaw gauge of a handheld session
// is not a measurement and is none of them). The attitude priors are the
// table's stated accuracy (turntable_accuracy_deg), not a measurement of
// this run: observability is also judged without them. The turn angle
// priors are the table's encoder, a measurement.
// kMotionLink: the extended model's turn, its rotation and velocity links
// in one block of 6 (JointInput::extended).
enum class Measurement { kStaticAcc, kStaticGyro, kTurn, kAttitudePrior, kTurnAnglePrior, kMotionLink };
constexpr Measurement kMeasurements[] = {Measurement::kStaticAcc, Measurement::kStaticGyro, Measurement::kTurn,
                                         Measurement::kAttitudePrior, Measurement::kTurnAnglePrior,
                                         Measurement::kMotionLink};

// How a measurement type is named in the results.
struct MeasurementNames {
  const char* fit;       // JointResult::by_type
  const char* residual;  // JointResult::residual_list (REPORT.json residuals)
  const char* before;    // in an outlier note, before the step id ...
  const char* after;     // ... and after it
};

const MeasurementNames& NamesOf(Measurement m) {
  static const MeasurementNames kNames[] = {
      {"static accelerometer means", "static accelerometers", "static", " accelerometers"},  // kStaticAcc
      {"static gyro means", "static gyros", "static", " gyros"},                             // kStaticGyro
      {"turns", "turn", "turn", ""},                                                        // kTurn
      {"attitude priors", "attitude prior", "attitude prior", ""},                          // kAttitudePrior
      {"turn angle priors", "turn angle prior", "turn angle prior", ""},                    // kTurnAnglePrior
      {"turns", "turn", "turn", " (with its velocity link)"},                               // kMotionLink
  };
  return kNames[static_cast<int>(m)];
}

// One measurement's residual block and what it is.
struct ResidualRecord {
  ceres::ResidualBlockId id;
  Measurement type;
  size_t run;
  std::string step;  // the plan step (or handheld static/motion)
  int index = -1;      // of the static (static means, attitude prior) or turn (turn, turn angle prior)
  int rows = 3;        // residuals
  int first_row = 0;   // in the problem's Jacobian (every residual block in the order added)

  bool IsPrior() const { return type == Measurement::kAttitudePrior || type == Measurement::kTurnAnglePrior; }

  // For the outlier note: "run 1 static 'A3' accelerometers", "run 1 turn 'S1R2'".
  std::string Label() const {
    const MeasurementNames& names = NamesOf(type);
    return "run " + std::to_string(run + 1) + " " + names.before + " '" + step + "'" + names.after;
  }
};

struct BuiltProblem {
  std::unique_ptr<ceres::Problem> problem;
  std::vector<ResidualRecord> records;  // every measurement, in the order of the measurements
  std::vector<ceres::ResidualBlockId> gauges;  // the yaw gauges
  int residuals = 0;                    // every residual, the yaw gauge's included
};

// The whitened problem at the current blocks, with the turns preintegrated
// at the current gyro parameters (RunBlocks::turns).
BuiltProblem BuildProblem(const PooledInput& pin, const JointOptions& opt, BlockLayout& layout) {
  static ceres::QuaternionManifold* const kQuaternion = new ceres::QuaternionManifold;
  const Vec3<double> f_n = pin.runs[0].site.SpecificForce();
  BuiltProblem out;
  ceres::Problem::Options po;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  out.problem = std::make_unique<ceres::Problem>(po);
  ceres::Problem& problem = *out.problem;
  auto make_loss = [&]() { return MakeJointLoss(opt); };
  auto record = [&](ceres::ResidualBlockId id, Measurement type, size_t run, const std::string& step, size_t index,
                    int rows = 3) {
    out.records.push_back({id, type, run, step, static_cast<int>(index), rows, out.residuals});
    out.residuals += rows;
  };
  for (size_t r = 0; r < pin.runs.size(); ++r) {
    const JointInput& in = pin.runs[r];
    const RunMeasurements& m = *in.measurements;
    RunBlocks& b = layout.runs[r];
    const double prior_sigma = PriorSigmaRad(in.turntable_accuracy_deg, opt);
    const Vec3<double> omega_n = in.model_earth_rate ? in.site.EarthRate() : Vec3<double>::Zero();
    if (!in.model_earth_rate && !m.statics.empty()) {
      out.gauges.push_back(
          problem.AddResidualBlock(CreateYawGauge(in.initial_attitudes[0], 1e-3), nullptr, b.quat[0]));
      out.residuals += 1;
    }
    for (size_t s = 0; s < m.statics.size(); ++s) {
      const StaticMeasurement& st = m.statics[s];
      const Vec3<double> sigma_acc = StaticAccSigma(in.noise, st.duration_s, opt);
      const Vec3<double> sigma_gyro = StaticGyroSigma(in.noise, st.duration_s, opt);
      if (b.ext != nullptr) {
        record(problem.AddResidualBlock(StaticAccExtendedCost::Create(st.acc_mps2, sigma_acc, f_n, omega_n),
                                        make_loss(), b.acc_bias, b.acc_scale_misalign, b.Group(ExtGroup::kAccK2),
                                        b.Group(ExtGroup::kAccLever), b.quat[s]),
               Measurement::kStaticAcc, r, st.id, s);
        record(problem.AddResidualBlock(StaticGyroExtendedCost::Create(st.gyro_radps, sigma_gyro, omega_n, f_n),
                                        make_loss(), b.gyro_bias, b.gyro_scale_misalign,
                                        b.Group(ExtGroup::kGyroGSens), b.quat[s]),
               Measurement::kStaticGyro, r, st.id, s);
      } else {
        record(problem.AddResidualBlock(StaticAccCost::Create(st.acc_mps2, sigma_acc, f_n), make_loss(), b.acc_bias,
                                        b.acc_scale_misalign, b.quat[s]),
               Measurement::kStaticAcc, r, st.id, s);
        record(problem.AddResidualBlock(StaticGyroCost::Create(st.gyro_radps, sigma_gyro, omega_n), make_loss(),
                                        b.gyro_bias, b.gyro_scale_misalign, b.quat[s]),
               Measurement::kStaticGyro, r, st.id, s);
      }
      problem.SetManifold(b.quat[s], kQuaternion);
      if (in.plan != nullptr && st.step >= 0 && in.plan->IsSetUp(st.step)) {
        record(problem.AddResidualBlock(CreateTablePrior(in.plan->steps[st.step].Attitude(), prior_sigma),
                                        nullptr, b.quat[s]),
               Measurement::kAttitudePrior, r, st.id, s);
      }
    }
    for (size_t t = 0; t < m.turns.size(); ++t) {
      const TurnMeasurement& tm = m.turns[t];
      if (b.ext != nullptr) {
        const Mat6 w = MotionLinkSqrtInformation(in.noise.vrw_mps_sqrt_s, in.noise.arw_rad_sqrt_s,
                                                 b.motions[t].duration_s, f_n, opt.floor_turn_rad,
                                                 opt.floor_velocity_mps);
        record(problem.AddResidualBlock(MotionLinkCost::Create(b.motions[t], omega_n, f_n, w), make_loss(),
                                        b.acc_bias, b.acc_scale_misalign, b.gyro_bias, b.gyro_scale_misalign,
                                        b.Group(ExtGroup::kGyroGSens), b.Group(ExtGroup::kAccK2),
                                        b.Group(ExtGroup::kAccLever), b.Group(ExtGroup::kTimeOffset),
                                        b.quat[tm.static_before], b.quat[tm.static_after]),
               Measurement::kMotionLink, r, tm.id, t, 6);
      } else {
        const double sigma = TurnSigmaRad(in.noise, b.turns[t].duration_s, opt, tm.timing_sigma_rad);
        record(problem.AddResidualBlock(TurnCost::Create(b.turns[t], omega_n, sigma), make_loss(), b.gyro_bias,
                                        b.gyro_scale_misalign, b.quat[tm.static_before], b.quat[tm.static_after]),
               Measurement::kTurn, r, tm.id, t);
      }
      if (in.plan != nullptr && in.turn_angle_accuracy_deg && tm.step >= 0) {
        const Step& step = in.plan->steps[tm.step];
        const double angle_sigma = PriorSigmaRad(*in.turn_angle_accuracy_deg, opt);
        record(problem.AddResidualBlock(TurnAnglePriorCost::Create(GeoUnit(step.axis), step.Turn(), angle_sigma),
                                        nullptr, b.quat[tm.static_before], b.quat[tm.static_after]),
               Measurement::kTurnAnglePrior, r, tm.id, t, 1);
      }
    }
    if (b.ext != nullptr) {
      // Groups not estimated are held; the lever arms' gauge holds
      // accelerometer x' at the origin.
      static ceres::SubsetManifold* const kLeverGauge = new ceres::SubsetManifold(9, {0, 1, 2});
      for (ExtGroup g : kExtGroups) {
        double* block = b.Group(g);
        if (!problem.HasParameterBlock(block)) continue;
        if (!(b.ext_groups & ExtGroupBit(g))) {
          problem.SetParameterBlockConstant(block);
        } else if (g == ExtGroup::kAccLever) {
          problem.SetManifold(block, kLeverGauge);
        }
      }
    }
  }
  return out;
}

// ---------------------------------------------------------------------------
// The solve and its re-linearisations.

ceres::Solver::Summary RunCeres(ceres::Problem& problem, const JointOptions& opt, size_t n_runs) {
  const bool schur = n_runs > 1 || opt.schur_single_run;
  return SolveJointCeres(problem, opt, schur ? ceres::DENSE_SCHUR : ceres::DENSE_QR, "joint solve");
}

// The largest first-order correction of any turn at the current gyro
// parameters (rad): how far they moved from the preintegration point.
double WorstCorrection(const BlockLayout& layout) {
  double worst = 0.0;
  for (const RunBlocks& b : layout.runs) {
    if (b.ext != nullptr) {
      const MotionVector p = MotionParams(Params{b.Acc(), b.Gyro()}, b.Ext());
      for (const PreintegratedMotion& m : b.motions) {
        worst = std::max(worst, (m.body_jacobian * (p - m.p0)).norm());
      }
      continue;
    }
    double gyro_block[kGyroBlockSize];
    TriadToBlock<Sensor::kGyro>(b.Gyro(), gyro_block);
    for (const PreintegratedTurn& t : b.turns) worst = std::max(worst, CorrectionAngle(t, gyro_block));
  }
  return worst;
}

struct Solution {
  BuiltProblem built;  // of the last pass, at the solution
  double final_cost = 0.0;
  JointSolverSummary solver;
  double preintegration_s = 0.0;
  double solve_s = 0.0;
};

// Preintegrates the turns at the current gyro parameters, builds and solves;
// again from the solution while some turn's correction exceeds
// relinearize_angle_rad, at most max_relinearizations times.
// The largest first-order velocity correction of any motion of the
// extended model (m/s); zero without it.
double WorstVelocityCorrection(const BlockLayout& layout) {
  double worst = 0.0;
  for (const RunBlocks& b : layout.runs) {
    if (b.ext == nullptr) continue;
    const MotionVector p = MotionParams(Params{b.Acc(), b.Gyro()}, b.Ext());
    for (const PreintegratedMotion& m : b.motions) {
      worst = std::max(worst, (m.velocity_jacobian[0] * (p - m.p0)).norm());
    }
  }
  return worst;
}

Solution SolveRelinearizing(const PooledInput& pin, const JointOptions& opt, BlockLayout& layout) {
  Solution out;
  for (int pass = 0;; ++pass) {
    const auto pre_start = ThreadCpuClock::now();
    for (size_t r = 0; r < layout.runs.size(); ++r) {
      RunBlocks& b = layout.runs[r];
      if (b.ext != nullptr) {
        const JointInput& in = pin.runs[r];
        const Vec3<double> omega_n = in.model_earth_rate ? in.site.EarthRate() : Vec3<double>::Zero();
        const Params now{b.Acc(), b.Gyro()};
        const std::vector<TurnMeasurement>& turns = in.measurements->turns;
        for (size_t t = 0; t < turns.size(); ++t) b.motions[t] = PreintegrateMotion(turns[t], now, b.Ext(), omega_n);
        continue;
      }
      const Triad gyro_now = b.Gyro();
      const std::vector<TurnMeasurement>& turns = pin.runs[r].measurements->turns;
      for (size_t t = 0; t < turns.size(); ++t) b.turns[t] = Preintegrate(turns[t], gyro_now);
    }
    out.preintegration_s += SecondsSince(pre_start);
    const auto solve_start = ThreadCpuClock::now();
    out.built = BuildProblem(pin, opt, layout);
    const ceres::Solver::Summary summary = RunCeres(*out.built.problem, opt, layout.runs.size());
    out.solve_s += SecondsSince(solve_start);
    out.final_cost = summary.final_cost;
    JointSolverSummary& s = out.solver;
    if (pass == 0) s.initial_cost = summary.initial_cost;
    s.iterations += static_cast<int>(summary.iterations.size());
    s.termination = summary.termination_type;
    s.converged = summary.termination_type == ceres::CONVERGENCE;
    s.gradient_max_norm = summary.iterations.empty() ? 0.0 : summary.iterations.back().gradient_max_norm;
    s.brief_report = summary.BriefReport();
    s.full_report = summary.FullReport();
    if (WorstCorrection(layout) <= opt.relinearize_angle_rad &&
        WorstVelocityCorrection(layout) <= opt.relinearize_velocity_mps) {
      break;
    }
    if (pass >= opt.max_relinearizations) {
      s.relinearization_cap_hit = true;
      break;
    }
    ++s.relinearizations;
  }
  return out;
}

// ---------------------------------------------------------------------------
// The fit at the solution.

struct Fit {
  std::vector<JointResult::TypeFit> by_type;
  std::vector<std::string> outliers;
  std::vector<std::vector<JointResult::MeasurementResidual>> residuals;  // per run
};

// Chi-square by measurement type, every static and turn's whitened
// residual, and the measurements and priors beyond 4 sigma (RMS per
// component).
Fit EvaluateFit(const BuiltProblem& built, size_t n_runs) {
  ceres::Problem& problem = *built.problem;
  Fit fit;
  for (Measurement type : kMeasurements) {
    ceres::Problem::EvaluateOptions eo;
    for (const ResidualRecord& r : built.records) {
      if (r.type == type) eo.residual_blocks.push_back(r.id);
    }
    if (eo.residual_blocks.empty()) continue;
    if (type == Measurement::kMotionLink) {
      // Two types from one block: the rotation links (the first 3 whitened
      // residuals) and the velocity links given them (the last 3); before
      // any robust loss.
      double chi2[2] = {0.0, 0.0};
      for (ceres::ResidualBlockId id : eo.residual_blocks) {
        double res[6];
        problem.EvaluateResidualBlock(id, /*apply_loss_function=*/false, nullptr, res, nullptr);
        for (int i = 0; i < 6; ++i) chi2[i / 3] += res[i] * res[i];
      }
      const int n = 3 * static_cast<int>(eo.residual_blocks.size());
      fit.by_type.push_back({NamesOf(type).fit, chi2[0], n});
      fit.by_type.push_back({"velocity links", chi2[1], n});
      continue;
    }
    double cost = 0.0;
    problem.Evaluate(eo, &cost, nullptr, nullptr, nullptr);
    int rows = 0;
    for (const ResidualRecord& r : built.records) rows += r.type == type ? r.rows : 0;
    fit.by_type.push_back({NamesOf(type).fit, 2.0 * cost, rows});
  }
  fit.residuals.resize(n_runs);
  for (const ResidualRecord& r : built.records) {
    if (r.type == Measurement::kMotionLink) {
      double res[6];
      problem.EvaluateResidualBlock(r.id, /*apply_loss_function=*/false, nullptr, res, nullptr);
      double sum = 0.0;
      for (double x : res) sum += x * x;
      const double rms = std::sqrt(sum / 6.0);
      if (rms > 4.0) {
        char buf[64];
        std::snprintf(buf, sizeof(buf), ": residual %.1f sigma (RMS per component)", rms);
        fit.outliers.push_back(r.Label() + buf);
      }
      fit.residuals[r.run].push_back({r.step, "turn", {res[0], res[1], res[2]}});
      fit.residuals[r.run].push_back({r.step, "velocity link", {res[3], res[4], res[5]}});
      continue;
    }
    JointResult::MeasurementResidual what{r.step, NamesOf(r.type).residual};
    double* res = what.whitened;
    double cost = 0.0;
    problem.EvaluateResidualBlock(r.id, /*apply_loss_function=*/false, &cost, res, nullptr);
    double sum2 = 0.0;
    for (int k = 0; k < r.rows; ++k) sum2 += res[k] * res[k];
    const double rms = std::sqrt(sum2 / r.rows);
    if (rms > 4.0) {
      char buf[64];
      std::snprintf(buf, sizeof(buf), r.rows > 1 ? ": residual %.1f sigma (RMS per component)" : ": residual %.1f sigma",
                    rms);
      fit.outliers.push_back(r.Label() + buf);
    }
    if (!r.IsPrior()) fit.residuals[r.run].push_back(what);
  }
  return fit;
}

// ---------------------------------------------------------------------------
// Covariance: white noise, the measurements alone, the bias instability.

struct Covariances {
  JacobianCovariance white;  // every residual: the information of the whole problem
  // Without the attitude priors (the yaw gauge kept: it fixes a gauge, it
  // is not information). Absent when the problem has no attitude prior.
  std::optional<JacobianCovariance> measurements;
  // white.covariance plus the bias instability's part (the sandwich);
  // absent without imu.bias_instability.
  std::optional<Eigen::MatrixXd> with_instability;
  // The chi-square's excess over the degrees of freedom that the
  // instability makes, tr(C K), and tr(C K C K), K = B^T M B (see
  // InstabilityCovariance); 0 without it.
  double chi_square_excess = 0.0, chi_square_excess_square = 0.0;
};

// The bias instability's part of the covariance. The problem is whitened
// for white noise only; a Gauss-Markov bias adds to every static mean and
// every turn's mean gyro rate an error d_k (the process's mean over the
// summary's interval minus its mean over the run, which the truth holds)
// that enters the residuals exactly as the bias parameters of the same
// residual blocks do: residual change B d, B's column k the Jacobian's bias
// column of d_k's axis restricted to the rows of d_k's block. The
// Gauss-Newton step then moves the estimate by -P J^T B d (P the white
// covariance, J the whitened Jacobian), so the covariance is
//   P + P J^T B C B^T J P,   C = cov(d) (BiasSummaryCovariance),
// one matrix product and no re-solves. Runs are independent processes.
// The same errors raise the chi-square: the fit's residuals are M e, M = I
// - J P J^T (the projector off the fitted directions), e of covariance
// I + B C B^T, so the chi-square has mean tr(M) + tr(C K) and variance
// 2 (tr(M) + 2 tr(C K) + tr(C K C K)), K = B^T M B = B^T B - (J^T B)^T P
// (J^T B), n x n and no residual-sized matrix (the misfit test's moments,
// JointResult::chi_square_mean).
void InstabilityCovariance(const Eigen::MatrixXd& j, const Eigen::MatrixXd& p, const BuiltProblem& built,
                           const PooledInput& pin, const Columns& columns, Covariances* out) {
  struct Entry {
    size_t run;
    BiasSummary summary;
    int row0, column;
  };
  std::vector<Entry> entries;
  for (const ResidualRecord& r : built.records) {
    const JointInput& in = pin.runs[r.run];
    if (!in.bias_instability) continue;
    const RunMeasurements& m = *in.measurements;
    int sensor = -1;
    double t0 = 0.0, t1 = 0.0;
    if (r.type == Measurement::kStaticAcc || r.type == Measurement::kStaticGyro) {
      sensor = r.type == Measurement::kStaticAcc ? 0 : 1;
      t0 = m.statics[r.index].t_start;
      t1 = m.statics[r.index].t_end;
    } else if (r.type == Measurement::kTurn) {
      sensor = 1;
      t0 = m.turns[r.index].t_start;
      t1 = m.turns[r.index].t_end;
    } else {
      continue;  // priors hold no sensor output
    }
    for (int axis = 0; axis < 3; ++axis) {
      const int param = (sensor == 0 ? 0 : kAccBlockSize) + axis;  // ParamTable(): acc_bias_*, gyro_bias_*
      entries.push_back({r.run, {sensor, axis, t0, t1}, r.first_row, columns.Of(r.run, param)});
    }
  }
  const int n = static_cast<int>(entries.size());
  Eigen::MatrixXd jtb = Eigen::MatrixXd::Zero(j.cols(), n);
  for (int k = 0; k < n; ++k) {
    const Entry& e = entries[k];
    const int rows = 3;  // static means and turns
    jtb.col(k) = j.middleRows(e.row0, rows).transpose() * j.block(e.row0, e.column, rows, 1);
  }
  Eigen::MatrixXd c = Eigen::MatrixXd::Zero(n, n);
  for (size_t r = 0; r < pin.runs.size(); ++r) {
    const JointInput& in = pin.runs[r];
    if (!in.bias_instability) continue;
    std::vector<int> index;
    std::vector<BiasSummary> summaries;
    for (int k = 0; k < n; ++k) {
      if (entries[k].run != r) continue;
      index.push_back(k);
      summaries.push_back(entries[k].summary);
    }
    const Eigen::MatrixXd cr = BiasSummaryCovariance(summaries, *in.bias_instability, in.measurements->t_begin_s,
                                                     in.measurements->t_end_s);
    for (size_t a = 0; a < index.size(); ++a) {
      for (size_t b = 0; b < index.size(); ++b) c(index[a], index[b]) = cr(a, b);
    }
  }
  const Eigen::MatrixXd g = p * jtb;
  out->with_instability = p + g * c * g.transpose();
  // B^T B: columns of one residual block (its three axes) overlap, others not.
  Eigen::MatrixXd k = -jtb.transpose() * g;
  for (int a = 0; a < n; ++a) {
    for (int b = 0; b < n; ++b) {
      if (entries[a].row0 != entries[b].row0 || entries[a].run != entries[b].run) continue;
      k(a, b) += j.col(entries[a].column).segment<3>(entries[a].row0).dot(j.col(entries[b].column).segment<3>(entries[b].row0));
    }
  }
  const Eigen::MatrixXd ck = c * k;
  out->chi_square_excess = ck.trace();
  out->chi_square_excess_square = ck.cwiseProduct(ck.transpose()).sum();
}

Covariances CovariancesOf(const BuiltProblem& built, const PooledInput& pin, const Columns& columns,
                          bool measurement_sigmas) {
  ceres::Problem& problem = *built.problem;
  Covariances out;
  const Eigen::MatrixXd j = JacobianOf(problem, columns.blocks);
  CHECK_EQ(j.rows(), built.residuals);
  out.white = CovarianceOfJacobian(j);
  std::vector<ceres::ResidualBlockId> measured = built.gauges;
  bool priors = false;
  for (const ResidualRecord& r : built.records) {
    if (r.type == Measurement::kAttitudePrior) {
      priors = true;
    } else {
      measured.push_back(r.id);
    }
  }
  if (priors && measurement_sigmas) {
    out.measurements = CovarianceOfJacobian(JacobianOf(problem, columns.blocks, measured));
  }
  bool instability = false;
  for (const JointInput& in : pin.runs) instability = instability || in.bias_instability.has_value();
  if (instability) InstabilityCovariance(j, out.white.covariance, built, pin, columns, &out);
  return out;
}

// ---------------------------------------------------------------------------
// Observability and sigma of one run's 21 parameters.

struct Uncertainty {
  Eigen::Matrix<double, kNumParams, kNumParams> covariance;
  std::array<double, kNumParams> sigma;
  std::array<bool, kNumParams> observable;
  std::array<bool, kNumParams> weakly_observed{};
  std::array<std::string, kNumParams> reason;
  std::array<double, kNumParams> sigma_measurements{};
};

// Without a covariance (JointOptions::covariance false): NaN, not observable.
Uncertainty NoUncertainty() {
  Uncertainty u;
  u.covariance.setConstant(std::numeric_limits<double>::quiet_NaN());
  u.sigma.fill(std::numeric_limits<double>::quiet_NaN());
  u.sigma_measurements.fill(std::numeric_limits<double>::quiet_NaN());
  u.observable.fill(false);
  return u;
}

// An accelerometer's bias and scale factor are told apart by its readings
// near +g and -g (method.md 5.1: up/down is optimal, the levelling errors
// enter at second order). Without a static whose measured up lies within
// 45 deg of the axis (cos 45 deg of the up/down lever arm), or of its
// opposite, they are separated only through the tilts of the other statics,
// which the other sensors' calibration and the motions between the statics
// must supply: the sigma then says what the model believes about those, not
// what this axis measured. Empty when both are there; else which is missing.
std::string UpDownGap(const RunMeasurements& m, const Triad& acc, const ParamInfo& info) {
  if (info.sensor != Sensor::kAcc || info.field == Field::kMisalign || m.statics.empty()) return "";
  const int axis = info.index;
  double highest = -1.0, lowest = 1.0;
  for (const StaticMeasurement& s : m.statics) {
    const Vec3<double> f = Correct(acc, s.acc_mps2);  // specific force in b: up
    const double c = f[axis] / f.norm();             // cos of the angle from up
    highest = std::max(highest, c);
    lowest = std::min(lowest, c);
  }
  constexpr double kCos45 = 0.7071067811865476;
  const char* name = "xyz" + axis;
  char buf[160];
  if (highest < kCos45) {
    std::snprintf(buf, sizeof(buf), "no static has accelerometer %c within 45 deg of up (nearest %.0f deg)", *name,
                  std::acos(highest) / kDegToRad);
    return buf;
  }
  if (lowest > -kCos45) {
    std::snprintf(buf, sizeof(buf), "no static has accelerometer %c within 45 deg of down (nearest %.0f deg)", *name,
                  180.0 - std::acos(lowest) / kDegToRad);
    return buf;
  }
  return "";
}

// Judged in this order, the reason naming the measurement that would
// observe the parameter:
// - rank-deficient with every residual: sigma NaN, not observable;
// - rank-deficient without the attitude priors: the table's stated accuracy
//   alone fixes it, which is no calibration: sigma NaN, not observable;
// - the priors give most of its information: its white sigma with them is
//   below 1/sqrt(2) of its sigma from the measurements alone, i.e. more than
//   half its information (1 / sigma^2) is the priors': weakly observed (a
//   numeric sigma, observable, flagged); likewise an accelerometer bias or
//   scale factor without a static near its up or its down (UpDownGap: a
//   handheld session has no priors, and there the motions between statics
//   carry the tilts instead);
// - a sigma above the expected magnitude (imu.expected, else the grade's
//   typical magnitude): not observable with its numeric sigma.
Uncertainty Diagnose(const Covariances& cov, const Columns& columns, size_t run, const JointInput& in,
                     const Triad& acc) {
  const Eigen::MatrixXd& full = cov.with_instability ? *cov.with_instability : cov.white.covariance;
  Uncertainty u;
  for (int i = 0; i < kNumParams; ++i) {
    for (int k = 0; k < kNumParams; ++k) u.covariance(i, k) = full(columns.Of(run, i), columns.Of(run, k));
  }
  for (int i = 0; i < kNumParams; ++i) {
    const ParamInfo& info = ParamTable()[i];
    const int c = columns.Of(run, i);
    u.observable[i] = true;
    u.sigma[i] = std::sqrt(std::max(u.covariance(i, i), 0.0));
    const double white_sigma = std::sqrt(std::max(cov.white.covariance(c, c), 0.0));
    u.sigma_measurements[i] = white_sigma;
    if (cov.measurements) {
      u.sigma_measurements[i] = cov.measurements->deficient[c]
                                    ? std::numeric_limits<double>::quiet_NaN()
                                    : std::sqrt(std::max(cov.measurements->covariance(c, c), 0.0));
    }
    char buf[256];
    if (cov.white.deficient[c]) {
      u.sigma[i] = std::numeric_limits<double>::quiet_NaN();
      u.observable[i] = false;
      u.reason[i] = "rank-deficient: the campaign does not determine it; " + MissingMeasurement(info);
      continue;
    }
    if (!std::isfinite(u.sigma_measurements[i])) {
      u.sigma[i] = std::numeric_limits<double>::quiet_NaN();
      u.observable[i] = false;
      u.reason[i] = "determined only by the attitude priors (turntable_accuracy_deg); " + MissingMeasurement(info);
      continue;
    }
    // Sigmas compare as information, 1 / sigma^2: below 1/sqrt(2) of the
    // other, more than half of it comes from what the other leaves out.
    constexpr double kMostInformation = 0.7071067811865476;  // 1 / sqrt(2)
    if (white_sigma < kMostInformation * u.sigma_measurements[i]) {
      u.weakly_observed[i] = true;
      std::snprintf(buf, sizeof(buf),
                    "weakly observed: the attitude priors (turntable_accuracy_deg) give most of its information "
                    "(sigma %.3g with them, %.3g from the measurements alone, SI); ",
                    white_sigma, u.sigma_measurements[i]);
      u.reason[i] = buf + MissingMeasurement(info);
    } else if (const std::string why = UpDownGap(*in.measurements, acc, info); !why.empty()) {
      u.weakly_observed[i] = true;
      u.reason[i] = "weakly observed: " + why + "; its bias and scale factor are told apart only through the "
                    "attitudes of the other statics; " + MissingMeasurement(info);
    }
    if (in.expected && u.sigma[i] > in.expected->ForParam(i)) {
      if (in.expected_source.empty()) {
        std::snprintf(buf, sizeof(buf), "sigma %.3g exceeds the expected magnitude %.3g (SI); ", u.sigma[i],
                      in.expected->ForParam(i));
      } else {
        std::snprintf(buf, sizeof(buf), "sigma %.3g exceeds the expected magnitude %.3g (SI, %s); ", u.sigma[i],
                      in.expected->ForParam(i), in.expected_source.c_str());
      }
      u.observable[i] = false;
      u.reason[i] = buf + MissingMeasurement(info);
    }
  }
  return u;
}

// JointResult::response of run `run`: for every static and turn of that
// run, C J_k^T J_k[:, bias] with J_k the rows of its residual block.
Eigen::MatrixXd ResponseToSummaries(const BuiltProblem& built, const Columns& columns, const JacobianCovariance& jc,
                                    size_t run, const RunMeasurements& m) {
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = columns.blocks;
  std::vector<int> first_column;  // of the summary's three columns in the response
  std::vector<int> bias_column;   // of the bias block it adds to
  int statics = 0, turns = 0;
  const int n_statics = static_cast<int>(m.statics.size());
  for (const ResidualRecord& r : built.records) {
    if (r.run != run) continue;
    if (r.type == Measurement::kStaticAcc) {
      first_column.push_back(6 * statics);
      bias_column.push_back(columns.Of(run, 0));
    } else if (r.type == Measurement::kStaticGyro) {
      first_column.push_back(6 * statics++ + 3);
      bias_column.push_back(columns.Of(run, kAccBlockSize));
    } else if (r.type == Measurement::kTurn) {
      first_column.push_back(6 * n_statics + 3 * turns++);
      bias_column.push_back(columns.Of(run, kAccBlockSize));
    } else {
      continue;
    }
    eo.residual_blocks.push_back(r.id);
  }
  CHECK_EQ(statics, n_statics);
  CHECK_EQ(turns, static_cast<int>(m.turns.size()));
  ceres::CRSMatrix crs;
  built.problem->Evaluate(eo, nullptr, nullptr, nullptr, &crs);
  Eigen::MatrixXd j = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int r = 0; r < crs.num_rows; ++r) {
    for (int k = crs.rows[r]; k < crs.rows[r + 1]; ++k) j(r, crs.cols[k]) = crs.values[k];
  }
  Eigen::MatrixXd params_cov(kNumParams, jc.covariance.cols());  // the 21 rows of C
  for (int i = 0; i < kNumParams; ++i) params_cov.row(i) = jc.covariance.row(columns.Of(run, i));
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(kNumParams, 6 * n_statics + 3 * turns);
  for (size_t k = 0; k < first_column.size(); ++k) {
    const auto rows = j.middleRows<3>(3 * static_cast<int>(k));
    out.middleCols<3>(first_column[k]) = params_cov * (rows.transpose() * rows.middleCols<3>(bias_column[k]));
  }
  return out;
}

// The extended terms of one run: sigma from the covariance where the term
// has a column that is not rank-deficient; the lever arm of accelerometer
// x' is the gauge (the origin), a group not estimated has no sigma.
void DiagnoseExtended(const JacobianCovariance* jc, const Columns& columns, size_t run, const RunBlocks& b,
                      JointResult* res) {
  res->extended_active = true;
  res->extended = b.Ext();
  res->extended_sigma.fill(std::numeric_limits<double>::quiet_NaN());
  res->extended_observable.fill(false);
  for (int i = 0; i < kNumExtParams; ++i) {
    const ExtGroup g = ExtendedParamTable()[i].group;
    std::string& reason = res->extended_reason[i];
    reason.clear();
    if (!(b.ext_groups & ExtGroupBit(g))) continue;  // not modelled: not reported
    const int c = columns.OfExtended(run, i);
    if (g == ExtGroup::kAccLever && i < ExtGroupOffset(g) + 3) {
      reason = "the gauge: accelerometer x' is the instrument origin (a displacement common to the three lever "
               "arms moves the origin, which no measurement of the unit sees)";
      continue;
    }
    if (jc == nullptr) continue;  // no covariance asked
    if (c < 0 || jc->deficient[c]) {
      reason = "rank-deficient: the campaign does not determine it; " + MissingExtendedMeasurement(g);
      continue;
    }
    res->extended_sigma[i] = std::sqrt(std::max(jc->covariance(c, c), 0.0));
    // A column the campaign barely sees is of full rank after scaling, with
    // a sigma of no use: beyond any unit's magnitude (kExtBeyondAnyUnit) it
    // is not observed.
    const double limit = kExtBeyondAnyUnit[static_cast<int>(g)];
    if (res->extended_sigma[i] > limit) {
      char buf[160];
      std::snprintf(buf, sizeof(buf), "sigma %.3g exceeds any unit's magnitude %.3g (SI); ", res->extended_sigma[i],
                    limit);
      reason = buf + MissingExtendedMeasurement(g);
      continue;
    }
    res->extended_observable[i] = true;
  }
}

}  // namespace

std::vector<JointResult> SolveJointPooled(const PooledInput& pin, const JointOptions& opt) {
  const size_t n_runs = pin.runs.size();
  CHECK_GT(n_runs, 0u);
  BlockLayout layout = LayOutBlocks(pin);
  Solution solution = SolveRelinearizing(pin, opt, layout);
  Fit fit = EvaluateFit(solution.built, n_runs);

  const auto cov_start = ThreadCpuClock::now();
  const Columns columns = ColumnsOf(layout, solution.built.problem.get());
  const std::optional<Covariances> cov =
      opt.covariance ? std::optional<Covariances>(CovariancesOf(solution.built, pin, columns, opt.measurement_sigmas))
                     : std::nullopt;
  std::vector<JointResult> results(n_runs);
  for (size_t r = 0; r < n_runs; ++r) {
    const RunBlocks& b = layout.runs[r];
    JointResult& res = results[r];
    res.params.acc = b.Acc();
    res.params.gyro = b.Gyro();
    const Uncertainty u = cov ? Diagnose(*cov, columns, r, pin.runs[r], res.params.acc) : NoUncertainty();
    res.covariance = u.covariance;
    if (cov && opt.response && b.ext == nullptr) {
      // The response of the white-noise solution (the instability enters through it).
      res.response = ResponseToSummaries(solution.built, columns, cov->white, r, *pin.runs[r].measurements);
    }
    res.sigma = u.sigma;
    res.observable = u.observable;
    res.weakly_observed = u.weakly_observed;
    res.reason = u.reason;
    res.sigma_measurements = u.sigma_measurements;
    res.sigma_model = pin.runs[r].bias_instability ? kSigmaModelInstability : kSigmaModelWhite;
    for (size_t a = 0; a < b.quat.size(); ++a) {
      res.attitudes.push_back(QuaternionToAttitude(b.quat[a]));
      if (cov && opt.attitude_covariance) {
        const Eigen::MatrixXd& full = cov->with_instability ? *cov->with_instability : cov->white.covariance;
        const int q = columns.quat_column[r] + 3 * static_cast<int>(a);  // tangent space, delta in n
        res.attitude_sigma_rad.push_back(full.block<3, 3>(q, q).diagonal().cwiseMax(0.0).cwiseSqrt());
      }
    }
    // The fit of the whole problem.
    res.final_cost = solution.final_cost;
    res.residuals = solution.built.residuals;
    res.degrees_of_freedom = solution.built.residuals - columns.total;
    if (cov && cov->with_instability) {
      res.chi_square_mean = res.degrees_of_freedom + cov->chi_square_excess;
      res.chi_square_variance =
          2.0 * (res.degrees_of_freedom + 2.0 * cov->chi_square_excess + cov->chi_square_excess_square);
    }
    res.solver = solution.solver;
    res.by_type = fit.by_type;
    res.outliers = fit.outliers;
    res.residual_list = std::move(fit.residuals[r]);
    if (b.ext != nullptr) DiagnoseExtended(cov ? &cov->white : nullptr, columns, r, b, &res);
    res.preintegration_s = solution.preintegration_s;
    res.solve_s = solution.solve_s;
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
