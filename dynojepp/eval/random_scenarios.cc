#include "dynojepp/eval/random_scenarios.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <random>
#include <sstream>

#include "dynojepp/io/key_value_file.h"
#include "dynojepp/planning/global_planner.h"
#include "dynojepp/sim/collision.h"

namespace dynojepp {
namespace {

constexpr double kPathSpacing = 0.1;      // m, path validity checks
constexpr double kWaypointSpacing = 1.0;  // m, object waypoints

std::string Stem(const std::string& path) {
  std::string name = path.substr(path.find_last_of('/') + 1);
  const auto dot = name.find_last_of('.');
  if (dot != std::string::npos) name = name.substr(0, dot);
  // "map.yaml" in a folder: use the folder's name.
  if (name == "map") {
    const auto slash = path.find_last_of('/');
    if (slash != std::string::npos && slash > 0) {
      const std::string dir = path.substr(0, slash);
      name = dir.substr(dir.find_last_of('/') + 1);
    }
  }
  return name;
}

class Generator {
 public:
  Generator(const OccupancyGrid& map,
            const Esdf& esdf,
            std::uint32_t seed,
            const RandomScenarioOptions& options)
      : map_(map), esdf_(esdf), options_(options) {
    std::seed_seq seq{seed, 0x73776570u /* "swep" */};
    rng_.seed(seq);
  }

  double Uniform(double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(rng_);
  }
  int UniformInt(int lo, int hi) {
    return std::uniform_int_distribution<int>(lo, hi)(rng_);
  }

  // A known-free cell centre with ESDF clearance >= clearance.
  bool FreePoint(double clearance, Eigen::Vector2d* p) {
    for (int i = 0; i < 1000; ++i) {
      const int row = UniformInt(0, map_.height - 1);
      const int col = UniformInt(0, map_.width - 1);
      if (map_.At(row, col) != CellState::kFree) continue;
      if (esdf_.AtCell(row, col) < clearance) continue;
      *p = Eigen::Vector2d(map_.CellCenterX(col), map_.CellCenterY(row));
      return true;
    }
    return false;
  }

  // A free point within `radius` of `centre` with the given clearance.
  bool FreePointNear(const Eigen::Vector2d& centre,
                     double radius,
                     double clearance,
                     Eigen::Vector2d* p) {
    for (int i = 0; i < 200; ++i) {
      const double r = radius * std::sqrt(Uniform(0.0, 1.0));
      const double a = Uniform(-M_PI, M_PI);
      const Eigen::Vector2d q =
          centre + r * Eigen::Vector2d(std::cos(a), std::sin(a));
      const int row = map_.CellRow(q.y()), col = map_.CellCol(q.x());
      if (!map_.InBounds(row, col) || map_.At(row, col) != CellState::kFree ||
          esdf_.AtCell(row, col) < clearance) {
        continue;
      }
      *p = q;
      return true;
    }
    return false;
  }

  bool PathOnFreeCells(const std::vector<Eigen::Vector2d>& path) const {
    for (const Eigen::Vector2d& p : ResamplePath(path, kPathSpacing)) {
      const int row = map_.CellRow(p.y()), col = map_.CellCol(p.x());
      if (!map_.InBounds(row, col) || map_.At(row, col) != CellState::kFree) {
        return false;
      }
    }
    return true;
  }

  std::mt19937& rng() { return rng_; }

