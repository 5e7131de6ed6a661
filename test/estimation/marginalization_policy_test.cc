// The point-marginalisation policies against exact references: a long run
// with objects passing head-on and turning (object estimates must not drift),
// SE(3) marginal covariances against the full batch, and covariance queries
// with prediction/planning blocks in the window.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <map>
#include <memory>
#include <vector>

#include "Eigen/Eigenvalues"
#include "ceres/autodiff_cost_function.h"
#include "ceres/covariance.h"
#include "dynojepp/estimation/estimator.h"
#include "dynojepp/estimation/keys.h"
#include "dynojepp/eval/metrics.h"
#include "dynojepp/eval/synthetic_scene.h"
#include "dynojepp/graph/directed_solver.h"
#include "dynojepp/graph/flow_policy.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

// Online object-tracking error: after each frame, for every object with a
// motion in it, the distance between the estimated position of the object's
// embedded-frame origin, t(H_k L_e), and where the true motion since the
// keyframe e moved that (estimated) origin, t(L^gt_k (L^gt_e)^{-1} L_e).
// This is the object pose error without the constant offset between L_e (the
// centroid of the first observed points) and the true centre.
struct TrackingError {
  double max = 0.0;
  double rms = 0.0;
  int samples = 0;
  // The same in the robot's body frame (the estimate X_k^{-1} t(L_k) against
  // the truth, the anchor mapped into the true world with X^gt_e X_e^{-1}):
  // the object estimate without the robot's own pose error.
  double max_relative = 0.0;
  double max_centre = 0.0;  // |t(L_k) - t(L^gt_k)|, offset included
  double ate = 0.0;
  std::map<int64_t, int> frames_per_object;
};

TrackingError RunAndTrack(const SyntheticScene& scene,
                          const EstimatorOptions& options) {
  Estimator est(options);
  TrackingError out;
  double sum_sq = 0.0;
  std::vector<int64_t> fed;
  for (const FrameInput& in : scene.frames) {
    const Status s = est.AddFrame(in);
    EXPECT_TRUE(s.ok()) << s.message();
    fed.push_back(in.frame);
    const int64_t k = in.frame;
    for (int64_t object : est.Objects()) {
      const Result<SE3d> L_k = est.ObjectPose(object, k);
      if (!L_k.ok()) continue;
      // The keyframe: first frame of the run of consecutive frames with a
      // motion that ends here.
      size_t i = fed.size() - 1;
      while (i > 0 && est.Motion(object, fed[i - 1]).ok()) --i;
      const int64_t e = fed[i];
      const SE3d L_e = *est.ObjectPose(object, e);  // H_e = I (tight prior)
      const auto& gt = scene.gt_object_poses.at(object);
      const SE3d W_gt = gt.at(k) * gt.at(e).inverse();  // true motion e -> k
      const SE3d expected = W_gt * L_e;
      const double err = (L_k->translation() - expected.translation()).norm();
      out.max = std::max(out.max, err);
      sum_sq += err * err;
      ++out.samples;
      ++out.frames_per_object[object];
      const SE3d X_k = *est.Pose(k), X_e = *est.Pose(e);
      const Eigen::Vector3d rel_est = X_k.inverse() * L_k->translation();
      const Eigen::Vector3d rel_gt =
          scene.gt_poses.at(k).inverse() *
          (W_gt * (scene.gt_poses.at(e) * (X_e.inverse() * L_e.translation())));
      out.max_relative = std::max(out.max_relative, (rel_est - rel_gt).norm());
      out.max_centre = std::max(
          out.max_centre, (L_k->translation() - gt.at(k).translation()).norm());
    }
  }
  out.rms = std::sqrt(sum_sq / std::max(1, out.samples));
  out.ate = AbsoluteTrajectoryError(est.Trajectory(), scene.gt_poses);
  return out;
}

