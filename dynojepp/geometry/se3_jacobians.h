// Closed-form Jacobians of SE(3) (tangent order [rho; phi], right
// perturbation, as geometry/se3.h), shared by the analytic factors and the
// marginaliser. Checked against automatic differentiation in
// test/geometry/se3_jacobians_test.cc.
#ifndef DYNOJEPP_GEOMETRY_SE3_JACOBIANS_H_
#define DYNOJEPP_GEOMETRY_SE3_JACOBIANS_H_

#include "dynojepp/geometry/se3.h"

namespace dynojepp {

// The inverse right Jacobian of SE(3), d Log(E Exp(eps)) / d eps at eps = 0
// with xi = Log(E): J_r^{-1}(xi) = J_l^{-1}(-xi), and (Barfoot, State
// Estimation for Robotics, eqs. 7.85-7.95)
//   J_l^{-1}(rho, phi) = [[J^{-1}, -J^{-1} Q J^{-1}], [0, J^{-1}]],
//   J^{-1}(phi) = I - [phi]x / 2 + e [phi]x^2,
//   e = 1/theta^2 - cot(theta/2) / (2 theta),
//   Q = [rho]x / 2 + a (P R + R P + P R P)
//       + b (P P R + R P P - 3 P R P) + c (P R P P + P P R P),
// with P = [phi]x, R = [rho]x, theta = |phi|,
//   a = (theta - sin)/theta^3, b = (theta^2 + 2 cos - 2)/(2 theta^4),
//   c = (2 theta - 3 sin + theta cos)/(2 theta^5);
// Taylor series below kSmallAngleSquared (truncation < 1e-15 there, as in
// geometry/se3.h).
Matrix6d SE3RightJacobianInverse(const Vector6d& xi);

// The adjoint of T for tangents [rho; phi], T Exp(xi) T^{-1} =
// Exp(Ad(T) xi): Ad(T) = [[R, [t]x R], [0, R]].
Matrix6d SE3Adjoint(const SE3d& T);

}  // namespace dynojepp

#endif  // DYNOJEPP_GEOMETRY_SE3_JACOBIANS_H_
