// The DynoJEPP estimation module (paper Sec. V-B): fixed-lag Dynamic SLAM in
// DynoSAM's Hybrid formulation, over a graph/window.h Window that prediction
// and planning can share.
//
// Per frame the caller feeds odometry, 3D point observations (track id,
// object id or kStaticObject, the point in the camera frame, its covariance)
// and optionally a global pose. The estimator
//  * creates the variables: X_k; for a new object (or one that reappears
//    after a gap) a keyframe e with embedded frame L_e = (I, mean of the first
//    observed points in the world) and motion H_e = I held by a tight prior;
//    H_k per observed object and frame; m^W per static track; m^L per dynamic
//    track and object keyframe;
//  * initialises them: X_k = X_{k-1} Z aligned to the static points already
//    in the window (EstimatorOptions::align_new_pose);
//    m^W = X_k z; H_k by aligning the object's known points (Umeyama, >= 3
//    points, refined: align_new_motions) or else by rolling the previous
//    frame-to-frame motion forward;
//    m^L = L_e^{-1} H_k^{-1} X_k z;
//  * adds the factors (factors/*: static point and hybrid motion with a
//    Huber loss, odometry, object smoothing (Eq. 7) over consecutive motions,
//    global pose, priors), solves, and marginalises the oldest frame when the
//    window holds more than `window_size` frames. Points and motions that no
//    remaining frame observes leave with it.
//
// Frames: X_k is T_world_body (body x forward, z up). Measurements are in the
// camera frame and mapped into the body with options.T_body_camera (the
// default is the RGB-D optical frame, z forward, x right, y down, at the body
// origin); their covariances are rotated with it. Errors (unknown ids, NaN,
// frames out of order, ...) are returned as a Status naming the field, and the
// estimator is left unchanged.
#ifndef DYNOJEPP_ESTIMATION_ESTIMATOR_H_
#define DYNOJEPP_ESTIMATION_ESTIMATOR_H_

#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "ceres/solver.h"
#include "dynojepp/estimation/object_centre.h"
#include "dynojepp/estimation/pose_alignment.h"
#include "dynojepp/estimation/status.h"
#include "dynojepp/geometry/se3.h"
#include "dynojepp/graph/marginalizer.h"
#include "dynojepp/graph/window.h"

