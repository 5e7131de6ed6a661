#ifndef DYNOJEPP_GRAPH_REMAINING_DECREASE_H_
#define DYNOJEPP_GRAPH_REMAINING_DECREASE_H_

#include "ceres/iteration_callback.h"

namespace dynojepp {

// Ends a Ceres solve once the cost decrease still to come is negligible in
// absolute terms (issue #8, README "Performance").
//
// Ceres' function_tolerance is relative: it stops when the last decrease is a
// fraction of the whole cost. In a sliding window that cost is dominated by
// terms no step can change (the noise of ~6000 point residuals, the marginal
// priors' constants, frozen downstream factors), so the default 1e-6 keeps
// iterating on decreases of ~0.005 (chi^2 units) long after the estimate has
// stopped moving by anything that matters; those last LM iterations are the
// dearest (the trust region has grown, the damping is small and CG needs
// 17-21 iterations instead of 3-8).
//
// This criterion extrapolates the decreases of the successful steps. After
// two successive successful steps with decreases c_prev > c > 0 and ratio
// q = c / c_prev <= max_ratio, the cost still to be gained at that rate is
// the geometric tail
//
//   R = c q / (1 - q) = c^2 / (c_prev - c),
//
// and the solve ends (SOLVER_TERMINATE_SUCCESSFULLY, so the accepted iterate
// is kept) once R <= tolerance. For a cost 1/2 |r|^2 of whitened residuals
// the Gauss-Newton decrease of a step d is 1/2 d^T H d, so R bounds the
// remaining step in the Mahalanobis norm of the whole state: |d|_H <=
// sqrt(2 R). Steps that converge slowly (q > max_ratio) or increase the cost
// never end the solve; Ceres' own criteria stay in force.
class RemainingDecreaseCallback final : public ceres::IterationCallback {
 public:
  static constexpr double kDefaultMaxRatio = 0.5;

  // tolerance in cost units (<= 0 or NaN: never ends a solve), 0 <
  // max_ratio < 1.
  explicit RemainingDecreaseCallback(double tolerance,
                                     double max_ratio = kDefaultMaxRatio);

  // Restarts at every iteration 0, so one callback can serve several solves.
  ceres::CallbackReturnType operator()(
      const ceres::IterationSummary& summary) override;

  // The tail estimate R of the last two successful steps (< 0 before there
  // are two, or when their ratio is out of range).
  double last_estimate() const { return last_estimate_; }
  // Whether it ended the last solve.
  bool terminated() const { return terminated_; }

 private:
  double tolerance_;
  double max_ratio_;
  double previous_decrease_ = -1.0;
  double last_estimate_ = -1.0;
  bool terminated_ = false;
};

}  // namespace dynojepp

#endif  // DYNOJEPP_GRAPH_REMAINING_DECREASE_H_
