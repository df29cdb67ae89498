// The noise terms of an inertial sensor's Allan variance (IEEE Std 952-1997
// annex C), the uncertainty of the Allan variance estimates of a log with
// that noise, and the weighted fit of the terms to a measured curve.
//
// Terms, SI, for rates (rad/s; m/s^2 in brackets):
//   quantization Q, rad [m/s]                AVAR = 3 Q^2 / tau^2
//   white noise N, rad/s/sqrt(Hz) [m/s^2/sqrt(Hz)] (angle / velocity random
//     walk; Kalibr's noise density)          AVAR = N^2 / tau
//   bias instability B, rad/s [m/s^2] (flicker, S(f) = B^2 / (2 pi f))
//                                            AVAR = (2 ln 2 / pi) B^2, ADEV 0.664 B
//   random walk K, rad/s^2/sqrt(Hz) [m/s^3/sqrt(Hz)] (rate / acceleration
//     random walk; Kalibr's random walk)     AVAR = K^2 tau / 3
//   ramp R, rad/s^2 [m/s^3]                  AVAR = R^2 tau^2 / 2
//
// Uncertainty. Each term has a generalized autocovariance of the angle
// (velocity) X, the function G with Cov(sum_p a_p X(t_p), sum_q b_q X(s_q))
// = sum_pq a_p b_q G(t_p - s_q) for the second-difference filters here:
//   white noise  G(x) = -N^2 |x| / 2          random walk  G(x) = K^2 |x|^3 / 12
//   flicker      G(x) = B^2 / (2 pi) x^2 ln|x|
// (Greenhall and Riley's "sx" functions for alpha = 0, -2, -1), quantization
// a white error of X of variance Q^2. The estimate is S / (2 tau^2 M) with
// S = sum of M squared second differences d, so for Gaussian noise
//   Cov(S_a, S_b) = 2 sum_{k,l} C_kl^2,   C_kl = Cov(d_a,k, d_b,l),
// summed exactly over the estimator's terms (ends every `stride` samples,
// so the stride of the long clusters enters exactly: Greenhall and Riley's
// stride factor), and EDF = 2 E[AVAR]^2 / Var(AVAR). For one power-law
// noise this is the sum their EDF algorithm evaluates (C. A. Greenhall and
// W. J. Riley, "Uncertainty of stability variances based on finite
// differences", 35th PTTI, 2003); here it is evaluated for the fitted mix
// of terms, so no single noise type has to be chosen per tau. A ramp is
// deterministic, so strictly it adds no scatter; but fitted over the last
// decade of averaging times it cannot be told from the excursion of a
// random walk, and as an exact term it would declare those estimates exact
// and itself significant. It is given the scatter of a random walk of the
// same Allan variance at each pair of averaging times (K^2 = 1.5 R^2 tau):
// conservative for a true ramp, honest for a false one.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "src/noise/allan.h"

namespace simucal {

enum NoiseTerm { kQuantization = 0, kWhite, kBiasInstability, kRandomWalk, kRamp, kNumNoiseTerms };

// NOISE.json's names: quantization, white, bias_instability, random_walk, ramp.
const char* NoiseTermName(int term);

// The coefficient of each term, SI (NoiseTerm order).
using NoiseCoefficients = std::array<double, kNumNoiseTerms>;

// The Allan variance of term `term` with coefficient 1 at tau.
double TermAvar(int term, double tau_s);
// The model's Allan variance, sum of coefficient^2 * TermAvar.
double ModelAvar(const NoiseCoefficients& c, double tau_s);

// The Allan variance of a first-order Gauss-Markov process of 1-sigma sigma
// and correlation time tc_s: the variance of a mean over tau minus the
// covariance of two adjacent ones (GaussMarkovMeanCovariance,
// src/data/unit_spec.h).
double GaussMarkovAvar(double sigma, double tc_s, double tau_s);
// Where its deviation peaks: tau / tc (about 1.89) and deviation / sigma
// (about 0.617), found numerically.
void GaussMarkovPeak(double* tau_over_tc, double* adev_over_sigma);

// The covariance of the Allan variance estimates of points a and b (their
// m, stride and terms; the sums are not used) of one log sampled every
// tau0_s, as a quadratic form in the squared coefficients: the lag sums of
// each pair of stochastic terms (quantization, white, flicker, random
// walk), done once, so a change of the coefficients costs nothing (the
// ramp enters as a random walk, see above). exact: every lag; else the lag sum is taken
// every m_min / 8 samples (for off-diagonal entries, where 1 % is enough).
// Beyond the overlap of the two filters only flicker remains, decaying as
// lag^-2; it is summed over twice the filters' length (the rest is under
// 1e-3 of the sum).
struct AvarCovarianceTerms {
  double pair[4][4] = {};  // Cov(S_a, S_b) per unit c_t^2 c_t'^2, t, t' < kRamp
  double ramp_tau_s = 0.0; // sqrt(tau_a tau_b): the ramp's random-walk equivalent
  double scale = 0.0;      // 1 / (4 tau_a^2 tau_b^2 M_a M_b)