namespace dynojepp {

constexpr int64_t kStaticObject = -1;

struct PointObservation {
  int64_t track_id = 0;
  int64_t object_id = kStaticObject;  // >= 0 for a dynamic object
  Eigen::Vector3d p_camera = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance = 0.01 * Eigen::Matrix3d::Identity();  // camera
};

struct OdometryMeasurement {
  SE3d T_prev_curr;  // body motion from the previous frame to this one
  // Covariance of the right-perturbation tangent [rho; phi] of T_prev_curr.
  Matrix6d covariance = (Vector6d() << 1e-4, 1e-4, 1e-4, 1e-5, 1e-5, 1e-5)
                            .finished()
                            .asDiagonal();
};

struct GlobalPoseMeasurement {
  Eigen::Vector3d p_world = Eigen::Vector3d::Zero();
  Eigen::Matrix3d position_covariance = Eigen::Matrix3d::Identity();
  bool has_yaw = false;
  double yaw = 0.0;  // heading of the body x axis, rad
  double yaw_sigma = 0.1;
};

struct FrameInput {
  int64_t frame = 0;  // strictly increasing
  // Required for every frame after the first (ignored on the first).
  std::optional<OdometryMeasurement> odometry;
  std::vector<PointObservation> points;
  std::optional<GlobalPoseMeasurement> global_pose;
};

// What happens to a point that the marginalised frame observed and a later
// frame in the window still observes.
enum class PointMarginalization {
  // The exact Markov blanket: such points are kept and enter the prior, which
  // becomes dense in them (exact, but slow with many tracked points).
  kMarkovBlanket,
  // The default. Static tracks are marginalised too, with all their
  // observations in the window (as VINS-Mono does with the features anchored
  // in the oldest frame): their information stays (linearised) in a prior
  // over poses and motions, but a static track seen again later becomes a
  // new, unlinked variable (the robot poses stay linked by odometry). Up to
  // EstimatorOptions::max_anchor_tracks_per_object dynamic tracks per object
  // ("anchors") are kept in the Markov blanket as in kMarkovBlanket, the
  // others are marginalised like static tracks: an object's points are the
  // only strong link between its motions H_k at consecutive frames, and the
  // anchors keep that link across the restart of the other tracks. The prior
  // is dense only in the anchors.
  kMarginalizeTracks,
  // Their observations in the marginalised frame are dropped first, so they
  // never enter the prior (discards information; object estimates drift).
  kDropObservations,
  // NOT for dynamic scenes; kept to measure what kMarginalizeTracks avoids.
  // Every track, static or dynamic, is marginalised with all its window
  // observations. An object's tracks then all restart together every
  // window_size + 1 frames, and the new points fix the object's motions only
  // up to a 6-DoF re-anchoring that nothing but the (weak) smoothing factors
  // holds: the object estimate random-walks (measured: a head-on object's
  // position off by metres ~25 frames after its first observation).
  kMarginalizeAllTracks,
};

// How kMarginalizeTracks lays out the marginalisation prior when the oldest
// frame f leaves. Every object's factors touch the ego pose X_f, so the
// exact prior (kJoint) is one dense block over the ego poses and every
// object's kept motions and anchor tracks: the linear system Ceres solves
// then couples all objects and its cost grows superlinearly in their number.
// The other two keep one prior per object plus one for the ego poses and
// static tracks, so the objects are coupled only through the kept poses
// (graph/marginalizer.h, MarginalizeGroups; README "Performance").
enum class ObjectPriors {
  kJoint,
  // The default. The ego factors of the blanket (odometry, static points,
  // global pose, the ego prior), with the static tracks eliminated, are
  // shared in equal parts by the object groups; each object group
  // eliminates X_f from its own factors and its share, its prior is over the
  // kept poses and the object's blocks. Exact with one object; with more,
  // conservative: the sum of the priors is never more informative than
  // kJoint's (the Schur complement is concave in the information).
  kShared,
  // The object factors' dependence on X_f is carried over to X_f+1 as if
  // X_f moved rigidly with it (conditioned on it); the ego prior is the
  // exact marginal of the ego factors. Sharper than kShared but
  // overconfident (measured: marginal covariances up to 3 % below the
  // batch's in test/estimation/marginalization_policy_test.cc).
  kConditioned,
};

// The RGB-D optical frame (z forward, x right, y down) at the origin of a body
// with x forward, z up.
SE3d DefaultTBodyCamera();

struct EstimatorOptions {
  // Frames kept (>= 2). DynoSAM uses 25; 10 is the default because, on the
  // benchmark scene, 25 gained ~5% ME_r and no ATE for ~10x the time
  // (README, "Estimation").
  int window_size = 10;
  SE3d T_body_camera = DefaultTBodyCamera();
  // Prior on X_0 (tangent covariance) and where it sits when the first frame
  // has no global pose.
  SE3d initial_pose;
  Matrix6d initial_pose_covariance = 1e-8 * Matrix6d::Identity();
  // Prior holding the keyframe motion H_e = I.
  Matrix6d keyframe_motion_covariance = 1e-8 * Matrix6d::Identity();
  // Object smoothing (Eq. 7): tangent covariance of the change of body-frame
  // velocity between consecutive frames.
  Matrix6d smoothing_covariance =
      (Vector6d() << 0.01, 0.01, 0.01, 0.001, 0.001, 0.001)
          .finished()
          .asDiagonal();
  // Huber threshold on whitened point residuals (ceres::HuberLoss(a)).
  double huber_threshold = 2.0;
  // New-frame initialisation (issue #8, README "Performance").
  // align_new_pose: X_k is the odometry prediction aligned to the static
  // points already in the window (AlignPose, pose_alignment.h: their current
  // estimates against this frame's measurements, with the Huber loss above
  // and the odometry as prior); false: X_k = X_{k-1} Z.
  // align_new_motions: each object's H_k (Umeyama on the object's known
  // points, from X_k) is refined by AlignPose with the points' information
  // and the Huber loss (Umeyama weighs every point alike); false: Umeyama.
  // New points are placed from the result. Either falls back to the
  // unaligned value when it does not apply (too few points, degenerate
  // spread).
  bool align_new_pose = true;
  bool align_new_motions = true;
  // Its settings (huber_threshold is taken from the option above).
  PoseAlignmentOptions alignment;
  // A new motion H_k of a tracked object starts from the constant-velocity
  // prediction H_{k-1} H_{k-2}^{-1} H_{k-1} (H_{k-1} at the second frame of
  // a keyframe), replaced by the alignment of the object's known points
  // (Umeyama, then the refinement above) only if that turns at most this
  // (rad) away from the prediction. With the few noisy points of a small or
  // distant object (3-6), Umeyama fits the noise with a motion turned by
  // 40-165 deg often enough, and the solve then keeps that local minimum
  // (no smoothing factor holds the first two motions of a keyframe): the
  // object's estimate flips and its motion error (ME_r) jumps (README
  // "Experiments", the bullet on the object-rotation failure mode). 0.5 rad
  // in one frame is far beyond the change of turn rate of the objects
  // planned around; the solve itself is not bounded. <= 0: no gate.
  double max_motion_init_rotation = 0.5;
  // An object needs this many points in a frame to get a motion there (fewer
  // are ignored for that frame): H_k has 6 degrees of freedom.
  int min_object_points = 3;
  PointMarginalization point_marginalization =
      PointMarginalization::kMarginalizeTracks;
  // kMarginalizeTracks: dynamic tracks per object kept in the Markov blanket
  // (-1: all, exact for the objects).
  int max_anchor_tracks_per_object = -1;
  // kMarginalizeTracks: how the prior is split across objects
  // (ObjectPriors above; the default keeps the cost of a solve linear in
  // the number of objects).
  ObjectPriors object_priors = ObjectPriors::kShared;
  // kMarginalizeTracks: spread the static tracks' restarts over the frames
  // (issue #8, README "Performance"). A static track is marginalised when
  // the frame it started in leaves and restarts at its next observation, so
  // tracks that started together leave together again window_size + 1
  // frames later: after the first frame (which starts every visible track)
  // the marginalisation eliminates almost nothing for window_size frames
  // and then a whole generation at once (~300 points with ~6000 factors on
  // the reference scene: the step's slowest part). With this on, when the
  // frame leaving has fewer static tracks than the window's mean per frame
  // (the live static tracks over the frames in the window), tracks of the
  // oldest generation holding more than twice that mean are marginalised
  // with it, early, up to the mean: they restart one frame later, so the
  // generations even out within one window length and then stay even. A
  // track marginalised early keeps all its observations' information (in
  // the prior, linearised like every other marginalised track); what it
  // loses, once, is the link between its two segments, which every track
  // loses at each restart anyway. false: the generations as they come.
  bool stagger_static_tracks = true;
  Marginalizer::Options marginalizer;
  // The object-centre fit (ObjectCentre below); its radius is the default
  // when a query gives none (unset: the radius is fitted too, bounded).
  ObjectCentreOptions object_centre;
  // Solver settings used at each frame (the defaults are set by the
  // constructor: SPARSE_SCHUR, 10 iterations, silent, one thread).
  ceres::Solver::Options solver;

