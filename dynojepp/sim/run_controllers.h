// Controllers for evaluated runs (eval/run_record.h) and the bridge from the
// simulator's frames to the estimator's input.
//
// "undirected", "directed", "decoupled" and "cooperative" run the joint
// DynoJEPP step (pipeline/sim_controller.h) with that information-flow
// configuration (and the cooperation weight); "route" is the blind route
// follower (route_controller.h) with the estimation module running alongside
// on the same measurements: the test double of the experiment tooling, and
// the "what happens without avoidance" reference.
#ifndef DYNOJEPP_SIM_RUN_CONTROLLERS_H_
#define DYNOJEPP_SIM_RUN_CONTROLLERS_H_

#include <memory>
#include <string>
#include <vector>

#include "dynojepp/estimation/estimator.h"
#include "dynojepp/map/esdf.h"
#include "dynojepp/pipeline/sim_controller.h"
#include "dynojepp/sim/measurements.h"
#include "dynojepp/sim/route_controller.h"
#include "dynojepp/sim/run_telemetry.h"
#include "dynojepp/sim/scenario.h"
#include "dynojepp/sim/simulator.h"

namespace dynojepp {
namespace sim {

// The estimator's input for a simulator frame. Point covariances follow the
// sensor model (depth noise along the pixel ray, sigma = depth_sigma) plus
// an isotropic floor of `floor_sigma` so that they are invertible; odometry
// and GPS covariances are the simulator's sigmas.
FrameInput ToEstimatorInput(const Frame& frame,
                            double depth_sigma,
                            double floor_sigma = 0.01);

// Estimator options matching a simulator configuration (camera extrinsic,
// the first pose at the true start, which the paper's robot knows).
EstimatorOptions EstimatorOptionsFor(const SimulatorConfig& config);

// Copies the estimator's current state into telemetry (pose at `frame`,
// object poses at `frame`, the trajectories and motions so far).
void FillEstimationTelemetry(const Estimator& estimator,
                             int64_t frame,
                             StepTelemetry* telemetry);

class EstimatingRouteController : public ReportingController {
 public:
  EstimatingRouteController(const Simulator* simulator,
                            const std::vector<Waypoint>& route,
                            double speed);
  EgoCommand Compute(const Frame& frame) override;
  const StepTelemetry& telemetry() const override { return telemetry_; }

 private:
  RouteController route_;
  Estimator estimator_;
  double depth_sigma_;
  std::vector<Eigen::Vector2d> route_points_;
  StepTelemetry telemetry_;
};

// DynoJEPP in the loop with telemetry from its StepResult and estimator.
class DynoJeppRunController : public ReportingController {
 public:
  // Throws std::invalid_argument when the scenario has no global path.
  DynoJeppRunController(const Simulator* simulator,
                        FlowConfig flow,
                        double cooperation_weight);
  EgoCommand Compute(const Frame& frame) override;
  const StepTelemetry& telemetry() const override { return telemetry_; }
  // Caps the joint solve's Ceres iterations (< 0: the configured limit).
  bool SetSolverIterationLimit(int max_iterations) override;

 private:
  Esdf esdf_;
  DynoJeppController controller_;
  int configured_max_iterations_ = 0;
  StepTelemetry telemetry_;
};

// The controller names MakeController accepts.
std::vector<std::string> ControllerNames();

// A controller by name for a simulator running `scenario` (the simulator
// must outlive it), wrapped in a FaultInjectingController when the scenario
// declares faults (sim/fault_injection.h). Unknown name: nullptr with *error
// set.
std::unique_ptr<ReportingController> MakeController(const std::string& name,
                                                    const Simulator* simulator,
                                                    const Scenario& scenario,
                                                    double cooperation_weight,
                                                    std::string* error);

}  // namespace sim
}  // namespace dynojepp

#endif  // DYNOJEPP_SIM_RUN_CONTROLLERS_H_
