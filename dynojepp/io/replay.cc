#include "dynojepp/io/replay.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <stdexcept>

#include "dynojepp/frontend/pinhole_camera.h"
#include "dynojepp/geometry/se2.h"
#include "dynojepp/graph/flow_policy.h"
#include "dynojepp/io/json_writer.h"
#include "dynojepp/io/text_file.h"
#include "dynojepp/map/esdf.h"
#include "dynojepp/map/map_io.h"
#include "dynojepp/pipeline/dynojepp_system.h"
#include "dynojepp/viz/canvas.h"
#include "opencv2/imgcodecs.hpp"
#include "opencv2/imgproc.hpp"

namespace dynojepp {
namespace {

using Clock = std::chrono::steady_clock;

double Since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Collects the estimator's final estimates into the result.
void CollectEstimates(const Estimator& estimator, ReplayResult* r) {
  r->trajectory = estimator.Trajectory();
  for (int64_t j : estimator.Objects()) {
    for (int64_t k : estimator.ObjectFrames(j)) {
      const Result<SE3d> L = estimator.ObjectPose(j, k);
      if (L.ok()) r->object_poses[j][k] = *L;
    }
    r->object_motions[j] = estimator.FrameToFrameMotions(j);
  }
}

void ComputeMetrics(ReplayResult* r) {
  if (!r->has_ground_truth) return;
  ReplayMetrics m;
  m.ate = AbsoluteTrajectoryError(r->trajectory, r->gt_trajectory);
  m.rpe = OneFrameRelativePoseError(r->trajectory, r->gt_trajectory);
  m.me = MeanMotionError(r->object_motions, r->gt_object_poses);
  r->metrics = m;
}

std::string Num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}

std::string PoseColumns(const SE3d& T, const char* sep) {
  const Eigen::Vector3d& t = T.translation();
  const Eigen::Quaterniond& q = T.rotation();
  const double v[7] = {t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w()};
  std::string s;
  for (int i = 0; i < 7; ++i) s += (i ? sep : "") + Num(v[i]);
  return s;
}

const char* kGtColumns = ",gt_tx,gt_ty,gt_tz,gt_qx,gt_qy,gt_qz,gt_qw";
const char* kNanPose = ",nan,nan,nan,nan,nan,nan,nan";

// One CSV log: estimates[j][k] with the ground truth gt[j][k] if known.
std::string ObjectLog(
    const std::map<int64_t, std::map<int64_t, SE3d>>& estimates,
    const std::map<int64_t, std::map<int64_t, SE3d>>& gt,
    bool has_gt) {
  std::string s = "frame_id,object_id,tx,ty,tz,qx,qy,qz,qw";
  if (has_gt) s += kGtColumns;
  s += "\n";
  // Rows in frame order, then object.
  std::map<std::pair<int64_t, int64_t>, const SE3d*> rows;
  for (const auto& [j, per_frame] : estimates) {
    for (const auto& [k, T] : per_frame) rows[{k, j}] = &T;
  }
  for (const auto& [kj, T] : rows) {
    s += std::to_string(kj.first) + "," + std::to_string(kj.second) + "," +
         PoseColumns(*T, ",");
    if (has_gt) {
      const auto oj = gt.find(kj.second);
      const SE3d* g = nullptr;
      if (oj != gt.end()) {
        const auto ok = oj->second.find(kj.first);
        if (ok != oj->second.end()) g = &ok->second;
      }
      s += g ? "," + PoseColumns(*g, ",") : std::string(kNanPose);
    }
    s += "\n";
  }
  return s;
}

// Ground-truth frame-to-frame motions L_k L_{k-1}^{-1} (consecutive frames).
std::map<int64_t, std::map<int64_t, SE3d>> GtMotions(
    const std::map<int64_t, std::map<int64_t, SE3d>>& poses) {
  std::map<int64_t, std::map<int64_t, SE3d>> out;
  for (const auto& [j, per_frame] : poses) {
    for (const auto& [k, L] : per_frame) {
      const auto prev = per_frame.find(k - 1);
      if (prev != per_frame.end()) out[j][k] = L * prev->second.inverse();
    }
  }
  return out;
}

cv::Scalar ObjectColor(size_t i) {
  static const cv::Scalar kColors[] = {cv::Scalar(200, 120, 30),
                                       cv::Scalar(40, 40, 220),
                                       cv::Scalar(160, 60, 160),
                                       cv::Scalar(30, 160, 200),
                                       cv::Scalar(120, 80, 40)};
  return kColors[i % 5];
}

}  // namespace

