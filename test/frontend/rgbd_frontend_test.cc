#include "dynojepp/frontend/rgbd_frontend.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "dynojepp/frontend/synthetic_rgbd.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "opencv2/imgproc.hpp"

namespace dynojepp {
namespace {

using ::testing::HasSubstr;

// Frames of the reference scene, rendered on first use (ctest runs every
// test in its own process).
const SyntheticFrame& ReferenceFrame(int k) {
  static const SyntheticRgbdScene scene(SyntheticRgbdSettings::Default());
  static std::vector<std::unique_ptr<SyntheticFrame>> cache(
      scene.settings().num_frames);
  if (!cache.at(k))
    cache[k] = std::make_unique<SyntheticFrame>(scene.Render(k));
  return *cache[k];
}

int NumReferenceFrames() { return SyntheticRgbdSettings::Default().num_frames; }

PinholeCamera ReferenceCamera() {
  return SyntheticRgbdScene(SyntheticRgbdSettings::Default()).camera();
}

double Quantile(std::vector<double> v, double q) {
  EXPECT_FALSE(v.empty());
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(q * (v.size() - 1))];
}

const SyntheticObjectState* FindObject(const SyntheticFrame& f, int id) {
  for (const SyntheticObjectState& o : f.objects) {
    if (o.object_id == id) return &o;
  }
  return nullptr;
}

// The point an observation claims, in the frame it is attached to according
// to ground truth: world for the background, the object frame otherwise.
// treat_all_static is the negative control (a wrong association).
Eigen::Vector3d Anchor(const FrontendObservation& o,
                       const SyntheticFrame& f,
                       bool treat_all_static = false) {
  const Eigen::Vector3d m_world = f.T_world_camera * o.p_camera;
  if (o.object_id == kStaticObjectId || treat_all_static) return m_world;
  return FindObject(f, o.object_id)->T_world_object.inverse() * m_world;
}

struct Errors {
  // |m_k - m_first| and |m_k - m_{k-1}| for every observation after the
  // first of its track, split by static / object.
  std::vector<double> from_first[2];
  std::vector<double> consecutive[2];
};

Errors RunAndMeasure(const RgbdFrontendSettings& settings,
                     bool treat_all_static = false,
                     const PinholeCamera& camera = ReferenceCamera()) {
  RgbdFrontend frontend(camera, settings);
  std::map<std::int64_t, Eigen::Vector3d> first;
  std::map<std::int64_t, Eigen::Vector3d> last;
  Errors errors;
  for (int k = 0; k < NumReferenceFrames(); ++k) {
    const SyntheticFrame& f = ReferenceFrame(k);
    for (const FrontendObservation& o :
         frontend.Process(f.bgr, f.depth_m, f.labels)) {
      const Eigen::Vector3d m = Anchor(o, f, treat_all_static);
      const int kind = o.object_id == kStaticObjectId ? 0 : 1;
      if (first.count(o.track_id)) {
        errors.from_first[kind].push_back((m - first[o.track_id]).norm());
        errors.consecutive[kind].push_back((m - last[o.track_id]).norm());
      } else {
        first[o.track_id] = m;
      }
      last[o.track_id] = m;
    }
  }
  return errors;
}

TEST(RgbdFrontendTest, TracksStaticAndObjectPointsOnTheReferenceScene) {
  RgbdFrontend frontend(ReferenceCamera());
  std::map<std::int64_t, int> object_of_track;
  std::int64_t max_id_seen = -1;
  for (int frame = 0; frame < NumReferenceFrames(); ++frame) {
    const SyntheticFrame& f = ReferenceFrame(frame);
    const FrontendObservations obs =
        frontend.Process(f.bgr, f.depth_m, f.labels);
    std::map<int, int> per_object;
    std::set<std::int64_t> ids;
    for (const FrontendObservation& o : obs) {
      ++per_object[o.object_id];
      EXPECT_TRUE(ids.insert(o.track_id).second) << "duplicate track id";
      // Persistent ids: a track never changes its object, new ids are new.
      auto [it, inserted] =
          object_of_track.try_emplace(o.track_id, o.object_id);
      EXPECT_EQ(it->second, o.object_id);
      if (inserted) {
        EXPECT_GT(o.track_id, max_id_seen) << "a track id was reused";
        EXPECT_EQ(o.age, 0);
      }
      // The observation is where it says it is and carries its pixel's label.
      const cv::Point p(cvRound(o.pixel.x()), cvRound(o.pixel.y()));
      EXPECT_EQ(f.labels.at<int>(p), o.object_id);
      // Depth is interpolated between neighbouring pixels.
      double lo = 1e9;
      double hi = 0.0;
      for (int dr = -1; dr <= 1; ++dr) {
        for (int dc = -1; dc <= 1; ++dc) {
          const float z = f.depth_m.at<float>(p + cv::Point(dc, dr));
          lo = std::min<double>(lo, z);
          hi = std::max<double>(hi, z);
        }
      }
      EXPECT_GE(o.p_camera.z(), lo - 1e-6);
      EXPECT_LE(o.p_camera.z(), hi + 1e-6);
    }
    for (const FrontendObservation& o : obs) {
      max_id_seen = std::max(max_id_seen, o.track_id);
    }
    EXPECT_GE(per_object[0], 120) << "frame " << frame;
    for (const SyntheticObjectState& s : f.objects) {
      // Both boxes cover > 1500 pixels in every frame of the scene.
      ASSERT_GT(s.visible_pixels, 1500) << "frame " << frame;
      EXPECT_GE(per_object[s.object_id], 25)
          << "frame " << frame << " object " << s.object_id;
    }
    const RgbdFrontendStats& stats = frontend.last_stats();
    EXPECT_EQ(stats.static_tracks, per_object[0]);
    EXPECT_EQ(stats.static_tracks + stats.object_tracks,
              static_cast<int>(obs.size()));
    if (frame > 0) {
      // Most tracks survive a frame of smooth motion.
      EXPECT_GE(
          stats.tracked,
          0.85 * (obs.size() - stats.detected_static - stats.detected_object));
      EXPECT_GT(stats.tracked, 200) << "frame " << frame;
    }
  }
}

TEST(RgbdFrontendTest, FirstFrameBackProjectionLiesOnTheTrueSurfaces) {
  // Independent of the tracker: frame-0 points, mapped with the true camera
  // pose, must lie on the room's planes or on their box's faces.
  const SyntheticRgbdSettings s = SyntheticRgbdSettings::Default();
  const SyntheticFrame& f = ReferenceFrame(0);
  RgbdFrontend frontend(ReferenceCamera());
  const FrontendObservations obs = frontend.Process(f.bgr, f.depth_m, f.labels);
  ASSERT_GT(obs.size(), 200u);
  for (const FrontendObservation& o : obs) {
    const Eigen::Vector3d m = f.T_world_camera * o.p_camera;
    if (o.object_id == kStaticObjectId) {
      const double d = std::min((m - s.room_min).cwiseAbs().minCoeff(),
                                (m - s.room_max).cwiseAbs().minCoeff());
      EXPECT_LT(d, 2e-3) << "static point " << m.transpose()
                         << " is off the room surfaces";
    } else {
      const SyntheticBox* box = nullptr;
      for (const SyntheticBox& b : s.boxes) {
        if (b.object_id == o.object_id) box = &b;
      }
      ASSERT_NE(box, nullptr);
      const Eigen::Vector3d local =
          FindObject(f, o.object_id)->T_world_box.inverse() * m;
      EXPECT_LT((local.cwiseAbs() - box->half_extents).maxCoeff(), 2e-3);
      EXPECT_LT((local.cwiseAbs() - box->half_extents).cwiseAbs().minCoeff(),
                2e-3)
          << "object point " << local.transpose() << " is off the box faces";
    }
  }
}

// The independent check of tracking + back-projection + association: every
// track's point, mapped with the ground-truth camera pose (static) or object
// pose (objects), must stay put. Measured with the default settings (README):
// static median 8 mm / p90 4.5 cm over the track (KLT drifts under the
// perspective change of a 21x21 window), frame to frame median 1.3 mm /
// p95 9 mm; objects similar. The bounds leave ~30% headroom.
TEST(RgbdFrontendTest, TrackedPointsAreConsistentIn3D) {
  const Errors e = RunAndMeasure(RgbdFrontendSettings());
  for (int kind = 0; kind < 2; ++kind) {
    SCOPED_TRACE(kind == 0 ? "static" : "objects");
    ASSERT_GT(e.from_first[kind].size(), 2000u);
    EXPECT_LT(Quantile(e.from_first[kind], 0.5), 0.015);
    EXPECT_LT(Quantile(e.from_first[kind], 0.9), 0.06);
    EXPECT_LT(Quantile(e.consecutive[kind], 0.5), 0.003);
    EXPECT_LT(Quantile(e.consecutive[kind], 0.95), 0.015);
    EXPECT_LT(Quantile(e.consecutive[kind], 0.99), 0.05);
  }
}

TEST(RgbdFrontendTest, KeepsTrackingUnderFastRotation) {
  // The camera turns at 0.6 rad/s (3.4 degrees, ~15 px per frame): the
  // pyramid carries the tracks. Measured: consecutive static error median
  // 1.3 mm, p95 8 mm; 87-95% of the tracks survive each frame (the rest
  // leave the view).
  SyntheticRgbdSettings settings = SyntheticRgbdSettings::Default();
  settings.camera.yaw_rate = 0.6;
  settings.num_frames = 20;
  const SyntheticRgbdScene scene(settings);
  RgbdFrontend frontend(scene.camera());
  std::map<std::int64_t, Eigen::Vector3d> last;
  std::vector<double> consecutive;
  int previous_count = 0;
  for (int k = 0; k < settings.num_frames; ++k) {
    const SyntheticFrame f = scene.Render(k);
    const FrontendObservations obs =
        frontend.Process(f.bgr, f.depth_m, f.labels);
    int static_count = 0;
    for (const FrontendObservation& o : obs) {
      if (o.object_id != kStaticObjectId) continue;
      ++static_count;
      const Eigen::Vector3d m = f.T_world_camera * o.p_camera;
      if (last.count(o.track_id)) {
        consecutive.push_back((m - last[o.track_id]).norm());
      }
      last[o.track_id] = m;
    }
    if (k > 0) {
      const RgbdFrontendStats& s = frontend.last_stats();
      EXPECT_GE(s.tracked, 0.8 * previous_count) << "frame " << k;
    }
    EXPECT_GE(static_count, 120) << "frame " << k;
    previous_count = static_cast<int>(obs.size());
  }
  EXPECT_LT(Quantile(consecutive, 0.5), 0.003);
  EXPECT_LT(Quantile(consecutive, 0.95), 0.015);
}

TEST(RgbdFrontendTest, ConsistencyCheckDetectsWrongAssociationAndIntrinsics) {
  // Negative controls: the same check fails loudly when object points are
  // taken as static (the boxes move ~1.5 m) or the intrinsics are wrong.
  const Errors right = RunAndMeasure(RgbdFrontendSettings());
  const Errors wrong_association = RunAndMeasure(RgbdFrontendSettings(), true);
  EXPECT_GT(Quantile(wrong_association.consecutive[1], 0.5), 0.03);
  PinholeCamera wrong = ReferenceCamera();
  wrong.fx *= 1.1;
  wrong.fy *= 1.1;
  const Errors wrong_intrinsics =
      RunAndMeasure(RgbdFrontendSettings(), false, wrong);
  EXPECT_GT(Quantile(wrong_intrinsics.from_first[0], 0.5),
            2.5 * Quantile(right.from_first[0], 0.5));
  EXPECT_GT(Quantile(wrong_intrinsics.from_first[0], 0.5), 0.02);
}

// Splits the image into 16x16 blocks and shuffles them: the content moves
// by tens of pixels in unrelated directions, so KLT may converge somewhere
// but not consistently in both directions.
cv::Mat Scramble(const cv::Mat& image, unsigned seed) {
  const int b = 16;
  std::vector<cv::Rect> blocks;
  for (int r = 0; r + b <= image.rows; r += b) {
    for (int c = 0; c + b <= image.cols; c += b) {
      blocks.emplace_back(c, r, b, b);
    }
  }
  std::vector<cv::Rect> shuffled = blocks;
  std::mt19937 rng(seed);
  std::shuffle(shuffled.begin(), shuffled.end(), rng);
  cv::Mat out = image.clone();
  for (size_t i = 0; i < blocks.size(); ++i) {
    image(shuffled[i]).copyTo(out(blocks[i]));
  }
  return out;
}

TEST(RgbdFrontendTest, ForwardBackwardCheckRejectsCorruptedFrame) {
  auto survivors = [&](double fb_threshold) {
    RgbdFrontendSettings settings;
    settings.fb_threshold_px = fb_threshold;
    settings.klt_max_error = 0.0;        // only the round trip decides
    settings.motion_threshold_px = 0.0;  // (no rigid-motion check either)
    settings.mask_margin_px = 0;         // labels are those of the clean frame
    RgbdFrontend frontend(ReferenceCamera(), settings);
    for (int k = 0; k < 5; ++k) {
      const SyntheticFrame& f = ReferenceFrame(k);
      frontend.Process(f.bgr, f.depth_m, f.labels);
    }
    const SyntheticFrame& f = ReferenceFrame(5);
    frontend.Process(Scramble(f.bgr, 3), f.depth_m, f.labels);
    return frontend.last_stats();
  };
  const RgbdFrontendStats checked = survivors(0.5);
  const RgbdFrontendStats unchecked = survivors(1e9);
  const int before = checked.tracked + checked.lost_klt +
                     checked.lost_forward_backward + checked.lost_border +
                     checked.lost_label_change + checked.lost_depth;
  ASSERT_GT(before, 250);
  EXPECT_GT(checked.lost_forward_backward, 0.5 * before);
  EXPECT_LT(checked.tracked, 0.2 * before);
  EXPECT_EQ(unchecked.lost_forward_backward, 0);
  EXPECT_GT(unchecked.tracked, 2 * checked.tracked);
}

TEST(RgbdFrontendTest, RigidMotionCheckRejectsTracksThatMoveOnTheirOwn) {
  // Frame 1 with a block of the image replaced by the same content shifted 6
  // px: the tracks inside follow it consistently forward and backward, but
  // not with the rigid motion of the background.
  const SyntheticFrame& f0 = ReferenceFrame(0);
  const SyntheticFrame& f1 = ReferenceFrame(1);
  const cv::Rect block(180, 20, 60, 60);  // far wall and ceiling, static
  ASSERT_EQ(cv::countNonZero(f1.labels(block)), 0);
  cv::Mat moved = f1.bgr.clone();
  f1.bgr(block - cv::Point(6, 0)).copyTo(moved(block));
  auto run = [&](double threshold, int* inside) {
    RgbdFrontendSettings settings;
    settings.motion_threshold_px = threshold;
    RgbdFrontend frontend(ReferenceCamera(), settings);
    frontend.Process(f0.bgr, f0.depth_m, f0.labels);
    const FrontendObservations obs =
        frontend.Process(moved, f1.depth_m, f1.labels);
    *inside = 0;
    for (const FrontendObservation& o : obs) {
      const cv::Point p(cvRound(o.pixel.x()), cvRound(o.pixel.y()));
      if (o.age == 1 &&
          (block - cv::Point(-8, -8) + cv::Size(-16, -16)).contains(p)) {
        ++*inside;
      }
    }
    return frontend.last_stats();
  };
  int inside_checked = 0;
  int inside_unchecked = 0;
  const RgbdFrontendStats checked = run(2.0, &inside_checked);
  const RgbdFrontendStats unchecked = run(0.0, &inside_unchecked);
  EXPECT_EQ(unchecked.lost_motion, 0);
  EXPECT_GE(inside_unchecked, 4) << "the shifted tracks should pass KLT";
  EXPECT_GE(checked.lost_motion, inside_unchecked);
  EXPECT_EQ(inside_checked, 0);
  // The rest of the background is untouched.
  EXPECT_GT(checked.tracked, 0.9 * unchecked.tracked - inside_unchecked);
}

TEST(RgbdFrontendTest, ReportsTheRigidMotionOfEveryLabel) {
  RgbdFrontend frontend(ReferenceCamera());
  for (int k = 0; k < 6; ++k) {
    const SyntheticFrame& f = ReferenceFrame(k);
    frontend.Process(f.bgr, f.depth_m, f.labels);
    if (k == 0) {
      EXPECT_TRUE(frontend.last_motions().empty());
      continue;
    }
    const SyntheticFrame& p = ReferenceFrame(k - 1);
    // p_k = X_k^{-1} L_k L_{k-1}^{-1} X_{k-1} p_{k-1}; the background has
    // L = I.
    for (const int label : {0, 1, 2}) {
      SCOPED_TRACE("frame " + std::to_string(k) + " label " +
                   std::to_string(label));
      SE3d H;
      if (label > 0) {
        H = FindObject(f, label)->T_world_object *
            FindObject(p, label)->T_world_object.inverse();
      }
      const SE3d truth = f.T_world_camera.inverse() * H * p.T_world_camera;
      const auto it = frontend.last_motions().find(label);
      ASSERT_NE(it, frontend.last_motions().end());
      // Compared where it acts: on the label's points. (Its translation at
      // the camera centre is ill-conditioned for a small distant object: a
      // 5 mrad rotation error about the box moves it by 2 cm there.) Probe
      // points: the box's corners, or for the background a 4 m grid ahead.
      std::vector<Eigen::Vector3d> probes;
      for (int c = 0; c < 8; ++c) {
        const Eigen::Vector3d corner(
            (c & 1) ? 1 : -1, (c & 2) ? 1 : -1, (c & 4) ? 1 : -1);
        if (label == 0) {
          probes.push_back(Eigen::Vector3d(0, 0, 4) + 1.5 * corner);
        } else {
          const SyntheticBox box =
              SyntheticRgbdSettings::Default().boxes[label - 1];
          probes.push_back(
              p.T_world_camera.inverse() *
              (FindObject(p, label)->T_world_box *
               Eigen::Vector3d(corner.cwiseProduct(box.half_extents))));
        }
      }
      for (const Eigen::Vector3d& x : probes) {
        EXPECT_LT((it->second * x - truth * x).norm(), 0.01);
      }
      EXPECT_LT(it->second.rotation().angularDistance(truth.rotation()), 0.01);
    }
  }
}

TEST(RgbdFrontendTest, LabelChangeTerminatesTracksAndKeepsTheOthers) {
  const SyntheticFrame& f = ReferenceFrame(0);
  RgbdFrontendSettings settings;
  settings.mask_margin_px = 0;
  RgbdFrontend frontend(ReferenceCamera(), settings);
  const FrontendObservations before =
      frontend.Process(f.bgr, f.depth_m, f.labels);
  // The same image again, but the background in the left half is now a new
  // object 7.
  cv::Mat relabelled = f.labels.clone();
  for (int r = 0; r < relabelled.rows; ++r) {
    for (int c = 0; c < relabelled.cols / 2; ++c) {
      if (relabelled.at<int>(r, c) == 0) relabelled.at<int>(r, c) = 7;
    }
  }
  const FrontendObservations after =
      frontend.Process(f.bgr, f.depth_m, relabelled);
  std::map<std::int64_t, FrontendObservation> after_by_id;
  for (const FrontendObservation& o : after) after_by_id[o.track_id] = o;
  int terminated = 0;
  for (const FrontendObservation& o : before) {
    const bool relabelled_pixel =
        relabelled.at<int>(cvRound(o.pixel.y()), cvRound(o.pixel.x())) !=
        o.object_id;
    const auto it = after_by_id.find(o.track_id);
    if (relabelled_pixel) {
      EXPECT_EQ(it, after_by_id.end())
          << "track on a relabelled pixel survived";
      ++terminated;
    } else {
      ASSERT_NE(it, after_by_id.end()) << "an unaffected track was lost";
      EXPECT_LT((it->second.pixel - o.pixel).norm(), 0.05);  // same image
      EXPECT_EQ(it->second.object_id, o.object_id);
      EXPECT_EQ(it->second.age, 1);
    }
  }
  EXPECT_GT(terminated, 30);
  EXPECT_EQ(frontend.last_stats().lost_label_change, terminated);
  // The new object gets its own features.
  int on_new_object = 0;
  for (const FrontendObservation& o : after) on_new_object += o.object_id == 7;
  EXPECT_GT(on_new_object, 20);
}

TEST(RgbdFrontendTest, RejectsInvalidAndOutOfRangeDepth) {
  const SyntheticFrame& f = ReferenceFrame(0);
  cv::Mat depth = f.depth_m.clone();
  depth(cv::Rect(0, 0, 160, 240)).setTo(0.0f);  // invalid
  depth(cv::Rect(160, 0, 80, 240)).setTo(NAN);  // invalid
  RgbdFrontendSettings settings;
  settings.max_static_depth_m = 6.0;  // the far wall (7-8.5 m) is out
  RgbdFrontend frontend(ReferenceCamera(), settings);
  const FrontendObservations obs = frontend.Process(f.bgr, depth, f.labels);
  ASSERT_GT(obs.size(), 20u);
  for (const FrontendObservation& o : obs) {
    EXPECT_GE(o.pixel.x(), 240.0);
    EXPECT_TRUE(std::isfinite(o.p_camera.z()));
    if (o.object_id == kStaticObjectId) {
      EXPECT_LE(o.p_camera.z(), 6.0);
    }
  }
  // 16-bit millimetre depth gives the same points as float metres to 1 mm.
  cv::Mat depth_mm(f.depth_m.size(), CV_16UC1);
  f.depth_m.convertTo(depth_mm, CV_16U, 1000.0);
  RgbdFrontend a(ReferenceCamera());
  RgbdFrontend b(ReferenceCamera());
  const FrontendObservations from_float = a.Process(f.bgr, f.depth_m, f.labels);
  const FrontendObservations from_mm = b.Process(f.bgr, depth_mm, f.labels);
  ASSERT_EQ(from_float.size(), from_mm.size());
  for (size_t i = 0; i < from_float.size(); ++i) {
    EXPECT_LT((from_float[i].p_camera - from_mm[i].p_camera).norm(), 2e-3);
  }
}

std::string ErrorOf(const cv::Mat& rgb,
                    const cv::Mat& depth,
                    const cv::Mat& mask) {
  try {
    RgbdFrontend frontend(ReferenceCamera());
    frontend.Process(rgb, depth, mask);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(RgbdFrontendTest, BadInputGivesClearErrors) {
  const SyntheticFrame& f = ReferenceFrame(0);
  EXPECT_THAT(ErrorOf(cv::Mat(), f.depth_m, f.labels), HasSubstr("empty rgb"));
  EXPECT_THAT(ErrorOf(f.bgr, cv::Mat(), f.labels), HasSubstr("empty depth"));
  EXPECT_THAT(ErrorOf(f.bgr, f.depth_m(cv::Rect(0, 0, 100, 100)), f.labels),
              HasSubstr("depth image is 100x100 but the rgb image is 320x240"));
  EXPECT_THAT(ErrorOf(f.bgr, f.depth_m, f.labels(cv::Rect(0, 0, 320, 200))),
              HasSubstr("mask is 320x200 but the rgb image is 320x240"));
  cv::Mat rgb_float;
  f.bgr.convertTo(rgb_float, CV_32FC3);
  EXPECT_THAT(ErrorOf(rgb_float, f.depth_m, f.labels),
              HasSubstr("rgb image must be CV_8UC1, CV_8UC3 or CV_8UC4"));
  cv::Mat depth_8u(f.depth_m.size(), CV_8UC1, cv::Scalar(3));
  EXPECT_THAT(ErrorOf(f.bgr, depth_8u, f.labels),
              HasSubstr("depth image must be CV_16UC1, CV_32FC1 or CV_64FC1"));
  cv::Mat mask_float;
  f.labels.convertTo(mask_float, CV_32F);
  EXPECT_THAT(ErrorOf(f.bgr, f.depth_m, mask_float),
              HasSubstr("mask must be CV_32SC1, CV_16UC1 or CV_8UC1"));

  RgbdFrontend frontend(ReferenceCamera());
  frontend.Process(f.bgr, f.depth_m, f.labels);
  cv::Mat small_rgb;
  cv::Mat small_depth;
  cv::Mat small_mask;
  cv::resize(f.bgr, small_rgb, cv::Size(160, 120));
  small_depth = cv::Mat(120, 160, CV_32FC1, cv::Scalar(2.0f));
  try {
    frontend.Process(small_rgb, small_depth, small_mask);
    ADD_FAILURE() << "a size change was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(),
                HasSubstr("frame 1 is 160x120 but the previous "
                          "frame was 320x240"));
  }
  frontend.Reset();
  EXPECT_NO_THROW(frontend.Process(small_rgb, small_depth, small_mask));

  PinholeCamera bad = ReferenceCamera();
  bad.fx = 0.0;
  EXPECT_THROW(RgbdFrontend{bad}, std::invalid_argument);
  RgbdFrontendSettings bad_settings;
  bad_settings.fb_threshold_px = -1.0;
  EXPECT_THROW(RgbdFrontend(ReferenceCamera(), bad_settings),
               std::invalid_argument);
}

TEST(RgbdFrontendTest, EmptyMaskMeansAllStaticAndGreyInputWorks) {
  const SyntheticFrame& f = ReferenceFrame(0);
  cv::Mat grey;
  cv::cvtColor(f.bgr, grey, cv::COLOR_BGR2GRAY);
  RgbdFrontend frontend(ReferenceCamera());
  const FrontendObservations obs = frontend.Process(grey, f.depth_m, cv::Mat());
  ASSERT_GT(obs.size(), 100u);
  for (const FrontendObservation& o : obs) EXPECT_EQ(o.object_id, 0);
}

}  // namespace
}  // namespace dynojepp