  EstimatorOptions();
};

struct FrameSummary {
  int64_t frame = 0;
  int iterations = 0;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  double solve_seconds = 0.0;
  double marginalize_seconds = 0.0;
  bool marginalized = false;
  int num_parameter_blocks = 0;
  int num_residual_blocks = 0;
  int prior_rank = 0;
  // Static point variables eliminated by this frame's marginalisation, and
  // of those the tracks marginalised early (stagger_static_tracks).
  int marginalized_static_points = 0;
  int early_static_points = 0;
};

// The centre of an object in its current keyframe (Estimator::ObjectCentre).
struct ObjectCentreInBody {
  int64_t keyframe = -1;  // frame e of the keyframe
  SE3d L_e;               // that keyframe's embedded frame
  // The centre in L_e coordinates: the ground-plane (x, y) circle fit, z the
  // mean height of the points.
  Eigen::Vector3d c_body = Eigen::Vector3d::Zero();
  // L_e moved to the centre, L_c = L_e (I, c_body) = (I, t(L_e) + c_body):
  // the object frame at its centre at the keyframe; H_k L_c is the
  // centre-anchored object pose at frame k (H_k as for L_e).
  SE3d L_c;
  ObjectCentreEstimate fit;  // model, number of points, RMS, ...
};

class Estimator {
 public:
  explicit Estimator(const EstimatorOptions& options = EstimatorOptions());
  Estimator(const Estimator&) = delete;
  Estimator& operator=(const Estimator&) = delete;

