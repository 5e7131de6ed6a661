// Runs the RGB-D frontend on a sequence in the VDO-SLAM / DynoSAM layout
// (io/vdo_dataset.h): tracks per frame, time per frame, and, if the
// sequence has ground truth, the 3D consistency of the tracks
// (frontend/track_consistency.h).
#include <chrono>
#include <cstdio>
#include <ctime>
#include <exception>
#include <map>

#include "dynojepp/frontend/rgbd_frontend.h"
#include "dynojepp/frontend/track_consistency.h"
#include "dynojepp/io/vdo_dataset.h"
#include "gflags/gflags.h"

DEFINE_string(dataset, "", "sequence root (image_0/, depth/, semantic/, ...)");
DEFINE_string(calibration,
              "",
              "settings file (default <dataset>/calibration.yaml;"
              " a VDO-SLAM settings yaml works)");
DEFINE_string(mask_folder,
              "",
              "semantic or motion (default: whichever exists)");
DEFINE_int32(max_frames, 0, "stop after this many frames (0 = all)");
DEFINE_int32(max_static_features, 800, "background feature target");
DEFINE_int32(max_object_features, 300, "per-object feature target");
DEFINE_double(fb_threshold, 0.5, "forward-backward threshold, px");
DEFINE_bool(verbose, true, "print one line per frame");

int main(int argc, char** argv) {
  gflags::SetUsageMessage("Track features on a VDO-SLAM-layout sequence");
  gflags::ParseCommandLineFlags(&argc, &argv, true);
  if (FLAGS_dataset.empty()) {
    std::fprintf(stderr, "error: --dataset is required\n");
    return 1;
  }
  try {
    dynojepp::VdoDataset::Options options;
    options.calibration_path = FLAGS_calibration;
    options.mask_folder = FLAGS_mask_folder;
    options.require_ground_truth = false;
    const dynojepp::VdoDataset dataset =
        dynojepp::VdoDataset::Open(FLAGS_dataset, options);
    const dynojepp::VdoCalibration& c = dataset.calibration();
    dynojepp::PinholeCamera camera;
    camera.fx = c.fx;
    camera.fy = c.fy;
    camera.cx = c.cx;
    camera.cy = c.cy;
    dynojepp::RgbdFrontendSettings settings;
    settings.max_static_features = FLAGS_max_static_features;
    settings.max_object_features = FLAGS_max_object_features;
    settings.fb_threshold_px = FLAGS_fb_threshold;
    dynojepp::RgbdFrontend frontend(camera, settings);
    dynojepp::TrackConsistency consistency;

    const int n = FLAGS_max_frames > 0
                      ? std::min(FLAGS_max_frames, dataset.size())
                      : dataset.size();
    double load_s = 0.0;
    double track_s = 0.0;
    double track_cpu_s = 0.0;
    long static_total = 0;
    long object_total = 0;
    for (int i = 0; i < n; ++i) {
      auto t0 = std::chrono::steady_clock::now();
      const dynojepp::VdoFrame f = dataset.Load(i);
      auto t1 = std::chrono::steady_clock::now();
      const std::clock_t c1 = std::clock();
      // Depth is passed in metres (CV_32F), already decoded by the loader.
      const dynojepp::FrontendObservations obs =
          frontend.Process(f.rgb, f.depth_m, f.mask);
      auto t2 = std::chrono::steady_clock::now();
      track_cpu_s += static_cast<double>(std::clock() - c1) / CLOCKS_PER_SEC;
      load_s += std::chrono::duration<double>(t1 - t0).count();
      track_s += std::chrono::duration<double>(t2 - t1).count();
      const dynojepp::RgbdFrontendStats& s = frontend.last_stats();
      static_total += s.static_tracks;
      object_total += s.object_tracks;
      if (f.has_pose) {
        std::map<int, dynojepp::SE3d> objects;
        for (const auto& o : f.objects) objects[o.object_id] = o.T_world_object;
        consistency.AddFrame(obs, f.T_world_camera, objects);
      }
      if (FLAGS_verbose) {
        std::printf(
            "frame %4d: static %4d object %4d | tracked %4d new %4d/%4d"
            " lost klt %d residual %d fb %d border %d label %d depth %d motion "
            "%d\n",
            i,
            s.static_tracks,
            s.object_tracks,
            s.tracked,
            s.detected_static,
            s.detected_object,
            s.lost_klt,
            s.lost_klt_error,
            s.lost_forward_backward,
            s.lost_border,
            s.lost_label_change,
            s.lost_depth,
            s.lost_motion);
      }
    }
    std::printf(
        "%d frames: mean %.1f static + %.1f object tracks per frame; "
        "%.2f ms load, %.2f ms track per frame (%.2f ms CPU)\n",
        n,
        static_cast<double>(static_total) / n,
        static_cast<double>(object_total) / n,
        1e3 * load_s / n,
        1e3 * track_s / n,
        1e3 * track_cpu_s / n);
    if (dataset.has_ground_truth()) {
      for (int k = 0; k < 2; ++k) {
        const dynojepp::ConsistencyStats s =
            k == 0 ? consistency.StaticStats() : consistency.ObjectStats();
        std::printf(
            "3D consistency (%s): %d tracks, %d obs; median %.4f m, "
            "p95 %.4f m, max %.4f m, rms %.4f m\n",
            k == 0 ? "static, world frame" : "objects, object frame",
            s.tracks,
            s.observations,
            s.median_m,
            s.p95_m,
            s.max_m,
            s.rms_m);
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
