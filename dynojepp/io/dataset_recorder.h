// Recording simulator runs as measurement datasets (io/measurement_dataset.h).
//
// DatasetRecorder is a sim::Controller decorator: it records every frame the
// simulator hands to the controller, with the simulator's ground truth of
// that frame, and delegates the command to the wrapped controller. Save()
// writes what was recorded. ScopedRecording wires it into an app in one line
// and saves when it goes out of scope:
//
//   dynojepp::ScopedRecording recording(FLAGS_record, scenario, &sim,
//   &controller);
//
// (does nothing when the directory is empty; otherwise *controller is
// replaced by the recorder for the rest of the scope).
#ifndef DYNOJEPP_IO_DATASET_RECORDER_H_
#define DYNOJEPP_IO_DATASET_RECORDER_H_

#include <memory>
#include <optional>
#include <string>

#include "Eigen/Core"
#include "dynojepp/io/measurement_dataset.h"
#include "dynojepp/sim/controller.h"
#include "dynojepp/sim/measurements.h"
#include "dynojepp/sim/scenario.h"
#include "dynojepp/sim/simulator.h"

namespace dynojepp {

struct RecorderOptions {
  std::string name;
  // The map_server YAML of the run (any path; written relative to the
  // dataset directory when possible), empty for none.
  std::string map_path;
  std::optional<Eigen::Vector3d> start;  // x y theta
  std::optional<Eigen::Vector3d> goal;
  // Isotropic floor of the point covariance (the simulator's depth noise is
  // along the ray, depth_sigma comes from the camera model).
  double lateral_sigma = 0.01;
};

RecorderOptions RecorderOptionsFor(const sim::Scenario& scenario);

// The header of a dataset recorded from a simulator with this config (no
// frames): dt, T_body_camera, initial pose (the ego start), noise, objects.
MeasurementDataset DatasetHeaderFor(const sim::SimulatorConfig& config,
                                    const RecorderOptions& options);
// One simulator frame as a dataset frame (no ground truth).
DatasetFrame ToDatasetFrame(const sim::Frame& frame);
// Ground truth of frame gt.k into *frame.
void AddGroundTruth(const sim::GroundTruthFrame& gt, DatasetFrame* frame);

class DatasetRecorder : public sim::Controller {
 public:
  // inner may be null (the ego then stands still). Neither is owned.
  DatasetRecorder(const sim::Simulator* simulator,
                  sim::Controller* inner,
                  const RecorderOptions& options);

  // Records the frame, then returns the wrapped controller's command.
  sim::EgoCommand Compute(const sim::Frame& frame) override;
  // Records a frame without delegating: for loops that own their controller
  // and call this once per frame, in order, e.g. from a per-step hook with
  // simulator.frame() before the simulator steps.
  void Record(const sim::Frame& frame);

  // The recorded frames with their ground truth.
  MeasurementDataset dataset() const;
  // Writes dataset() into dir (throws std::runtime_error on failure).
  void Save(const std::string& dir) const;
  int frames() const { return static_cast<int>(frames_.size()); }

 private:
  const sim::Simulator* simulator_;
  sim::Controller* inner_;
  RecorderOptions options_;
  std::vector<DatasetFrame> frames_;
};

class ScopedRecording {
 public:
  ScopedRecording(const std::string& dir,
                  const sim::Scenario& scenario,
                  const sim::Simulator* simulator,
                  sim::Controller** controller);
  // Saves (errors are printed to stderr).
  ~ScopedRecording();
  ScopedRecording(const ScopedRecording&) = delete;
  ScopedRecording& operator=(const ScopedRecording&) = delete;
  DatasetRecorder* recorder() { return recorder_.get(); }

 private:
  std::string dir_;
  std::unique_ptr<DatasetRecorder> recorder_;
};

}  // namespace dynojepp

#endif  // DYNOJEPP_IO_DATASET_RECORDER_H_
