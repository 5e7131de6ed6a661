#include "dynojepp/factors/object_smoothing_factor.h"

#include "ceres/autodiff_cost_function.h"

namespace dynojepp {

ceres::CostFunction* ObjectSmoothingFactor::Create(const SE3d& L_e,
                                                   const Matrix6d& sqrt_info) {
  return new ceres::AutoDiffCostFunction<ObjectSmoothingFactor, 6, 7, 7, 7>(
      new ObjectSmoothingFactor(L_e, sqrt_info));
}

}  // namespace dynojepp
