#include "dynojepp/estimation/estimator.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <utility>

#include "Eigen/Geometry"
#include "ceres/covariance.h"
#include "ceres/jet.h"
#include "ceres/loss_function.h"
#include "dynojepp/estimation/keys.h"
#include "dynojepp/factors/global_pose_factor.h"
#include "dynojepp/factors/hybrid_motion_factor.h"
#include "dynojepp/factors/object_smoothing_factor.h"
#include "dynojepp/factors/odometry_factor.h"
#include "dynojepp/factors/pooled_huber_loss.h"
#include "dynojepp/factors/pose_prior_factor.h"
#include "dynojepp/factors/sqrt_information.h"
#include "dynojepp/factors/static_point_factor.h"
#include "dynojepp/geometry/se3_manifold.h"

namespace dynojepp {
namespace {

template <typename... Args>
std::string Str(Args&&... args) {
  std::ostringstream s;
  (s << ... << args);
  return s.str();
}

bool WithinBound(const Eigen::Vector3d& v) {
  return v.cwiseAbs().maxCoeff() <= Estimator::kMaxMeasurementValue;
}

constexpr const char* kBeyondBound = ": beyond the bound |value| <= 1e6";

bool IsFinitePose(const SE3d& T) {
  return T.translation().allFinite() && T.rotation().coeffs().allFinite() &&
         std::abs(T.rotation().norm() - 1.0) < 1e-6;
}

template <int N>
bool IsCovariance(const Eigen::Matrix<double, N, N>& c) {
  Eigen::Matrix<double, N, N> s;
  return SqrtInformation<N>(c, &s);
}

template <int N>
Eigen::Matrix<double, N, N> SqrtInfo(const Eigen::Matrix<double, N, N>& c) {
  Eigen::Matrix<double, N, N> s = Eigen::Matrix<double, N, N>::Identity();
  SqrtInformation<N>(c, &s);  // validated before use
  return s;
}

SE3d FromMatrix(const Eigen::Matrix4d& m) {
  Eigen::Quaterniond q(Eigen::Matrix3d(m.topLeftCorner<3, 3>()));
  q.normalize();
  return SE3d(q, m.topRightCorner<3, 1>());
}

}  // namespace

SE3d DefaultTBodyCamera() {
  // Columns: the camera's x (right), y (down) and z (forward) axes in the
  // body (x forward, y left, z up).
  Eigen::Matrix3d R;
  R << 0, 0, 1,  //
      -1, 0, 0,  //
      0, -1, 0;
  return SE3d(Eigen::Quaterniond(R), Eigen::Vector3d::Zero());
}

EstimatorOptions::EstimatorOptions() {
  // The object priors of ObjectPriors::kShared all keep the ego poses:
  // their ego information goes into one prior (Marginalizer::Options).
  marginalizer.merge_shared_blocks = true;
  // Their constants only shift the cost (README "Performance", session 20).
  marginalizer.merged_cost_constant = false;
  solver.linear_solver_type = ceres::SPARSE_SCHUR;
  solver.max_num_iterations = 10;
  solver.num_threads = 1;
  solver.logging_type = ceres::SILENT;
  solver.minimizer_progress_to_stdout = false;
}

Status Estimator::ValidateOptions(const EstimatorOptions& o) {
  if (o.window_size < 2) {
    return Status::Error(
        Str("options.window_size: ", o.window_size, " (must be >= 2)"));
  }
  if (!IsFinitePose(o.T_body_camera)) {
    return Status::Error(
        "options.T_body_camera: not a finite unit-quaternion pose");
  }
  if (!IsFinitePose(o.initial_pose)) {
    return Status::Error(
        "options.initial_pose: not a finite unit-quaternion pose");
  }
  if (!IsCovariance<6>(o.initial_pose_covariance)) {
    return Status::Error(
        "options.initial_pose_covariance: not symmetric positive definite");
  }
  if (!IsCovariance<6>(o.keyframe_motion_covariance)) {
    return Status::Error(
        "options.keyframe_motion_covariance: not symmetric positive definite");
  }
  if (!IsCovariance<6>(o.smoothing_covariance)) {
    return Status::Error(
        "options.smoothing_covariance: not symmetric positive definite");
  }
  if (!(o.huber_threshold > 0.0) || !std::isfinite(o.huber_threshold)) {
    return Status::Error("options.huber_threshold: must be finite and > 0");
  }
  if (o.max_anchor_tracks_per_object < -1) {
    return Status::Error(
        "options.max_anchor_tracks_per_object: must be >= -1 (-1: all)");
  }
  if (!std::isfinite(o.max_motion_init_rotation)) {
    return Status::Error(
        "options.max_motion_init_rotation: must be finite (<= 0: no gate)");
  }
  if (o.min_object_points < 1) {
    return Status::Error("options.min_object_points: must be >= 1");
  }
  if (o.alignment.min_points < 3 || o.alignment.max_iterations < 0 ||
      !(o.alignment.min_spread >= 0.0) ||
      !std::isfinite(o.alignment.min_spread) ||
      !(o.alignment.step_tolerance >= 0.0)) {
    return Status::Error(
        "options.alignment: min_points >= 3, max_iterations >= 0, finite "
        "min_spread >= 0 and step_tolerance >= 0 required");
  }
  {
    // EstimateObjectCentre validates its options before looking at points.
    const Result<ObjectCentreEstimate> probe = EstimateObjectCentre(
        {Eigen::Vector2d(0, 1)}, {Eigen::Vector2d(0, 0)}, o.object_centre);
    if (!probe.ok()) {
      return Status::Error("options.object_centre: " + probe.message());
    }
  }
  std::string why;
  if (!o.solver.IsValid(&why)) return Status::Error("options.solver: " + why);
  return Status::Ok();
}

Estimator::Estimator(const EstimatorOptions& options)
    : options_(options),
      options_status_(ValidateOptions(options)),
      marginalizer_(options.marginalizer) {}

Status Estimator::Validate(const FrameInput& in) const {
  if (!options_status_.ok()) return options_status_;
  if (!frames_.empty() && in.frame <= frames_.back()) {
    return Status::Error(Str(
        "frame: ", in.frame, " is not after the last frame ", frames_.back()));
  }
  if (!frames_.empty() && !in.odometry) {
    return Status::Error(
        Str("odometry: required for every frame after the first (frame ",
            in.frame,
            ")"));
  }
  if (in.odometry) {
    if (!IsFinitePose(in.odometry->T_prev_curr)) {
      return Status::Error(
          Str("odometry.T_prev_curr: not a finite unit-quaternion pose (frame ",
              in.frame,
              ")"));
    }
    if (!WithinBound(in.odometry->T_prev_curr.translation())) {
      return Status::Error(Str("odometry.T_prev_curr.translation",
                               kBeyondBound,
                               " m (frame ",
                               in.frame,
                               ")"));
    }
    if (!IsCovariance<6>(in.odometry->covariance)) {
      return Status::Error(
          Str("odometry.covariance: not symmetric positive definite (frame ",
              in.frame,
              ")"));
    }
  }
  if (in.global_pose) {
    const GlobalPoseMeasurement& g = *in.global_pose;
    if (!g.p_world.allFinite()) {
      return Status::Error(
          Str("global_pose.p_world: not finite (frame ", in.frame, ")"));
    }
    if (!WithinBound(g.p_world)) {
      return Status::Error(Str(
          "global_pose.p_world", kBeyondBound, " m (frame ", in.frame, ")"));
    }
    if (g.has_yaw && std::isfinite(g.yaw) &&
        std::abs(g.yaw) > kMaxMeasurementValue) {
      return Status::Error(
          Str("global_pose.yaw", kBeyondBound, " rad (frame ", in.frame, ")"));
    }
    if (!IsCovariance<3>(g.position_covariance)) {
      return Status::Error(
          Str("global_pose.position_covariance: not symmetric positive "
              "definite (frame ",
              in.frame,
              ")"));
    }
    if (g.has_yaw && (!std::isfinite(g.yaw) || !std::isfinite(g.yaw_sigma) ||
                      !(g.yaw_sigma > 0.0))) {
      return Status::Error(
          Str("global_pose.yaw: yaw and yaw_sigma must be finite, yaw_sigma > "
              "0 (frame ",
              in.frame,
              ")"));
    }
  }
  std::set<int64_t> tracks;
  for (size_t i = 0; i < in.points.size(); ++i) {
    const PointObservation& p = in.points[i];
    // The field name only when there is an error (365 points per frame).
    const auto field = [i]() { return Str("points[", i, "]"); };
    if (p.object_id < 0 && p.object_id != kStaticObject) {
      return Status::Error(Str(field(),
                               ".object_id: ",
                               p.object_id,
                               " is not an object id (objects are >= 0, static "
                               "points kStaticObject = -1)"));
    }
    if (!p.p_camera.allFinite()) {
      return Status::Error(
          Str(field(), ".p_camera: not finite (track ", p.track_id, ")"));
    }
    if (!WithinBound(p.p_camera)) {
      return Status::Error(Str(
          field(), ".p_camera", kBeyondBound, " m (track ", p.track_id, ")"));
    }
    if (!IsCovariance<3>(p.covariance)) {
      return Status::Error(
          Str(field(),
              ".covariance: not symmetric positive definite (track ",
              p.track_id,
              ")"));
    }
    if (!tracks.insert(p.track_id).second) {
      return Status::Error(Str(field(),
                               ".track_id: ",
                               p.track_id,
                               " appears twice in frame ",
                               in.frame));
    }
    auto it = track_object_.find(p.track_id);
    if (it != track_object_.end() && it->second != p.object_id) {
      return Status::Error(
          Str(field(),
              ".object_id: track ",
              p.track_id,
              " belonged to ",
              it->second == kStaticObject ? std::string("the static scene")
                                          : Str("object ", it->second),
              ", now ",
              p.object_id == kStaticObject ? std::string("static")
                                           : Str("object ", p.object_id)));
    }
  }
  return Status::Ok();
}

Status Estimator::AddFrame(const FrameInput& in, FrameSummary* summary) {
  Status status = AddMeasurements(in);
  if (!status.ok()) return status;
  FrameSummary local;
  FrameSummary& sum = summary ? *summary : local;
  sum = FrameSummary();
  sum.frame = in.frame;
  Solve(&sum);
  return FinishFrame(&sum);
}

Status Estimator::AddMeasurements(const FrameInput& in) {
  Status status = Validate(in);
  if (!status.ok()) return status;

  const int64_t k = in.frame;
  const bool first = frames_.empty();
  const int64_t prev = first ? -1 : frames_.back();
  const int64_t prev2 = frames_.size() >= 2 ? frames_[frames_.size() - 2] : -1;

  // Measurements in the body frame.
  const Eigen::Matrix3d R_bc =
      options_.T_body_camera.rotation().toRotationMatrix();
  auto to_body =
      [&](const PointObservation& p, Eigen::Vector3d* z, Eigen::Matrix3d* S) {
        *z = options_.T_body_camera * p.p_camera;
        const Eigen::Matrix3d cov = R_bc * p.covariance * R_bc.transpose();
        *S = SqrtInfo<3>(Eigen::Matrix3d(0.5 * (cov + cov.transpose())));
      };
  PoseAlignmentOptions alignment = options_.alignment;
  alignment.huber_threshold = options_.huber_threshold;

  // The robot pose: the odometry prediction, aligned to the static points
  // already in the window with the odometry as prior (pose_alignment.h).
  odometry_prediction_.reset();
  if (!first) odometry_prediction_ = poses_.at(prev) * in.odometry->T_prev_curr;
  SE3d X_init = first ? options_.initial_pose : *odometry_prediction_;
  if (!first && options_.align_new_pose) {
    std::vector<AlignmentPoint> known;
    for (const PointObservation& p : in.points) {
      if (p.object_id != kStaticObject) continue;
      const double* m = window_.Data(StaticPointKey(p.track_id));
      if (m == nullptr) continue;
      AlignmentPoint a;
      a.m_world = Eigen::Vector3d(m[0], m[1], m[2]);
      to_body(p, &a.z_body, &a.sqrt_info);
      known.push_back(a);
    }
    const PoseAlignment aligned = AlignPose(
        known, X_init, SqrtInfo<6>(in.odometry->covariance), alignment);
    X_init = aligned.T_world_body;
  }
  double buffer[7];
  X_init.ToArray(buffer);
  window_.AddBlock(
      PoseKey(k), Module::kEstimation, k, 7, buffer, SharedSE3Manifold());
  if (first) {
    window_.AddFactor(
        Module::kEstimation,
        PosePriorFactor::Create(options_.initial_pose,
                                SqrtInfo<6>(options_.initial_pose_covariance)),
        nullptr,
        std::vector<Key>{PoseKey(k)},
        k);
  } else {
    window_.AddFactor(
        Module::kEstimation,
        OdometryFactor::Create(in.odometry->T_prev_curr,
                               SqrtInfo<6>(in.odometry->covariance)),
        nullptr,
        std::vector<Key>{PoseKey(prev), PoseKey(k)},
        k);
  }
  if (in.global_pose) {
    const GlobalPoseMeasurement& g = *in.global_pose;
    const Eigen::Matrix3d S = SqrtInfo<3>(g.position_covariance);
    window_.AddFactor(Module::kEstimation,
                      g.has_yaw
                          ? GlobalPoseFactor::CreatePositionYaw(
                                g.p_world, S, g.yaw, g.yaw_sigma)
                          : GlobalPoseFactor::CreatePosition(g.p_world, S),
                      nullptr,
                      std::vector<Key>{PoseKey(k)},
                      k);
  }

  auto huber = [&]() { return new PooledHuberLoss(options_.huber_threshold); };

  std::map<int64_t, std::vector<size_t>> by_object;
  for (size_t i = 0; i < in.points.size(); ++i) {
    const PointObservation& p = in.points[i];
    if (p.object_id != kStaticObject) {
      by_object[p.object_id].push_back(i);
      continue;
    }
    Eigen::Vector3d z;
    Eigen::Matrix3d S;
    to_body(p, &z, &S);
    const Key key = StaticPointKey(p.track_id);
    if (!window_.Has(key)) {
      const Eigen::Vector3d m = X_init * z;
      window_.AddBlock(key, Module::kEstimation, k, 3, m.data());
    }
    window_.AddFactor(Module::kEstimation,
                      StaticPointFactor::Create(z, S),
                      huber(),
                      std::vector<Key>{PoseKey(k), key},
                      k);
    point_last_frame_[key] = k;
  }

  for (const auto& [object, indices] : by_object) {
    if (static_cast<int>(indices.size()) < options_.min_object_points) continue;
    std::vector<Eigen::Vector3d> z(indices.size());
    std::vector<Eigen::Matrix3d> S(indices.size());
    for (size_t n = 0; n < indices.size(); ++n)
      to_body(in.points[indices[n]], &z[n], &S[n]);

    ObjectState& o = objects_[object];
    const bool continuing =
        !first && o.last_frame == prev && window_.Has(MotionKey(object, prev));
    SE3d H_init;
    if (!continuing) {
      // A new keyframe: L_e at the centroid of the first observed points.
      Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
      for (const auto& zn : z) centroid += X_init * zn;
      centroid /= static_cast<double>(z.size());
      o.keyframe = k;
      o.L_e = SE3d(Eigen::Quaterniond::Identity(), centroid);
    } else {
      // Align the object's known points, or roll the last motion forward.
      Eigen::Matrix3Xd src(3, indices.size()), dst(3, indices.size());
      int n_known = 0;
      for (size_t n = 0; n < indices.size(); ++n) {
        const double* m = window_.Data(
            DynamicPointKey(in.points[indices[n]].track_id, o.keyframe));
        if (m == nullptr) continue;
        src.col(n_known) = o.L_e * Eigen::Vector3d(m[0], m[1], m[2]);
        dst.col(n_known) = X_init * z[n];
        ++n_known;
      }
      const SE3d H_prev = motions_.at({object, prev}).H;
      H_init = H_prev;
      auto it2 = motions_.find({object, prev2});
      if (prev2 >= 0 && it2 != motions_.end() &&
          it2->second.keyframe == o.keyframe) {
        H_init = H_prev * it2->second.H.inverse() * H_prev;
      }
      // The constant-velocity prediction: what an alignment may not turn
      // away from by more than max_motion_init_rotation.
      const SE3d H_rolled = H_init;
      const double gate = options_.max_motion_init_rotation;
      auto plausible = [&](const SE3d& H) {
        return gate <= 0.0 ||
               Eigen::AngleAxisd((H_rolled.inverse() * H).rotation()).angle() <=
                   gate;
      };
      if (n_known >= 3) {
        const Eigen::Matrix3Xd s = src.leftCols(n_known),
                               d = dst.leftCols(n_known);
        const Eigen::Vector3d spread =
            (s.colwise() - s.rowwise().mean()).jacobiSvd().singularValues();
        if (spread[1] > 1e-3) {
          const Eigen::Matrix4d T = Eigen::umeyama(s, d, false);
          if (T.allFinite()) {
            const SE3d H_umeyama = FromMatrix(T);
            if (plausible(H_umeyama)) H_init = H_umeyama;
          }
        }
      }
      if (options_.align_new_motions) {
        // Umeyama weighs every point alike; refine with the points'
        // information and the Huber loss of the hybrid motion factors:
        // X^{-1} H (L_e m) - z = G^{-1} (L_e m) - z with G = H^{-1} X.
        std::vector<AlignmentPoint> known;
        for (size_t n = 0; n < indices.size(); ++n) {
          const double* m = window_.Data(
              DynamicPointKey(in.points[indices[n]].track_id, o.keyframe));
          if (m == nullptr) continue;
          AlignmentPoint a;
          a.m_world = o.L_e * Eigen::Vector3d(m[0], m[1], m[2]);
          a.z_body = z[n];
          a.sqrt_info = S[n];
          known.push_back(a);
        }
        const PoseAlignment aligned = AlignPose(
            known, H_init.inverse() * X_init, Matrix6d::Zero(), alignment);
        const SE3d H_aligned = X_init * aligned.T_world_body.inverse();
        if (aligned.aligned && plausible(H_aligned)) H_init = H_aligned;
      }
    }
    H_init.ToArray(buffer);
    const Key motion = MotionKey(object, k);
    window_.AddBlock(
        motion, Module::kEstimation, k, 7, buffer, SharedSE3Manifold());
    // One chain per object: its motions (SchurLmSolve's chain
    // preconditioner; the smoothing factors couple each to its neighbours).
    window_.SetChain(motion, object);
    if (motions_
            .insert_or_assign({object, k},
                              MotionRecord{H_init, o.L_e, o.keyframe})
            .second) {
      // In order (frames are fed in increasing order: at the end).
      std::vector<int64_t>& seen = object_frames_[object];
      seen.insert(std::upper_bound(seen.begin(), seen.end(), k), k);
    }
    window_motion_objects_[k].push_back(object);
    if (!continuing) {
      window_.AddFactor(
          Module::kEstimation,
          PosePriorFactor::Create(
              SE3d(), SqrtInfo<6>(options_.keyframe_motion_covariance)),
          nullptr,
          std::vector<Key>{motion},
          k);
    } else if (prev2 >= 0 && window_.Has(MotionKey(object, prev2)) &&
               motions_.at({object, prev2}).keyframe == o.keyframe) {
      window_.AddFactor(
          Module::kEstimation,
          ObjectSmoothingFactor::Create(
              o.L_e, SqrtInfo<6>(options_.smoothing_covariance)),
          nullptr,
          std::vector<Key>{
              MotionKey(object, prev2), MotionKey(object, prev), motion},
          k);
    }
    for (size_t n = 0; n < indices.size(); ++n) {
      const Key key =
          DynamicPointKey(in.points[indices[n]].track_id, o.keyframe);
      if (!window_.Has(key)) {
        const Eigen::Vector3d m =
            o.L_e.inverse() * (H_init.inverse() * (X_init * z[n]));
        window_.AddBlock(key, Module::kEstimation, k, 3, m.data());
      }
      window_.AddFactor(Module::kEstimation,
                        HybridMotionFactor::Create(z[n], S[n], o.L_e),
                        huber(),
                        std::vector<Key>{PoseKey(k), motion, key},
                        k);
      point_last_frame_[key] = k;
    }
    o.last_frame = k;
  }
  for (const PointObservation& p : in.points)
    track_object_[p.track_id] = p.object_id;
  frames_.push_back(k);
  window_frames_.push_back(k);
  poses_[k] = X_init;
  return Status::Ok();
}

Status Estimator::FinishFrame(FrameSummary* summary) {
  return FinishFrame(summary, true);
}

Status Estimator::FinishFrame(FrameSummary* summary, bool marginalize) {
  FrameSummary local;
  FrameSummary& sum = summary ? *summary : local;
  if (!frames_.empty()) sum.frame = frames_.back();
  UpdateFromWindow();
  UpdateSurfaces();
  if (marginalize) return FinishMarginalization(&sum);
  sum.num_parameter_blocks = window_.problem().NumParameterBlocks();
  sum.num_residual_blocks = window_.problem().NumResidualBlocks();
  return Status::Ok();
}

Status Estimator::FinishMarginalization(FrameSummary* summary) {
  FrameSummary local;
  FrameSummary& sum = summary ? *summary : local;
  if (MarginalizationPending()) {
    Status m = MarginalizeOldest(&sum);
    if (!m.ok()) return m;
  }
  sum.num_parameter_blocks = window_.problem().NumParameterBlocks();
  sum.num_residual_blocks = window_.problem().NumResidualBlocks();
  return Status::Ok();
}

void Estimator::Solve(FrameSummary* sum) {
  ceres::Solver::Summary summary;
  ceres::Solve(options_.solver, &window_.problem(), &summary);
  sum->iterations = static_cast<int>(summary.iterations.size()) - 1;
  sum->initial_cost = summary.initial_cost;
  sum->final_cost = summary.final_cost;
  sum->solve_seconds = summary.total_time_in_seconds;
}

void Estimator::UpdateFromWindow() {
  for (int64_t f : window_frames_) {
    if (const double* d = window_.Data(PoseKey(f)))
      poses_[f] = SE3d::FromArray(d);
  }
  // The motions of the window's frames only (motions_ keeps every motion
  // ever estimated: a pass over it grew with the length of the run).
  for (const auto& [f, objects] : window_motion_objects_) {
    for (int64_t object : objects) {
      if (const double* d = window_.Data(MotionKey(object, f)))
        motions_.at({object, f}).H = SE3d::FromArray(d);
    }
  }
}

void Estimator::UpdateSurfaces() {
  for (const auto& [object, o] : objects_) {
    Surface& surface = surfaces_[object];
    if (surface.keyframe != o.keyframe) {
      surface = Surface();  // a new keyframe: a new embedded frame
      surface.keyframe = o.keyframe;
    }
  }
  const Eigen::Vector3d t_bc = options_.T_body_camera.translation();
  // The dynamic points only: the keys are ordered by symbol first, so they
  // are one run of the map, after the static points' (issue #8: most of the
  // map, walked node by node, for nothing).
  const Key first_dynamic{'m',
                          std::numeric_limits<int64_t>::min(),
                          std::numeric_limits<int64_t>::min()};
  for (auto it = point_last_frame_.lower_bound(first_dynamic);
       it != point_last_frame_.end() && it->first.symbol == 'm';
       ++it) {
    const Key& key = it->first;
    const int64_t last = it->second;
    const int64_t object = track_object_.at(key.i);
    const ObjectState& o = objects_.at(object);
    if (key.j != o.keyframe) continue;
    const double* d = window_.Data(key);
    auto motion = motions_.find({object, last});
    auto pose = poses_.find(last);
    if (d == nullptr || motion == motions_.end() || pose == poses_.end() ||
        motion->second.keyframe != o.keyframe) {
      continue;
    }
    SurfacePoint p;
    p.m_L = Eigen::Vector3d(d[0], d[1], d[2]);
    p.view_L =
        o.L_e.inverse() * (motion->second.H.inverse() * (pose->second * t_bc));
    if (p.m_L.allFinite() && p.view_L.allFinite())
      surfaces_[object].points[key.i] = p;
  }
}

Status Estimator::MarginalizeOldest(FrameSummary* sum) {
  const auto start = std::chrono::steady_clock::now();
  const int64_t f = window_frames_.front();
  std::vector<Key> marg = {PoseKey(f)};
  for (const Key& key : window_.KeysOfFrame(f)) {
    if (key.symbol == 'h') marg.push_back(key);
  }
  std::set<Key> marg_points;
  for (auto it = point_last_frame_.begin(); it != point_last_frame_.end();) {
    if (it->second <= f) {
      marg.push_back(it->first);
      marg_points.insert(it->first);
      it = point_last_frame_.erase(it);
    } else {
      ++it;
    }
  }
  // The point observations made in frame f (factors on X_f and a point).
  std::vector<std::pair<Key, ceres::ResidualBlockId>> observations;
  for (ceres::ResidualBlockId id : window_.FactorsOf(PoseKey(f))) {
    const FactorInfo* info = window_.Factor(id);
    if (info == nullptr) continue;
    for (const Key& key : info->keys) {
      if (key.symbol == 'l' || key.symbol == 'm')
        observations.push_back({key, id});
    }
  }
  const PointMarginalization policy = options_.point_marginalization;
  // Dynamic tracks kept in the Markov blanket (kMarginalizeTracks): the
  // anchors already in the prior, then, per object up to
  // max_anchor_tracks_per_object, the most recently observed (the likeliest
  // to live on), ties by key.
  std::set<Key> anchors;
  if (policy == PointMarginalization::kMarginalizeTracks) {
    const int cap = options_.max_anchor_tracks_per_object;
    std::map<int64_t, int> count;  // anchors per object
    for (const Key& key : anchors_) {
      if (window_.Has(key) && marg_points.count(key) == 0) {
        anchors.insert(key);
        ++count[track_object_.at(key.i)];
      }
    }
    std::vector<std::pair<int64_t, Key>> candidates;  // (-last frame, key)
    for (const auto& obs : observations) {
      const Key& key = obs.first;
      if (key.symbol != 'm' || marg_points.count(key) || anchors.count(key))
        continue;
      candidates.push_back({-point_last_frame_.at(key), key});
    }
    std::sort(candidates.begin(), candidates.end());
    for (const auto& c : candidates) {
      int& n = count[track_object_.at(c.second.i)];
      if (cap < 0 || n < cap) {
        anchors.insert(c.second);
        ++n;
      }
    }
  }
  if (policy == PointMarginalization::kMarginalizeTracks ||
      policy == PointMarginalization::kMarginalizeAllTracks) {
    for (const auto& obs : observations) {
      // Anchors stay (Markov blanket): they are what links the object's
      // motions across frames (estimator.h).
      if (anchors.count(obs.first)) continue;
      if (marg_points.insert(obs.first).second) {
        marg.push_back(obs.first);
        point_last_frame_.erase(obs.first);
      }
    }
  }
  int leaving = 0;  // static tracks marginalised with frame f
  for (const Key& key : marg_points)
    if (key.symbol == 'l') ++leaving;
  if (policy == PointMarginalization::kMarginalizeTracks &&
      options_.stagger_static_tracks) {
    sum->early_static_points =
        StaggerStaticTracks(leaving, &marg, &marg_points);
  }
  sum->marginalized_static_points = leaving + sum->early_static_points;
  if (options_.point_marginalization ==
      PointMarginalization::kDropObservations) {
    for (const auto& obs : observations) {
      if (marg_points.count(obs.first) == 0) window_.RemoveFactor(obs.second);
    }
  }
  Marginalizer::Report report;
  std::string error;
  std::vector<Marginalizer::Group> groups;
  Marginalizer::Common common;
  if (policy == PointMarginalization::kMarginalizeTracks &&
      options_.object_priors != ObjectPriors::kJoint &&
      ObjectGroups(marg, f, &groups, &common)) {
    std::vector<Marginalizer::Report> reports;
    if (!marginalizer_.MarginalizeGroups(
            groups,
            &window_,
            &reports,
            &error,
            options_.object_priors == ObjectPriors::kShared ? &common
                                                            : nullptr)) {
      return Status::Error("marginalisation of frame " + std::to_string(f) +
                           ": " + error);
    }
    for (const Marginalizer::Report& r : reports)
      report.prior_rank += r.prior_rank;
  } else if (!marginalizer_.Marginalize(marg, &window_, &report, &error)) {
    return Status::Error("marginalisation of frame " + std::to_string(f) +
                         ": " + error);
  }
  window_frames_.pop_front();
  window_motion_objects_.erase(window_motion_objects_.begin(),
                               window_motion_objects_.upper_bound(f));
  anchors_ = std::move(anchors);
  sum->marginalized = true;
  sum->prior_rank = report.prior_rank;
  sum->marginalize_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();
  return Status::Ok();
}

int Estimator::StaggerStaticTracks(int leaving,
                                   std::vector<Key>* marg,
                                   std::set<Key>* marg_points) {
  // The other static tracks by generation (the frame their variable was
  // made in), each in key order.
  std::map<int64_t, std::vector<Key>> generations;
  int live = leaving;
  for (const auto& [key, last] : point_last_frame_) {
    if (key.symbol != 'l' || marg_points->count(key)) continue;
    const BlockInfo* block = window_.Find(key);
    if (block == nullptr) continue;
    generations[block->frame].push_back(key);
    ++live;
  }
  const double mean =
      static_cast<double>(live) / static_cast<double>(window_frames_.size());
  const int target = static_cast<int>(std::lround(mean));
  int wanted = target - leaving;
  int early = 0;
  for (auto& [frame, keys] : generations) {
    if (wanted <= 0) break;
    if (static_cast<double>(keys.size()) <= 2.0 * mean) continue;
    // Down to the mean at most; the tracks seen least recently first (they
    // are the likeliest to have left the view), ties by key.
    const int n = std::min<int>(wanted, static_cast<int>(keys.size()) - target);
    std::stable_sort(keys.begin(), keys.end(), [&](const Key& a, const Key& b) {
      return point_last_frame_.at(a) < point_last_frame_.at(b);
    });
    for (int i = 0; i < n; ++i) {
      marg->push_back(keys[i]);
      marg_points->insert(keys[i]);
      point_last_frame_.erase(keys[i]);
    }
    wanted -= n;
    early += n;
  }
  return early;
}

bool Estimator::ObjectGroups(const std::vector<Key>& marg,
                             int64_t f,
                             std::vector<Marginalizer::Group>* out,
                             Marginalizer::Common* common) const {
  std::vector<Marginalizer::Group>& groups = *out;
  groups.clear();
  // The object of a block (-1: ego / static).
  auto object_of = [&](const Key& key) -> int64_t {
    if (key.symbol == 'h') return key.i;
    if (key.symbol == 'm') {
      auto it = track_object_.find(key.i);
      return it == track_object_.end() ? -1 : it->second;
    }
    return -1;
  };
  const Key X_f = PoseKey(f);
  if (window_frames_.size() < 2) return false;
  const Key X_next = PoseKey(window_frames_[1]);
  if (!window_.Has(X_next) || window_.IsConstant(X_next)) return false;
  std::map<int64_t, Marginalizer::Group> by_object;  // -1: ego
  for (const Key& key : marg) by_object[object_of(key)].keys.push_back(key);
  // In insertion order (never by address): the groups' factor lists below
  // keep this order.
  std::vector<ceres::ResidualBlockId> touching;
  for (ceres::ResidualBlockId id : window_.FactorsOfAny(marg)) {
    const FactorInfo* info = window_.Factor(id);
    if (info != nullptr && info->owner == Module::kEstimation &&
        !info->directed)
      touching.push_back(id);
  }
  for (ceres::ResidualBlockId id : touching) {
    int64_t object = -1;
    for (const Key& key : window_.Factor(id)->keys) {
      const int64_t o = object_of(key);
      if (o < 0) continue;
      // A factor over two objects (a dense prior made before): exact.
      if (object >= 0 && o != object) return false;
      object = o;
    }
    by_object[object].factors.push_back(id);
  }
  if (by_object.size() < 2) return false;  // no object: exact anyway
  if (options_.object_priors == ObjectPriors::kShared) {
    // The ego factors and static points: the common part, shared equally by
    // the object groups, each of which eliminates X_f.
    Marginalizer::Group& ego = by_object[-1];
    common->factors = ego.factors;
    common->keys.clear();
    for (const Key& key : ego.keys)
      if (key != X_f) common->keys.push_back(key);
    const double w = 1.0 / static_cast<double>(by_object.size() - 1);
    for (auto& [object, group] : by_object) {
      if (object < 0) continue;
      group.keys.push_back(X_f);
      group.common_weight = w;
      groups.push_back(std::move(group));
    }
    return true;
  }
  // kConditioned: X_f moves rigidly with X_next in the object groups:
  // X_f Exp(d_f) = X_next Exp(d) Z^{-1} with Z = X_f^{-1} X_next, i.e.
  // d_f = Ad_Z d.
  const SE3d Z = SE3d::FromArray(window_.Data(X_f)).inverse() *
                 SE3d::FromArray(window_.Data(X_next));
  Eigen::MatrixXd A(6, 6);
  {
    using Jet = ceres::Jet<double, 6>;
    Eigen::Matrix<Jet, 6, 1> d;
    for (int i = 0; i < 6; ++i) d[i] = Jet(0.0, i);
    const SE3<Jet> Zj = Z.cast<Jet>();
    const Eigen::Matrix<Jet, 6, 1> e =
        (Zj * SE3<Jet>::Exp(d) * Zj.inverse()).Log();
    for (int r = 0; r < 6; ++r) A.row(r) = e[r].v.transpose();
  }
  // The ego group first (X_f must be in it even if no factor is left).
  groups.push_back(by_object[-1]);
  for (auto& [object, group] : by_object) {
    if (object < 0) continue;
    group.substitutions.push_back({X_f, X_next, A});
    groups.push_back(std::move(group));
  }
  return true;
}

Result<SE3d> Estimator::Pose(int64_t frame) const {
  auto it = poses_.find(frame);
  if (it == poses_.end())
    return Status::Error(Str("frame ", frame, ": unknown"));
  return it->second;
}

Result<SE3d> Estimator::Motion(int64_t object, int64_t frame) const {
  if (objects_.count(object) == 0)
    return Status::Error(Str("object ", object, ": unknown"));
  auto it = motions_.find({object, frame});
  if (it == motions_.end()) {
    return Status::Error(
        Str("object ", object, ": no motion at frame ", frame));
  }
  return it->second.H;
}

Result<SE3d> Estimator::ObjectPose(int64_t object, int64_t frame) const {
  if (objects_.count(object) == 0)
    return Status::Error(Str("object ", object, ": unknown"));
  auto it = motions_.find({object, frame});
  if (it == motions_.end()) {
    return Status::Error(
        Str("object ", object, ": no motion at frame ", frame));
  }
  return it->second.H * it->second.L_e;
}

Result<SE3d> Estimator::FrameToFrameMotion(int64_t object,
                                           int64_t frame) const {
  Result<SE3d> L_k = ObjectPose(object, frame);
  if (!L_k.ok()) return L_k.status();
  auto it = std::lower_bound(frames_.begin(), frames_.end(), frame);
  if (it == frames_.begin()) {
    return Status::Error(Str("frame ", frame, ": no previous frame"));
  }
  Result<SE3d> L_prev = ObjectPose(object, *(it - 1));
  if (!L_prev.ok()) return L_prev.status();
  return *L_k * L_prev->inverse();
}

Result<Eigen::Vector3d> Estimator::StaticPoint(int64_t track) const {
  const double* d = window_.Data(StaticPointKey(track));
  if (d == nullptr)
    return Status::Error(
        Str("track ", track, ": no static point in the window"));
  return Eigen::Vector3d(d[0], d[1], d[2]);
}

Result<ObjectCentreInBody> Estimator::ObjectCentre(
    int64_t object, std::optional<double> radius) const {
  auto o = objects_.find(object);
  if (o == objects_.end())
    return Status::Error(Str("object ", object, ": unknown"));
  auto s = surfaces_.find(object);
  if (s == surfaces_.end() || s->second.keyframe != o->second.keyframe ||
      s->second.points.empty()) {
    return Status::Error(Str("object ",
                             object,
                             ": no points of its keyframe ",
                             o->second.keyframe,
                             " yet (they are stored at FinishFrame)"));
  }
  std::vector<Eigen::Vector2d> points, views;
  double z = 0.0;
  for (const auto& [track, p] : s->second.points) {
    points.push_back(p.m_L.head<2>());
    views.push_back(p.view_L.head<2>());
    z += p.m_L.z();
  }
  ObjectCentreOptions options = options_.object_centre;
  if (radius) options.radius = *radius;
  const Result<ObjectCentreEstimate> fit =
      EstimateObjectCentre(points, views, options);
  if (!fit.ok()) {
    return Status::Error(
        Str("object ", object, ": centre fit: ", fit.message()));
  }
  ObjectCentreInBody out;
  out.keyframe = o->second.keyframe;
  out.L_e = o->second.L_e;
  out.c_body = Eigen::Vector3d(
      fit->centre.x(), fit->centre.y(), z / static_cast<double>(points.size()));
  out.L_c = out.L_e * SE3d(Eigen::Quaterniond::Identity(), out.c_body);
  out.fit = *fit;
  return out;
}

Result<Eigen::Vector3d> Estimator::ObjectCentreInWorld(
    int64_t object, int64_t frame, std::optional<double> radius) const {
  const Result<ObjectCentreInBody> c = ObjectCentre(object, radius);
  if (!c.ok()) return c.status();
  auto it = motions_.find({object, frame});
  if (it == motions_.end()) {
    return Status::Error(
        Str("object ", object, ": no motion at frame ", frame));
  }
  if (it->second.keyframe != c->keyframe) {
    return Status::Error(Str("object ",
                             object,
                             ": frame ",
                             frame,
                             " belongs to keyframe ",
                             it->second.keyframe,
                             ", the centre to the current keyframe ",
                             c->keyframe));
  }
  return Eigen::Vector3d(it->second.H * c->L_c.translation());
}

Result<Matrix6d> Estimator::Covariance(const Key& key) const {
  const double* d = window_.Data(key);
  if (d == nullptr)
    return Status::Error(KeyToString(key) + ": not in the window");
  // The estimation problem alone, over the same storage, costs and losses
  // (not owned): the window may hold prediction and planning blocks that
  // only directed factors constrain, which would make the full problem
  // rank-deficient, and undirected cross-module factors must not count.
  ceres::Problem::Options problem_options;
  problem_options.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem estimation(problem_options);
  const ceres::Problem& full = window_.problem();
  std::set<const double*> added;
  for (ceres::ResidualBlockId id :
       window_.FactorsOfModule(Module::kEstimation)) {
    const FactorInfo* f = window_.Factor(id);
    if (f == nullptr || f->directed) continue;
    std::vector<double*> blocks;
    for (const Key& k : f->keys) {
      const BlockInfo* b = window_.Find(k);
      blocks.push_back(b->data);
      if (!added.insert(b->data).second) continue;
      estimation.AddParameterBlock(
          b->data, b->size, const_cast<ceres::Manifold*>(b->manifold));
      if (b->module != Module::kEstimation || window_.IsConstant(k))
        estimation.SetParameterBlockConstant(b->data);
    }
    estimation.AddResidualBlock(const_cast<ceres::CostFunction*>(
                                    full.GetCostFunctionForResidualBlock(id)),
                                const_cast<ceres::LossFunction*>(
                                    full.GetLossFunctionForResidualBlock(id)),
                                blocks);
  }
  if (added.count(d) == 0 || estimation.IsParameterBlockConstant(d)) {
    return Status::Error(KeyToString(key) +
                         ": no estimation factor constrains it");
  }
  ceres::Covariance::Options options;
  ceres::Covariance covariance(options);
  std::vector<std::pair<const double*, const double*>> pairs = {{d, d}};
  if (!covariance.Compute(pairs, &estimation)) {
    return Status::Error(KeyToString(key) +
                         ": covariance failed (rank-deficient estimation "
                         "problem)");
  }
  Eigen::Matrix<double, 6, 6, Eigen::RowMajor> c;
  covariance.GetCovarianceBlockInTangentSpace(d, d, c.data());
  return Matrix6d(c);
}

Result<Matrix6d> Estimator::PoseCovariance(int64_t frame) const {
  if (!window_.Has(PoseKey(frame))) {
    return Status::Error(Str("frame ", frame, ": not in the window"));
  }
  return Covariance(PoseKey(frame));
}

Result<Matrix6d> Estimator::MotionCovariance(int64_t object,
                                             int64_t frame) const {
  if (objects_.count(object) == 0)
    return Status::Error(Str("object ", object, ": unknown"));
  if (!window_.Has(MotionKey(object, frame))) {
    return Status::Error(
        Str("object ", object, ": no motion in the window at frame ", frame));
  }
  return Covariance(MotionKey(object, frame));
}

const std::vector<int64_t>& Estimator::Frames() const { return frames_; }

std::vector<int64_t> Estimator::WindowFrames() const {
  return std::vector<int64_t>(window_frames_.begin(), window_frames_.end());
}

std::vector<int64_t> Estimator::Objects() const {
  std::vector<int64_t> ids;
  for (const auto& kv : objects_) ids.push_back(kv.first);
  return ids;
}

const std::vector<int64_t>& Estimator::ObjectFrames(int64_t object) const {
  static const std::vector<int64_t> kNone;
  auto it = object_frames_.find(object);
  return it == object_frames_.end() ? kNone : it->second;
}

std::map<int64_t, SE3d> Estimator::FrameToFrameMotions(int64_t object) const {
  std::map<int64_t, SE3d> out;
  for (int64_t f : ObjectFrames(object)) {
    Result<SE3d> h = FrameToFrameMotion(object, f);
    if (h.ok()) out[f] = *h;
  }
  return out;
}

std::map<int64_t, SE3d> Estimator::Trajectory() const { return poses_; }

}  // namespace dynojepp
