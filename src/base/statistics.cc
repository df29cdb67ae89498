#include "src/base/statistics.h"

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace simucal {

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

double Quantile(std::vector<double>* v, double p) {
  if (v->empty()) return 0.0;
  const auto k = v->begin() + static_cast<std::ptrdiff_t>(p * static_cast<double>(v->size() - 1));
  std::nth_element(v->begin(), k, v->end());
  return *k;
}

double Rms(const std::vector<double>& v) {
  if (v.empty()) return 0.0;
  double s = 0.0;
  for (double x : v) s += x * x;
  return std::sqrt(s / static_cast<double>(v.size()));
}

double ChiSquareUpperTail(double x, double k) {
  // Q(k/2, x/2): the regularised upper incomplete gamma function, by its
  // series below a + 1 and its continued fraction above (Numerical Recipes).
  if (x <= 0.0) return 1.0;
  const double a = 0.5 * k, z = 0.5 * x;
  const double log_prefix = -z + a * std::log(z) - std::lgamma(a);
  if (z < a + 1.0) {
    double term = 1.0 / a, sum = term;
    for (int n = 1; n < 500; ++n) {
      term *= z / (a + n);
      sum += term;
      if (std::abs(term) < 1e-15 * std::abs(sum)) break;
    }
    return std::max(0.0, 1.0 - sum * std::exp(log_prefix));
  }
  double b = z + 1.0 - a, c = 1e300, d = 1.0 / b, h = d;
  for (int i = 1; i < 500; ++i) {
    const double an = -i * (i - a);
    b += 2.0;
    d = an * d + b;
    if (std::abs(d) < 1e-300) d = 1e-300;
    c = b + an / c;
    if (std::abs(c) < 1e-300) c = 1e-300;
    d = 1.0 / d;
    const double delta = d * c;
    h *= delta;
    if (std::abs(delta - 1.0) < 1e-15) break;
  }
  return std::exp(log_prefix) * h;
}

}  // namespace simucal
