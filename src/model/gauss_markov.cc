#include "src/model/gauss_markov.h"

#include <cmath>

namespace simucal {

double GaussMarkovMeanCovariance(double sigma, double tau_s, double a1, double b1, double a2, double b2) {
  auto psi = [tau_s](double x) {
    const double u = std::abs(x);
    return tau_s * u + tau_s * tau_s * std::expm1(-u / tau_s);
  };
  const double integral = psi(b1 - a2) - psi(a1 - a2) - psi(b1 - b2) + psi(a1 - b2);
  return sigma * sigma * integral / ((b1 - a1) * (b2 - a2));
}

Eigen::MatrixXd BiasSummaryCovariance(const std::vector<BiasSummary>& in, const GaussMarkovBias& bias,
                                      double run0, double run1) {
  const double sigma[2] = {bias.acc_sigma, bias.gyro_sigma};
  const double tau = bias.tau_s;
  const int n = static_cast<int>(in.size());
  Eigen::MatrixXd cov = Eigen::MatrixXd::Zero(n, n);
  for (int a = 0; a < n; ++a) {
    const BiasSummary& p = in[a];
    for (int b = 0; b < n; ++b) {
      const BiasSummary& q = in[b];
      if (p.sensor != q.sensor || p.axis != q.axis) continue;
      const double s = sigma[p.sensor];
      cov(a, b) = p.scale * q.scale *
                  (GaussMarkovMeanCovariance(s, tau, p.t0, p.t1, q.t0, q.t1) -
                   GaussMarkovMeanCovariance(s, tau, p.t0, p.t1, run0, run1) -
                   GaussMarkovMeanCovariance(s, tau, run0, run1, q.t0, q.t1) +
                   GaussMarkovMeanCovariance(s, tau, run0, run1, run0, run1));
    }
  }
  return cov;
}

}  // namespace simucal
