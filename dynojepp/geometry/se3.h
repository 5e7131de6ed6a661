// SE(3) rigid transforms, templated so that Ceres' Jets flow through them.
//
// Conventions used by the whole library (README, "Conventions"):
//  * A transform T_a_b maps coordinates in frame b into frame a:
//      p_a = T_a_b * p_b = R_a_b p_b + t_a_b.
//  * Parameter-block layout of a pose, kPoseSize = 7 doubles:
//      [t_x, t_y, t_z, q_x, q_y, q_z, q_w]
//    translation first, then the unit quaternion in Eigen's (x, y, z, w) memory
//    order.
//  * Tangent vectors, kPoseTangentSize = 6: xi = [rho; phi], translational part
//    first. Exp(xi) = [[Exp_SO3(phi), V(phi) rho], [0, 1]]: the true group
//    exponential, so that Log(A^{-1} B) is the geodesic error used by the
//    odometry and smoothing factors.
//  * Perturbations are on the right: T [+] xi = T * Exp(xi) (see se3_manifold.h).
//
// Exp and Log switch to Taylor series near zero angle so that both the values
// and their automatic derivatives stay exact there (a residual at its optimum
// is evaluated at identity, where sqrt(|phi|^2) has no derivative).
#ifndef DYNOJEPP_GEOMETRY_SE3_H_
#define DYNOJEPP_GEOMETRY_SE3_H_

#include <cmath>

#include "Eigen/Core"
#include "Eigen/Geometry"
#include "ceres/jet.h"

namespace dynojepp {

constexpr int kPoseSize = 7;
constexpr int kPoseTangentSize = 6;

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

namespace internal {

// Angle^2 below which the Taylor branches are used. The series below are
// carried far enough that their truncation error at this bound is < 1e-15.
constexpr double kSmallAngleSquared = 1e-2;
// |q.vec()|^2 below which the quaternion logarithm uses its series.
constexpr double kSmallQuaternionVecSquared = 1e-12;

using std::atan2;
using std::cos;
using std::sin;
using std::sqrt;
using ceres::atan2;
using ceres::cos;
using ceres::sin;
using ceres::sqrt;

template <typename T>
Eigen::Matrix<T, 3, 3> Hat(const Eigen::Matrix<T, 3, 1>& w) {
  Eigen::Matrix<T, 3, 3> m;
  m << T(0), -w.z(), w.y(), w.z(), T(0), -w.x(), -w.y(), w.x(), T(0);
  return m;
}

// Unit quaternion of the rotation vector phi (the SO(3) exponential).
template <typename T>
Eigen::Quaternion<T> QuaternionExp(const Eigen::Matrix<T, 3, 1>& phi) {
  const T theta_sq = phi.squaredNorm();
  T real;
  T imag_factor;  // sin(theta / 2) / theta
  if (theta_sq < T(1e-6)) {
    real = T(1) - theta_sq / T(8) + theta_sq * theta_sq / T(384);
    imag_factor = T(0.5) - theta_sq / T(48) + theta_sq * theta_sq / T(3840);
  } else {
    const T theta = sqrt(theta_sq);
    real = cos(theta / T(2));
    imag_factor = sin(theta / T(2)) / theta;
  }
  return Eigen::Quaternion<T>(
      real, imag_factor * phi.x(), imag_factor * phi.y(), imag_factor * phi.z());
}

// Rotation vector of a unit quaternion, taking the short way round (the sign
// of q is chosen so that the angle lies in [0, pi]).
template <typename T>
Eigen::Matrix<T, 3, 1> QuaternionLog(const Eigen::Quaternion<T>& q_in) {
  Eigen::Quaternion<T> q = q_in;
  if (q.w() < T(0)) q.coeffs() = -q.coeffs();
  const Eigen::Matrix<T, 3, 1> v = q.vec();
  const T n_sq = v.squaredNorm();
  T factor;  // theta / |v|, theta = 2 atan2(|v|, w)
  if (n_sq < T(kSmallQuaternionVecSquared)) {
    const T w_sq = q.w() * q.w();
    factor = T(2) / q.w() * (T(1) - n_sq / (T(3) * w_sq));
  } else {
    const T n = sqrt(n_sq);
    factor = T(2) * atan2(n, q.w()) / n;
  }
  return factor * v;
}

}  // namespace internal

// A rigid transform with a unit quaternion and a translation.
template <typename T>
class SE3 {
 public:
  using Scalar = T;
  using Vector3 = Eigen::Matrix<T, 3, 1>;
  using Tangent = Eigen::Matrix<T, 6, 1>;
  using Quaternion = Eigen::Quaternion<T>;

