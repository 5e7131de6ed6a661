// An OpenCV RGB-D + instance-mask feature tracker (the frontend of DynoSAM's
// RGB-D pipeline, without its optical-flow input and motion solvers):
//
//  1. KLT (pyramidal Lucas-Kanade, cv::calcOpticalFlowPyrLK) tracks every
//     live feature from the previous grey image into the current one, then
//     back again; a track survives only if both directions converge, the
//     forward window residual is at most klt_max_error and the round trip
//     lands within fb_threshold_px of where it started.
//  2. A surviving track must land inside the image border, in a
//     neighbourhood (mask_margin_px) whose instance labels all equal the
//     label it was born with (a track that moves from the background onto an
//     object, or between objects, is terminated: it has become a different
//     physical point), and on a valid depth.
//  3. Per label, the tracks must agree with one rigid motion of their 3D
//     points (RANSAC, motion_threshold_px).
//  4. New features (cv::goodFeaturesToTrack) are detected where there are no
//     tracks, separately on the background (label 0) and on every object
//     label, so that a small object is not starved by the background; each
//     region is topped up to its own target count.
//  5. Every live feature is back-projected with its depth into the camera
//     optical frame (z forward, x right, y down).
//
// Defaults follow DynoSAM (params/FrontendParams.yaml, KltFeatureTracker):
// 800 static / 300 per-object features, 15 px between static features, a
// 21x21 KLT window on 3 pyramid levels, 30 iterations / 0.03 px, a 0.5 px
// forward-backward threshold, KLT residual <= 20, 200 m (static) / 30 m
// (object) depth limits.
//
// Bad input (empty image, sizes that differ between rgb, depth and mask or
// from the previous frame, unsupported pixel types, invalid intrinsics)
// throws std::invalid_argument with a message saying which.
#ifndef DYNOJEPP_FRONTEND_RGBD_FRONTEND_H_
#define DYNOJEPP_FRONTEND_RGBD_FRONTEND_H_

#include <cstdint>
#include <map>
#include <random>
#include <vector>

#include "dynojepp/frontend/observation.h"
#include "dynojepp/frontend/pinhole_camera.h"
#include "dynojepp/geometry/se3.h"
#include "opencv2/core.hpp"

namespace dynojepp {

struct RgbdFrontendSettings {
  // Target number of background tracks per frame (DynoSAM
  // max_features_per_frame).
  int max_static_features = 800;
  // Target number of tracks per object (DynoSAM
  // max_dynamic_features_per_frame).
  int max_object_features = 300;
  // Minimum distance between a new feature and any other feature, pixels
  // (DynoSAM min_distance_btw_tracked_and_detected_static_features = 15;
  // its dynamic value is 2 px, which clusters points on small images, so the
  // object default here is 5 px).
  double static_min_distance_px = 15.0;
  double object_min_distance_px = 5.0;
  // cv::goodFeaturesToTrack: Shi-Tomasi quality relative to the best corner
  // of the region, and the structure-tensor block size.
  double quality_level = 0.01;
  int block_size = 3;
  // Objects whose (eroded) mask has fewer pixels are not given new features.
  int min_object_area_px = 50;
  // A feature must have no pixel of a different label within this distance
  // (a square neighbourhood), both when it is detected and after every
  // tracking step. Corners on a silhouette belong to neither side, their
  // depth mixes foreground and background, and a KLT window that straddles
  // an occlusion boundary is dragged along by the foreground, so such tracks
  // slide over the background instead of following one point.
  int mask_margin_px = 4;
  // Tracks and detections closer than this to the image edge are dropped.
  int border_px = 3;

  // KLT (DynoSAM KltFeatureTracker): window, pyramid levels above the base
  // image, termination criteria.
  int klt_window_px = 21;
  int klt_pyramid_levels = 3;
  int klt_max_iterations = 30;
  double klt_epsilon = 0.03;
  // Forward-backward round-trip error above which a track is rejected,
  // pixels (DynoSAM: 0.5).
  double fb_threshold_px = 0.5;
  // Mean absolute intensity residual of the KLT window (the err output of
  // cv::calcOpticalFlowPyrLK) above which a track is rejected (DynoSAM
  // kMaxErr = 20); 0 disables the check.
  double klt_max_error = 20.0;

  // Depth validity, metres (DynoSAM max_background_depth / max_object_depth
  // for KITTI; min: closer than any RGB-D sensor measures).
  double min_depth_m = 0.1;
  double max_static_depth_m = 200.0;
  double max_object_depth_m = 30.0;
  // Bilinear depth interpolation at the sub-pixel feature position when the
  // four neighbours are valid and within this relative spread of each other
  // (otherwise the nearest pixel is used). 0 disables interpolation.
  double depth_interpolation_max_spread = 0.05;

