// An optional second interface of cost functions whose pose blocks live on
// SE3Manifold (geometry/se3_manifold.h): the Jacobians written directly in
// the blocks' tangent spaces (right perturbation [rho; phi]) instead of the
// 7 ambient columns that ceres::CostFunction::Evaluate writes and Ceres
// multiplies by the manifold's PlusJacobian. SchurLm (graph/schur_lm.h)
// uses it for factors whose pose blocks are all on SE3Manifold (issue #8);
// Ceres keeps the ambient ones. The two agree to round-off:
// J_tangent = J_ambient * SE3Manifold::PlusJacobian
// (test/factors/analytic_jacobian_test.cc).
#ifndef DYNOJEPP_GEOMETRY_TANGENT_JACOBIANS_H_
#define DYNOJEPP_GEOMETRY_TANGENT_JACOBIANS_H_

namespace dynojepp {

class TangentJacobians {
 public:
  virtual ~TangentJacobians() = default;
  // As ceres::CostFunction::Evaluate, except that jacobians[i] (where not
  // null) is num_residuals x TangentSize(i), row-major: for a pose block
  // the 6 tangent columns.
  virtual bool EvaluateTangent(double const* const* parameters,
                               double* residuals,
                               double** jacobians) const = 0;
  // The tangent size of parameter block i: 6 for a pose, else the block
  // size.
  virtual int TangentSize(int i) const = 0;
};

}  // namespace dynojepp

#endif  // DYNOJEPP_GEOMETRY_TANGENT_JACOBIANS_H_
