// The static and turn residuals of the joint thermal problem (issue 17,
// problems/thermal_joint.h): the same residuals as the joint problem's
// (StaticMeanCost, TurnCost), with the triad's parameters not a block of
// their own but the thermal polynomials (src/model/thermal.h) evaluated at
// the static's or turn's own temperature T, dT = T - T0:
//   p = sum_k dT^k c_k   (+ gyro_bias_tdot dT/dt for the gyro biases).
// Parameter blocks (dynamic): per group of the triad (bias 3, scale 3,
// angles 3 or 6) its coefficients c_0 .. c_3 (four blocks each; the
// problem holds those above a group's degree constant at zero), for the
// gyros then the rate term (3), then the attitude (static) or the attitudes
// before and after (turn).
#pragma once

#include <array>

#include <ceres/dynamic_autodiff_cost_function.h>

#include "cost_functions/static_cost.h"
#include "cost_functions/turn_cost.h"
#include "src/model/thermal.h"

namespace simucal {

// Coefficient blocks of a triad: 3 groups of kMaxThermalDegree + 1.
constexpr int kThermalCoefficientBlocks = 3 * (kMaxThermalDegree + 1);

// The triad's bias and scale-and-misalignment blocks from its coefficient
// blocks p[0 .. kThermalCoefficientBlocks) at dT, plus tdot * rate on the
// bias when tdot is given.
template <Sensor kSensor, typename T>
void ThermalTriadBlocks(T const* const* p, double dt_c, const T* tdot, double rate_c_per_s, T* bias,
                        T* scale_misalign) {
  constexpr int kK = kMaxThermalDegree + 1;
  const std::array<T, kK> powers = ThermalPowers(T(dt_c), kMaxThermalDegree);
  auto value = [&](int group, int j) {
    std::array<T, kK> c;
    for (int k = 0; k < kK; ++k) c[k] = p[group * kK + k][j];
    return ThermalValue(powers, c);
  };
  for (int j = 0; j < kBiasBlockSize; ++j) bias[j] = value(0, j);
  for (int j = 0; j < 3; ++j) scale_misalign[j] = value(1, j);
  for (int j = 0; j < kBlockAngles<kSensor>; ++j) scale_misalign[3 + j] = value(2, j);
  if (tdot != nullptr) {
    for (int j = 0; j < kBiasBlockSize; ++j) bias[j] += tdot[j] * T(rate_c_per_s);
  }
}

template <Sensor kSensor>
struct ThermalStaticCost {
  static constexpr bool kGyro = kSensor == Sensor::kGyro;
  ThermalStaticCost(const StaticMeanCost<kSensor>& inner, double dt_c, double rate_c_per_s)
      : inner_(inner), dt_c_(dt_c), rate_c_per_s_(rate_c_per_s) {}

  template <typename T>
  bool operator()(T const* const* p, T* residual) const {
    T bias[kBiasBlockSize], scale_misalign[kScaleMisalignSize<kSensor>];
    ThermalTriadBlocks<kSensor>(p, dt_c_, kGyro ? p[kThermalCoefficientBlocks] : nullptr, rate_c_per_s_, bias,
                                scale_misalign);
    return inner_(bias, scale_misalign, p[kThermalCoefficientBlocks + (kGyro ? 1 : 0)], residual);
  }

  // Blocks: the coefficients (group sizes 3, 3, angles), [tdot,] attitude.
  static ceres::CostFunction* Create(const StaticMeanCost<kSensor>& inner, double dt_c, double rate_c_per_s) {
    auto* f = new ceres::DynamicAutoDiffCostFunction<ThermalStaticCost, 4>(
        new ThermalStaticCost(inner, dt_c, rate_c_per_s));
    AddCoefficientBlocks<kSensor>(f);
    if (kGyro) f->AddParameterBlock(3);
    f->AddParameterBlock(4);
    f->SetNumResiduals(3);
    return f;
  }

  template <Sensor kS, typename F>
  static void AddCoefficientBlocks(F* f) {
    const int sizes[3] = {kBiasBlockSize, 3, kBlockAngles<kS>};
    for (int size : sizes) {
      for (int k = 0; k <= kMaxThermalDegree; ++k) f->AddParameterBlock(size);
    }
  }

 private:
  StaticMeanCost<kSensor> inner_;
  double dt_c_, rate_c_per_s_;
};

struct ThermalTurnCost {
  ThermalTurnCost(const TurnCost& inner, double dt_c, double rate_c_per_s)
      : inner_(inner), dt_c_(dt_c), rate_c_per_s_(rate_c_per_s) {}

  template <typename T>
  bool operator()(T const* const* p, T* residual) const {
    T bias[kBiasBlockSize], scale_misalign[kGyroScaleMisalignSize];
    ThermalTriadBlocks<Sensor::kGyro>(p, dt_c_, p[kThermalCoefficientBlocks], rate_c_per_s_, bias, scale_misalign);
    return inner_(bias, scale_misalign, p[kThermalCoefficientBlocks + 1], p[kThermalCoefficientBlocks + 2],
                  residual);
  }

  // Blocks: the gyro coefficients, tdot, attitude before, attitude after.
  static ceres::CostFunction* Create(const TurnCost& inner, double dt_c, double rate_c_per_s) {
    auto* f = new ceres::DynamicAutoDiffCostFunction<ThermalTurnCost, 4>(new ThermalTurnCost(inner, dt_c, rate_c_per_s));
    ThermalStaticCost<Sensor::kGyro>::AddCoefficientBlocks<Sensor::kGyro>(f);
    f->AddParameterBlock(3);
    f->AddParameterBlock(4);
    f->AddParameterBlock(4);
    f->SetNumResiduals(3);
    return f;
  }

 private:
  TurnCost inner_;
  double dt_c_, rate_c_per_s_;
};

}  // namespace simucal
