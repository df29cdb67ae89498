#include "src/noise/noise_model.h"

#include "src/data/unit_spec.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Dense>
#include <glog/logging.h>

namespace simucal {

namespace {

constexpr double kPiHere = 3.14159265358979323846;
constexpr double kLn2 = 0.69314718055994530942;
constexpr int kC[3] = {1, -2, 1};  // the second difference X_e - 2 X_{e-m} + X_{e-2m}

int64_t FloorDiv(int64_t a, int64_t b) {
  const int64_t q = a / b;
  return (a % b != 0 && (a < 0) != (b < 0)) ? q - 1 : q;
}
int64_t CeilDiv(int64_t a, int64_t b) { return -FloorDiv(-a, b); }

// The generalized autocovariance of X at a lag of x samples for each
// stochastic term with unit coefficient, in sample units (scaled to
// seconds by TermScale), without the parts every second-difference pair
// annihilates (polynomials of degree 2).
void UnitAutocovariance(int64_t lag, double g[4]) {
  if (lag == 0) {
    g[kQuantization] = 1.0;
    g[kWhite] = g[kBiasInstability] = g[kRandomWalk] = 0.0;
    return;
  }
  const double x = std::abs(static_cast<double>(lag));
  g[kQuantization] = 0.0;
  g[kWhite] = -0.5 * x;
  g[kBiasInstability] = x * x * std::log(x) / (2.0 * kPiHere);
  g[kRandomWalk] = x * x * x / 12.0;
}

// tau0^k of each term's autocovariance (X in seconds times the rate).
double TermScale(int t, double tau0) {
  switch (t) {
    case kWhite:
      return tau0;
    case kBiasInstability:
      return tau0 * tau0;
    case kRandomWalk:
      return tau0 * tau0 * tau0;
    default:
      return 1.0;
  }
}

}  // namespace

const char* NoiseTermName(int term) {
  static const char* const kNames[kNumNoiseTerms] = {"quantization", "white", "bias_instability", "random_walk",
                                                     "ramp"};
  CHECK(term >= 0 && term < kNumNoiseTerms);
  return kNames[term];
}

double TermAvar(int term, double tau) {
  switch (term) {
    case kQuantization:
      return 3.0 / (tau * tau);
    case kWhite:
      return 1.0 / tau;
    case kBiasInstability:
      return 2.0 * kLn2 / kPiHere;
    case kRandomWalk:
      return tau / 3.0;
    case kRamp:
      return 0.5 * tau * tau;
  }
  LOG(FATAL) << "no term " << term;
  return 0.0;
}

double ModelAvar(const NoiseCoefficients& c, double tau) {
  double a = 0.0;
  for (int t = 0; t < kNumNoiseTerms; ++t) a += c[t] * c[t] * TermAvar(t, tau);
  return a;
}

double GaussMarkovAvar(double sigma, double tc, double tau) {
  return GaussMarkovMeanCovariance(sigma, tc, 0.0, tau, 0.0, tau) -
         GaussMarkovMeanCovariance(sigma, tc, 0.0, tau, tau, 2.0 * tau);
}

void GaussMarkovPeak(double* tau_over_tc, double* adev_over_sigma) {
  // Golden-section search of the deviation over tau / tc in [0.5, 5].
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  double a = 0.5, b = 5.0;
  auto f = [](double x) { return GaussMarkovAvar(1.0, 1.0, x); };
  double c = b - g * (b - a), d = a + g * (b - a);
  for (int i = 0; i < 80; ++i) {
    if (f(c) > f(d)) {
      b = d;
    } else {
      a = c;
    }
    c = b - g * (b - a);
    d = a + g * (b - a);
  }
  *tau_over_tc = 0.5 * (a + b);
  *adev_over_sigma = std::sqrt(f(*tau_over_tc));
}

AvarCovarianceTerms::AvarCovarianceTerms(const AllanPoint& a_in, const AllanPoint& b_in, double tau0, bool exact) {
  const bool swap = a_in.stride > b_in.stride;
  const AllanPoint& a = swap ? b_in : a_in;
  const AllanPoint& b = swap ? a_in : b_in;
  const int64_t ma = a.m, mb = b.m, sa = a.stride, sb = b.stride;
  // Ends: e_a = 2 ma + k sa (k < Ma), e_b = 2 mb + l sb (l < Mb); u = e_a - e_b
  // runs over multiples of sa (sb is a multiple of sa).
  const int64_t tail = 2 * (ma + mb);
  const int64_t h = exact ? sa : sa * std::max<int64_t>(1, std::min(ma, mb) / 8 / sa);
  const int64_t lo = FloorDiv(-2 * mb - tail, sa) * sa, hi = 2 * ma + tail;
  const int64_t ea_last = 2 * ma + (a.terms - 1) * sa;
  double sum2[4][4] = {};
  for (int64_t u = lo; u <= hi; u += h) {
    // Pairs at this offset: l with 2 ma <= 2 mb + l sb + u <= ea_last.
    const int64_t l0 = std::max<int64_t>(0, CeilDiv(2 * ma - 2 * mb - u, sb));
    const int64_t l1 = std::min<int64_t>(b.terms - 1, FloorDiv(ea_last - 2 * mb - u, sb));
    if (l1 < l0) continue;
    // Cov(d_a at e, d_b at e - u) per term: a's filter at e, e - ma, e - 2 ma.
    double f[4] = {};
    for (int p = 0; p < 3; ++p) {
      for (int q = 0; q < 3; ++q) {
        double g[4];
        UnitAutocovariance(u - p * ma + q * mb, g);
        for (int t = 0; t < 4; ++t) f[t] += kC[p] * kC[q] * g[t];
      }
    }
    const double count = static_cast<double>(l1 - l0 + 1);
    for (int t = 0; t < 4; ++t) {
      for (int v = 0; v < 4; ++v) sum2[t][v] += count * f[t] * f[v];
    }
  }
  const double w = static_cast<double>(h / sa);
  for (int t = 0; t < 4; ++t) {
    for (int v = 0; v < 4; ++v) pair[t][v] = 2.0 * w * sum2[t][v] * TermScale(t, tau0) * TermScale(v, tau0);
  }
  const double ta = static_cast<double>(ma) * tau0, tb = static_cast<double>(mb) * tau0;
  ramp_tau_s = std::sqrt(ta * tb);
  scale = 1.0 / (4.0 * ta * ta * tb * tb * static_cast<double>(a.terms) * static_cast<double>(b.terms));
}

double AvarCovarianceTerms::Evaluate(const NoiseCoefficients& c) const {
  double sq[4];
  for (int t = 0; t < 4; ++t) sq[t] = c[t] * c[t];
  // The ramp scatters as a random walk of its Allan variance (K^2 tau / 3 =
  // R^2 tau^2 / 2) at these averaging times.
  sq[kRandomWalk] += 1.5 * c[kRamp] * c[kRamp] * ramp_tau_s;
  double s = 0.0;
  for (int t = 0; t < 4; ++t) {
    for (int v = 0; v < 4; ++v) s += sq[t] * sq[v] * pair[t][v];
  }
  return s * scale;
}

double AvarCovariance(const AllanPoint& a, const AllanPoint& b, double tau0, const NoiseCoefficients& c, bool exact) {
  return AvarCovarianceTerms(a, b, tau0, exact).Evaluate(c);
}

double EquivalentDof(const AllanPoint& p, double tau0, const NoiseCoefficients& c) {
  const double e = ModelAvar(c, static_cast<double>(p.m) * tau0);
  const double var = AvarCovariance(p, p, tau0, c, true);
  return var > 0.0 ? 2.0 * e * e / var : std::numeric_limits<double>::infinity();
}

AllanCovarianceModel::AllanCovarianceModel(const std::vector<AllanPoint>& points, double tau0, double ratio)
    : points_(points), tau0_s_(tau0) {
  for (size_t i = 0; i < points_.size(); ++i) {
    diag_.emplace_back(points_[i], points_[i], tau0, true);
    for (size_t j = i + 1; j < points_.size(); ++j) {
      if (static_cast<double>(points_[j].m) > ratio * static_cast<double>(points_[i].m)) break;
      pairs_.push_back({i, j, AvarCovarianceTerms(points_[i], points_[j], tau0, false)});
    }
  }
}

double AllanCovarianceModel::Edf(size_t i, const NoiseCoefficients& c) const {
  const double e = ModelAvar(c, tau_s(i));
  const double var = Variance(i, c);
  return var > 0.0 ? 2.0 * e * e / var : std::numeric_limits<double>::infinity();
}

std::vector<std::vector<double>> AllanCovarianceModel::Covariance(const NoiseCoefficients& c) const {
  std::vector<std::vector<double>> out(size(), std::vector<double>(size(), 0.0));
  for (size_t i = 0; i < size(); ++i) out[i][i] = Variance(i, c);
  for (const Pair& p : pairs_) out[p.i][p.j] = out[p.j][p.i] = p.terms.Evaluate(c);
  return out;
}

double ChiSquareQuantileWh(double nu, double z) {
  const double k = 2.0 / (9.0 * nu);
  const double base = std::max(1e-3, 1.0 - k + z * std::sqrt(k));
  return nu * base * base * base;
}

void AdevInterval(double avar, double edf, double z, double* low, double* high) {
  if (!std::isfinite(edf)) {
    *low = *high = std::sqrt(avar);
    return;
  }
  *low = std::sqrt(avar * edf / ChiSquareQuantileWh(edf, z));
  *high = std::sqrt(avar * edf / ChiSquareQuantileWh(edf, -z));
}

namespace {

struct Solution {
  bool ok = false;
  NoiseCoefficients sq{};  // coefficient^2
  double cost = 0.0;
};

// Weighted least squares of y on the columns `set` of design (points x
// terms), weights w; coefficients^2 are free in sign.
Solution SolveSet(const Eigen::MatrixXd& design, const Eigen::VectorXd& y, const Eigen::VectorXd& w,
                  const std::vector<int>& set) {
  Solution s;
  const Eigen::Index n = design.rows(), k = static_cast<Eigen::Index>(set.size());
  if (k == 0 || n < k) return s;
  Eigen::MatrixXd a(n, k);
  Eigen::VectorXd scale(k);
  const Eigen::VectorXd sw = w.cwiseSqrt();
  for (Eigen::Index j = 0; j < k; ++j) {
    a.col(j) = design.col(set[static_cast<size_t>(j)]).cwiseProduct(sw);
    scale[j] = a.col(j).norm();
    if (!(scale[j] > 0.0)) return s;
    a.col(j) /= scale[j];
  }
  const Eigen::VectorXd b = y.cwiseProduct(sw);
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(a);
  if (qr.rank() < k) return s;
  const Eigen::VectorXd x = qr.solve(b);
  for (Eigen::Index j = 0; j < k; ++j) s.sq[set[static_cast<size_t>(j)]] = x[j] / scale[j];
  s.cost = (a * x - b).squaredNorm();
  s.ok = true;
  return s;
}

// Non-negative least squares over the allowed terms: every subset's
// unconstrained solution, the cheapest with all coefficients positive (the
// optimum of the constrained problem is one of them).
Solution SolveNonNegative(const Eigen::MatrixXd& design, const Eigen::VectorXd& y, const Eigen::VectorXd& w,
                          const std::array<bool, kNumNoiseTerms>& allowed) {
  Solution best;
  for (int mask = 1; mask < (1 << kNumNoiseTerms); ++mask) {
    std::vector<int> set;
    bool ok = true;
    for (int t = 0; t < kNumNoiseTerms; ++t) {
      if (mask & (1 << t)) {
        ok &= allowed[t];
        set.push_back(t);
      }
    }
    if (!ok) continue;
    const Solution s = SolveSet(design, y, w, set);
    if (!s.ok) continue;
    bool positive = true;
    for (int t : set) positive &= s.sq[t] > 0.0;
    if (positive && (!best.ok || s.cost < best.cost)) best = s;
  }
  return best;
}

// Sandwich covariance of the coefficients^2 of `set`: H^-1 A' W C W A H^-1.
Eigen::MatrixXd SandwichCovariance(const Eigen::MatrixXd& design, const Eigen::VectorXd& w,
                                   const Eigen::MatrixXd& cov, const std::vector<int>& set) {
  const Eigen::Index n = design.rows(), k = static_cast<Eigen::Index>(set.size());
  Eigen::MatrixXd a(n, k);
  for (Eigen::Index j = 0; j < k; ++j) a.col(j) = design.col(set[static_cast<size_t>(j)]);
  // Scaled for conditioning: a = A D, cov(x) = D cov(x_scaled) D.
  Eigen::VectorXd d(k);
  for (Eigen::Index j = 0; j < k; ++j) {
    d[j] = 1.0 / a.col(j).cwiseProduct(w.cwiseSqrt()).norm();
    a.col(j) *= d[j];
  }
  const Eigen::MatrixXd wa = w.asDiagonal() * a;
  const Eigen::MatrixXd h = a.transpose() * wa;
  const Eigen::MatrixXd hinv = h.completeOrthogonalDecomposition().pseudoInverse();
  const Eigen::MatrixXd meat = wa.transpose() * cov * wa;
  return d.asDiagonal() * (hinv * meat * hinv) * d.asDiagonal();
}

}  // namespace

NoiseFit FitNoiseTerms(const AllanCovarianceModel& model, const std::vector<double>& avar,
                       const NoiseFitOptions& o) {
  CHECK_EQ(model.size(), avar.size());
  const Eigen::Index n = static_cast<Eigen::Index>(model.size());
  CHECK_GE(n, 1);
  Eigen::MatrixXd design(n, kNumNoiseTerms);
  Eigen::VectorXd y(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double tau = model.tau_s(static_cast<size_t>(i));
    for (int t = 0; t < kNumNoiseTerms; ++t) design(i, t) = TermAvar(t, tau);
    y[i] = avar[static_cast<size_t>(i)];
  }
  // First weights: the measured values with white-noise degrees of freedom.
  NoiseCoefficients white{};
  white[kWhite] = 1.0;
  Eigen::VectorXd w(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double edf = model.Edf(static_cast<size_t>(i), white);
    w[i] = edf / (2.0 * std::max(y[i] * y[i], 1e-300));
  }
  auto coefficients = [](const Solution& s) {
    NoiseCoefficients c;
    for (int t = 0; t < kNumNoiseTerms; ++t) c[t] = std::sqrt(std::max(0.0, s.sq[t]));
    return c;
  };

  NoiseFit fit;
  std::array<bool, kNumNoiseTerms> allowed;
  allowed.fill(true);
  Solution sol;
  // Reweighting until the coefficients settle.
  for (int it = 0; it < o.max_iterations; ++it) {
    const Solution next = SolveNonNegative(design, y, w, allowed);
    CHECK(next.ok) << "no non-negative fit";  // a single positive term always fits
    bool settled = sol.ok;
    for (int t = 0; t < kNumNoiseTerms && settled; ++t) {
      settled = std::abs(next.sq[t] - sol.sq[t]) <= 1e-5 * std::abs(next.sq[t]);
    }
    sol = next;
    ++fit.iterations;
    const NoiseCoefficients c = coefficients(sol);
    fit.edf.assign(static_cast<size_t>(n), 0.0);
    for (Eigen::Index i = 0; i < n; ++i) {
      const double m = ModelAvar(c, model.tau_s(static_cast<size_t>(i)));
      fit.edf[static_cast<size_t>(i)] = model.Edf(static_cast<size_t>(i), c);
      w[i] = fit.edf[static_cast<size_t>(i)] / (2.0 * m * m);
    }
    if (settled) break;
  }
  fit.model = coefficients(sol);
  const std::vector<std::vector<double>> full = model.Covariance(fit.model);
  Eigen::MatrixXd cov(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < n; ++j) cov(i, j) = full[static_cast<size_t>(i)][static_cast<size_t>(j)];
  }
  std::vector<int> active;
  for (int t = 0; t < kNumNoiseTerms; ++t) {
    if (sol.sq[t] > 0.0) active.push_back(t);
  }
  // Every term the fit keeps stays in it, resolved or not: dropping one
  // that is there but under the threshold would push its share into its
  // neighbours (a ramp into the random walk) with sigmas that ignore it.
  const Eigen::MatrixXd sc = SandwichCovariance(design, w, cov, active);
  for (size_t k = 0; k < active.size(); ++k) {
    const int t = active[k];
    const double s = std::sqrt(std::max(0.0, sc(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(k))));
    TermEstimate& e = fit.terms[t];
    e = TermEstimate{};
    e.estimate_sq = sol.sq[t];
    e.estimate_sq_sigma = s;
    e.resolved = s == 0.0 || sol.sq[t] >= o.significance * s;
    if (e.resolved) {
      e.value = fit.model[t];
      e.sigma = s / (2.0 * e.value);
    } else {
      e.upper_bound = std::sqrt(e.estimate_sq + o.bound_sigmas * s);
    }
  }
  // Each term the fit put at zero added to the others, unconstrained, with
  // the weights and covariance of that model: its estimate, sigma and
  // upper bound.
  for (int t = 0; t < kNumNoiseTerms; ++t) {
    TermEstimate& e = fit.terms[t];
    if (sol.sq[t] > 0.0) continue;  // in the fit: done above
    e = TermEstimate{};
    std::vector<int> set = active;
    set.push_back(t);
    std::sort(set.begin(), set.end());
    Eigen::VectorXd wt = w;
    Eigen::MatrixXd ct = cov;
    Solution s;
    for (int it = 0; it < 3; ++it) {
      s = SolveSet(design, y, wt, set);
      if (!s.ok) break;
      const NoiseCoefficients c = coefficients(s);
      const std::vector<std::vector<double>> full = model.Covariance(c);
      for (Eigen::Index i = 0; i < n; ++i) {
        const double m = ModelAvar(c, model.tau_s(static_cast<size_t>(i)));
        const double var = full[static_cast<size_t>(i)][static_cast<size_t>(i)];
        if (m > 0.0 && var > 0.0) wt[i] = 1.0 / var;
        for (Eigen::Index j = 0; j < n; ++j) ct(i, j) = full[static_cast<size_t>(i)][static_cast<size_t>(j)];
      }
    }
    if (!s.ok) continue;
    const Eigen::MatrixXd sc = SandwichCovariance(design, wt, ct, set);
    const auto k = static_cast<Eigen::Index>(std::find(set.begin(), set.end(), t) - set.begin());
    e.estimate_sq = s.sq[t];
    e.estimate_sq_sigma = std::sqrt(std::max(0.0, sc(k, k)));
    e.upper_bound = std::sqrt(std::max(0.0, e.estimate_sq) + o.bound_sigmas * e.estimate_sq_sigma);
  }
  return fit;
}

}  // namespace simucal
