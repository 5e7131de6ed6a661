#include "dynojepp/frontend/rgbd_frontend.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>
#include <string>

#include "Eigen/Geometry"
#include "opencv2/imgproc.hpp"
#include "opencv2/video/tracking.hpp"

namespace dynojepp {
namespace {

std::string SizeText(const cv::Mat& m) {
  return std::to_string(m.cols) + "x" + std::to_string(m.rows);
}

[[noreturn]] void Fail(const std::string& message) {
  throw std::invalid_argument("RgbdFrontend: " + message);
}

void CheckSettings(const RgbdFrontendSettings& s) {
  if (s.max_static_features < 0 || s.max_object_features < 0) {
    Fail("feature targets must be >= 0");
  }
  if (!(s.static_min_distance_px >= 0.0) ||
      !(s.object_min_distance_px >= 0.0)) {
    Fail("minimum feature distances must be >= 0");
  }
  if (!(s.quality_level > 0.0 && s.quality_level < 1.0)) {
    Fail("quality_level must lie in (0, 1)");
  }
  if (s.block_size < 1 || s.klt_window_px < 3 || s.klt_pyramid_levels < 0 ||
      s.klt_max_iterations < 1 || !(s.klt_epsilon > 0.0)) {
    Fail("invalid KLT / detector window settings");
  }
  if (!(s.fb_threshold_px > 0.0)) Fail("fb_threshold_px must be > 0");
  if (!(s.klt_max_error >= 0.0)) Fail("klt_max_error must be >= 0");
  if (s.mask_margin_px < 0 || s.border_px < 0 || s.max_track_age < 0 ||
      s.min_object_area_px < 0) {
    Fail("erosion, border, age and area settings must be >= 0");
  }
  if (!(s.min_depth_m >= 0.0) || !(s.max_static_depth_m > s.min_depth_m) ||
      !(s.max_object_depth_m > s.min_depth_m)) {
    Fail("depth limits must satisfy 0 <= min_depth_m < max_*_depth_m");
  }
  if (!(s.motion_threshold_px >= 0.0) || s.motion_ransac_iterations < 1 ||
      s.motion_min_tracks < 3) {
    Fail("motion check needs threshold >= 0, >= 1 iteration, >= 3 tracks");
  }
  if (!(s.depth_interpolation_max_spread >= 0.0)) {
    Fail("depth_interpolation_max_spread must be >= 0");
  }
}

cv::Mat ToGrey(const cv::Mat& rgb) {
  if (rgb.empty()) Fail("empty rgb image");
  cv::Mat grey;
  switch (rgb.type()) {
    case CV_8UC1:
      grey = rgb;
      break;
    case CV_8UC3:
      cv::cvtColor(rgb, grey, cv::COLOR_BGR2GRAY);
      break;
    case CV_8UC4:
      cv::cvtColor(rgb, grey, cv::COLOR_BGRA2GRAY);
      break;
    default:
      Fail("rgb image must be CV_8UC1, CV_8UC3 or CV_8UC4 (got type " +
           std::to_string(rgb.type()) + ")");
  }
  return grey;
}

cv::Mat ToMetres(const cv::Mat& depth, const cv::Mat& rgb, double scale) {
  if (depth.empty()) Fail("empty depth image");
  if (depth.size() != rgb.size()) {
    Fail("depth image is " + SizeText(depth) + " but the rgb image is " +
         SizeText(rgb));
  }
  cv::Mat metres;
  switch (depth.type()) {
    case CV_16UC1:
      depth.convertTo(metres, CV_32F, 1.0 / scale);
      break;
    case CV_32FC1:
      metres = depth;
      break;
    case CV_64FC1:
      depth.convertTo(metres, CV_32F);
      break;
    default:
      Fail("depth image must be CV_16UC1, CV_32FC1 or CV_64FC1 (got type " +
           std::to_string(depth.type()) + ")");
  }
  return metres;
}

cv::Mat ToLabels(const cv::Mat& mask, const cv::Mat& rgb) {
  if (mask.empty()) return cv::Mat::zeros(rgb.size(), CV_32SC1);
  if (mask.size() != rgb.size()) {
    Fail("mask is " + SizeText(mask) + " but the rgb image is " +
         SizeText(rgb));
  }
  cv::Mat labels;
  switch (mask.type()) {
    case CV_32SC1:
      labels = mask;
      break;
    case CV_16UC1:
    case CV_8UC1:
      mask.convertTo(labels, CV_32S);
      break;
    default:
      Fail("mask must be CV_32SC1, CV_16UC1 or CV_8UC1 (got type " +
           std::to_string(mask.type()) + ")");
  }
  return labels;
}

bool ValidDepth(float z) { return std::isfinite(z) && z > 0.0f; }

}  // namespace

RgbdFrontend::RgbdFrontend(const PinholeCamera& camera,
                           const RgbdFrontendSettings& settings)
    : camera_(camera), settings_(settings) {
  if (!camera_.IsValid()) {
    Fail("invalid intrinsics (fx, fy and depth_scale must be finite and > 0)");
  }
  CheckSettings(settings_);
}

void RgbdFrontend::Reset() {
  tracks_.clear();
  previous_pyramid_.clear();
  previous_size_ = cv::Size();
}

double RgbdFrontend::DepthAt(const cv::Mat& depth_m,
                             const cv::Point2f& p) const {
  const int x0 = static_cast<int>(std::floor(p.x));
  const int y0 = static_cast<int>(std::floor(p.y));
  if (settings_.depth_interpolation_max_spread > 0.0 && x0 >= 0 && y0 >= 0 &&
      x0 + 1 < depth_m.cols && y0 + 1 < depth_m.rows) {
    const float z00 = depth_m.at<float>(y0, x0);
    const float z01 = depth_m.at<float>(y0, x0 + 1);
    const float z10 = depth_m.at<float>(y0 + 1, x0);
    const float z11 = depth_m.at<float>(y0 + 1, x0 + 1);
    if (ValidDepth(z00) && ValidDepth(z01) && ValidDepth(z10) &&
        ValidDepth(z11)) {
      const float lo = std::min({z00, z01, z10, z11});
      const float hi = std::max({z00, z01, z10, z11});
      if (hi - lo <= settings_.depth_interpolation_max_spread * lo) {
        const double ax = p.x - x0;
        const double ay = p.y - y0;
        return (1 - ay) * ((1 - ax) * z00 + ax * z01) +
               ay * ((1 - ax) * z10 + ax * z11);
      }
    }
  }
  const int x = cvRound(p.x);
  const int y = cvRound(p.y);
  if (x < 0 || y < 0 || x >= depth_m.cols || y >= depth_m.rows) return -1.0;
  const float z = depth_m.at<float>(y, x);
  return ValidDepth(z) ? z : -1.0;
}

bool RgbdFrontend::InsideLabel(const cv::Mat& labels,
                               const cv::Point2f& p,
                               int label) const {
  const int x = cvRound(p.x);
  const int y = cvRound(p.y);
  const int m = settings_.mask_margin_px;
  const int r0 = std::max(0, y - m);
  const int r1 = std::min(labels.rows - 1, y + m);
  const int c0 = std::max(0, x - m);
  const int c1 = std::min(labels.cols - 1, x + m);
  for (int r = r0; r <= r1; ++r) {
    const int* row = labels.ptr<int>(r);
    for (int c = c0; c <= c1; ++c) {
      if (row[c] != label) return false;
    }
  }
  return true;
}

bool RgbdFrontend::DepthInRange(double z, int object_id) const {
  const double max_depth = object_id == kStaticObjectId
                               ? settings_.max_static_depth_m
                               : settings_.max_object_depth_m;
  return z >= settings_.min_depth_m && z <= max_depth;
}

void RgbdFrontend::RejectMotionOutliers(
    const std::vector<Eigen::Vector3d>& previous) {
  const RgbdFrontendSettings& s = settings_;
  const double threshold_sq = s.motion_threshold_px * s.motion_threshold_px;
  std::map<int, std::vector<int>> groups;
  for (int i = 0; i < static_cast<int>(tracks_.size()); ++i) {
    groups[tracks_[i].object_id].push_back(i);
  }
  std::vector<bool> keep(tracks_.size(), true);
  for (const auto& [label, members] : groups) {
    const int n = static_cast<int>(members.size());
    if (n < s.motion_min_tracks) continue;
    // The tracks of this label consistent with p_k = T p_{k-1}.
    auto inliers_of = [&](const Eigen::Matrix4d& T, std::vector<int>* out) {
      out->clear();
      const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
      const Eigen::Vector3d t = T.topRightCorner<3, 1>();
      for (int m = 0; m < n; ++m) {
        const int i = members[m];
        const Eigen::Vector3d q = R * previous[i] + t;
        if (!(q.z() > 0.0)) continue;
        const Eigen::Vector2d u = camera_.Project(q);
        const double dx = u.x() - tracks_[i].pixel.x;
        const double dy = u.y() - tracks_[i].pixel.y;
        if (dx * dx + dy * dy <= threshold_sq) out->push_back(m);
      }
    };
    auto fit = [&](const std::vector<int>& subset) {
      Eigen::Matrix3Xd from(3, subset.size());
      Eigen::Matrix3Xd to(3, subset.size());
      for (size_t k = 0; k < subset.size(); ++k) {
        from.col(k) = previous[members[subset[k]]];
        to.col(k) = tracks_[members[subset[k]]].p_camera;
      }
      return Eigen::Matrix4d(Eigen::umeyama(from, to, false));
    };
    std::uniform_int_distribution<int> pick(0, n - 1);
    std::vector<int> best;
    std::vector<int> candidate;
    for (int it = 0; it < s.motion_ransac_iterations; ++it) {
      const int a = pick(rng_);
      const int b = pick(rng_);
      const int c = pick(rng_);
      if (a == b || b == c || a == c) continue;
      const Eigen::Vector3d& pa = previous[members[a]];
      const Eigen::Vector3d& pb = previous[members[b]];
      const Eigen::Vector3d& pc = previous[members[c]];
      if ((pb - pa).cross(pc - pa).norm() < 1e-6) continue;  // collinear
      inliers_of(fit({a, b, c}), &candidate);
      if (candidate.size() > best.size()) best.swap(candidate);
      if (static_cast<int>(best.size()) == n) break;
    }
    if (best.size() < 3) continue;
    // Refit on the inliers, then take the inliers of the refined motion.
    const Eigen::Matrix4d T = fit(best);
    inliers_of(T, &candidate);
    if (2 * candidate.size() < static_cast<size_t>(n)) continue;
    std::vector<bool> inlier(n, false);
    for (const int m : candidate) inlier[m] = true;
    for (int m = 0; m < n; ++m) {
      if (!inlier[m]) keep[members[m]] = false;
    }
    Eigen::Quaterniond q(Eigen::Matrix3d(T.topLeftCorner<3, 3>()));
    q.normalize();
    motions_[label] = SE3d(q, T.topRightCorner<3, 1>());
  }
  std::vector<Track> kept;
  kept.reserve(tracks_.size());
  for (size_t i = 0; i < tracks_.size(); ++i) {
    if (keep[i]) {
      kept.push_back(tracks_[i]);
    } else {
      ++stats_.lost_motion;
    }
  }
  tracks_.swap(kept);
}

void RgbdFrontend::Detect(const cv::Mat& grey,
                          const cv::Mat& depth_m,
                          const cv::Mat& labels) {
  const RgbdFrontendSettings& s = settings_;
  // Every label present, background first so that it is filled before the
  // objects (the regions are disjoint, so the order matters only at edges).
  std::set<int> present;
  for (int r = 0; r < labels.rows; ++r) {
    const int* row = labels.ptr<int>(r);
    for (int c = 0; c < labels.cols; ++c) {
      if (row[c] >= 0) present.insert(row[c]);
    }
  }
  cv::Mat inner = cv::Mat::zeros(grey.size(), CV_8UC1);
  const int b = s.border_px;
  if (grey.cols > 2 * b && grey.rows > 2 * b) {
    inner(cv::Rect(b, b, grey.cols - 2 * b, grey.rows - 2 * b)).setTo(255);
  }
  cv::Mat valid_depth = (depth_m >= s.min_depth_m);
  const cv::Mat kernel =
      s.mask_margin_px > 0
          ? cv::getStructuringElement(
                cv::MORPH_RECT,
                cv::Size(2 * s.mask_margin_px + 1, 2 * s.mask_margin_px + 1))
          : cv::Mat();

  for (const int label : present) {
    const bool is_static = label == kStaticObjectId;
    const int target =
        is_static ? s.max_static_features : s.max_object_features;
    const double min_distance =
        is_static ? s.static_min_distance_px : s.object_min_distance_px;
    int have = 0;
    for (const Track& t : tracks_) have += t.object_id == label ? 1 : 0;
    const int need = target - have;
    if (need <= 0) continue;

    cv::Mat region = (labels == label);
    if (!kernel.empty()) {
      // Pixels outside the image count as "same label" so that the region
      // is not eroded away from the image edge (the border handles that).
      cv::erode(region,
                region,
                kernel,
                cv::Point(-1, -1),
                1,
                cv::BORDER_CONSTANT,
                cv::Scalar(255));
    }
    region &= inner;
    region &= valid_depth;
    if (!is_static && cv::countNonZero(region) < s.min_object_area_px) continue;
    const int radius = static_cast<int>(std::ceil(min_distance));
    if (radius > 0) {
      for (const Track& t : tracks_) {
        cv::circle(region, t.pixel, radius, cv::Scalar(0), cv::FILLED);
      }
    }
    if (cv::countNonZero(region) == 0) continue;

    // Detect inside the region's bounding box only (objects are small); the
    // margin keeps the corner response at the region's pixels identical to
    // that of the full image.
    const int pad = s.block_size + 2;
    const cv::Rect roi = (cv::boundingRect(region) +
                          cv::Size(2 * pad, 2 * pad) - cv::Point(pad, pad)) &
                         cv::Rect(0, 0, grey.cols, grey.rows);
    std::vector<cv::Point2f> corners;
    cv::goodFeaturesToTrack(grey(roi),
                            corners,
                            need,
                            s.quality_level,
                            min_distance,
                            region(roi),
                            s.block_size);
    for (cv::Point2f& p : corners) {
      p += cv::Point2f(static_cast<float>(roi.x), static_cast<float>(roi.y));
      const double z = DepthAt(depth_m, p);
      if (z <= 0.0 || !DepthInRange(z, label)) continue;
      tracks_.push_back(Track{
          next_track_id_++, label, -1, p, camera_.BackProject(p.x, p.y, z)});
      if (is_static) {
        ++stats_.detected_static;
      } else {
        ++stats_.detected_object;
      }
    }
  }
}

FrontendObservations RgbdFrontend::Process(const cv::Mat& rgb,
                                           const cv::Mat& depth,
                                           const cv::Mat& mask) {
  const cv::Mat grey = ToGrey(rgb);
  const cv::Mat depth_m = ToMetres(depth, rgb, camera_.depth_scale);
  const cv::Mat labels = ToLabels(mask, rgb);
  if (!previous_pyramid_.empty() && previous_size_ != grey.size()) {
    Fail("frame " + std::to_string(frame_count_) + " is " + SizeText(grey) +
         " but the previous frame was " + std::to_string(previous_size_.width) +
         "x" + std::to_string(previous_size_.height) +
         " (call Reset() to start a new sequence)");
  }
  const RgbdFrontendSettings& s = settings_;
  stats_ = RgbdFrontendStats();
  motions_.clear();

  const cv::Size window(s.klt_window_px, s.klt_window_px);
  std::vector<cv::Mat> pyramid;
  // A copy (tryReuseInputImage = false): the caller's image may change.
  const int levels = cv::buildOpticalFlowPyramid(grey,
                                                 pyramid,
                                                 window,
                                                 s.klt_pyramid_levels,
                                                 true,
                                                 cv::BORDER_REFLECT_101,
                                                 cv::BORDER_CONSTANT,
                                                 false);

  // 1. Track the live features forward and backward.
  if (!tracks_.empty() && !previous_pyramid_.empty()) {
    std::vector<cv::Point2f> previous;
    previous.reserve(tracks_.size());
    for (const Track& t : tracks_) previous.push_back(t.pixel);
    const cv::TermCriteria criteria(
        cv::TermCriteria::COUNT | cv::TermCriteria::EPS,
        s.klt_max_iterations,
        s.klt_epsilon);
    std::vector<cv::Point2f> forward;
    std::vector<cv::Point2f> backward;
    std::vector<unsigned char> status_forward;
    std::vector<unsigned char> status_backward;
    std::vector<float> error;
    std::vector<float> error_backward;
    const int max_level = std::min(levels, previous_levels_);
    cv::calcOpticalFlowPyrLK(previous_pyramid_,
                             pyramid,
                             previous,
                             forward,
                             status_forward,
                             error,
                             window,
                             max_level,
                             criteria);
    // The backward pass starts from the forward result (no initial guess at
    // the original position, which would bias the check towards passing).
    cv::calcOpticalFlowPyrLK(pyramid,
                             previous_pyramid_,
                             forward,
                             backward,
                             status_backward,
                             error_backward,
                             window,
                             max_level,
                             criteria);
    std::vector<Track> survivors;
    std::vector<Eigen::Vector3d> previous_points;
    survivors.reserve(tracks_.size());
    for (size_t i = 0; i < tracks_.size(); ++i) {
      Track t = tracks_[i];
      if (!status_forward[i] || !status_backward[i]) {
        ++stats_.lost_klt;
        continue;
      }
      if (s.klt_max_error > 0.0 && error[i] > s.klt_max_error) {
        ++stats_.lost_klt_error;
        continue;
      }
      const cv::Point2f round_trip = backward[i] - previous[i];
      if (std::hypot(round_trip.x, round_trip.y) > s.fb_threshold_px) {
        ++stats_.lost_forward_backward;
        continue;
      }
      const cv::Point2f& p = forward[i];
      if (!(p.x >= s.border_px && p.y >= s.border_px &&
            p.x <= grey.cols - 1 - s.border_px &&
            p.y <= grey.rows - 1 - s.border_px)) {
        ++stats_.lost_border;
        continue;
      }
      if (!InsideLabel(labels, p, t.object_id)) {
        ++stats_.lost_label_change;
        continue;
      }
      const double z = DepthAt(depth_m, p);
      if (z <= 0.0 || !DepthInRange(z, t.object_id)) {
        ++stats_.lost_depth;
        continue;
      }
      if (s.max_track_age > 0 && t.age + 1 > s.max_track_age) {
        ++stats_.lost_age;
        continue;
      }
      t.pixel = p;
      survivors.push_back(t);
      previous_points.push_back(t.p_camera);
      survivors.back().p_camera = camera_.BackProject(p.x, p.y, z);
    }
    tracks_.swap(survivors);
    if (s.motion_threshold_px > 0.0) RejectMotionOutliers(previous_points);
    stats_.tracked = static_cast<int>(tracks_.size());
  }

  // 2. Top up every region to its target.
  Detect(grey, depth_m, labels);

  // 3. Back-project.
  FrontendObservations observations;
  observations.reserve(tracks_.size());
  for (Track& t : tracks_) {
    ++t.age;  // new detections go from -1 to 0
    const double z = DepthAt(depth_m, t.pixel);
    FrontendObservation o;
    o.track_id = t.id;
    o.object_id = t.object_id;
    o.pixel = Eigen::Vector2d(t.pixel.x, t.pixel.y);
    o.p_camera = camera_.BackProject(t.pixel.x, t.pixel.y, z);
    t.p_camera = o.p_camera;
    o.age = t.age;
    observations.push_back(o);
    if (t.object_id == kStaticObjectId) {
      ++stats_.static_tracks;
    } else {
      ++stats_.object_tracks;
    }
  }
  previous_pyramid_.swap(pyramid);
  previous_levels_ = levels;
  previous_size_ = grey.size();
  ++frame_count_;
  return observations;
}

}  // namespace dynojepp