// A 160-frame run: object 0 ahead at constant velocity (in view throughout),
// object 1 turning on a circle (leaves and re-enters the view: new
// keyframes), object 2 head-on, first measured at frame ~44 and passing the
// robot at frame ~100. The old all-tracks policy (kMarginalizeAllTracks)
// loses the link between an object's motions every window_size + 1 frames
// and drifts; the default must stay at the exact blanket's accuracy.
//
// The bound, from the noise: an object's position relative to the camera
// comes from ~30 points with sigma = 5 cm per axis, i.e. sigma/sqrt(30) =
// 9 mm per axis (16 mm in 3D) per frame; the world position adds the robot
// pose error (ATE ~3-4 cm here) and its heading error times the range (an
// odometry heading random walk of 0.002 rad/frame over the ~20 frames that
// the window and the points do not fix: ~0.01 rad x <= 10 m = ~0.1 m at the
// far end of the range). 0.25 m is ~2x that sum; the drift this test guards
// against is metres.
TEST(MarginalizationPolicy, HeadOnAndTurningObjectsDoNotDrift) {
  SyntheticSceneOptions so;
  so.frames = 160;
  so.static_points = 150;
  so.seed = 5;
  so.objects = HeadOnSceneObjects();
  const SyntheticScene scene = MakeSyntheticScene(so);

  EstimatorOptions options;  // the defaults: kMarginalizeTracks, window 10
  const TrackingError def = RunAndTrack(scene, options);
  options.point_marginalization = PointMarginalization::kMarkovBlanket;
  const TrackingError exact = RunAndTrack(scene, options);
  options.point_marginalization = PointMarginalization::kMarginalizeAllTracks;
  const TrackingError all = RunAndTrack(scene, options);
  options.point_marginalization = PointMarginalization::kDropObservations;
  const TrackingError drop = RunAndTrack(scene, options);

  auto print = [](const char* name, const TrackingError& t) {
    std::cout << name << ": tracking max " << t.max << " rms " << t.rms
              << " (samples " << t.samples << "), body-frame max "
              << t.max_relative << ", centre max " << t.max_centre << ", ATE "
              << t.ate << "\n";
  };
  print("default (kMarginalizeTracks)", def);
  print("kMarkovBlanket", exact);
  print("kMarginalizeAllTracks", all);
  print("kDropObservations", drop);

  // Every object is tracked for a good part of the run.
  ASSERT_EQ(def.frames_per_object.size(), 3u);
  for (const auto& [object, n] : def.frames_per_object)
    EXPECT_GE(n, 40) << "object " << object;
  EXPECT_EQ(def.samples, exact.samples);

  EXPECT_LT(def.max, 0.25);
  EXPECT_LT(exact.max, 0.25);
  // Relative to the robot: the point-noise term alone (16 mm, 1 sigma) x 6.
  EXPECT_LT(def.max_relative, 0.1);
  // Relative to the robot the default is as good as the exact blanket ...
  EXPECT_LT(def.max_relative, 1.25 * exact.max_relative + 0.01);
  // ... in the world it carries the robot's larger pose error (static tracks
  // restart, see FixedLagVsBatch600Points).
  EXPECT_LT(def.max, 2.5 * exact.max);
  // The old all-tracks policy random-walks (slowly) and dropping the
  // observations drifts by metres: the test sees drift.
  EXPECT_LT(def.max, all.max);
  EXPECT_GT(drop.max, 1.0);
}

// Sum of |A - B| relative to |B| (Frobenius).
double RelativeError(const Matrix6d& a, const Matrix6d& b) {
  return (a - b).norm() / b.norm();
}

struct CovarianceComparison {
  double max_rel_error = 0.0;      // over poses and motions in the window
  double min_eig_of_excess = 0.0;  // min eigenvalue of C_lag - C_batch,
                                   // relative to |C_batch|
  int compared = 0;
};

CovarianceComparison CompareCovariances(const SyntheticScene& scene,
                                        int frames,
                                        PointMarginalization policy) {
  EstimatorOptions lag_options;
  lag_options.window_size = 8;
  lag_options.point_marginalization = policy;
  lag_options.solver.function_tolerance = 1e-14;
  lag_options.solver.gradient_tolerance = 1e-14;
  lag_options.solver.parameter_tolerance = 1e-14;
  lag_options.solver.max_num_iterations = 50;
  EstimatorOptions batch_options = lag_options;
  batch_options.window_size = frames + 1;
  Estimator lag(lag_options), batch(batch_options);
  for (int k = 0; k < frames; ++k) {
    EXPECT_TRUE(lag.AddFrame(scene.frames[k]).ok());
    EXPECT_TRUE(batch.AddFrame(scene.frames[k]).ok());
  }
  CovarianceComparison out;
  out.min_eig_of_excess = 1e300;
  auto compare = [&](const Result<Matrix6d>& l, const Result<Matrix6d>& b) {
    ASSERT_TRUE(l.ok()) << l.message();
    ASSERT_TRUE(b.ok()) << b.message();
    out.max_rel_error = std::max(out.max_rel_error, RelativeError(*l, *b));
    const Matrix6d excess = *l - *b;
    out.min_eig_of_excess = std::min(out.min_eig_of_excess,
                                     Eigen::SelfAdjointEigenSolver<Matrix6d>(
                                         0.5 * (excess + excess.transpose()))
                                             .eigenvalues()
                                             .minCoeff() /
                                         b->norm());
    ++out.compared;
  };
  for (int64_t f : lag.WindowFrames()) {
    compare(lag.PoseCovariance(f), batch.PoseCovariance(f));
    for (int64_t object : lag.Objects()) {
      if (lag.window().Has(MotionKey(object, f)))
        compare(lag.MotionCovariance(object, f),
                batch.MotionCovariance(object, f));
    }
  }
  return out;
}

