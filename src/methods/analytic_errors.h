// Analytic error relations of the closed-form methods (issue 3, item 4;
// method.md 5.1-5.5): the methodological (noise-free) error each method
// makes, predicted from the truth, the realised table (true attitude of
// every static), the site and the plan, without simulating samples.
//
// Every relation is the first-order sensitivity of a stage's estimate to
// the error of what the stage takes as known: cos phi (stage 1), the
// pair's normalised readings (stage 2), the coefficient matrix H (scalar
// method), the alignment (stage 3), the alignment and the residual sensor
// errors (stage 4). Those input errors are evaluated from the model of the
// data (the truth, or at iteration k the residual model left by the
// predicted iterations 1..k-1) and the true attitudes, exactly in the
// table's deviation and to first order in the sensor errors, unless the
// comment beside the code says otherwise. Derivations are in
// analytic_errors.cc beside each relation.
#pragma once

#include <array>
#include <vector>

#include "src/data/campaign.h"
#include "src/methods/closed_form.h"

namespace simucal {

// A noise-free run as the relations see it.
struct AnalyticScene {
  Plan plan;
  Site site;
  std::vector<Mat3<double>> attitude;  // true L = C_b^n per plan step (statics)
  // Every turn lasts turn_s and follows the simulator's profile
  // (TurnProfileAngle, src/model/turn_profile.h) about its realised axis;
  // only stage 4 uses it.
  double turn_s = 20.0;
};

// The scene of a run with known truth; throws InputError when the truth
// lacks the attitude of a static of the plan.
AnalyticScene MakeAnalyticScene(const Plan& plan, const Site& site, const RunTruth& truth,
                                double turn_s);

// What a relation gives for a parameter.
enum class Relation {
  kNone,        // no relation (the method's options are not covered)
  kFirstOrder,  // a first-order prediction of the error
  kBound,       // only a bound on |error| (scalar method, measured direction)
};
const char* RelationName(Relation relation);

// Stage 2's predicted error of the angle theta between the two axes of each
// symmetric pair (0: x'y', 1: x'z', 2: y'z'), split into the in-plane part
// from the residual scale factors and biases of the pair (P9) and the
// out-of-plane part, the tilt of the pair's plane times the third
// accelerometer's reading error (P11).
struct Stage2Terms {
  Vec3<double> in_plane_rad = Vec3<double>::Zero();
  Vec3<double> out_of_plane_rad = Vec3<double>::Zero();
};

struct PredictedIteration {
  Params model;     // the sensor model of the data this iteration works on
  Params estimate;  // the residual model the relations predict it finds
  Params bound;     // Relation::kBound: |found - model| <= bound
  std::array<Relation, kNumParams> relation{};
  Stage2Terms stage2;  // sequential method only
};

struct AnalyticPrediction {
  std::vector<PredictedIteration> iterations;
  // The predicted calibration after iterations 1..N (composed, method.md 5.6).
  std::vector<Params> composed;
};

// Predicts options.iterations iterations of a method on a noise-free run
// whose sensors are `truth`. Iteration k applies the same relations to the
// residual model of the data corrected by the predicted iterations 1..k-1.
// Relations: sequential stages 1-4 first order (stage 4 kNone with
// programmed_azimuth); scalar method with programmed coefficients (P14)
// first order; scalar method with the measured direction a second-order
// bound for the accelerometers, stage 3 first order with the accelerometer
// errors taken as zero (they are of second order there), stage 4 kNone.
// Iteration k >= 2 is predicted only where iteration k - 1 was first order
// in every parameter (kNone otherwise).
AnalyticPrediction PredictClosedForm(ClosedFormMethod method, const Params& truth,
                                     const AnalyticScene& scene, const ClosedFormOptions& options);

// (P7) as an order of magnitude: the RMS over random table tilts (per-axis
// 1-sigma tilt_sigma_rad of the vertical) of the stage-1 errors of one
// up/down pair per axis, to first order in the tilt:
//   RMS d(kA_p) = tilt * sqrt(sum_{j != p} (S_pj^2 + (dw_j / g)^2) / 2),
//   RMS d(dw_p) = g * RMS d(kA_p),
// S_pj = a_pj + a_jp the angle coupling of axes p and j. Returned in the
// bias and scale fields of a triad (angles zero).
Triad Stage1ErrorScale(const Triad& acc, double gravity_mps2, double tilt_sigma_rad);

// The residual model of data from sensors `truth` corrected by
// `calibration`: A_r = A_c^-1 A_t, b_r = A_c^-1 (b_t - b_c), so that
// Compose(calibration, residual) = truth (method.md 5.6).
Triad ResidualModel(const Triad& truth, const Triad& calibration);
Params ResidualModel(const Params& truth, const Params& calibration);

}  // namespace simucal
