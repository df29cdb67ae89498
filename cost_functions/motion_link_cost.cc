#include "cost_functions/motion_link_cost.h"

#include <ceres/autodiff_cost_function.h>

namespace simucal {

ceres::CostFunction* MotionLinkCost::Create(const PreintegratedMotion& motion, const Vec3<double>& earth_rate_n,
                                            const Vec3<double>& f_n, const Mat6& sqrt_information) {
  return new ceres::AutoDiffCostFunction<MotionLinkCost, 6, kBiasBlockSize, kAccScaleMisalignSize, kBiasBlockSize,
                                         kGyroScaleMisalignSize, ExtGroupSize(ExtGroup::kGyroGSens),
                                         ExtGroupSize(ExtGroup::kAccK2), ExtGroupSize(ExtGroup::kAccLever),
                                         ExtGroupSize(ExtGroup::kTimeOffset), 4, 4>(
      new MotionLinkCost(motion, earth_rate_n, f_n, sqrt_information));
}

}  // namespace simucal