// With exact measurements every estimate (fixed-lag and batch) sits at the
// truth, so the fixed-lag prior was linearised where the batch is: the
// exact Markov-blanket marginal covariances of the in-window poses and
// motions must equal the batch's. The default policy loses the identity of
// static tracks that restart after marginalisation (estimator.h), so its
// covariances may only be larger: never overconfident.
TEST(MarginalizationPolicy, MarginalCovariancesMatchTheBatchWithoutNoise) {
  SyntheticSceneOptions so;
  so.frames = 30;
  so.static_points = 100;
  so.add_noise = false;
  const SyntheticScene scene = MakeSyntheticScene(so);

  const CovarianceComparison exact = CompareCovariances(
      scene, so.frames, PointMarginalization::kMarkovBlanket);
  const CovarianceComparison def = CompareCovariances(
      scene, so.frames, PointMarginalization::kMarginalizeTracks);
  std::cout << "noise-free: blanket rel err " << exact.max_rel_error << " ("
            << exact.compared << " blocks); default rel err "
            << def.max_rel_error << ", min eig(C_lag - C_batch)/|C_batch| "
            << def.min_eig_of_excess << "\n";
  EXPECT_GE(exact.compared, 12);
  EXPECT_LT(exact.max_rel_error, 1e-6);
  EXPECT_GT(def.min_eig_of_excess, -1e-6);
}

// With noise the linearisation points differ (fixed-lag: the estimate when a
// frame was marginalised; batch: the final one) by about the estimation
// error, which changes the Jacobians (mostly through the rotations) by a
// small relative amount. Tolerance: 5 % (measured below 1 %).
TEST(MarginalizationPolicy, MarginalCovariancesCloseToTheBatchWithNoise) {
  SyntheticSceneOptions so;
  so.frames = 30;
  so.static_points = 100;
  so.seed = 7;
  const SyntheticScene scene = MakeSyntheticScene(so);
  const CovarianceComparison exact = CompareCovariances(
      scene, so.frames, PointMarginalization::kMarkovBlanket);
  std::cout << "noisy: blanket rel err " << exact.max_rel_error << "\n";
  EXPECT_LT(exact.max_rel_error, 0.05);
}

// A prediction-like factor directed from an estimated motion (issue 5's
// use), r = 10 [p - t(H) - 1; p], and a planning-like block constrained in x
// only by a factor directed from the same motion: u is rank-deficient in the
// full problem.
struct PullToMotion {
  template <typename T>
  bool operator()(const T* motion, const T* p, T* r) const {
    for (int i = 0; i < 3; ++i) {
      r[i] = T(10.0) * (p[i] - motion[i] - T(1.0));
      r[3 + i] = T(10.0) * p[i];
    }
    return true;
  }
};
struct FollowX {
  template <typename T>
  bool operator()(const T* motion, const T* u, T* r) const {
    r[0] = u[0] - motion[0];
    return true;
  }
};

