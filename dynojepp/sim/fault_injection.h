// Faults in the loop (issue #9 item 4): a layer between the simulator's
// sensors and the controller that corrupts the frames of a frame interval
// the way real sensors and solvers fail, so that closed-loop tests and the
// sweep can check that the robot keeps a safe command and recovers.
//
// A FaultSpec is active on frames [first_frame, first_frame + num_frames):
//  * kSensorDropout: the camera delivers nothing (no static and no object
//    point measurements); odometry and GPS are unaffected.
//  * kGlobalPoseLoss: no global pose measurement.
//  * kObjectOcclusion: the points of one object (object_id, or every object
//    when object_id < 0) are removed; the object reappears afterwards.
//  * kOdometrySpike: the odometry increment is replaced by a wrong one,
//    T_prev_curr * Exp([spike_translation, 0, 0, 0, 0, spike_yaw]) (body x
//    forward, yaw about z), with the sigmas unchanged (the estimator is not
//    told).
//  * kSolverIterationCap: the controller's solver is limited to
//    max_iterations iterations per solve (ReportingController::
//    SetSolverIterationLimit; restored when the fault ends); 0 makes a
//    solver that never takes a step (it cannot converge). Controllers
//    without a solver ignore it.
//  * kNonFiniteMeasurement: the odometry translation and the first point
//    measurement of the frame become NaN (a corrupted driver message).
// Faults are applied in the order given; several may overlap.
//
// Scenario files declare faults in "fault:" sections (sim/scenario.h):
//
//   fault:
//     kind: sensor_dropout     # see FaultKindName
//     first_frame: 20
//     frames: 10
//     object: 1                # object_occlusion only (default: all)
//     spike_translation: 1.0   # odometry_spike only (m)
//     spike_yaw: 0.0           # odometry_spike only (rad)
//     max_iterations: 0        # solver_iteration_cap only (0: no step)
#ifndef DYNOJEPP_SIM_FAULT_INJECTION_H_
#define DYNOJEPP_SIM_FAULT_INJECTION_H_

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "dynojepp/sim/measurements.h"
#include "dynojepp/sim/run_telemetry.h"

namespace dynojepp {
namespace sim {

enum class FaultKind {
  kSensorDropout,
  kGlobalPoseLoss,
  kObjectOcclusion,
  kOdometrySpike,
  kSolverIterationCap,
  kNonFiniteMeasurement,
};

// "sensor_dropout", "global_pose_loss", "object_occlusion",
// "odometry_spike", "solver_iteration_cap", "non_finite_measurement".
std::string FaultKindName(FaultKind kind);
std::optional<FaultKind> ParseFaultKind(const std::string& name);
std::vector<FaultKind> AllFaultKinds();

struct FaultSpec {
  FaultKind kind = FaultKind::kSensorDropout;
  int first_frame = 0;
  int num_frames = 1;
  int object_id = -1;              // kObjectOcclusion; < 0: every object
  double spike_translation = 1.0;  // m, kOdometrySpike
  double spike_yaw = 0.0;          // rad, kOdometrySpike
  int max_iterations = 0;          // kSolverIterationCap, >= 0

  int end_frame() const { return first_frame + num_frames; }  // exclusive
  bool ActiveAt(int k) const { return k >= first_frame && k < end_frame(); }
};

// "kind@first+frames", e.g. "sensor_dropout@20+10".
std::string DescribeFault(const FaultSpec& fault);

// The faults active at frame k.
std::vector<FaultSpec> ActiveFaults(const std::vector<FaultSpec>& faults,
                                    int k);

// The frame as the controller sees it with the measurement faults active at
// frame.k applied (kSolverIterationCap does not change frames).
Frame ApplyFaults(const Frame& frame, const std::vector<FaultSpec>& faults);

// The solver iteration limit in force at frame k: the smallest
// max_iterations of the active kSolverIterationCap faults, -1 if none.
int SolverIterationLimitAt(const std::vector<FaultSpec>& faults, int k);

// Wraps a controller: every frame goes through ApplyFaults, the solver limit
// is set before Compute, and the telemetry's `faults` field lists the active
// faults (DescribeFault, comma-separated; empty when none).
class FaultInjectingController : public ReportingController {
 public:
  FaultInjectingController(std::unique_ptr<ReportingController> inner,
                           std::vector<FaultSpec> faults);
  EgoCommand Compute(const Frame& frame) override;
  const StepTelemetry& telemetry() const override { return telemetry_; }
  bool SetSolverIterationLimit(int max_iterations) override;

  const std::vector<FaultSpec>& faults() const { return faults_; }
  ReportingController* inner() { return inner_.get(); }

 private:
  std::unique_ptr<ReportingController> inner_;
  std::vector<FaultSpec> faults_;
  int applied_limit_ = -1;
  StepTelemetry telemetry_;
};

}  // namespace sim
}  // namespace dynojepp

#endif  // DYNOJEPP_SIM_FAULT_INJECTION_H_
