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
// Use: a fixed number of Levenberg-Marquardt steps per frame in a sliding
// window (DynoJeppConfig::StageOptions::max_successful_steps), where what a
// frame's steps leave is taken up by the next frame's. Measured on this
// problem (README "Performance", session 9), that holds for the ego but not
// for the objects' bilinear motion-point terms (one step per frame: ~40 %
// larger closed-loop motion errors), nor after a disturbance (a 1 m odometry
// spike took one to two frames longer to recover from), so it is not the
// default.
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
