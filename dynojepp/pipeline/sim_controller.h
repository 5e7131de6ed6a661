// DynoJEPP in the simulator loop: the adapter from the simulator's per-frame
// measurements (sim/measurements.h) to a StepInput, and a sim::Controller
// that runs DynoJeppSystem::Step every frame (closed loop).
//
// Measurement models handed to the estimator:
//  * points: the simulator's depth noise moves a point along its pixel ray
//    (sigma = camera depth_sigma in optical z), so the camera-frame
//    covariance is sigma_z^2 u u^T + sigma_lateral^2 I with u = p / p_z;
//  * odometry: diag(sigma_t^2 I3, sigma_r^2 I3) from the measurement;
//  * GPS: position sigma^2 I3 and the yaw with its sigma.
// The robot knows its start pose (the estimator's initial pose), the camera
// extrinsic, its own radius and (as in the paper, whose objects are spheres
// of known size) the objects' radii.
#ifndef DYNOJEPP_PIPELINE_SIM_CONTROLLER_H_
#define DYNOJEPP_PIPELINE_SIM_CONTROLLER_H_

#include <map>
#include <memory>
#include <optional>
#include <vector>

#include "dynojepp/map/esdf.h"
#include "dynojepp/pipeline/dynojepp_system.h"
#include "dynojepp/sim/controller.h"
#include "dynojepp/sim/measurements.h"
#include "dynojepp/sim/simulator.h"

namespace dynojepp {

struct SimAdapterOptions {
  double depth_sigma = 0.1;     // m, along the optical axis (CameraModel)
  double lateral_sigma = 0.01;  // m, isotropic floor on the point covariance
  bool use_gps = true;
};

// One simulator frame as a Step input (object_radii left empty).
StepInput StepInputFromSim(const sim::Frame& frame,
                           const SimAdapterOptions& options = {});

// A DynoJeppConfig for a simulator configuration: dt, the ego's limits and
// radius (d_os = radius + 0.05 m + half a map cell), the camera extrinsic,
// the known start pose, and the object smoothing translation sigma
// max_accel dt^2 of the scenario's objects (the same in estimation and
// prediction; see the .cc for the measurement). `flow` selects the
// information-flow config.
DynoJeppConfig SimDynoJeppConfig(const sim::SimulatorConfig& config,
                                 double map_resolution,
                                 FlowConfig flow = FlowConfig::kDirected);

// Odometry over frames the estimator rejected (e.g. a NaN measurement).
// The simulator's odometry is always relative to the previous *simulator*
// frame; after a rejected frame the estimator's previous frame is an older
// one, so the next odometry must be the composition of the motions since
// then. OdometryChain keeps that composition:
//   T = T_{a,a+1} T_{a+1,a+2} ... (a: the last accepted frame),
//   Sigma_{AB} = Ad(B^{-1}) Sigma_A Ad(B^{-1})^T + Sigma_B
// (right-perturbation tangents [rho; phi], first order). A rejected frame
// whose own odometry is not finite contributes the motion of the executed
// velocity over dt (the unicycle, Eq. 8) with `fallback_sigma_*`.
class OdometryChain {
 public:
  // Frame k was rejected; `odometry` is its (possibly absent or non-finite)
  // measurement, `executed` the velocity (v, w) executed into it.
  void AddRejected(const std::optional<OdometryMeasurement>& odometry,
                   const Eigen::Vector2d& executed,
                   double dt);
  // The odometry to hand the estimator for an accepted-to-be frame whose own
  // measurement is `odometry` (unchanged when nothing is pending).
  std::optional<OdometryMeasurement> Chain(
      const std::optional<OdometryMeasurement>& odometry) const;
  void Reset() { pending_.reset(); }
  bool pending() const { return pending_.has_value(); }

  double fallback_sigma_translation = 0.05;  // m
  double fallback_sigma_rotation = 0.05;     // rad

 private:
  std::optional<OdometryMeasurement> pending_;
};

// First-order composition of two right-perturbed relative motions (above).
OdometryMeasurement ComposeOdometry(const OdometryMeasurement& a,
                                    const OdometryMeasurement& b);

class DynoJeppController final : public sim::Controller {
 public:
  // Builds the system on `esdf` (must outlive the controller) and the global
  // path from the scenario's start to its goal. Throws std::invalid_argument
  // when no global path exists.
  DynoJeppController(const DynoJeppConfig& config,
                     const sim::SimulatorConfig& sim_config,
                     const Esdf* esdf,
                     const SimAdapterOptions& adapter = {});

  sim::EgoCommand Compute(const sim::Frame& frame) override;

  // Every step's result, in order (the experiments' record).
  const std::vector<StepResult>& results() const { return results_; }
  // Keep only the last result (long runs); default false.
  void set_keep_all_results(bool keep) { keep_all_ = keep; }
  DynoJeppSystem& system() { return *system_; }

 private:
  std::unique_ptr<DynoJeppSystem> system_;
  SimAdapterOptions adapter_;
  std::map<int64_t, double> object_radii_;
  OdometryChain odometry_chain_;
  std::vector<StepResult> results_;
  bool keep_all_ = true;
};

}  // namespace dynojepp

#endif  // DYNOJEPP_PIPELINE_SIM_CONTROLLER_H_