void ApplyEstimatorConfig(const std::string& path, EstimatorOptions* o) {
  const KeyValueFile kv = KeyValueFile::Read(path);
  for (const KeyValueEntry& e : kv.entries()) {
    if (e.key == "window_size") {
      o->window_size = kv.ToInt(e);
      if (o->window_size < 2) kv.Fail(e, "expected an integer >= 2");
    } else if (e.key == "huber_threshold") {
      o->huber_threshold = kv.ToDouble(e);
      if (!(o->huber_threshold > 0.0)) kv.Fail(e, "expected a number > 0");
    } else if (e.key == "min_object_points") {
      o->min_object_points = kv.ToInt(e);
      if (o->min_object_points < 3) kv.Fail(e, "expected an integer >= 3");
    } else if (e.key == "max_iterations") {
      o->solver.max_num_iterations = kv.ToInt(e);
      if (o->solver.max_num_iterations < 1) kv.Fail(e, "expected >= 1");
    } else if (e.key == "stagger_static_tracks") {
      o->stagger_static_tracks = kv.ToBool(e);
    } else if (e.key == "max_motion_init_rotation") {
      o->max_motion_init_rotation = kv.ToDouble(e);  // finite
    } else if (e.key == "point_marginalization") {
      if (e.value == "markov_blanket") {
        o->point_marginalization = PointMarginalization::kMarkovBlanket;
      } else if (e.value == "marginalize_tracks") {
        o->point_marginalization = PointMarginalization::kMarginalizeTracks;
      } else if (e.value == "drop_observations") {
        o->point_marginalization = PointMarginalization::kDropObservations;
      } else {
        kv.Fail(e,
                "expected markov_blanket, marginalize_tracks or "
                "drop_observations");
      }
    } else {
      kv.Fail(e, "unknown key");
    }
  }
}

