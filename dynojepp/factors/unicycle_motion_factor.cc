#include "dynojepp/factors/unicycle_motion_factor.h"

#include <cmath>

#include "ceres/autodiff_cost_function.h"
#include "ceres/sized_cost_function.h"
#include "dynojepp/factors/jacobian_mode.h"
#include "dynojepp/graph/small_object_pool.h"

namespace dynojepp {
namespace {

// The factor with the analytic Jacobians of the header comment.
class UnicycleMotionCost final
    : public ceres::SizedCostFunction<5, 3, 3, 2, 2, 2>,
      public PooledAllocation {
 public:
  explicit UnicycleMotionCost(const UnicycleMotionFactor& f) : f_(f) {}

  bool Evaluate(double const* const* parameters,
                double* residuals,
                double** jacobians) const override {
    const double* x_k = parameters[0];
    const double* x_k1 = parameters[1];
    const double* v_k = parameters[2];
    const double* v_k1 = parameters[3];
    const double* a_k = parameters[4];
    const double dt = f_.dt;
    const Vector5d& w = f_.sqrt_info;
    const double h = x_k[2] + v_k1[1] * (dt / 2.0);
    const double C = std::cos(h), S = std::sin(h);
    const double c = std::cos(x_k1[2]), s = std::sin(x_k1[2]);
    const double dx = x_k[0] + v_k1[0] * dt * C - x_k1[0];
    const double dy = x_k[1] + v_k1[0] * dt * S - x_k1[1];
    const double u = c * dx + s * dy;
    const double n = -s * dx + c * dy;
    const double ftheta = x_k[2] + v_k1[1] * dt;
    residuals[0] = w[0] * u;
    residuals[1] = w[1] * n;
    residuals[2] = w[2] * WrapAngle(ftheta - x_k1[2]);
    residuals[3] = w[3] * (v_k1[0] - (v_k[0] + a_k[0] * dt));
    residuals[4] = w[4] * (v_k1[1] - (v_k[1] + a_k[1] * dt));
    if (jacobians == nullptr) return true;
    // (d dx, d dy) along theta_k and w, and along v.
    const double vdt = v_k1[0] * dt;
    const double ex = -vdt * S, ey = vdt * C;  // d(dx, dy) / d theta_k
    // Rotated: d u = c d dx + s d dy, d n = -s d dx + c d dy.
    const double u_theta = c * ex + s * ey, n_theta = -s * ex + c * ey;
    const double u_v = dt * (c * C + s * S), n_v = dt * (-s * C + c * S);
    if (double* J = jacobians[0]) {  // x_k, 5 x 3
      J[0] = w[0] * c, J[1] = w[0] * s, J[2] = w[0] * u_theta;
      J[3] = -w[1] * s, J[4] = w[1] * c, J[5] = w[1] * n_theta;
      J[6] = 0.0, J[7] = 0.0, J[8] = w[2];
      for (int i = 9; i < 15; ++i) J[i] = 0.0;
    }
    if (double* J = jacobians[1]) {  // x_{k+1}, 5 x 3
      J[0] = -w[0] * c, J[1] = -w[0] * s, J[2] = w[0] * n;
      J[3] = w[1] * s, J[4] = -w[1] * c, J[5] = -w[1] * u;
      J[6] = 0.0, J[7] = 0.0, J[8] = -w[2];
      for (int i = 9; i < 15; ++i) J[i] = 0.0;
    }
    if (double* J = jacobians[2]) {  // v_k, 5 x 2
      for (int i = 0; i < 10; ++i) J[i] = 0.0;
      J[6] = -w[3];
      J[9] = -w[4];
    }
    if (double* J = jacobians[3]) {  // v_{k+1} = (v, w), 5 x 2
      J[0] = w[0] * u_v, J[1] = w[0] * u_theta * (dt / 2.0);
      J[2] = w[1] * n_v, J[3] = w[1] * n_theta * (dt / 2.0);
      J[4] = 0.0, J[5] = w[2] * dt;
      J[6] = w[3], J[7] = 0.0;
      J[8] = 0.0, J[9] = w[4];
    }
    if (double* J = jacobians[4]) {  // a_k, 5 x 2
      for (int i = 0; i < 10; ++i) J[i] = 0.0;
      J[6] = -w[3] * dt;
      J[9] = -w[4] * dt;
    }
    return true;
  }

 private:
  UnicycleMotionFactor f_;
};

}  // namespace

ceres::CostFunction* UnicycleMotionFactor::Create(double dt,
                                                  const Vector5d& sqrt_info) {
  if (!UseAnalyticJacobians()) return CreateAutoDiff(dt, sqrt_info);
  return new UnicycleMotionCost(UnicycleMotionFactor(dt, sqrt_info));
}

ceres::CostFunction* UnicycleMotionFactor::CreateAutoDiff(
    double dt, const Vector5d& sqrt_info) {
  return new ceres::
      AutoDiffCostFunction<UnicycleMotionFactor, 5, 3, 3, 2, 2, 2>(
          new UnicycleMotionFactor(dt, sqrt_info));
}

ceres::CostFunction* UnicycleMotionSE3Factor::Create(
    double dt, const Vector5d& sqrt_info) {
  return new ceres::
      AutoDiffCostFunction<UnicycleMotionSE3Factor, 5, 7, 3, 2, 2, 2>(
          new UnicycleMotionSE3Factor(dt, sqrt_info));
}

}  // namespace dynojepp
