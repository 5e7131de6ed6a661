#include "dynojepp/graph/remaining_decrease.h"

namespace dynojepp {

RemainingDecreaseCallback::RemainingDecreaseCallback(double tolerance,
                                                     double max_ratio)
    : tolerance_(tolerance), max_ratio_(max_ratio) {}

ceres::CallbackReturnType RemainingDecreaseCallback::operator()(
    const ceres::IterationSummary& summary) {
  if (summary.iteration == 0) {
    previous_decrease_ = -1.0;
    last_estimate_ = -1.0;
    terminated_ = false;
    return ceres::SOLVER_CONTINUE;
  }
  if (!summary.step_is_successful) return ceres::SOLVER_CONTINUE;
  const double c = summary.cost_change;
  const double c_prev = previous_decrease_;
  previous_decrease_ = c;
  last_estimate_ = -1.0;
  if (!(c > 0.0) || !(c_prev > 0.0) || !(c <= max_ratio_ * c_prev) ||
      !(c < c_prev)) {
    return ceres::SOLVER_CONTINUE;
  }
  last_estimate_ = c * c / (c_prev - c);
  if (last_estimate_ <= tolerance_) {
    terminated_ = true;
    return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
  }
  return ceres::SOLVER_CONTINUE;
}

}  // namespace dynojepp
