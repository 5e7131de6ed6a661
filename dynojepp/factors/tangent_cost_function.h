// The analytic cost functions with both Jacobian forms (issue #8):
// Evaluate, the ambient form Ceres takes, and EvaluateTangent
// (geometry/tangent_jacobians.h), the tangent-space form SchurLm takes,
// both forward to Derived::Compute(parameters, residuals, jacobians,
// tangent). Derived still says TangentSize.
#ifndef DYNOJEPP_FACTORS_TANGENT_COST_FUNCTION_H_
#define DYNOJEPP_FACTORS_TANGENT_COST_FUNCTION_H_

#include "ceres/sized_cost_function.h"
#include "dynojepp/geometry/tangent_jacobians.h"
#include "dynojepp/graph/small_object_pool.h"

namespace dynojepp {

template <typename Derived, int kNumResiduals, int... Ns>
class TangentSizedCostFunction
    : public ceres::SizedCostFunction<kNumResiduals, Ns...>,
      public TangentJacobians,
      public PooledAllocation {
 public:
  bool Evaluate(double const* const* parameters,
                double* residuals,
                double** jacobians) const final {
    return static_cast<const Derived&>(*this).Compute(
        parameters, residuals, jacobians, /*tangent=*/false);
  }
  bool EvaluateTangent(double const* const* parameters,
                       double* residuals,
                       double** jacobians) const final {
    return static_cast<const Derived&>(*this).Compute(
        parameters, residuals, jacobians, /*tangent=*/true);
  }
};

}  // namespace dynojepp

#endif  // DYNOJEPP_FACTORS_TANGENT_COST_FUNCTION_H_