namespace {

bool CanPlan(const MeasurementDataset& d, const std::string& map_path) {
  return !map_path.empty() && d.goal.has_value() && !d.frames.empty() &&
         d.frames.front().velocity.has_value();
}

// The frames to replay: all, or the first options.max_frames.
int FramesToReplay(const ReplayOptions& options, int size) {
  return options.max_frames >= 0 ? std::min(options.max_frames, size) : size;
}

// The result's header fields for a measurement dataset.
ReplayResult DatasetResult(const MeasurementDataset& dataset,
                           const EstimatorOptions& estimator_options) {
  ReplayResult r;
  r.name = dataset.name;
  r.dt = dataset.dt;
  r.T_body_camera = estimator_options.T_body_camera;
  r.has_ground_truth = dataset.has_ground_truth;
  r.goal = dataset.goal;
  return r;
}

// Counts the frame's observations and keeps its time and ground truth.
void RecordDatasetFrame(const DatasetFrame& f, ReplayResult* r) {
  for (const DatasetPoint& p : f.points) {
    (p.object_id == kStaticObject ? r->static_observations
                                  : r->object_observations)++;
  }
  r->times[f.frame] = f.time;
  if (f.T_world_body) r->gt_trajectory[f.frame] = *f.T_world_body;
  for (const DatasetObjectPose& o : f.objects) {
    r->gt_object_poses[o.object_id][f.frame] = o.T_world_object;
  }
  ++r->frames;
}

// The joint step's configuration for a dataset, as SimDynoJeppConfig does
// for a simulator configuration.
DynoJeppConfig JointConfig(const MeasurementDataset& d,
                           const EstimatorOptions& eo,
                           const ReplayOptions& options,
                           FlowConfig flow,
                           double map_resolution) {
  DynoJeppConfig c;
  c.flow = flow;
  c.mpc.dt = d.dt;
  if (options.horizon > 0) c.mpc.horizon = options.horizon;
  const double radius = d.ego_radius > 0 ? d.ego_radius : 0.3;
  const double speed = d.ego_max_speed > 0 ? d.ego_max_speed : 1.0;
  const double yaw_rate = d.ego_max_yaw_rate > 0 ? d.ego_max_yaw_rate : 1.5;
  c.mpc.velocity_max = Eigen::Vector2d(speed, yaw_rate);
  c.mpc.velocity_min = Eigen::Vector2d(-0.3, -yaw_rate);
  c.robot_radius = radius;
  c.mpc.d_os = radius + 0.05 + 0.5 * map_resolution;
  c.global_planner.robot_radius = radius;
  c.lookahead = 0.8 * speed * c.mpc.horizon * c.mpc.dt;
  // The joint step keeps its own marginalisation policy and solver.
  c.estimator.T_body_camera = eo.T_body_camera;
  c.estimator.initial_pose = eo.initial_pose;
  c.estimator.window_size = eo.window_size;
  c.estimator.huber_threshold = eo.huber_threshold;
  c.estimator.min_object_points = eo.min_object_points;
  c.estimator.stagger_static_tracks = eo.stagger_static_tracks;
  c.estimator.max_motion_init_rotation = eo.max_motion_init_rotation;
  return c;
}

Result<ReplayResult> ReplayDatasetJoint(
    const MeasurementDataset& dataset,
    const EstimatorOptions& estimator_options,
    const ReplayOptions& options,
    const std::string& map_path) {
  const std::optional<FlowConfig> flow = ParseFlowConfig(options.flow);
  if (!flow) return Status::Error("unknown flow config '" + options.flow + "'");
  OccupancyGrid grid;
  try {
    grid = LoadOccupancyGrid(map_path);
  } catch (const ParseError& e) {
    return Status::Error(e.what());
  }
  const Esdf esdf(grid);
  const DynoJeppConfig config =
      JointConfig(dataset, estimator_options, options, *flow, grid.resolution);
  std::unique_ptr<DynoJeppSystem> system;
  try {
    system = std::make_unique<DynoJeppSystem>(config, &esdf);
  } catch (const std::invalid_argument& e) {
    return Status::Error(e.what());
  }
  const Eigen::Vector2d start =
      dataset.start ? dataset.start->head<2>()
                    : estimator_options.initial_pose.translation().head<2>();
  const Status goal = system->SetGoal(start, *dataset.goal);
  if (!goal.ok()) return Status::Error("goal: " + goal.message());

  ReplayResult r = DatasetResult(dataset, estimator_options);
  r.map_path = map_path;
  r.planned = true;
  r.flow = FlowConfigName(*flow);
  const int total =
      FramesToReplay(options, static_cast<int>(dataset.frames.size()));
  const Clock::time_point t0 = Clock::now();
  for (int i = 0; i < total; ++i) {
    const DatasetFrame& f = dataset.frames[i];
    StepInput in;
    in.frame = ToFrameInput(dataset.noise, f);
    in.velocity = f.velocity ? *f.velocity : Eigen::Vector2d::Zero();
    in.object_radii = dataset.object_radii;
    const StepResult step = system->Step(in);
    // A failed plan still estimates (braking command); an estimator error
    // leaves the frame out, which the next frame cannot recover from.
    const std::vector<int64_t>& frames = system->estimator().Frames();
    if (frames.empty() || frames.back() != f.frame) {
      return Status::Error("frame " + std::to_string(f.frame) + ": " +
                           step.reason);
    }
    if (!step.ok) {
      if (r.failed_steps++ == 0) {
        r.first_failure =
            "frame " + std::to_string(f.frame) + ": " + step.reason;
      }
    }
    r.plans[f.frame] = step.plan_poses;
    for (const ObjectPrediction& p : step.predictions) {
      r.predictions[f.frame][p.object] = p.poses;
    }
    RecordDatasetFrame(f, &r);
    if (options.progress) options.progress(i + 1, total, Since(t0));
  }
  r.seconds = Since(t0);
  CollectEstimates(system->estimator(), &r);
  ComputeMetrics(&r);
  return r;
}

}  // namespace