  // Rigid-motion check (a stand-in for DynoSAM's PnP-RANSAC camera and
  // object motion solvers): per label, RANSAC over the tracks carried into
  // the frame finds the rigid motion p_k = T p_{k-1} of their 3D points
  // (3-point Umeyama hypotheses, refitted on the inliers) and terminates the
  // tracks whose previous point, moved by T, reprojects farther than this
  // from the tracked pixel. Scoring in the image keeps far points with noisy
  // stereo depth. Labels with fewer than motion_min_tracks tracks, or whose
  // best motion explains less than half of them, are not checked. 0 disables.
  double motion_threshold_px = 2.0;
  int motion_ransac_iterations = 100;
  int motion_min_tracks = 8;

  // Tracks older than this are terminated (and replaced by new detections);
  // 0 = no limit. DynoSAM uses 20 (max_feature_track_age).
  int max_track_age = 0;
};

// Counters of the last Process call, for logs and tests.
struct RgbdFrontendStats {
  int tracked = 0;                // tracks carried over from the previous frame
  int lost_klt = 0;               // KLT did not converge (either direction)
  int lost_forward_backward = 0;  // round trip > fb_threshold_px
  int lost_border = 0;            // left the image (minus border)
  int lost_klt_error = 0;         // KLT residual > klt_max_error
  int lost_label_change = 0;      // a different label within mask_margin_px
  int lost_depth = 0;             // invalid / out-of-range depth
  int lost_age = 0;               // reached max_track_age
  int lost_motion = 0;            // inconsistent with its label's rigid motion
  int detected_static = 0;        // new background features
  int detected_object = 0;        // new object features (all objects)
  int static_tracks = 0;          // observations output with object_id 0
  int object_tracks = 0;          // observations output with object_id > 0
};

class RgbdFrontend {
 public:
  RgbdFrontend(const PinholeCamera& camera,
               const RgbdFrontendSettings& settings = RgbdFrontendSettings());

  // Processes the next frame and returns one observation per live track.
  //  rgb:   CV_8UC1 (grey), CV_8UC3 (BGR, as cv::imread) or CV_8UC4 (BGRA).
  //  depth: CV_16UC1 (metres = value / camera.depth_scale), CV_32FC1 or
  //         CV_64FC1 (metres). 0, negative, NaN or out-of-range = invalid.
  //  mask:  instance labels, CV_32SC1, CV_16UC1 or CV_8UC1; 0 = static
  //         background, > 0 = object id, < 0 = unknown (no features).
  //         An empty mask means "everything is static".
  FrontendObservations Process(const cv::Mat& rgb,
                               const cv::Mat& depth,
                               const cv::Mat& mask);

  // Forgets all tracks (track ids keep increasing).
  void Reset();

  const RgbdFrontendStats& last_stats() const { return stats_; }
  // The rigid motion of every checked label in the last frame, in the
  // camera frame: p_k = T * p_{k-1} for the label's points. For the
  // background T = T_camera_k_camera_{k-1} (the inverse camera motion); for
  // an object, X_k^{-1} H X_{k-1} with H its world-frame motion. Useful to
  // initialise an estimator.
  const std::map<int, SE3d>& last_motions() const { return motions_; }
  const RgbdFrontendSettings& settings() const { return settings_; }
  const PinholeCamera& camera() const { return camera_; }
  int frame_count() const { return frame_count_; }

 private:
  struct Track {
    std::int64_t id;
    int object_id;
    int age;
    cv::Point2f pixel;
    Eigen::Vector3d p_camera;  // at the last frame it was seen in
  };

  // Depth in metres at a sub-pixel position, or a value <= 0 if invalid.
  double DepthAt(const cv::Mat& depth_m, const cv::Point2f& p) const;
  bool DepthInRange(double z, int object_id) const;
  // True if every pixel within mask_margin_px of p carries label.
  bool InsideLabel(const cv::Mat& labels,
                   const cv::Point2f& p,
                   int label) const;
  // Terminates the tracks that break their label's rigid motion; previous
  // holds each track's point in the previous frame, tracks the current.
  void RejectMotionOutliers(const std::vector<Eigen::Vector3d>& previous);
  void Detect(const cv::Mat& grey,
              const cv::Mat& depth_m,
              const cv::Mat& labels);

  PinholeCamera camera_;
  RgbdFrontendSettings settings_;
  // Image pyramid (with derivatives) of the previous grey image, kept so
  // that every image's pyramid is built once.
  std::vector<cv::Mat> previous_pyramid_;
  int previous_levels_ = 0;
  cv::Size previous_size_;
  std::vector<Track> tracks_;
  std::int64_t next_track_id_ = 0;
  int frame_count_ = 0;
  RgbdFrontendStats stats_;
  std::map<int, SE3d> motions_;
  std::mt19937 rng_{20260101u};
};

}  // namespace dynojepp

#endif  // DYNOJEPP_FRONTEND_RGBD_FRONTEND_H_