TEST(MarginalizationPolicy, CovarianceQueriesIgnoreOtherModulesBlocks) {
  SyntheticSceneOptions so;
  so.frames = 20;
  so.static_points = 80;
  const SyntheticScene scene = MakeSyntheticScene(so);
  EstimatorOptions options;
  options.window_size = 6;
  Estimator est(options);
  for (const FrameInput& in : scene.frames) ASSERT_TRUE(est.AddFrame(in).ok());
  const int64_t k = scene.frames.back().frame;
  ASSERT_TRUE(est.window().Has(MotionKey(0, k)));
  const Result<Matrix6d> pose_before = est.PoseCovariance(k);
  const Result<Matrix6d> motion_before = est.MotionCovariance(0, k);
  ASSERT_TRUE(pose_before.ok()) << pose_before.message();
  ASSERT_TRUE(motion_before.ok()) << motion_before.message();

  DirectedSolver solver;
  Window& w = est.window();
  const AddFactorFn add =
      MakeFlowAddFactorFn(FlowConfig::kDirected, &solver, &w);
  const double zero[3] = {0, 0, 0};
  for (int64_t f : est.WindowFrames()) {
    const Key motion = MotionKey(0, f);
    if (!w.Has(motion)) continue;
    double* p = w.AddBlock(Key{'p', 0, f}, Module::kPrediction, f, 3, zero);
    double* u = w.AddBlock(Key{'u', 0, f}, Module::kPlanning, f, 3, zero);
    ASSERT_NE(p, nullptr);
    ASSERT_NE(u, nullptr);
    const auto a = add(Module::kPrediction,
                       new ceres::AutoDiffCostFunction<PullToMotion, 6, 7, 3>(
                           new PullToMotion),
                       nullptr,
                       {w.Data(motion), p});
    const auto b =
        add(Module::kPlanning,
            new ceres::AutoDiffCostFunction<FollowX, 1, 7, 3>(new FollowX),
            nullptr,
            {w.Data(motion), u});
    ASSERT_NE(a, nullptr);
    ASSERT_NE(b, nullptr);
    EXPECT_TRUE(w.Factor(a)->directed);
    EXPECT_TRUE(w.Factor(b)->directed);
  }
  // The whole window is rank-deficient (u_y, u_z are free) ...
  {
    ceres::Covariance::Options co;
    ceres::Covariance full(co);
    const double* d = w.Data(PoseKey(k));
    std::vector<std::pair<const double*, const double*>> pairs = {{d, d}};
    EXPECT_FALSE(full.Compute(pairs, &w.problem()));
  }
  // ... the estimator's queries are over the estimation problem and do not
  // change.
  const Result<Matrix6d> pose_after = est.PoseCovariance(k);
  const Result<Matrix6d> motion_after = est.MotionCovariance(0, k);
  ASSERT_TRUE(pose_after.ok()) << pose_after.message();
  ASSERT_TRUE(motion_after.ok()) << motion_after.message();
  EXPECT_LT(RelativeError(*pose_after, *pose_before), 1e-9);
  EXPECT_LT(RelativeError(*motion_after, *motion_before), 1e-9);
}

}  // namespace
}  // namespace dynojepp

namespace dynojepp {
namespace {

// Issue 3, item 2: with many long-lived static tracks the default's ATE is a
// stated factor above the batch's, and the exact blanket's is not. The
// default marginalises a static track with all its window observations when
// the oldest frame that saw it leaves; the track then restarts as a new
// variable, so the equality of the old and new variable (the long-range link
// a point seen for ~100 frames gives the batch) is lost, while the robot
// poses stay linked by odometry. The more points are seen for long, the
// more the batch profits; the exact blanket keeps the links and tracks the
// batch. Measured (60 frames, 600 static points, window 10, seed 3): ATE
// batch 0.0179 m, kMarkovBlanket 0.0179 (1.001x), default 0.0464 (2.59x);
// the bounds are these factors rounded up.
TEST(MarginalizationPolicy, FixedLagVsBatch600Points) {
  SyntheticSceneOptions so;
  so.frames = 60;
  so.static_points = 600;
  so.seed = 3;
  const SyntheticScene scene = MakeSyntheticScene(so);
  auto ate = [&](const EstimatorOptions& options) {
    Estimator est(options);
    for (const FrameInput& in : scene.frames)
      EXPECT_TRUE(est.AddFrame(in).ok());
    return AbsoluteTrajectoryError(est.Trajectory(), scene.gt_poses);
  };
  EstimatorOptions options;
  options.window_size = so.frames + 1;
  const double batch = ate(options);
  options.window_size = 10;
  const double def = ate(options);
  options.point_marginalization = PointMarginalization::kMarkovBlanket;
  const double exact = ate(options);
  std::cout << "600 points: ATE batch " << batch << ", kMarkovBlanket " << exact
            << " (" << exact / batch << "x), default " << def << " ("
            << def / batch << "x)\n";
  EXPECT_LT(exact, 1.2 * batch);
  EXPECT_LT(def, 3.0 * batch);
}

}  // namespace
}  // namespace dynojepp

