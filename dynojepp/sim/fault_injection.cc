#include "dynojepp/sim/fault_injection.h"

#include <algorithm>
#include <limits>
#include <utility>

namespace dynojepp {
namespace sim {

std::string FaultKindName(FaultKind kind) {
  switch (kind) {
    case FaultKind::kSensorDropout:
      return "sensor_dropout";
    case FaultKind::kGlobalPoseLoss:
      return "global_pose_loss";
    case FaultKind::kObjectOcclusion:
      return "object_occlusion";
    case FaultKind::kOdometrySpike:
      return "odometry_spike";
    case FaultKind::kSolverIterationCap:
      return "solver_iteration_cap";
    case FaultKind::kNonFiniteMeasurement:
      return "non_finite_measurement";
  }
  return "unknown";
}

std::vector<FaultKind> AllFaultKinds() {
  return {FaultKind::kSensorDropout,
          FaultKind::kGlobalPoseLoss,
          FaultKind::kObjectOcclusion,
          FaultKind::kOdometrySpike,
          FaultKind::kSolverIterationCap,
          FaultKind::kNonFiniteMeasurement};
}

std::optional<FaultKind> ParseFaultKind(const std::string& name) {
  for (FaultKind kind : AllFaultKinds()) {
    if (FaultKindName(kind) == name) return kind;
  }
  return std::nullopt;
}

std::string DescribeFault(const FaultSpec& fault) {
  return FaultKindName(fault.kind) + "@" + std::to_string(fault.first_frame) +
         "+" + std::to_string(fault.num_frames);
}

std::vector<FaultSpec> ActiveFaults(const std::vector<FaultSpec>& faults,
                                    int k) {
  std::vector<FaultSpec> out;
  for (const FaultSpec& f : faults) {
    if (f.ActiveAt(k)) out.push_back(f);
  }
  return out;
}

Frame ApplyFaults(const Frame& frame, const std::vector<FaultSpec>& faults) {
  Frame out = frame;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const FaultSpec& f : faults) {
    if (!f.ActiveAt(frame.k)) continue;
    switch (f.kind) {
      case FaultKind::kSensorDropout:
        out.static_points.clear();
        out.object_points.clear();
        break;
      case FaultKind::kGlobalPoseLoss:
        out.global_pose.reset();
        break;
      case FaultKind::kObjectOcclusion:
        out.object_points.erase(
            std::remove_if(out.object_points.begin(),
                           out.object_points.end(),
                           [&](const ObjectPointMeasurement& m) {
                             return f.object_id < 0 ||
                                    m.object_id == f.object_id;
                           }),
            out.object_points.end());
        break;
      case FaultKind::kOdometrySpike:
        if (out.odometry) {
          SE3d::Tangent xi = SE3d::Tangent::Zero();
          xi[0] = f.spike_translation;
          xi[5] = f.spike_yaw;
          out.odometry->T_prev_curr = out.odometry->T_prev_curr * SE3d::Exp(xi);
        }
        break;
      case FaultKind::kSolverIterationCap:
        break;
      case FaultKind::kNonFiniteMeasurement:
        if (out.odometry) out.odometry->T_prev_curr.translation().x() = nan;
        if (!out.static_points.empty()) {
          out.static_points.front().p_camera.x() = nan;
        } else if (!out.object_points.empty()) {
          out.object_points.front().p_camera.x() = nan;
        }
        break;
    }
  }
  return out;
}

int SolverIterationLimitAt(const std::vector<FaultSpec>& faults, int k) {
  int limit = -1;
  for (const FaultSpec& f : faults) {
    if (f.kind != FaultKind::kSolverIterationCap || !f.ActiveAt(k)) continue;
    const int cap = std::max(0, f.max_iterations);
    limit = limit < 0 ? cap : std::min(limit, cap);
  }
  return limit;
}

FaultInjectingController::FaultInjectingController(
    std::unique_ptr<ReportingController> inner, std::vector<FaultSpec> faults)
    : inner_(std::move(inner)), faults_(std::move(faults)) {}

bool FaultInjectingController::SetSolverIterationLimit(int max_iterations) {
  return inner_->SetSolverIterationLimit(max_iterations);
}

EgoCommand FaultInjectingController::Compute(const Frame& frame) {
  const int limit = SolverIterationLimitAt(faults_, frame.k);
  if (limit != applied_limit_) {
    inner_->SetSolverIterationLimit(limit);
    applied_limit_ = limit;
  }
  const EgoCommand command = inner_->Compute(ApplyFaults(frame, faults_));
  telemetry_ = inner_->telemetry();
  telemetry_.faults.clear();
  for (const FaultSpec& f : ActiveFaults(faults_, frame.k)) {
    if (!telemetry_.faults.empty()) telemetry_.faults += ",";
    telemetry_.faults += DescribeFault(f);
  }
  return command;
}

}  // namespace sim
}  // namespace dynojepp