Result<ReplayResult> ReplayDataset(const MeasurementDataset& dataset,
                                   const EstimatorOptions& estimator_options,
                                   const ReplayOptions& options,
                                   const std::string& dataset_dir) {
  const Status valid = Estimator::ValidateOptions(estimator_options);
  if (!valid.ok()) return valid;
  const std::string map_path =
      dataset_dir.empty() ? "" : ResolveDatasetMap(dataset, dataset_dir);
  if (options.plan && CanPlan(dataset, map_path)) {
    return ReplayDatasetJoint(dataset, estimator_options, options, map_path);
  }
  Estimator estimator(estimator_options);
  ReplayResult r = DatasetResult(dataset, estimator_options);
  if (!dataset_dir.empty())
    r.map_path = ResolveDatasetMap(dataset, dataset_dir);
  const int total =
      FramesToReplay(options, static_cast<int>(dataset.frames.size()));
  const Clock::time_point t0 = Clock::now();
  for (int i = 0; i < total; ++i) {
    const DatasetFrame& f = dataset.frames[i];
    const FrameInput in = ToFrameInput(dataset.noise, f);
    const Status s = estimator.AddFrame(in);
    if (!s.ok()) {
      return Status::Error("frame " + std::to_string(f.frame) + ": " +
                           s.message());
    }
    RecordDatasetFrame(f, &r);
    if (options.progress) options.progress(i + 1, total, Since(t0));
  }
  r.seconds = Since(t0);
  CollectEstimates(estimator, &r);
  ComputeMetrics(&r);
  return r;
}

Result<ReplayResult> ReplayVdoDataset(const VdoDataset& dataset,
                                      const VdoReplayOptions& vdo,
                                      const EstimatorOptions& estimator_options,
                                      const ReplayOptions& options) {
  EstimatorOptions eo = estimator_options;
  eo.T_body_camera = SE3d();
  if (dataset.has_ground_truth() && dataset.size() > 0) {
    eo.initial_pose = dataset.T_world_camera(0);
  }
  const Status valid = Estimator::ValidateOptions(eo);
  if (!valid.ok()) return valid;
  PinholeCamera camera;
  camera.fx = dataset.calibration().fx;
  camera.fy = dataset.calibration().fy;
  camera.cx = dataset.calibration().cx;
  camera.cy = dataset.calibration().cy;
  if (!camera.IsValid()) return Status::Error("invalid camera calibration");
  RgbdFrontend frontend(camera, vdo.frontend);
  Estimator estimator(eo);
  DatasetNoise noise;
  noise.depth_sigma = vdo.depth_sigma;
  noise.lateral_sigma = vdo.lateral_sigma;

  ReplayResult r;
  r.name = dataset.root();
  r.T_body_camera = SE3d();
  r.has_ground_truth = dataset.has_ground_truth();
  const int total = FramesToReplay(options, dataset.size());
  r.dt = total > 1 ? (dataset.timestamp(total - 1) - dataset.timestamp(0)) /
                         (total - 1)
                   : 0.1;
  const Clock::time_point t0 = Clock::now();
  for (int i = 0; i < total; ++i) {
    VdoFrame frame;
    try {
      frame = dataset.Load(i);
    } catch (const ParseError& e) {
      return Status::Error(e.what());
    }
    const FrontendObservations obs =
        frontend.Process(frame.rgb, frame.depth_m, frame.mask);
    FrameInput in;
    in.frame = i;
    if (i > 0) {
      OdometryMeasurement odo;
      const auto it = frontend.last_motions().find(kStaticObjectId);
      double st = vdo.vo_sigma_translation;
      double sr = vdo.vo_sigma_rotation;
      if (it != frontend.last_motions().end()) {
        odo.T_prev_curr = it->second.inverse();
      } else {
        // No background fit: constant position with a weak prior.
        st = 1.0;
        sr = 1.0;
      }
      Vector6d d;
      d << st * st, st * st, st * st, sr * sr, sr * sr, sr * sr;
      odo.covariance = d.asDiagonal();
      in.odometry = odo;
    }
    for (const FrontendObservation& o : obs) {
      PointObservation p;
      p.track_id = o.track_id;
      p.object_id =
          o.object_id == kStaticObjectId ? kStaticObject : o.object_id;
      p.p_camera = o.p_camera;
      p.covariance = DatasetPointCovariance(noise, o.p_camera);
      in.points.push_back(p);
      (p.object_id == kStaticObject ? r.static_observations
                                    : r.object_observations)++;
    }
    const Status s = estimator.AddFrame(in);
    if (!s.ok()) {
      return Status::Error("frame " + std::to_string(i) + ": " + s.message());
    }
    r.times[i] = frame.timestamp;
    if (frame.has_pose) r.gt_trajectory[i] = frame.T_world_camera;
    for (const VdoObjectPose& o : frame.objects) {
      r.gt_object_poses[o.object_id][i] = o.T_world_object;
    }
    ++r.frames;
    if (options.progress) options.progress(i + 1, total, Since(t0));
  }
  r.seconds = Since(t0);
  CollectEstimates(estimator, &r);
  ComputeMetrics(&r);
  return r;
}

