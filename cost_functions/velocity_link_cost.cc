#include "cost_functions/velocity_link_cost.h"

#include <ceres/autodiff_cost_function.h>

namespace simucal {

ceres::CostFunction* VelocityLinkCost::Create(const PreintegratedMotion& motion, const Vec3<double>& f_n,
                                              const Vec3<double>& sigma_n) {
  return new ceres::AutoDiffCostFunction<VelocityLinkCost, 3, kBiasBlockSize, kAccScaleMisalignSize,
                                         kBiasBlockSize, kGyroScaleMisalignSize,
                                         ExtGroupSize(ExtGroup::kGyroGSens), ExtGroupSize(ExtGroup::kAccK2),
                                         ExtGroupSize(ExtGroup::kAccLever), ExtGroupSize(ExtGroup::kTimeOffset), 4>(
      new VelocityLinkCost(motion, f_n, sigma_n));
}

}  // namespace simucal
