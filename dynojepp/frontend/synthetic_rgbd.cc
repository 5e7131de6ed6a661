#include "dynojepp/frontend/synthetic_rgbd.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>

#include "Eigen/Geometry"
#include "dynojepp/io/vdo_dataset.h"
#include "opencv2/imgproc.hpp"

namespace dynojepp {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kNoHit = std::numeric_limits<double>::infinity();
// Half width of the blend band at texture cell edges, in cells.
constexpr double kEdgeBand = 0.15;

std::uint32_t Mix(std::uint32_t h) {
  // murmur3's 32-bit finaliser.
  h ^= h >> 16;
  h *= 0x85ebca6bu;
  h ^= h >> 13;
  h *= 0xc2b2ae35u;
  h ^= h >> 16;
  return h;
}

std::uint32_t Hash(std::uint32_t seed,
                   std::uint32_t surface,
                   std::int64_t i,
                   std::int64_t j) {
  std::uint32_t h = Mix(seed ^ 0x9e3779b9u);
  h = Mix(h ^ surface);
  h = Mix(h ^ static_cast<std::uint32_t>(i));
  h = Mix(h ^ static_cast<std::uint32_t>(j));
  return h;
}

double Unit(std::uint32_t h) { return h / 4294967296.0; }

double Band(double f) {
  const double x =
      std::clamp((f - (0.5 - kEdgeBand)) / (2 * kEdgeBand), 0.0, 1.0);
  return x * x * (3 - 2 * x);
}

struct Surface {
  std::uint32_t seed;
  std::uint32_t id;
  double cell;
  double tint[3];  // B, G, R
};

// Grey level in [40, 215] of a surface point with surface coordinates (a, b).
double Texture(const Surface& s, double a, double b) {
  const double u = a / s.cell - 0.5;
  const double v = b / s.cell - 0.5;
  const double iu = std::floor(u);
  const double iv = std::floor(v);
  const double wu = Band(u - iu);
  const double wv = Band(v - iv);
  const auto i = static_cast<std::int64_t>(iu);
  const auto j = static_cast<std::int64_t>(iv);
  auto cell = [&](std::int64_t di, std::int64_t dj) {
    return 40.0 + 175.0 * Unit(Hash(s.seed, s.id, i + di, j + dj));
  };
  const double top = (1 - wu) * cell(0, 0) + wu * cell(1, 0);
  const double bottom = (1 - wu) * cell(0, 1) + wu * cell(1, 1);
  return (1 - wv) * top + wv * bottom;
}

Surface MakeSurface(std::uint32_t seed, std::uint32_t id, double cell) {
  Surface s{seed, id, cell, {1, 1, 1}};
  for (int k = 0; k < 3; ++k) {
    s.tint[k] = 0.75 + 0.25 * Unit(Hash(seed, id, -1000 - k, 77));
  }
  return s;
}

struct Hit {
  double s = kNoHit;  // ray parameter = depth along the optical axis
  int label = 0;
  const Surface* surface = nullptr;
  double a = 0.0;
  double b = 0.0;
};

struct BoxInFrame {
  int label;
  Eigen::Matrix3d R_box_world;
  Eigen::Vector3d centre;
  Eigen::Vector3d half;
  const Surface* faces;  // 6
};

void IntersectRoom(const Eigen::Vector3d& o,
                   const Eigen::Vector3d& d,
                   const Eigen::Vector3d& lo,
                   const Eigen::Vector3d& hi,
                   const Surface* faces,
                   Hit* hit) {
  double best = kNoHit;
  int face = -1;
  for (int i = 0; i < 3; ++i) {
    double s = kNoHit;
    int f = -1;
    if (d(i) > 1e-12) {
      s = (hi(i) - o(i)) / d(i);
      f = 2 * i + 1;
    } else if (d(i) < -1e-12) {
      s = (lo(i) - o(i)) / d(i);
      f = 2 * i;
    }
    if (s < best) {
      best = s;
      face = f;
    }
  }
  if (face < 0 || !(best < hit->s)) return;
  const Eigen::Vector3d p = o + best * d;
  const int axis = face / 2;
  hit->s = best;
  hit->label = 0;
  hit->surface = &faces[face];
  hit->a = p((axis + 1) % 3);
  hit->b = p((axis + 2) % 3);
}

void IntersectBox(const Eigen::Vector3d& o_world,
                  const Eigen::Vector3d& d_world,
                  const BoxInFrame& box,
                  Hit* hit) {
  const Eigen::Vector3d o = box.R_box_world * (o_world - box.centre);
  const Eigen::Vector3d d = box.R_box_world * d_world;
  double t_near = -kNoHit;
  double t_far = kNoHit;
  int axis_near = -1;
  for (int i = 0; i < 3; ++i) {
    if (std::fabs(d(i)) < 1e-12) {
      if (std::fabs(o(i)) > box.half(i)) return;
      continue;
    }
    double t1 = (-box.half(i) - o(i)) / d(i);
    double t2 = (box.half(i) - o(i)) / d(i);
    if (t1 > t2) std::swap(t1, t2);
    if (t1 > t_near) {
      t_near = t1;
      axis_near = i;
    }
    t_far = std::min(t_far, t2);
  }
  if (axis_near < 0 || t_near > t_far || t_near <= 1e-9 || !(t_near < hit->s)) {
    return;
  }
  const Eigen::Vector3d p = o + t_near * d;
  const int face = 2 * axis_near + (p(axis_near) > 0 ? 1 : 0);
  hit->s = t_near;
  hit->label = box.label;
  hit->surface = &box.faces[face];
  hit->a = p((axis_near + 1) % 3);
  hit->b = p((axis_near + 2) % 3);
}

Eigen::Matrix3d RotZ(double yaw) {
  return Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

SE3d MakePose(const Eigen::Matrix3d& r, const Eigen::Vector3d& t) {
  Eigen::Quaterniond q(r);
  q.normalize();
  return SE3d(q, t);
}

}  // namespace

Eigen::Vector3d UnicycleTrajectory::PositionAndYaw(double t) const {
  const double yaw = start_yaw + yaw_rate * t;
  Eigen::Vector2d p;
  if (std::fabs(yaw_rate) < 1e-9) {
    p = start +
        speed * t * Eigen::Vector2d(std::cos(start_yaw), std::sin(start_yaw));
  } else {
    const double r = speed / yaw_rate;
    p = start + r * Eigen::Vector2d(std::sin(yaw) - std::sin(start_yaw),
                                    std::cos(start_yaw) - std::cos(yaw));
  }
  return Eigen::Vector3d(p.x(), p.y(), yaw);
}

Eigen::Matrix3d BodyFromOpticalRotation() {
  Eigen::Matrix3d r;
  // Columns: the optical x (right), y (down), z (forward) axes in the body.
  r.col(0) = Eigen::Vector3d(0, -1, 0);
  r.col(1) = Eigen::Vector3d(0, 0, -1);
  r.col(2) = Eigen::Vector3d(1, 0, 0);
  return r;
}

SyntheticRgbdSettings SyntheticRgbdSettings::Default() {
  SyntheticRgbdSettings s;
  s.camera.start = Eigen::Vector2d(-3.5, 0.3);
  s.camera.start_yaw = 0.0;
  s.camera.speed = 0.4;
  s.camera.yaw_rate = 0.05;
  SyntheticBox a;
  a.object_id = 1;
  a.half_extents = Eigen::Vector3d(0.4, 0.3, 0.4);
  a.trajectory.start = Eigen::Vector2d(0.0, 1.5);
  a.trajectory.start_yaw = -kPi / 2;
  a.trajectory.speed = 0.5;
  a.trajectory.yaw_rate = 0.0;
  a.texture_seed = 11;
  SyntheticBox b;
  b.object_id = 2;
  b.half_extents = Eigen::Vector3d(0.35, 0.35, 0.5);
  b.trajectory.start = Eigen::Vector2d(1.5, -1.8);
  b.trajectory.start_yaw = 2.0;
  b.trajectory.speed = 0.4;
  b.trajectory.yaw_rate = 0.3;
  b.texture_seed = 23;
  s.boxes = {a, b};
  return s;
}

SyntheticRgbdScene::SyntheticRgbdScene(const SyntheticRgbdSettings& settings)
    : settings_(settings) {
  const SyntheticRgbdSettings& s = settings_;
  if (s.width < 8 || s.height < 8 || !(s.fx > 0) || !(s.fy > 0) ||
      s.supersampling < 1 || s.num_frames < 1 || !(s.frame_dt > 0) ||
      !(s.texture_cell_m > 0)) {
    throw std::invalid_argument(
        "SyntheticRgbdScene: invalid image, camera "
        "or sequence settings");
  }
  if (!((s.room_max - s.room_min).minCoeff() > 0)) {
    throw std::invalid_argument(
        "SyntheticRgbdScene: room_max must exceed room_min");
  }
  if (!(s.camera_height > 0 &&
        s.room_min.z() + s.camera_height < s.room_max.z())) {
    throw std::invalid_argument(
        "SyntheticRgbdScene: camera height outside the room");
  }
  std::set<int> ids;
  for (const SyntheticBox& b : s.boxes) {
    if (b.object_id <= 0 || !ids.insert(b.object_id).second) {
      throw std::invalid_argument(
          "SyntheticRgbdScene: box object ids must be unique and > 0");
    }
    if (!(b.half_extents.minCoeff() > 0)) {
      throw std::invalid_argument(
          "SyntheticRgbdScene: box extents must be > 0");
    }
  }
  for (int k = 0; k < s.num_frames; ++k) {
    const double t = k * s.frame_dt;
    const Eigen::Vector3d c = s.camera.PositionAndYaw(t);
    if (c.x() <= s.room_min.x() || c.x() >= s.room_max.x() ||
        c.y() <= s.room_min.y() || c.y() >= s.room_max.y()) {
      throw std::invalid_argument(
          "SyntheticRgbdScene: camera leaves the room at frame " +
          std::to_string(k));
    }
  }
}

PinholeCamera SyntheticRgbdScene::camera(double depth_scale) const {
  PinholeCamera c;
  c.fx = settings_.fx;
  c.fy = settings_.fy;
  c.cx = settings_.cx;
  c.cy = settings_.cy;
  c.depth_scale = depth_scale;
  return c;
}

SE3d SyntheticRgbdScene::CameraPose(double t) const {
  const Eigen::Vector3d c = settings_.camera.PositionAndYaw(t);
  return MakePose(
      RotZ(c.z()) * BodyFromOpticalRotation(),
      Eigen::Vector3d(
          c.x(), c.y(), settings_.room_min.z() + settings_.camera_height));
}

SE3d SyntheticRgbdScene::BoxPose(int box, double t) const {
  const SyntheticBox& b = settings_.boxes.at(box);
  const Eigen::Vector3d c = b.trajectory.PositionAndYaw(t);
  return MakePose(
      RotZ(c.z()),
      Eigen::Vector3d(
          c.x(), c.y(), settings_.room_min.z() + b.half_extents.z()));
}

SE3d SyntheticRgbdScene::ObjectPose(int box, double t) const {
  const SyntheticBox& b = settings_.boxes.at(box);
  const SE3d T_box_object = MakePose(
      BodyFromOpticalRotation(), Eigen::Vector3d(0, 0, -b.half_extents.z()));
  return BoxPose(box, t) * T_box_object;
}

SyntheticFrame SyntheticRgbdScene::Render(int frame) const {
  const SyntheticRgbdSettings& s = settings_;
  if (frame < 0 || frame >= s.num_frames) {
    throw std::out_of_range("SyntheticRgbdScene::Render: frame " +
                            std::to_string(frame) + " outside the sequence");
  }
  SyntheticFrame out;
  out.index = frame;
  out.timestamp = frame * s.frame_dt;
  out.T_world_camera = CameraPose(out.timestamp);

  Surface room_faces[6];
  for (int f = 0; f < 6; ++f) {
    room_faces[f] =
        MakeSurface(s.seed, static_cast<std::uint32_t>(f), s.texture_cell_m);
  }
  std::vector<Surface> box_faces(6 * s.boxes.size());
  std::vector<BoxInFrame> boxes;
  for (size_t k = 0; k < s.boxes.size(); ++k) {
    for (int f = 0; f < 6; ++f) {
      box_faces[6 * k + f] = MakeSurface(s.seed ^ Mix(s.boxes[k].texture_seed),
                                         static_cast<std::uint32_t>(6 + f),
                                         0.5 * s.texture_cell_m);
    }
    const SE3d T_world_box = BoxPose(static_cast<int>(k), out.timestamp);
    boxes.push_back(
        BoxInFrame{s.boxes[k].object_id,
                   T_world_box.rotation().toRotationMatrix().transpose(),
                   T_world_box.translation(),
                   s.boxes[k].half_extents,
                   &box_faces[6 * k]});
  }

  const Eigen::Matrix3d R_wc = out.T_world_camera.rotation().toRotationMatrix();
  const Eigen::Vector3d o = out.T_world_camera.translation();
  auto cast = [&](double u, double v) {
    const Eigen::Vector3d d =
        R_wc * Eigen::Vector3d((u - s.cx) / s.fx, (v - s.cy) / s.fy, 1.0);
    Hit hit;
    IntersectRoom(o, d, s.room_min, s.room_max, room_faces, &hit);
    for (const BoxInFrame& b : boxes) IntersectBox(o, d, b, &hit);
    return hit;
  };

  out.bgr.create(s.height, s.width, CV_8UC3);
  out.depth_m.create(s.height, s.width, CV_32FC1);
  out.labels.create(s.height, s.width, CV_32SC1);
  const int n = s.supersampling;
  for (int r = 0; r < s.height; ++r) {
    cv::Vec3b* colour = out.bgr.ptr<cv::Vec3b>(r);
    float* depth = out.depth_m.ptr<float>(r);
    int* label = out.labels.ptr<int>(r);
    for (int c = 0; c < s.width; ++c) {
      const Hit centre = cast(c, r);
      depth[c] = static_cast<float>(centre.s);
      label[c] = centre.label;
      double sum[3] = {0, 0, 0};
      for (int i = 0; i < n; ++i) {
        for (int j = 0; j < n; ++j) {
          const Hit h =
              n == 1 ? centre
                     : cast(c + (j + 0.5) / n - 0.5, r + (i + 0.5) / n - 0.5);
          const double g = Texture(*h.surface, h.a, h.b);
          for (int k = 0; k < 3; ++k) sum[k] += g * h.surface->tint[k];
        }
      }
      for (int k = 0; k < 3; ++k) {
        colour[c][k] = cv::saturate_cast<unsigned char>(sum[k] / (n * n));
      }
    }
  }

  for (size_t k = 0; k < s.boxes.size(); ++k) {
    SyntheticObjectState state;
    state.object_id = s.boxes[k].object_id;
    state.T_world_box = BoxPose(static_cast<int>(k), out.timestamp);
    state.T_world_object = ObjectPose(static_cast<int>(k), out.timestamp);
    const cv::Mat visible = out.labels == state.object_id;
    state.visible_pixels = cv::countNonZero(visible);
    if (state.visible_pixels > 0) state.bbox = cv::boundingRect(visible);
    out.objects.push_back(state);
  }
  return out;
}

int WriteSyntheticVdoSequence(const SyntheticRgbdScene& scene,
                              const std::string& root,
                              bool text_masks,
                              bool disparity) {
  const SyntheticRgbdSettings& s = scene.settings();
  VdoCalibration calibration;
  calibration.fx = s.fx;
  calibration.fy = s.fy;
  calibration.cx = s.cx;
  calibration.cy = s.cy;
  calibration.width = s.width;
  calibration.height = s.height;
  calibration.bf = 0.5 * s.fx;  // a 0.5 m stereo baseline
  calibration.encoding =
      disparity ? VdoDepthEncoding::kDisparity : VdoDepthEncoding::kDepth;
  calibration.depth_map_factor = disparity ? 256.0 : 1000.0;
  VdoSequenceWriter::Options options;
  options.text_masks = text_masks;
  VdoSequenceWriter writer(root, calibration, options);
  for (int k = 0; k < s.num_frames; ++k) {
    const SyntheticFrame f = scene.Render(k);
    std::vector<VdoObjectPose> objects;
    for (const SyntheticObjectState& state : f.objects) {
      if (state.visible_pixels == 0) continue;
      VdoObjectPose o;
      o.frame_id = k;
      o.object_id = state.object_id;
      o.bbox[0] = state.bbox.x;
      o.bbox[1] = state.bbox.y;
      o.bbox[2] = state.bbox.x + state.bbox.width - 1;
      o.bbox[3] = state.bbox.y + state.bbox.height - 1;
      o.T_camera_object = f.T_world_camera.inverse() * state.T_world_object;
      objects.push_back(o);
    }
    writer.WriteFrame(
        f.timestamp, f.bgr, f.depth_m, f.labels, f.T_world_camera, objects);
  }
  writer.Finish();
  return s.num_frames;
}

}  // namespace dynojepp