namespace dynojepp {
namespace {

// max_anchor_tracks_per_object caps the dynamic tracks the prior holds per
// object (the rest are marginalised like static tracks), and nothing is
// stranded.
TEST(MarginalizationPolicy, AnchorCapBoundsTheDynamicTracksInThePrior) {
  SyntheticSceneOptions so;
  so.frames = 40;
  so.static_points = 80;
  const SyntheticScene scene = MakeSyntheticScene(so);
  for (int cap : {2, -1}) {
    EstimatorOptions options;
    options.window_size = 5;
    options.max_anchor_tracks_per_object = cap;
    Estimator est(options);
    size_t most = 0;
    for (const FrameInput& in : scene.frames) {
      ASSERT_TRUE(est.AddFrame(in).ok());
      for (ceres::ResidualBlockId id :
           est.window().FactorsOfModule(Module::kEstimation)) {
        if (dynamic_cast<const MarginalPriorFactor*>(
                est.window().problem().GetCostFunctionForResidualBlock(id)) ==
            nullptr)
          continue;
        std::map<int64_t, size_t> per_object;
        for (const Key& key : est.window().Factor(id)->keys) {
          if (key.symbol == 'm') ++per_object[key.i / 10000];
        }
        for (const auto& kv : per_object) {
          if (cap >= 0) {
            EXPECT_LE(kv.second, static_cast<size_t>(cap));
          }
          most = std::max(most, kv.second);
        }
      }
    }
    if (cap < 0) {
      EXPECT_GT(most, 10u);  // all of an object's ~30 tracks
    } else {
      EXPECT_EQ(most, static_cast<size_t>(cap));
    }
  }
}

}  // namespace
}  // namespace dynojepp

