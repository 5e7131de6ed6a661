// Replays a recorded measurement dataset (or, with --vdo, a VDO-SLAM layout
// image sequence through the RGB-D frontend) through the estimator frame by
// frame, with a progress bar on stderr, and writes the trajectory (TUM), the
// DynoSAM-style object pose / motion CSV logs, metrics.json and replay.png
// (io/replay.h).
// Usage: dynojepp_replay DIR [--out OUT] [--window N] [--config FILE]
//        dynojepp_replay --vdo DIR [...]
#include <algorithm>
#include <cstdio>
#include <exception>
#include <string>

#include "dynojepp/io/measurement_dataset.h"
#include "dynojepp/io/replay.h"
#include "dynojepp/io/vdo_dataset.h"
#include "gflags/gflags.h"

DEFINE_string(vdo, "", "a VDO-SLAM layout image dataset to replay instead");
DEFINE_string(out, "", "output directory (default: DIR/replay)");
DEFINE_string(config, "", "estimator options, key: value (io/replay.h)");
DEFINE_int32(window, 0, "estimator window length (0: default or config)");
DEFINE_int32(max_frames, -1, "replay at most this many frames");
DEFINE_bool(progress, true, "progress bar on stderr");
DEFINE_bool(plan,
            true,
            "open-loop DynoJEPP (prediction + planning) when the dataset has "
            "a map, a goal and velocities; false: estimation only");
DEFINE_int32(horizon, 0, "MPC horizon N (0: default 30)");
DEFINE_string(flow,
              "directed",
              "undirected, directed, decoupled or cooperative");

int main(int argc, char** argv) {
  gflags::SetUsageMessage(
      "dynojepp_replay DATASET_DIR | --vdo VDO_DIR [--out DIR]");
  gflags::ParseCommandLineFlags(&argc, &argv, true);
  const std::string dir =
      FLAGS_vdo.empty() ? (argc > 1 ? argv[1] : "") : FLAGS_vdo;
  if (dir.empty()) {
    std::fprintf(stderr, "usage: %s DATASET_DIR | --vdo VDO_DIR\n", argv[0]);
    return 2;
  }
  const std::string out = FLAGS_out.empty() ? dir + "/replay" : FLAGS_out;
  dynojepp::ReplayOptions options;
  options.max_frames = FLAGS_max_frames;
  options.plan = FLAGS_plan;
  options.horizon = FLAGS_horizon;
  options.flow = FLAGS_flow;
  if (FLAGS_progress) {
    options.progress = [last = -1.0](
                           int done, int total, double seconds) mutable {
      if (done < total && seconds - last < 0.2) return;  // 5 updates per s
      last = seconds;
      std::fprintf(
          stderr, "\r%s", dynojepp::ProgressBar(done, total, seconds).c_str());
      if (done == total) std::fprintf(stderr, "\n");
    };
  }
  try {
    dynojepp::Result<dynojepp::ReplayResult> result =
        dynojepp::Status::Error("not run");
    dynojepp::EstimatorOptions eo;
    if (FLAGS_vdo.empty()) {
      const dynojepp::MeasurementDataset dataset =
          dynojepp::ReadMeasurementDataset(dir);
      eo = dynojepp::DatasetEstimatorOptions(dataset);
      if (!FLAGS_config.empty())
        dynojepp::ApplyEstimatorConfig(FLAGS_config, &eo);
      if (FLAGS_window > 0) eo.window_size = FLAGS_window;
      result = dynojepp::ReplayDataset(dataset, eo, options, dir);
    } else {
      const dynojepp::VdoDataset dataset = dynojepp::VdoDataset::Open(dir);
      if (!FLAGS_config.empty())
        dynojepp::ApplyEstimatorConfig(FLAGS_config, &eo);
      if (FLAGS_window > 0) eo.window_size = FLAGS_window;
      result = dynojepp::ReplayVdoDataset(
          dataset, dynojepp::VdoReplayOptions(), eo, options);
    }
    if (!result.ok()) {
      std::fprintf(stderr, "%s: %s\n", dir.c_str(), result.message().c_str());
      return 1;
    }
    const dynojepp::ReplayResult& r = *result;
    dynojepp::WriteReplayOutputs(r, out);
    std::printf(
        "%s: %d frames in %.2f s = %.1f fps (recorded at %.1f Hz); "
        "%.1f static + %.1f object observations per frame\n",
        dir.c_str(),
        r.frames,
        r.seconds,
        r.frames_per_second(),
        r.dt > 0 ? 1.0 / r.dt : 0.0,
        double(r.static_observations) / std::max(1, r.frames),
        double(r.object_observations) / std::max(1, r.frames));
    if (r.metrics) {
      std::printf(
          "  ATE %.4f m, RPE %.4f m / %.3f deg, ME_t %.4f m, "
          "ME_r %.3f deg\n",
          r.metrics->ate,
          r.metrics->rpe.rmse_t,
          r.metrics->rpe.rmse_r_deg,
          r.metrics->me.me_t,
          r.metrics->me.me_r_deg);
    }
    std::printf(
        "  wrote %s/{camera_trajectory.tum,object_pose_log.csv,"
        "object_motion_log.csv,metrics.json,replay.png}\n",
        out.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  return 0;
}
