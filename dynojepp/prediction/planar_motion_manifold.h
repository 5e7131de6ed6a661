// The manifold of a predicted object motion H (pose block layout of
// geometry/se3.h) restricted to planar changes (issue #6):
//   Plus(H, (dx, dy, dtheta)) = (Rz(dtheta) * R_H, t_H + (dx, dy, 0))
//   Minus(H2, H1)             = (t2 - t1)_xy, yaw of R_2 R_1^{-1}
// that is, a world-frame translation in x-y and a rotation about the world z
// axis through t_H. Ambient size 7, tangent size 3. Only the x-y position and
// yaw of a predicted motion are variables; its z, roll and pitch stay at
// their initial values (the roll-out of the estimated motions).
//
// Why: the planner, the static and the dynamic obstacle factors only read
// the x-y of a predicted CoM, so on the full SE(3) manifold the predicted
// z, roll and pitch are constrained by nothing but the smoothing chain.
// Measured on exp03_reactive (k = 99, cap 30 -> 1000): when the static hinge
// pushed a tightly turning prediction off a wall, the cheapest way out was
// to tilt the predicted circle out of the plane (it shrinks its x-y
// footprint); the softest direction of J^T J (eigenvalue 3e-5 against 8e7)
// was the predicted z, Gauss-Newton steps of norm 10-110 followed it, every
// 25 or so iterations a step emptied the hinge set and threw the chain back
// into the wall (cost x1000, 7 rejected steps), and the solve stopped at the
// 30-iteration cap; run to convergence (214 iterations) the predicted object
// was tipped over by 1.5 rad. With this manifold the same solve has no
// tilt and 5 instead of 49 rejected steps, but still needs 144 iterations:
// it creeps (rho ~0.65, cost -1e-3 per step) because the tangent rotates
// about t_H, which is |t(L_e)| (~18 m) from the object's CoM, so a yaw step
// moves the CoM along an 18 m-radius arc the linear model does not see (not
// fixed here; a CoM-centred perturbation would be the next step). Minus is
// exact for two motions with the same z, roll and pitch (what Plus makes).
#ifndef DYNOJEPP_PREDICTION_PLANAR_MOTION_MANIFOLD_H_
#define DYNOJEPP_PREDICTION_PLANAR_MOTION_MANIFOLD_H_

#include "ceres/manifold.h"

namespace dynojepp {

class PlanarMotionManifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 7; }
  int TangentSize() const override { return 3; }
  bool Plus(const double* x,
            const double* delta,
            double* x_plus_delta) const override;
  bool PlusJacobian(const double* x, double* jacobian) const override;
  bool Minus(const double* y,
             const double* x,
             double* y_minus_x) const override;
  bool MinusJacobian(const double* x, double* jacobian) const override;
};

// A process-wide instance, to be added to problems without ownership
// (geometry/se3_manifold.h).
PlanarMotionManifold* SharedPlanarMotionManifold();

}  // namespace dynojepp

#endif  // DYNOJEPP_PREDICTION_PLANAR_MOTION_MANIFOLD_H_
