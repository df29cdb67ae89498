// The thermal model (issue 17): every parameter a polynomial in temperature,
//
//   p(T) = p0 + c1 dT + c2 dT^2 + c3 dT^3,   dT = T - T0 (degC),
//
// p0 the value at the reference temperature T0, c_k in the parameter's SI
// unit per degC^k, named P_tc1, P_tc2, P_tc3 (contract "Extensions"). The
// powers of dT (ThermalPowers) are the one copy of the equation: the
// simulator evaluates p(T) with them (ThermalParams::At), the thermal fit
// builds its design rows from them, and the joint thermal problem
// (problems/thermal_joint.h) evaluates every static's and turn's
// parameters with ThermalValue inside its cost.
//
// Optionally the gyro biases also move with the rate of temperature change
// (the thermal-gradient effect of fibre-optic gyros):
//   b_g,i(T, dT/dt) = p(T) + gyro_bias_i_tdot dT/dt   (rad/s per degC/s).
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

// sum_k powers[k] c[k]: a parameter's value from its coefficients (c[0]
// the value at T0), powers from ThermalPowers.
template <typename T, typename C>
T ThermalValue(const std::array<T, kMaxThermalDegree + 1>& powers, const std::array<C, kMaxThermalDegree + 1>& c) {
  T value = T(0.0);
  for (int k = 0; k <= kMaxThermalDegree; ++k) value += powers[k] * c[k];
  return value;
}

// The parameter groups a degree is chosen for (calibrate --thermal_degree
// acc_bias=3,gyro_bias=3,other=1): contiguous ranges of ParamTable().
enum class ThermalGroup { kAccBias, kAccScale, kAccMisalign, kGyroBias, kGyroScale, kGyroMisalign };
constexpr int kNumThermalGroups = 6;
constexpr ThermalGroup kThermalGroups[kNumThermalGroups] = {
    ThermalGroup::kAccBias,  ThermalGroup::kAccScale,  ThermalGroup::kAccMisalign,
    ThermalGroup::kGyroBias, ThermalGroup::kGyroScale, ThermalGroup::kGyroMisalign};
// "acc_bias", "acc_scale", "acc_misalign", "gyro_bias", "gyro_scale", "gyro_misalign".
const char* ThermalGroupName(ThermalGroup g);
ThermalGroup ThermalGroupOf(int param);  // of parameter i of ParamTable()

// The 21 parameters as polynomials of one degree (0: constant) about T0.
struct ThermalParams {
  double reference_c = 0.0;  // T0, degC
  int degree = 0;            // 0 .. kMaxThermalDegree
  Params p0;                 // the values at T0
  std::array<Params, kMaxThermalDegree> tc;  // tc[k - 1]: the coefficients of dT^k
  // gyro_bias_i_tdot, rad/s per degC/s (zero: no rate term).
  Vec3<double> gyro_bias_tdot = Vec3<double>::Zero();

  // The parameters at temperature temp_c, changing at rate_c_per_s.
  Params At(double temp_c, double rate_c_per_s = 0.0) const;
  // The same polynomials about another reference temperature:
  // c'_j = sum_{k >= j} binomial(k, j) (reference_c' - reference_c)^(k - j) c_k.
  ThermalParams About(double reference_c) const;
};

// "acc_bias_x" (k = 0), "acc_bias_x_tc1" (k = 1), ... for parameter i of ParamTable().
std::string ThermalCoefficientName(int param, int k);

// "gyro_bias_x_tdot" (axis 0), _y, _z: the gyro biases' rate term.
std::string ThermalTdotName(int axis);

// The reference temperature of a set of temperatures: their mean rounded
// to a whole degC (so that T0 reads well in a report and the same
// temperatures give the same T0).
double ThermalReferenceC(const std::vector<double>& temps_c);

}  // namespace simucal
