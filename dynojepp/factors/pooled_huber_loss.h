// The Huber loss of the point factors, from the small-object pool.
//
//   rho(s) = s                 for s <= a^2,
//   rho(s) = 2 a sqrt(s) - a^2 for s >  a^2,
//
// with its first and second derivatives, as ceres::HuberLoss(a) computes
// them, bit for bit (test/factors/pooled_huber_loss_test.cc checks every
// output against Ceres'). It exists because ceres::HuberLoss is final, so it
// cannot take PooledAllocation's operators: the estimation stage reads one
// loss object per point factor at every evaluation (~7000 in a reference
// window), and pooled they lie side by side (graph/small_object_pool.h).
#ifndef DYNOJEPP_FACTORS_POOLED_HUBER_LOSS_H_
#define DYNOJEPP_FACTORS_POOLED_HUBER_LOSS_H_

#include "ceres/loss_function.h"
#include "dynojepp/graph/small_object_pool.h"

namespace dynojepp {

class PooledHuberLoss final : public ceres::LossFunction,
                              public PooledAllocation {
 public:
  explicit PooledHuberLoss(double a) : a_(a), b_(a * a) {}
  void Evaluate(double s, double rho[3]) const override;

 private:
  const double a_;
  const double b_;  // a^2
};

}  // namespace dynojepp

#endif  // DYNOJEPP_FACTORS_POOLED_HUBER_LOSS_H_