std::string ProgressBar(int done, int total, double seconds) {
  constexpr int kWidth = 30;
  const int filled =
      total > 0 ? static_cast<int>(std::lround(kWidth * double(done) / total))
                : kWidth;
  std::string bar =
      "[" + std::string(filled, '#') + std::string(kWidth - filled, '.') + "]";
  char buf[128];
  std::snprintf(buf,
                sizeof(buf),
                " %d/%d frames  %.1f s  %.1f fps",
                done,
                total,
                seconds,
                seconds > 0 ? done / seconds : 0.0);
  return bar + buf;
}

cv::Mat DrawReplayFigure(const ReplayResult& r) {
  std::optional<OccupancyGrid> map;
  if (!r.map_path.empty()) {
    try {
      map = LoadOccupancyGrid(r.map_path);
    } catch (const std::exception&) {
      map.reset();  // drawn without the map
    }
  }
  Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
  auto grow = [&](const Eigen::Vector3d& p) {
    lo = lo.cwiseMin(p.head<2>());
    hi = hi.cwiseMax(p.head<2>());
  };
  for (const auto& [k, T] : r.trajectory) grow(T.translation());
  for (const auto& [k, T] : r.gt_trajectory) grow(T.translation());
  for (const auto& [j, m] : r.object_poses)
    for (const auto& [k, T] : m) grow(T.translation());
  for (const auto& [j, m] : r.gt_object_poses)
    for (const auto& [k, T] : m) grow(T.translation());
  if (r.goal) grow(Eigen::Vector3d(r.goal->x(), r.goal->y(), 0));
  if (!(lo.x() <= hi.x())) {
    lo.setZero();
    hi.setOnes();
  }
  const Eigen::Vector2d pad =
      Eigen::Vector2d::Constant(std::max(0.5, 0.05 * (hi - lo).maxCoeff()));
  Canvas canvas(1000, 800, lo - pad, hi + pad);
  const double span = (hi - lo).maxCoeff() + 2 * pad.x();
  const double tick = span > 40 ? 10 : span > 16 ? 5 : span > 6 ? 2 : 1;
  if (map) {
    for (int row = 0; row < map->height; ++row) {
      for (int col = 0; col < map->width; ++col) {
        if (!map->IsOccupied(row, col)) continue;
        const Eigen::Vector2d c(map->CellCenterX(col), map->CellCenterY(row));
        if ((c.array() < canvas.world_min().array()).any() ||
            (c.array() > canvas.world_max().array()).any())
          continue;
        const double h = 0.5 * map->resolution;
        const cv::Point2d a = canvas.ToPixel(c - Eigen::Vector2d(h, h));
        const cv::Point2d b = canvas.ToPixel(c + Eigen::Vector2d(h, h));
        cv::Mat image = canvas.image();  // shares the canvas' pixels
        cv::rectangle(
            image, cv::Point(a), cv::Point(b), colors::kObstacle, cv::FILLED);
      }
    }
  }
  canvas.DrawAxes(tick);
  auto xy = [](const std::map<int64_t, SE3d>& m) {
    std::vector<Eigen::Vector2d> v;
    for (const auto& [k, T] : m) v.push_back(T.translation().head<2>());
    return v;
  };
  std::vector<LegendEntry> legend;
  if (!r.gt_trajectory.empty()) {
    canvas.DrawPolyline(xy(r.gt_trajectory), colors::kBlack, 2, true);
    legend.push_back(
        {"ego ground truth", colors::kBlack, LegendEntry::Kind::kDashedLine});
  }
  canvas.DrawPolyline(xy(r.trajectory), colors::kEstimation, 2);
  legend.push_back({"ego estimate", colors::kEstimation});
  size_t i = 0;
  for (const auto& [j, m] : r.object_poses) {
    const cv::Scalar c = ObjectColor(i++);
    const auto gt = r.gt_object_poses.find(j);
    if (gt != r.gt_object_poses.end()) {
      // Over the frames the object was estimated in.
      std::map<int64_t, SE3d> seen;
      for (const auto& [k, L] : gt->second) {
        if (m.count(k)) seen[k] = L;
      }
      canvas.DrawPolyline(xy(seen), c, 2, true);
    }
    canvas.DrawPolyline(xy(m), c, 2);
    if (!m.empty()) {
      canvas.DrawText(m.rbegin()->second.translation().head<2>(),
                      "object " + std::to_string(j),
                      c);
    }
    legend.push_back(
        {"object " + std::to_string(j) + " (dashed: ground truth)", c});
  }
  if (r.planned) {
    // Every 10th plan, and the predictions made at the same frames.
    int n = 0;
    for (const auto& [k, poses] : r.plans) {
      if (n++ % 10 != 0 || poses.empty()) continue;
      std::vector<Eigen::Vector2d> line;
      const auto X = r.trajectory.find(k);
      if (X != r.trajectory.end()) {
        line.push_back(X->second.translation().head<2>());
      }
      for (const Eigen::Vector3d& p : poses) line.push_back(p.head<2>());
      canvas.DrawPolyline(line, colors::kPlanning, 1);
      const auto pred = r.predictions.find(k);
      if (pred == r.predictions.end()) continue;
      for (const auto& [obj, poses_j] : pred->second) {
        std::vector<Eigen::Vector2d> pl;
        for (const SE3d& L : poses_j) pl.push_back(L.translation().head<2>());
        canvas.DrawPolyline(pl, colors::kPrediction, 1, true);
      }
    }
    legend.push_back(
        {"plans (every 10th frame, open loop)", colors::kPlanning});
    legend.push_back(
        {"predictions", colors::kPrediction, LegendEntry::Kind::kDashedLine});
  }
  if (r.goal) {
    canvas.DrawMarker(
        r.goal->head<2>(), MarkerShape::kStar, colors::kPlanning, 14);
    legend.push_back({"goal",
                      colors::kPlanning,
                      LegendEntry::Kind::kMarker,
                      MarkerShape::kStar});
  }
  canvas.DrawLegend(legend);
  std::string subtitle = std::to_string(r.frames) + " frames";
  if (r.metrics) {
    char buf[200];
    std::snprintf(buf,
                  sizeof(buf),
                  ", ATE %.3f m, RPE %.3f m / %.2f deg, ME %.3f m / %.2f deg",
                  r.metrics->ate,
                  r.metrics->rpe.rmse_t,
                  r.metrics->rpe.rmse_r_deg,
                  r.metrics->me.me_t,
                  r.metrics->me.me_r_deg);
    subtitle += buf;
  }
  if (r.planned) subtitle += ", " + r.flow + " DynoJEPP";
  canvas.DrawTitle("Replay: " + r.name, subtitle);
  return canvas.image().clone();
}