  AvarCovarianceTerms(const AllanPoint& a, const AllanPoint& b, double tau0_s, bool exact);
  double Evaluate(const NoiseCoefficients& c) const;
};

// Cov(AVAR_a, AVAR_b) for a log whose noise is c.
double AvarCovariance(const AllanPoint& a, const AllanPoint& b, double tau0_s, const NoiseCoefficients& c,
                      bool exact = true);
// Equivalent degrees of freedom of point p: 2 E[AVAR]^2 / Var(AVAR).
double EquivalentDof(const AllanPoint& p, double tau0_s, const NoiseCoefficients& c);

// The covariance terms of every point and of the pairs within
// correlation_ratio of each other in m: shared by the six channels of a log
// (they have the same points).
class AllanCovarianceModel {
 public:
  AllanCovarianceModel(const std::vector<AllanPoint>& points, double tau0_s, double correlation_ratio);
  size_t size() const { return points_.size(); }
  double tau_s(size_t i) const { return static_cast<double>(points_[i].m) * tau0_s_; }
  double Variance(size_t i, const NoiseCoefficients& c) const { return diag_[i].Evaluate(c); }
  double Edf(size_t i, const NoiseCoefficients& c) const;
  // The covariance matrix between points (zero beyond the ratio).
  std::vector<std::vector<double>> Covariance(const NoiseCoefficients& c) const;

 private:
  std::vector<AllanPoint> points_;
  double tau0_s_;
  std::vector<AvarCovarianceTerms> diag_;
  struct Pair {
    size_t i, j;
    AvarCovarianceTerms terms;
  };
  std::vector<Pair> pairs_;
};

// The chi-square quantile with nu (real) degrees of freedom at the normal
// quantile z (Wilson-Hilferty: nu (1 - 2/(9 nu) + z sqrt(2/(9 nu)))^3; its
// probability error is below 0.005 for nu >= 2 at |z| <= 3, tests/noise).
double ChiSquareQuantileWh(double nu, double z);
// The interval of the true Allan deviation given an estimate avar with edf
// degrees of freedom, at z normal sigmas (z = 1: 68.3 %).
void AdevInterval(double avar, double edf, double z, double* low, double* high);

// One term of a fit.
struct TermEstimate {
  bool resolved = false;  // significant (coefficient^2 >= significance sigmas) in the final fit
  double value = 0.0;     // SI, when resolved
  double sigma = 0.0;     // 1-sigma of value, when resolved
  // Not resolved: the unconstrained estimate with the resolved terms, its
  // sigma (of coefficient^2, may be negative), and the upper bound of the
  // coefficient (bound_sigmas above the estimate of coefficient^2).
  double estimate_sq = 0.0, estimate_sq_sigma = 0.0;
  double upper_bound = 0.0;
};

struct NoiseFitOptions {
  // A term is resolved when coefficient^2 / its sigma >= this: 3 keeps the
  // chance of a term that is not there under 0.2 % a term (with 2, a log
  // of six channels with three absent terms each showed a false one about
  // every third time).
  double significance = 3.0;
  double bound_sigmas = 2.0;  // an unresolved term's upper bound: estimate + this many sigmas
  double correlation_ratio = 10.0;  // covariance between points kept within this ratio of m (AllanCovarianceModel)
  int max_iterations = 20;          // reweighting: weights from the fitted model's EDF
};

struct NoiseFit {
  std::array<TermEstimate, kNumNoiseTerms> terms;
  NoiseCoefficients model{};   // the fitted coefficients (resolved or not; zero where the fit puts them)
  std::vector<double> edf;     // per point, under the model
  int iterations = 0;
};

// Fits the terms (non-negative, weighted least squares on the Allan
// variance, weights 1 / Var from the model's EDF, iterated) to the points of
// `model` with measured avar (SI); the covariance of the coefficients is
// the sandwich with the model's covariance between points. A term is
// resolved when its coefficient^2 is `significance` sigmas from zero;
// every term the fit keeps, resolved or not, stays in the fit and in the
// others' sigmas. A term the non-negative fit puts at zero gets its
// unconstrained estimate beside the others for its bound.
NoiseFit FitNoiseTerms(const AllanCovarianceModel& model, const std::vector<double>& avar,
                       const NoiseFitOptions& options = {});

}  // namespace simucal
