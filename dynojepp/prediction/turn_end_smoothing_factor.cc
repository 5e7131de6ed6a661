#include "dynojepp/prediction/turn_end_smoothing_factor.h"

#include "ceres/autodiff_cost_function.h"

namespace dynojepp {

ceres::CostFunction* TurnEndSmoothingFactor::Create(const SE3d& L_e,
                                                    const Matrix6d& sqrt_info) {
  return new ceres::AutoDiffCostFunction<TurnEndSmoothingFactor, 6, 7, 7, 7>(
      new TurnEndSmoothingFactor(L_e, sqrt_info));
}

}  // namespace dynojepp