void WriteReplayOutputs(const ReplayResult& r, const std::string& out_dir) {
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec)
    throw std::runtime_error(out_dir + ": cannot create: " + ec.message());
  auto time_of = [&](int64_t k) {
    const auto it = r.times.find(k);
    return it != r.times.end() ? it->second : k * r.dt;
  };
  std::string tum = "# timestamp tx ty tz qx qy qz qw (T_world_camera)\n";
  for (const auto& [k, X] : r.trajectory) {
    tum += Num(time_of(k)) + " " + PoseColumns(X * r.T_body_camera, " ") + "\n";
  }
  WriteTextFileOrThrow(out_dir + "/camera_trajectory.tum", tum);
  std::string cam = "frame_id,tx,ty,tz,qx,qy,qz,qw";
  if (r.has_ground_truth) cam += kGtColumns;
  cam += "\n";
  for (const auto& [k, X] : r.trajectory) {
    cam += std::to_string(k) + "," + PoseColumns(X * r.T_body_camera, ",");
    if (r.has_ground_truth) {
      const auto g = r.gt_trajectory.find(k);
      cam += g != r.gt_trajectory.end()
                 ? "," + PoseColumns(g->second * r.T_body_camera, ",")
                 : std::string(kNanPose);
    }
    cam += "\n";
  }
  WriteTextFileOrThrow(out_dir + "/camera_pose_log.csv", cam);
  if (r.has_ground_truth) {
    std::string gt = "# timestamp tx ty tz qx qy qz qw (T_world_camera)\n";
    for (const auto& [k, X] : r.gt_trajectory) {
      gt +=
          Num(time_of(k)) + " " + PoseColumns(X * r.T_body_camera, " ") + "\n";
    }
    WriteTextFileOrThrow(out_dir + "/groundtruth.tum", gt);
  }
  WriteTextFileOrThrow(
      out_dir + "/object_pose_log.csv",
      ObjectLog(r.object_poses, r.gt_object_poses, r.has_ground_truth));
  WriteTextFileOrThrow(
      out_dir + "/object_motion_log.csv",
      ObjectLog(
          r.object_motions, GtMotions(r.gt_object_poses), r.has_ground_truth));

  if (r.planned) {
    std::string plans = "frame_id,step,x,y,theta\n";
    for (const auto& [k, poses] : r.plans) {
      for (size_t i = 0; i < poses.size(); ++i) {
        plans += std::to_string(k) + "," + std::to_string(i + 1) + "," +
                 Num(poses[i].x()) + "," + Num(poses[i].y()) + "," +
                 Num(poses[i].z()) + "\n";
      }
    }
    WriteTextFileOrThrow(out_dir + "/plans.csv", plans);
    std::string pred = "frame_id,object_id,step,tx,ty,tz,qx,qy,qz,qw\n";
    for (const auto& [k, objects] : r.predictions) {
      for (const auto& [j, poses] : objects) {
        for (size_t i = 0; i < poses.size(); ++i) {
          pred += std::to_string(k) + "," + std::to_string(j) + "," +
                  std::to_string(i + 1) + "," + PoseColumns(poses[i], ",") +
                  "\n";
        }
      }
    }
    WriteTextFileOrThrow(out_dir + "/predictions.csv", pred);
  }

  JsonValue j = JsonValue::Object();
  j.Set("name", r.name);
  j.Set("frames", r.frames);
  j.Set("seconds", r.seconds);
  j.Set("frames_per_second", r.frames_per_second());
  j.Set("recording_rate_hz", r.dt > 0 ? 1.0 / r.dt : 0.0);
  j.Set("planned", r.planned);
  if (r.planned) {
    j.Set("flow", r.flow);
    j.Set("failed_steps", r.failed_steps);
    j.Set("first_failure", r.first_failure);
  }
  j.Set("static_observations", static_cast<double>(r.static_observations));
  j.Set("object_observations", static_cast<double>(r.object_observations));
  if (r.metrics) {
    JsonValue m = JsonValue::Object();
    m.Set("ate_m", r.metrics->ate);
    m.Set("rpe_t_m", r.metrics->rpe.rmse_t);
    m.Set("rpe_r_deg", r.metrics->rpe.rmse_r_deg);
    m.Set("me_t_m", r.metrics->me.me_t);
    m.Set("me_r_deg", r.metrics->me.me_r_deg);
    JsonValue per = JsonValue::Object();
    for (const auto& [id, e] : r.metrics->me.per_object) {
      JsonValue o = JsonValue::Object();
      o.Set("me_t_m", e.rmse_t);
      o.Set("me_r_deg", e.rmse_r_deg);
      o.Set("frames", e.frames);
      per.Set(std::to_string(id), o);
    }
    m.Set("per_object", per);
    j.Set("metrics", m);
  }
  std::string error;
  if (!WriteJsonFile(out_dir + "/metrics.json", j, &error)) {
    throw std::runtime_error(error);
  }
  if (!cv::imwrite(out_dir + "/replay.png", DrawReplayFigure(r))) {
    throw std::runtime_error(out_dir + "/replay.png: write failed");
  }
}

}  // namespace dynojepp
