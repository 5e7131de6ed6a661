#ifndef DYNOJEPP_GRAPH_STEP_LIMIT_H_
#define DYNOJEPP_GRAPH_STEP_LIMIT_H_

#include "ceres/iteration_callback.h"

namespace dynojepp {

// Ends a Ceres solve after a number of successful (accepted) steps (issue #8,
// README "Performance", session 9).
//
// Solver::Options::max_num_iterations counts rejected steps too: with a cap
// of 1, a solve whose first step is rejected returns the initial point. This
// callback counts only the accepted steps, so rejected ones go on (with the
// smaller trust region Ceres gives them) until one is accepted or Ceres' own
// criteria end the solve. It returns SOLVER_TERMINATE_SUCCESSFULLY, so the
// accepted iterate is kept.
//
// Use: one Levenberg-Marquardt step per frame in a sliding window, the
// incremental smoother's "relinearise once per update". What a frame's step
// leaves is taken up by the next frame's, as long as the estimate is not
// marginalised first.
class SuccessfulStepLimitCallback final : public ceres::IterationCallback {
 public:
  // max_steps <= 0: never ends a solve.
  explicit SuccessfulStepLimitCallback(int max_steps);

  // Restarts at every iteration 0 (which Ceres reports as successful; it is
  // not a step), so one callback can serve several solves.
  ceres::CallbackReturnType operator()(
      const ceres::IterationSummary& summary) override;

  // Accepted steps of the current (last) solve.
  int successful_steps() const { return successful_steps_; }
  // Whether it ended the last solve.
  bool terminated() const { return terminated_; }

 private:
  int max_steps_;
  int successful_steps_ = 0;
  bool terminated_ = false;
};

}  // namespace dynojepp

#endif  // DYNOJEPP_GRAPH_STEP_LIMIT_H_