  static Status ValidateOptions(const EstimatorOptions& options);

  // Largest magnitude AddFrame/AddMeasurements accept in a measured value
  // (point coordinates, odometry and global-pose translations, m; yaw, rad).
  // A larger finite value (a point at 1e300 m) is rejected with the field
  // named: it would overflow the cost to inf.
  static constexpr double kMaxMeasurementValue = 1e6;

  // Adds a frame, solves and slides the window. On error nothing changes.
  // Equivalent to AddMeasurements, a solve of the window with
  // options().solver, then FinishFrame.
  Status AddFrame(const FrameInput& input, FrameSummary* summary = nullptr);

  // The two halves of AddFrame for a caller that solves the shared window
  // itself (the joint DynoJEPP step, pipeline/dynojepp_system.h):
  // AddMeasurements creates and initialises the frame's variables and
  // factors (on error nothing changes); FinishFrame reads the solved
  // estimates back and marginalises the oldest frame if the window is full.
  // Remove the other modules' factors before FinishFrame: only estimation
  // factors may enter the prior (the marginaliser drops any other factor
  // touching a marginalised block).
  Status AddMeasurements(const FrameInput& input);
  Status FinishFrame(FrameSummary* summary = nullptr);
  // FinishFrame in two parts, for a caller that acts on the estimates before
  // the marginalisation: FinishFrame(summary, false) reads the estimates
  // back only, and FinishMarginalization marginalises the oldest frame if
  // the window holds more than window_size frames (a no-op otherwise: call
  // it before the next AddMeasurements). The two in a row are FinishFrame.
  Status FinishFrame(FrameSummary* summary, bool marginalize);
  Status FinishMarginalization(FrameSummary* summary = nullptr);
  bool MarginalizationPending() const {
    return static_cast<int>(window_frames_.size()) > options_.window_size;
  }

  // ---- Queries (latest estimates; frames that left the window keep the
  // estimate they had when they were marginalised) ----------------------------
  Result<SE3d> Pose(int64_t frame) const;  // X_k = T_world_body
  // The newest frame's odometry prediction X_{k-1} Z_k, as AddMeasurements
  // computed it before any alignment (align_new_pose); nullopt for the first
  // frame.
  const std::optional<SE3d>& OdometryPrediction() const {
    return odometry_prediction_;
  }
  // H_k = ^W_e H_k, relative to the object's keyframe at that frame.
  Result<SE3d> Motion(int64_t object, int64_t frame) const;
  // L_k = H_k L_e.
  Result<SE3d> ObjectPose(int64_t object, int64_t frame) const;
  // ^W_{k-1}H_k = L_k L_{k-1}^{-1} (= H_k H_{k-1}^{-1} within a keyframe),
  // k-1 the previous frame fed; the object must be seen in both.
  Result<SE3d> FrameToFrameMotion(int64_t object, int64_t frame) const;
  Result<Eigen::Vector3d> StaticPoint(int64_t track) const;  // in the window

  // ---- Object centre (a derived quantity: no factor uses it) ----------
  // L_e sits at the centroid of the first observed points, i.e. on the near
  // side of the object, about a radius short of its centre. The centre is
  // fitted (object_centre.h, EstimateObjectCentre) to every point of the
  // object's current keyframe: the m^L (which are fixed in L_e) as estimated
  // at the last FinishFrame, kept after the point leaves the window, so the
  // surface grows as the object turns, seen from the camera position (in
  // L_e) of the point's last observation. The stored points are refreshed
  // at every FinishFrame and cleared when the object starts a new keyframe;
  // the fit runs on each query. `radius`: the object's known radius
  // (default options().object_centre.radius; none: fitted).
  // Errors: unknown object, no points of its current keyframe yet (between
  // the AddMeasurements that starts a keyframe and its FinishFrame), a
  // failed fit.
  Result<ObjectCentreInBody> ObjectCentre(
      int64_t object, std::optional<double> radius = std::nullopt) const;
  // The centre in the world at `frame`: H_frame L_e c_body. The frame's
  // motion must belong to the current keyframe.
  Result<Eigen::Vector3d> ObjectCentreInWorld(
      int64_t object,
      int64_t frame,
      std::optional<double> radius = std::nullopt) const;

