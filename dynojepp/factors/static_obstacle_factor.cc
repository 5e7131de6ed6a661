#include "dynojepp/factors/static_obstacle_factor.h"

#include "ceres/autodiff_cost_function.h"

namespace dynojepp {

ceres::CostFunction* StaticObstacleFactor::Create(const Esdf* esdf,
                                                  double d_os,
                                                  double weight) {
  return new ceres::AutoDiffCostFunction<StaticObstacleFactor, 1, 3>(
      new StaticObstacleFactor(esdf, d_os, weight));
}

ceres::CostFunction* StaticObstacleMotionFactor::Create(const Esdf* esdf,
                                                        const SE3d& L_e,
                                                        double d_os,
                                                        double weight) {
  return new ceres::AutoDiffCostFunction<StaticObstacleMotionFactor, 1, 7>(
      new StaticObstacleMotionFactor(esdf, L_e, d_os, weight));
}

}  // namespace dynojepp
