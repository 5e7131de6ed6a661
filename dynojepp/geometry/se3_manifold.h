// The ceres::Manifold of a pose block (layout in se3.h):
//   Plus(T, xi)  = T * Exp(xi)           (right perturbation, body frame)
//   Minus(B, A)  = Log(A^{-1} * B)
// Ambient size 7, tangent size 6. Compiles against Ceres 2.1 and 2.2 (only
// the ceres::Manifold interface is used).
//
// A problem should share one instance for all its pose blocks and add it with
// Problem::Options::manifold_ownership = DO_NOT_TAKE_OWNERSHIP: Ceres 2.1 keeps
// every manifold it was given until the problem is destroyed.
//
// The ambient vector of a rotation is unique only up to the sign of the
// quaternion; Plus(x, Minus(y, x)) returns y or -y's quaternion, whichever lies
// in the same hemisphere as x's (both are the same pose).
#ifndef DYNOJEPP_GEOMETRY_SE3_MANIFOLD_H_
#define DYNOJEPP_GEOMETRY_SE3_MANIFOLD_H_

#include "ceres/manifold.h"

namespace dynojepp {

class SE3Manifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 7; }
  int TangentSize() const override { return 6; }
  bool Plus(const double* x,
            const double* delta,
            double* x_plus_delta) const override;
  bool PlusJacobian(const double* x, double* jacobian) const override;
  bool Minus(const double* y,
             const double* x,
             double* y_minus_x) const override;
  bool MinusJacobian(const double* x, double* jacobian) const override;
};

// A process-wide instance, to be added to problems without ownership.
SE3Manifold* SharedSE3Manifold();

}  // namespace dynojepp

#endif  // DYNOJEPP_GEOMETRY_SE3_MANIFOLD_H_