 private:
  const OccupancyGrid& map_;
  const Esdf& esdf_;
  RandomScenarioOptions options_;
  std::mt19937 rng_;
};

// Waypoints every ~kWaypointSpacing along a polyline (first and last kept).
std::vector<sim::Waypoint> ToWaypoints(const std::vector<Eigen::Vector2d>& p) {
  std::vector<sim::Waypoint> out;
  for (const Eigen::Vector2d& q : ResamplePath(p, kWaypointSpacing)) {
    sim::Waypoint w;
    w.x = q.x();
    w.y = q.y();
    out.push_back(w);
  }
  return out;
}

// The part of `path` between arc lengths s0 <= s1, as a polyline.
std::vector<Eigen::Vector2d> SubPath(const std::vector<Eigen::Vector2d>& path,
                                     double s0,
                                     double s1) {
  std::vector<Eigen::Vector2d> out;
  for (double s = s0; s < s1; s += kPathSpacing) {
    out.push_back(PathPoseAt(path, s).head<2>());
  }
  out.push_back(PathPoseAt(path, s1).head<2>());
  return out;
}

}  // namespace

std::string RandomObjectKindName(RandomObjectKind kind) {
  switch (kind) {
    case RandomObjectKind::kHeadOn:
      return "head_on";
    case RandomObjectKind::kCrossing:
      return "crossing";
    case RandomObjectKind::kStanding:
      return "standing";
    case RandomObjectKind::kReactive:
      return "reactive";
  }
  return "unknown";
}

bool GenerateRandomScenario(const OccupancyGrid& map,
                            const Esdf& esdf,
                            const std::string& map_path,
                            std::uint32_t seed,
                            const sim::SimulatorConfig& base,
                            const RandomScenarioOptions& options,
                            RandomScenario* out,
                            std::string* error) {
  if (!(options.min_path_length > 0.0) ||
      options.max_path_length < options.min_path_length ||
      options.max_objects < 0 || options.object_radius_min <= 0.0 ||
      options.object_radius_max < options.object_radius_min ||
      options.object_speed_max < options.object_speed_min ||
      options.max_attempts < 1 || !(options.nominal_speed > 0.0)) {
    *error = "random scenario options out of range";
    return false;
  }
  Generator g(map, esdf, seed, options);
  const double ego_r = base.ego.radius;
  GlobalPlannerOptions planner_options;
  planner_options.robot_radius = ego_r;
  const GlobalPlanner planner(&esdf, planner_options);

  RandomScenario r;
  sim::Scenario& s = r.scenario;
  s.name = "random_" + Stem(map_path) + "_" + std::to_string(seed);
  s.description = "random sweep scenario (eval/random_scenarios.h)";
  s.map_path = map_path;
  s.config = base;
  s.config.seed = seed;
  s.config.objects.clear();

  // Start and goal.
  bool found = false;
  for (int attempt = 0; attempt < options.max_attempts && !found; ++attempt) {
    Eigen::Vector2d start, goal;
    if (!g.FreePoint(ego_r + options.start_margin, &start) ||
        !g.FreePointNear(start,
                         options.max_path_length,
                         ego_r + options.start_margin,
                         &goal)) {
      continue;
    }
    if ((goal - start).norm() < options.min_path_length * 0.5) continue;
    const GlobalPlanResult plan = planner.Plan(start, goal);
    if (!plan.ok) continue;
    const double length = PathLength(plan.path);
    if (length < options.min_path_length || length > options.max_path_length ||
        !g.PathOnFreeCells(plan.path)) {
      continue;
    }
    r.global_path = plan.path;
    r.global_path_length = length;
    const Eigen::Vector3d ahead =
        PathPoseAt(plan.path, std::min(1.0, 0.5 * length));
    s.config.ego_start.x = start.x();
    s.config.ego_start.y = start.y();
    s.config.ego_start.theta =
        std::atan2(ahead.y() - start.y(), ahead.x() - start.x()) +
        g.Uniform(-options.heading_jitter, options.heading_jitter);
    s.config.ego_goal.x = goal.x();
    s.config.ego_goal.y = goal.y();
    const Eigen::Vector3d end = PathPoseAt(plan.path, length);
    s.config.ego_goal.theta = end.z();
    found = true;
  }
  if (!found) {
    *error = s.name + ": no start/goal pair with a global path of " +
             std::to_string(options.min_path_length) + ".." +
             std::to_string(options.max_path_length) + " m in " +
             std::to_string(options.max_attempts) + " attempts";
    return false;
  }
  const double L = r.global_path_length;
  const Eigen::Vector2d start(s.config.ego_start.x, s.config.ego_start.y);
  const Eigen::Vector2d goal(s.config.ego_goal.x, s.config.ego_goal.y);

  // Objects.
  const int count = g.UniformInt(0, options.max_objects);
  for (int j = 0; j < count; ++j) {
    bool placed = false;
    for (int attempt = 0; attempt < options.max_attempts && !placed;
         ++attempt) {
      sim::ObjectSpec o;
      o.id = j + 1;
      o.radius =
          g.Uniform(options.object_radius_min, options.object_radius_max);
      o.speed = g.Uniform(options.object_speed_min, options.object_speed_max);
      o.start_delay = g.Uniform(0.0, options.object_delay_max);
      const RandomObjectKind kind =
          static_cast<RandomObjectKind>(g.UniformInt(0, 3));
      const double clearance = o.radius + 0.05;
      GlobalPlannerOptions object_planner_options;
      object_planner_options.robot_radius = clearance;
      const GlobalPlanner object_planner(&esdf, object_planner_options);
      std::vector<Eigen::Vector2d> path;
      if (kind == RandomObjectKind::kHeadOn) {
        path = SubPath(r.global_path, 0.0, g.Uniform(0.5 * L, L));
        std::reverse(path.begin(), path.end());
      } else if (kind == RandomObjectKind::kStanding) {
        Eigen::Vector2d p;
        const Eigen::Vector2d c =
            PathPoseAt(r.global_path, g.Uniform(0.3 * L, 0.8 * L)).head<2>();
        if (!g.FreePointNear(c, options.standing_offset, clearance, &p)) {
          continue;
        }
        path = {p};
        o.speed = 0.0;
      } else {
        const Eigen::Vector2d c =
            PathPoseAt(r.global_path, g.Uniform(0.2 * L, 0.9 * L)).head<2>();
        Eigen::Vector2d a, b;
        if (!g.FreePointNear(c, options.crossing_radius, clearance, &a) ||
            !g.FreePointNear(c, options.crossing_radius, clearance, &b)) {
          continue;
        }
        const GlobalPlanResult plan = object_planner.Plan(a, b);
        if (!plan.ok || PathLength(plan.path) < 1.5 ||
            !g.PathOnFreeCells(plan.path)) {
          continue;
        }
        path = plan.path;
        if (kind == RandomObjectKind::kReactive) {
          o.behaviour = sim::ObjectBehaviour::kReactive;
        }
      }
      o.waypoints = ToWaypoints(path);
      // Clear of the ego's start (1 m beyond contact) and, for an object
      // that stays, of the goal.
      const Eigen::Vector2d first(o.waypoints.front().x, o.waypoints.front().y);
      const Eigen::Vector2d last(o.waypoints.back().x, o.waypoints.back().y);
      if ((first - start).norm() < ego_r + o.radius + 1.0) continue;
      if ((last - goal).norm() < ego_r + o.radius + 0.3) continue;
      // Objects do not start on top of each other.
      bool apart = true;
      for (const sim::ObjectSpec& other : s.config.objects) {
        apart = apart && std::hypot(other.waypoints.front().x - first.x(),
                                    other.waypoints.front().y - first.y()) >=
                             other.radius + o.radius + 0.2;
      }
      if (!apart) continue;
      sim::Scenario candidate = s;
      candidate.config.objects.push_back(o);
      candidate.object_lines.push_back(0);
      candidate.object_waypoint_lines.push_back(0);
      try {
        sim::ValidateScenario(candidate, map);
      } catch (const ParseError&) {
        continue;
      }
      s = candidate;
      r.object_kinds.push_back(kind);
      placed = true;
    }
    // An object that does not fit is left out (the count is an upper bound
    // in cramped maps); the draw sequence stays deterministic.
  }

  const double steps =
      std::ceil(L / options.nominal_speed / s.config.dt) + options.extra_steps;
  s.config.max_steps = static_cast<int>(
      std::min(steps, static_cast<double>(std::max(1, options.step_cap))));
  try {
    sim::ValidateScenario(s, map);
  } catch (const ParseError& e) {
    *error = s.name + ": " + e.what();
    return false;
  }
  *out = std::move(r);
  return true;
}

std::string ScenarioFileText(const sim::Scenario& s) {
  const sim::SimulatorConfig& c = s.config;
  std::ostringstream o;
  o << std::setprecision(std::numeric_limits<double>::max_digits10);
  const auto pose = [&](const sim::PlanarPose& p) {
    std::ostringstream t;
    t << std::setprecision(std::numeric_limits<double>::max_digits10) << p.x
      << " " << p.y << " " << p.theta;
    return t.str();
  };
  const auto waypoints = [&](const std::vector<sim::Waypoint>& w) {
    std::ostringstream t;
    t << std::setprecision(std::numeric_limits<double>::max_digits10);
    for (size_t i = 0; i < w.size(); ++i) {
      t << (i ? ", " : "") << w[i].x << " " << w[i].y;
      if (w[i].wait > 0.0) t << " " << w[i].wait;
    }
    return t.str();
  };
  if (!s.name.empty()) o << "name: " << s.name << "\n";
  if (!s.description.empty()) o << "description: " << s.description << "\n";
  o << "map: " << s.map_path << "\n";
  o << "seed: " << c.seed << "\n";
  o << "dt: " << c.dt << "\n";
  o << "max_steps: " << c.max_steps << "\n";
  o << "substeps: " << c.substeps << "\n";
  o << "goal_tolerance: " << c.goal_tolerance << "\n";
  o << "ego_start: " << pose(c.ego_start) << "\n";
  o << "ego_goal: " << pose(c.ego_goal) << "\n";
  if (!s.ego_route.empty())
    o << "ego_route: " << waypoints(s.ego_route) << "\n";
  o << "ego_radius: " << c.ego.radius << "\n";
  o << "ego_max_speed: " << c.ego.max_speed << "\n";
  o << "ego_max_yaw_rate: " << c.ego.max_yaw_rate << "\n";
  const Eigen::Vector3d& t = c.camera.T_body_camera.translation();
  const Eigen::Vector3d z =
      c.camera.T_body_camera.rotation().toRotationMatrix().col(2);
  o << "camera_position: " << t.x() << " " << t.y() << " " << t.z() << "\n";
  o << "camera_tilt: " << std::atan2(-z.z(), z.x()) << "\n";
  o << "camera_hfov_deg: " << c.camera.horizontal_fov * 180.0 / M_PI << "\n";
  o << "camera_vfov_deg: " << c.camera.vertical_fov * 180.0 / M_PI << "\n";
  o << "camera_min_depth: " << c.camera.min_depth << "\n";
  o << "camera_max_depth: " << c.camera.max_depth << "\n";
  o << "depth_sigma: " << c.camera.depth_sigma << "\n";
  o << "landmark_spacing: " << c.landmarks.spacing << "\n";
  o << "landmark_heights:";
  for (double h : c.landmarks.heights) o << " " << h;
  o << "\n";
  const sim::PoseSensorParams& ps = c.pose_sensors;
  o << "odometry_sigma_translation: " << ps.odometry_sigma_translation << "\n";
  o << "odometry_sigma_rotation: " << ps.odometry_sigma_rotation << "\n";
  o << "gps_rate: " << ps.gps_rate << "\n";
  o << "gps_sigma_position: " << ps.gps_sigma_position << "\n";
  o << "gps_sigma_yaw: " << ps.gps_sigma_yaw << "\n";
  for (const sim::ObjectSpec& b : c.objects) {
    o << "object:\n";
    o << "  id: " << b.id << "\n";
    o << "  behaviour: "
      << (b.behaviour == sim::ObjectBehaviour::kReactive ? "reactive" : "path")
      << "\n";
    o << "  radius: " << b.radius << "\n";
    o << "  height: " << b.height << "\n";
    o << "  speed: " << b.speed << "\n";
    o << "  max_accel: " << b.max_accel << "\n";
    o << "  max_yaw_rate: " << b.max_yaw_rate << "\n";
    o << "  start_delay: " << b.start_delay << "\n";
    if (std::isfinite(b.heading)) o << "  heading: " << b.heading << "\n";
    o << "  sensing_range: " << b.sensing_range << "\n";
    o << "  point_rings: " << b.point_rings << "\n";
    o << "  points_per_ring: " << b.points_per_ring << "\n";
    o << "  waypoints: " << waypoints(b.waypoints) << "\n";
  }
  for (const sim::FaultSpec& f : s.faults) {
    o << "fault:\n";
    o << "  kind: " << sim::FaultKindName(f.kind) << "\n";
    o << "  first_frame: " << f.first_frame << "\n";
    o << "  frames: " << f.num_frames << "\n";
    if (f.object_id >= 0) o << "  object: " << f.object_id << "\n";
    o << "  spike_translation: " << f.spike_translation << "\n";
    o << "  spike_yaw: " << f.spike_yaw << "\n";
    o << "  max_iterations: " << f.max_iterations << "\n";
  }
  return o.str();
}

}  // namespace dynojepp
