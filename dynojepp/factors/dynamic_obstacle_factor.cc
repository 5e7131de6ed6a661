#include "dynojepp/factors/dynamic_obstacle_factor.h"

#include <cmath>

#include "ceres/autodiff_cost_function.h"
#include "ceres/sized_cost_function.h"
#include "dynojepp/factors/jacobian_mode.h"
#include "dynojepp/graph/small_object_pool.h"

namespace dynojepp {
namespace {

// The factor with the analytic Jacobians of the header comment.
class DynamicObstacleCost final : public ceres::SizedCostFunction<1, 3, 7>,
                                  public PooledAllocation {
 public:
  explicit DynamicObstacleCost(const DynamicObstacleFactor& f) : f_(f) {}

  bool Evaluate(double const* const* parameters,
                double* residuals,
                double** jacobians) const override {
    const double* x = parameters[0];
    const double* h = parameters[1];
    const Eigen::Map<const Eigen::Vector3d> t(h);
    const Eigen::Map<const Eigen::Vector3d> u(h + 3);
    const double w = h[6];
    const Eigen::Vector3d& v = f_.t_e;
    // Eigen's Quaternion * vector, as the functor evaluates it.
    const Eigen::Vector3d uv = 2.0 * u.cross(v);
    const Eigen::Vector3d p_obj = v + w * uv + u.cross(uv) + t;
    const double dx = x[0] - p_obj[0];
    const double dy = x[1] - p_obj[1];
    const double range = std::sqrt(dx * dx + dy * dy + 1e-18);
    const double eps = f_.d_ros - range;
    const bool active = eps > 0.0;
    residuals[0] = active ? f_.weight * eps : 0.0;
    if (jacobians == nullptr) return true;
    // g = dr / dp_obj.
    const Eigen::Vector3d g =
        active ? Eigen::Vector3d(
                     f_.weight * dx / range, f_.weight * dy / range, 0.0)
               : Eigen::Vector3d::Zero();
    if (jacobians[0] != nullptr) {
      jacobians[0][0] = -g[0];
      jacobians[0][1] = -g[1];
      jacobians[0][2] = 0.0;
    }
    if (jacobians[1] != nullptr) {
      double* J = jacobians[1];
      J[0] = g[0];
      J[1] = g[1];
      J[2] = g[2];
      // (d(q * v) / du)^T g with d(q * v) / du = 2 (-w [v]x + (u.v) I +
      // u v^T - 2 v u^T).
      const Eigen::Vector3d du = 2.0 * (w * v.cross(g) + u.dot(v) * g +
                                        v * u.dot(g) - 2.0 * u * v.dot(g));
      J[3] = du[0];
      J[4] = du[1];
      J[5] = du[2];
      J[6] = g.dot(uv);
    }
    return true;
  }

 private:
  DynamicObstacleFactor f_;
};

}  // namespace

ceres::CostFunction* DynamicObstacleFactor::Create(const SE3d& L_e,
                                                   double d_ros,
                                                   double weight) {
  if (!UseAnalyticJacobians()) return CreateAutoDiff(L_e, d_ros, weight);
  return new DynamicObstacleCost(DynamicObstacleFactor(L_e, d_ros, weight));
}

ceres::CostFunction* DynamicObstacleFactor::CreateAutoDiff(const SE3d& L_e,
                                                           double d_ros,
                                                           double weight) {
  return new ceres::AutoDiffCostFunction<DynamicObstacleFactor, 1, 3, 7>(
      new DynamicObstacleFactor(L_e, d_ros, weight));
}

}  // namespace dynojepp
