// The thermal model (issue 17): every parameter a polynomial in temperature,
//
//   p(T) = p0 + c1 dT + c2 dT^2 + c3 dT^3,   dT = T - T0 (degC),
//
// p0 the value at the reference temperature T0, c_k in the parameter's SI
// unit per degC^k, named P_tc1, P_tc2, P_tc3 (contract "Extensions"). The
// powers of dT (ThermalPowers) are the one copy of the equation: the
// simulator evaluates p(T) with them (ThermalParams::At), the thermal fit
// builds its design rows from them.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "src/model/params.h"

namespace simucal {

constexpr int kMaxThermalDegree = 3;

// 1, dT, dT^2, ..., dT^degree (the rest 0): p(T) = sum_k powers[k] c_k with c_0 = p0.
template <typename T>
std::array<T, kMaxThermalDegree + 1> ThermalPowers(const T& dt_c, int degree) {
  std::array<T, kMaxThermalDegree + 1> powers;
  powers.fill(T(0.0));
  powers[0] = T(1.0);
  for (int k = 1; k <= degree; ++k) powers[k] = powers[k - 1] * dt_c;
  return powers;
}

// The 21 parameters as polynomials of one degree (0: constant) about T0.
struct ThermalParams {
  double reference_c = 0.0;  // T0, degC
  int degree = 0;            // 0 .. kMaxThermalDegree
  Params p0;                 // the values at T0
  std::array<Params, kMaxThermalDegree> tc;  // tc[k - 1]: the coefficients of dT^k

  // The parameters at temperature temp_c.
  Params At(double temp_c) const;
  // The same polynomials about another reference temperature:
  // c'_j = sum_{k >= j} binomial(k, j) (reference_c' - reference_c)^(k - j) c_k.
  ThermalParams About(double reference_c) const;
};

// "acc_bias_x" (k = 0), "acc_bias_x_tc1" (k = 1), ... for parameter i of ParamTable().
std::string ThermalCoefficientName(int param, int k);

// The reference temperature of a set of temperatures: their mean rounded
// to a whole degC (so that T0 reads well in a report and the same
// temperatures give the same T0).
double ThermalReferenceC(const std::vector<double>& temps_c);

}  // namespace simucal