  // Marginal covariances (right-perturbation tangent), frames in the window,
  // of the estimation problem alone: computed over the estimation factors
  // (and the marginalisation prior) with every block of another module held
  // constant, so prediction/planning blocks and directed factors sharing the
  // window change nothing (they carry no information about the estimate).
  Result<Matrix6d> PoseCovariance(int64_t frame) const;
  Result<Matrix6d> MotionCovariance(int64_t object, int64_t frame) const;

  const std::vector<int64_t>& Frames() const;  // every frame fed
  std::vector<int64_t> WindowFrames() const;  // frames in the window
  std::vector<int64_t> Objects() const;       // every object id seen
  // The frames with a motion estimate of `object`, in order (empty if
  // unknown): a reference to the object's own list, kept as the motions are
  // made, so a caller that reads the last few (DynoJeppSystem, every step)
  // does not copy or walk the whole track.
  const std::vector<int64_t>& ObjectFrames(int64_t object) const;
  // Frame -> ^W_{k-1}H_k of one object (frames with a previous-frame motion).
  std::map<int64_t, SE3d> FrameToFrameMotions(int64_t object) const;
  std::map<int64_t, SE3d> Trajectory() const;

  const EstimatorOptions& options() const { return options_; }
  // The shared window: prediction and planning add their blocks here.
  Window& window() { return window_; }
  const Window& window() const { return window_; }

 private:
  struct ObjectState {
    int64_t keyframe = -1;    // frame e of the current keyframe
    SE3d L_e;                 // embedded frame of the current keyframe
    int64_t last_frame = -1;  // last frame with a motion
  };
  struct MotionRecord {
    SE3d H;
    SE3d L_e;
    int64_t keyframe = -1;
  };

  Status Validate(const FrameInput& input) const;
  void Solve(FrameSummary* summary);
  // Copies the window's solved pose and motion blocks into the query state.
  void UpdateFromWindow();
  Status MarginalizeOldest(FrameSummary* summary);
  // stagger_static_tracks: adds the static tracks to marginalise early to
  // `marg` and `marg_points` (which hold the oldest frame's, `leaving` of
  // them static tracks); returns how many.
  int StaggerStaticTracks(int leaving,
                          std::vector<Key>* marg,
                          std::set<Key>* marg_points);
  // Copies the window's dynamic points of every object's current keyframe
  // (and where they were last seen from) into surfaces_.
  void UpdateSurfaces();
  // object_priors: the groups (and common part) of marginalising `marg`
  // (frame f); false when they do not apply (then one exact prior).
  bool ObjectGroups(const std::vector<Key>& marg,
                    int64_t f,
                    std::vector<Marginalizer::Group>* groups,
                    Marginalizer::Common* common) const;
  Result<Matrix6d> Covariance(const Key& key) const;

  EstimatorOptions options_;
  Status options_status_;
  Window window_;
  Marginalizer marginalizer_;
  std::deque<int64_t> window_frames_;
  std::vector<int64_t> frames_;
  std::map<int64_t, int64_t> track_object_;  // track -> object (or static)
  std::map<int64_t, ObjectState> objects_;
  // Last frame observing each point variable still in the window.
  std::map<Key, int64_t> point_last_frame_;
  // Dynamic tracks kept in the Markov blanket (kMarginalizeTracks).
  std::set<Key> anchors_;
  std::map<int64_t, SE3d> poses_;
  std::optional<SE3d> odometry_prediction_;  // of the newest frame
  std::map<std::pair<int64_t, int64_t>, MotionRecord> motions_;
  // Per object, the frames of its motions_ in order (ObjectFrames).
  std::map<int64_t, std::vector<int64_t>> object_frames_;
  // The objects with a motion block of each window frame (UpdateFromWindow).
  std::map<int64_t, std::vector<int64_t>> window_motion_objects_;
  // Per object, the points of its current keyframe in L_e (ObjectCentre).
  struct SurfacePoint {
    Eigen::Vector3d m_L;
    Eigen::Vector3d view_L;  // camera position in L_e at the last sighting
  };
  struct Surface {
    int64_t keyframe = -1;
    std::map<int64_t, SurfacePoint> points;  // by track
  };
  std::map<int64_t, Surface> surfaces_;
};

}  // namespace dynojepp

#endif  // DYNOJEPP_ESTIMATION_ESTIMATOR_H_
