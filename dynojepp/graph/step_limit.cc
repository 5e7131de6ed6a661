#include "dynojepp/graph/step_limit.h"

namespace dynojepp {

SuccessfulStepLimitCallback::SuccessfulStepLimitCallback(int max_steps)
    : max_steps_(max_steps) {}

ceres::CallbackReturnType SuccessfulStepLimitCallback::operator()(
    const ceres::IterationSummary& summary) {
  if (summary.iteration == 0) {
    successful_steps_ = 0;
    terminated_ = false;
    return ceres::SOLVER_CONTINUE;
  }
  if (!summary.step_is_successful) return ceres::SOLVER_CONTINUE;
  ++successful_steps_;
  if (max_steps_ > 0 && successful_steps_ >= max_steps_) {
    terminated_ = true;
    return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
  }
  return ceres::SOLVER_CONTINUE;
}

}  // namespace dynojepp