namespace dynojepp {
namespace {

// Issue 8: the prior layouts of kMarginalizeTracks (EstimatorOptions::
// object_priors) on the noise-free scene of the covariance tests above
// (two objects). kJoint is the exact marginalisation of the policy; the
// per-object kShared must never be more confident than kJoint (the sum of
// its priors is a conservative split, graph/marginalizer.h), kConditioned
// is (it conditions the objects on the kept pose).
TEST(MarginalizationPolicy, PerObjectPriorsAreConservativeOnlyWhenShared) {
  SyntheticSceneOptions so;
  so.frames = 30;
  so.static_points = 100;
  so.add_noise = false;
  const SyntheticScene scene = MakeSyntheticScene(so);
  auto run = [&](ObjectPriors layout, std::unique_ptr<Estimator>* out) {
    EstimatorOptions o;
    o.window_size = 8;
    o.object_priors = layout;
    o.solver.function_tolerance = 1e-14;
    o.solver.gradient_tolerance = 1e-14;
    o.solver.parameter_tolerance = 1e-14;
    o.solver.max_num_iterations = 50;
    *out = std::make_unique<Estimator>(o);
    for (int k = 0; k < so.frames; ++k)
      ASSERT_TRUE((*out)->AddFrame(scene.frames[k]).ok());
  };
  std::unique_ptr<Estimator> joint, shared, conditioned;
  run(ObjectPriors::kJoint, &joint);
  run(ObjectPriors::kShared, &shared);
  run(ObjectPriors::kConditioned, &conditioned);
  // min eigenvalue of (C_layout - C_joint) / |C_joint| over the in-window
  // motions (the poses barely differ), and the largest relative difference.
  auto compare = [&](const Estimator& e, double* min_eig, double* max_rel) {
    *min_eig = 1e300;
    *max_rel = 0.0;
    int n = 0;
    for (int64_t f : joint->WindowFrames()) {
      for (int64_t object : joint->Objects()) {
        if (!joint->window().Has(MotionKey(object, f))) continue;
        const Result<Matrix6d> c = e.MotionCovariance(object, f);
        const Result<Matrix6d> r = joint->MotionCovariance(object, f);
        ASSERT_TRUE(c.ok() && r.ok());
        const Matrix6d d = *c - *r;
        *min_eig = std::min(
            *min_eig,
            Eigen::SelfAdjointEigenSolver<Matrix6d>(0.5 * (d + d.transpose()))
                    .eigenvalues()
                    .minCoeff() /
                r->norm());
        *max_rel = std::max(*max_rel, d.norm() / r->norm());
        ++n;
      }
    }
    EXPECT_GE(n, 12);
  };
  double shared_min, shared_rel, cond_min, cond_rel;
  compare(*shared, &shared_min, &shared_rel);
  compare(*conditioned, &cond_min, &cond_rel);
  std::cout << "motion covariances vs kJoint: kShared min eig " << shared_min
            << ", max rel diff " << shared_rel << "; kConditioned min eig "
            << cond_min << ", max rel diff " << cond_rel << "\n";
  EXPECT_GT(shared_min, -1e-6);
  EXPECT_LT(cond_min, -1e-3);
}

// Marginalizer::Options::merge_shared_blocks (the estimator's default) on
// the two-object scene: right after the first marginalisation (the two
// estimators solved the same problems until then) the window is the same
// function (cost, gradient) with and without the merge, with fewer Jacobian
// entries; later the priors differ (the ego information that each object
// prior held is shared equally at the next marginalisation) and the
// estimates stay close. (The estimator drops the merged priors' constant,
// Options::merged_cost_constant: at a linearisation point at the minimum
// the moved constants g^T H^+ g are far below 1e-9 of the cost.)
TEST(MarginalizationPolicy, MergedEgoPriorKeepsTheWindowFunction) {
  SyntheticSceneOptions so;
  so.frames = 30;
  so.static_points = 100;
  const SyntheticScene scene = MakeSyntheticScene(so);
  EstimatorOptions o;
  o.window_size = 8;
  EstimatorOptions plain_options = o;
  plain_options.marginalizer.merge_shared_blocks = false;
  ASSERT_TRUE(o.marginalizer.merge_shared_blocks);
  Estimator merged(o), plain(plain_options);
  auto entries = [](const Estimator& e) {
    const ceres::Problem& p = e.window().problem();
    std::vector<ceres::ResidualBlockId> ids;
    p.GetResidualBlocks(&ids);
    long n = 0;
    for (ceres::ResidualBlockId id : ids) {
      std::vector<double*> blocks;
      p.GetParameterBlocksForResidualBlock(id, &blocks);
      for (double* b : blocks)
        n += static_cast<long>(p.ParameterBlockTangentSize(b)) *
             p.GetCostFunctionForResidualBlock(id)->num_residuals();
    }
    return n;
  };
  int k = 0;
  for (; k <= o.window_size; ++k) {
    ASSERT_TRUE(merged.AddFrame(scene.frames[k]).ok());
    ASSERT_TRUE(plain.AddFrame(scene.frames[k]).ok());
  }
  ceres::Problem& pm = merged.window().problem();
  ceres::Problem& pp = plain.window().problem();
  ASSERT_EQ(pm.NumParameterBlocks(), pp.NumParameterBlocks());
  // One more residual block (the ego prior), fewer Jacobian entries.
  EXPECT_EQ(pm.NumResidualBlocks(), pp.NumResidualBlocks() + 1);
  EXPECT_LT(entries(merged), 0.9 * entries(plain));
  double cm = 0.0, cp = 0.0;
  std::vector<double> gm, gp;
  ASSERT_TRUE(pm.Evaluate({}, &cm, nullptr, &gm, nullptr));
  ASSERT_TRUE(pp.Evaluate({}, &cp, nullptr, &gp, nullptr));
  EXPECT_NEAR(cm, cp, 1e-9 * cp);
  ASSERT_EQ(gm.size(), gp.size());
  double dg = 0.0, ng = 0.0;
  for (size_t i = 0; i < gm.size(); ++i) {
    dg = std::max(dg, std::abs(gm[i] - gp[i]));
    ng = std::max(ng, std::abs(gp[i]));
  }
  EXPECT_LT(dg, 1e-7 * ng) << "max |gradient| " << ng;
  for (; k < so.frames; ++k) {
    ASSERT_TRUE(merged.AddFrame(scene.frames[k]).ok());
    ASSERT_TRUE(plain.AddFrame(scene.frames[k]).ok());
  }
  const int64_t last = scene.frames.back().frame;
  EXPECT_LT((merged.Pose(last)->translation() - plain.Pose(last)->translation())
                .norm(),
            0.01);
}

}  // namespace
}  // namespace dynojepp
