// What a controller reports about one closed-loop step, so that a run can be
// evaluated (metrics), logged and drawn without knowing how the controller
// works: its current estimates of the ego and the objects, the trajectories
// estimated so far, its plan, the global path and local goal, and the
// predicted object motions. Controllers that have no estimator or planner
// leave the corresponding fields empty.
#ifndef DYNOJEPP_SIM_RUN_TELEMETRY_H_
#define DYNOJEPP_SIM_RUN_TELEMETRY_H_

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "dynojepp/geometry/se3.h"
#include "dynojepp/sim/controller.h"

namespace dynojepp {
namespace sim {

struct StepTelemetry {
  // The estimate of the current ego pose X_k = T_world_body (if any).
  std::optional<SE3d> T_world_body;
  // Estimated object poses L_k at the current frame (objects with an
  // estimate at k).
  std::map<int64_t, SE3d> object_poses;
  // The trajectories as estimated *now* (frames <= k): ego X_j, object
  // poses L_j and frame-to-frame motions ^W_{j-1}H_j (DESIGN §7). The
  // per-step motion error of the paper is computed from object_motions at
  // every step.
  std::map<int64_t, SE3d> ego_trajectory;
  std::map<int64_t, std::map<int64_t, SE3d>> object_trajectories;
  std::map<int64_t, std::map<int64_t, SE3d>> object_motions;
  // Planning: the planned poses x_{k+1..k+N} as (x, y, theta), the global
  // path and the local goal (x, y, heading).
  std::vector<Eigen::Vector3d> ego_plan;
  std::vector<Eigen::Vector2d> global_path;
  std::optional<Eigen::Vector3d> local_goal;
  // Prediction: predicted object centres (x, y) for k+1..k+N.
  std::map<int64_t, std::vector<Eigen::Vector2d>> predictions;
  // Solver effort of this step as the controller measured it (0 if none).
  double solve_seconds = 0.0;
  int iterations = 0;
  // A short word on the step ("ok", "brake: plan collides", ...).
  std::string status;
  // The injected faults active at this frame (sim/fault_injection.h),
  // comma-separated; empty without fault injection.
  std::string faults;
};

// A controller that reports telemetry() after each Compute().
class ReportingController : public Controller {
 public:
  // The telemetry of the last Compute() call.
  virtual const StepTelemetry& telemetry() const = 0;
  // Limits the controller's solver to `max_iterations` >= 0 iterations per
  // solve from the next Compute() on (< 0: back to its own setting). False
  // if the controller has no solver to limit (sim/fault_injection.h).
  virtual bool SetSolverIterationLimit(int max_iterations) {
    (void)max_iterations;
    return false;
  }
};

}  // namespace sim
}  // namespace dynojepp

#endif  // DYNOJEPP_SIM_RUN_TELEMETRY_H_