  SE3() : q_(Quaternion::Identity()), t_(Vector3::Zero()) {}
  SE3(const Quaternion& q, const Vector3& t) : q_(q), t_(t) {}

  // Reads the 7-double parameter-block layout [t, q_xyzw].
  static SE3 FromArray(const T* p) {
    return SE3(Quaternion(p[6], p[3], p[4], p[5]), Vector3(p[0], p[1], p[2]));
  }
  void ToArray(T* p) const {
    p[0] = t_.x();
    p[1] = t_.y();
    p[2] = t_.z();
    p[3] = q_.x();
    p[4] = q_.y();
    p[5] = q_.z();
    p[6] = q_.w();
  }

  const Quaternion& rotation() const { return q_; }
  const Vector3& translation() const { return t_; }
  Quaternion& rotation() { return q_; }
  Vector3& translation() { return t_; }

  SE3 inverse() const {
    const Quaternion q_inv = q_.conjugate();
    return SE3(q_inv, -(q_inv * t_));
  }
  SE3 operator*(const SE3& other) const {
    return SE3(q_ * other.q_, t_ + q_ * other.t_);
  }
  Vector3 operator*(const Vector3& p) const { return q_ * p + t_; }

  template <typename U>
  SE3<U> cast() const {
    return SE3<U>(q_.template cast<U>(), t_.template cast<U>());
  }

  // The group exponential of xi = [rho; phi].
  static SE3 Exp(const Tangent& xi) {
    const Vector3 rho = xi.template head<3>();
    const Vector3 phi = xi.template tail<3>();
    const T theta_sq = phi.squaredNorm();
    T b;  // (1 - cos theta) / theta^2
    T c;  // (theta - sin theta) / theta^3
    if (theta_sq < T(internal::kSmallAngleSquared)) {
      const T t2 = theta_sq;
      b = T(1.0 / 2) - t2 * (T(1.0 / 24) - t2 * (T(1.0 / 720) -
                                                 t2 * T(1.0 / 40320)));
      c = T(1.0 / 6) - t2 * (T(1.0 / 120) - t2 * (T(1.0 / 5040) -
                                                  t2 * T(1.0 / 362880)));
    } else {
      using internal::cos;
      using internal::sin;
      using internal::sqrt;
      const T theta = sqrt(theta_sq);
      b = (T(1) - cos(theta)) / theta_sq;
      c = (theta - sin(theta)) / (theta_sq * theta);
    }
    const Vector3 phi_x_rho = phi.cross(rho);
    const Vector3 t = rho + b * phi_x_rho + c * phi.cross(phi_x_rho);
    return SE3(internal::QuaternionExp(phi), t);
  }

  // The group logarithm, [rho; phi] with |phi| in [0, pi].
  Tangent Log() const {
    const Vector3 phi = internal::QuaternionLog(q_);
    const T theta_sq = phi.squaredNorm();
    T c;  // (1 - (theta/2) cot(theta/2)) / theta^2, the V^{-1} coefficient
    if (theta_sq < T(internal::kSmallAngleSquared)) {
      const T t2 = theta_sq;
      c = T(1.0 / 12) + t2 * (T(1.0 / 720) + t2 * (T(1.0 / 30240) +
                                                   t2 * T(1.0 / 1209600)));
    } else {
      using internal::cos;
      using internal::sin;
      using internal::sqrt;
      const T theta = sqrt(theta_sq);
      const T half = theta / T(2);
      c = (T(1) - half * cos(half) / sin(half)) / theta_sq;
    }
    const Vector3 phi_x_t = phi.cross(t_);
    Tangent xi;
    xi.template head<3>() = t_ - T(0.5) * phi_x_t + c * phi.cross(phi_x_t);
    xi.template tail<3>() = phi;
    return xi;
  }

 private:
  Quaternion q_;
  Vector3 t_;
};

using SE3d = SE3<double>;

}  // namespace dynojepp

#endif  // DYNOJEPP_GEOMETRY_SE3_H_
