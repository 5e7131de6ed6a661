#include "dynojepp/sim/scenario.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include "dynojepp/map/map_io.h"
#include "dynojepp/sim/collision.h"

namespace dynojepp {
namespace sim {
namespace {

constexpr double kDegToRad = M_PI / 180.0;

std::string DirectoryOf(const std::string& path) {
  const auto slash = path.find_last_of('/');
  return slash == std::string::npos ? std::string(".") : path.substr(0, slash);
}

std::string Num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// Reads the entries of one section (top level or an object), rejecting
// unknown and duplicated keys, and hands each to its handler.
class SectionReader {
 public:
  using Handler = std::function<void(const KeyValueEntry&)>;

  SectionReader(const KeyValueFile& file, std::string section)
      : file_(file), section_(std::move(section)) {}

  void On(const std::string& key, Handler handler) { handlers_[key] = handler; }

  void Read(const KeyValueEntry& e) {
    auto it = handlers_.find(e.key);
    if (it == handlers_.end()) {
      file_.Fail(e,
                 "unknown key" +
                     (section_.empty() ? std::string() : " in " + section_));
    }
    if (!seen_.insert(e.key).second) file_.Fail(e, "duplicated field");
    it->second(e);
  }

  void Require(const std::vector<std::string>& keys, int header_line) const {
    for (const std::string& key : keys) {
      if (seen_.count(key) == 0) {
        throw ParseError(
            file_.path() +
            (header_line > 0 ? ":" + std::to_string(header_line) : "") + ": " +
            (section_.empty() ? "" : section_ + ": ") + "missing field '" +
            key + "'");
      }
    }
  }

 private:
  const KeyValueFile& file_;
  std::string section_;
  std::map<std::string, Handler> handlers_;
  std::set<std::string> seen_;
};

// Number parsers with range checks. Every number is at most
// kMaxScenarioValue in magnitude (a finite 1e300 would overflow to inf in
// the simulator and the planners).
double Bounded(const KeyValueFile& f, const KeyValueEntry& e, double v) {
  static_assert(kMaxScenarioValue == 1e6, "update the message");
  if (std::abs(v) > kMaxScenarioValue) {
    f.Fail(e, Num(v) + " is beyond the bound |value| <= 1e6");
  }
  return v;
}

double Real(const KeyValueFile& f, const KeyValueEntry& e) {
  return Bounded(f, e, f.ToDouble(e));
}

std::vector<double> Reals(const KeyValueFile& f,
                          const KeyValueEntry& e,
                          int expected_size = -1) {
  const std::vector<double> v = f.ToDoubles(e, expected_size);
  for (double x : v) Bounded(f, e, x);
  return v;
}

double Positive(const KeyValueFile& f, const KeyValueEntry& e) {
  const double v = Real(f, e);
  if (!(v > 0.0)) f.Fail(e, "must be > 0, got " + e.value);
  return v;
}

double NonNegative(const KeyValueFile& f, const KeyValueEntry& e) {
  const double v = Real(f, e);
  if (v < 0.0) f.Fail(e, "must be >= 0, got " + e.value);
  return v;
}

PlanarPose Pose(const KeyValueFile& f, const KeyValueEntry& e) {
  const std::vector<double> v = Reals(f, e, 3);
  PlanarPose p;
  p.x = v[0];
  p.y = v[1];
  p.theta = v[2];
  return p;
}

// "x y [wait], x y [wait], ..."
std::vector<Waypoint> Waypoints(const KeyValueFile& f, const KeyValueEntry& e) {
  std::vector<Waypoint> out;
  std::string text = e.value;
  if (!text.empty() && text.front() == '[') {
    if (text.back() != ']') f.Fail(e, "unterminated '['");
    text = text.substr(1, text.size() - 2);
  }
  std::stringstream groups(text);
  std::string group;
  int index = 0;
  while (std::getline(groups, group, ',')) {
    KeyValueEntry sub = e;
    sub.value = group;
    std::vector<double> v;
    try {
      v = f.ToDoubles(sub);
    } catch (const ParseError&) {
      f.Fail(e,
             "waypoint " + std::to_string(index) +
                 ": expected 'x y' or "
                 "'x y wait', got '" +
                 group + "'");
    }
    if (v.size() != 2 && v.size() != 3) {
      f.Fail(e,
             "waypoint " + std::to_string(index) +
                 ": expected 'x y' or 'x y wait', got '" + group + "'");
    }
    for (double x : v) {
      if (std::abs(x) > kMaxScenarioValue) {
        f.Fail(e,
               "waypoint " + std::to_string(index) + ": " + Num(x) +
                   " is beyond the bound |value| <= 1e6");
      }
    }
    Waypoint w;
    w.x = v[0];
    w.y = v[1];
    w.wait = v.size() == 3 ? v[2] : 0.0;
    if (w.wait < 0.0) {
      f.Fail(e, "waypoint " + std::to_string(index) + ": negative wait");
    }
    out.push_back(w);
    ++index;
  }
  if (out.empty()) f.Fail(e, "needs at least one waypoint");
  return out;
}

void ParseObject(const KeyValueFile& f,
                 const std::vector<KeyValueEntry>& entries,
                 int header_line,
                 Scenario* s) {
  ObjectSpec o;
  int waypoints_line = header_line;
  SectionReader r(f, "object");
  r.On("id", [&](const KeyValueEntry& e) {
    o.id = f.ToInt(e);
    if (o.id < 0) f.Fail(e, "must be >= 0");
  });
  r.On("behaviour", [&](const KeyValueEntry& e) {
    if (e.value == "path") {
      o.behaviour = ObjectBehaviour::kPath;
    } else if (e.value == "reactive") {
      o.behaviour = ObjectBehaviour::kReactive;
    } else {
      f.Fail(e,
             "unknown behaviour '" + e.value +
                 "' (expected 'path' or 'reactive')");
    }
  });
  r.On("radius", [&](const KeyValueEntry& e) { o.radius = Positive(f, e); });
  r.On("height", [&](const KeyValueEntry& e) { o.height = Positive(f, e); });
  r.On("speed", [&](const KeyValueEntry& e) { o.speed = NonNegative(f, e); });
  r.On("max_accel",
       [&](const KeyValueEntry& e) { o.max_accel = Positive(f, e); });
  r.On("max_yaw_rate",
       [&](const KeyValueEntry& e) { o.max_yaw_rate = Positive(f, e); });
  r.On("start_delay",
       [&](const KeyValueEntry& e) { o.start_delay = NonNegative(f, e); });
  r.On("heading", [&](const KeyValueEntry& e) { o.heading = Real(f, e); });
  r.On("sensing_range",
       [&](const KeyValueEntry& e) { o.sensing_range = NonNegative(f, e); });
  r.On("point_rings", [&](const KeyValueEntry& e) {
    o.point_rings = f.ToInt(e);
    if (o.point_rings < 0 || o.point_rings > 100)
      f.Fail(e, "must be in [0, 100]");
  });
  r.On("points_per_ring", [&](const KeyValueEntry& e) {
    o.points_per_ring = f.ToInt(e);
    if (o.points_per_ring < 0 || o.points_per_ring > 1000) {
      f.Fail(e, "must be in [0, 1000]");
    }
  });
  r.On("waypoints", [&](const KeyValueEntry& e) {
    o.waypoints = Waypoints(f, e);
    waypoints_line = e.line;
  });
  for (const KeyValueEntry& e : entries) r.Read(e);
  r.Require({"id", "behaviour", "radius", "speed", "waypoints"}, header_line);
  for (size_t j = 0; j < s->config.objects.size(); ++j) {
    if (s->config.objects[j].id == o.id) {
      throw ParseError(f.path() + ":" + std::to_string(header_line) +
                       ": object: duplicated object id " +
                       std::to_string(o.id));
    }
  }
  s->config.objects.push_back(o);
  s->object_lines.push_back(header_line);
  s->object_waypoint_lines.push_back(waypoints_line);
}

void ParseFault(const KeyValueFile& f,
                const std::vector<KeyValueEntry>& entries,
                int header_line,
                Scenario* s) {
  FaultSpec fault;
  SectionReader r(f, "fault");
  r.On("kind", [&](const KeyValueEntry& e) {
    const std::optional<FaultKind> kind = ParseFaultKind(e.value);
    if (!kind) {
      std::string known;
      for (FaultKind k : AllFaultKinds()) {
        known += (known.empty() ? "" : ", ") + FaultKindName(k);
      }
      f.Fail(e,
             "unknown fault kind '" + e.value + "' (expected " + known + ")");
    }
    fault.kind = *kind;
  });
  // At most 1e8 each, so that first_frame + frames (FaultSpec::end_frame)
  // cannot overflow an int.
  r.On("first_frame", [&](const KeyValueEntry& e) {
    fault.first_frame = f.ToInt(e);
    if (fault.first_frame < 0) f.Fail(e, "must be >= 0");
    if (fault.first_frame > 100000000) f.Fail(e, "must be <= 100000000");
  });
  r.On("frames", [&](const KeyValueEntry& e) {
    fault.num_frames = f.ToInt(e);
    if (fault.num_frames < 1) f.Fail(e, "must be >= 1");
    if (fault.num_frames > 100000000) f.Fail(e, "must be <= 100000000");
  });
  r.On("object", [&](const KeyValueEntry& e) { fault.object_id = f.ToInt(e); });
  r.On("spike_translation",
       [&](const KeyValueEntry& e) { fault.spike_translation = Real(f, e); });
  r.On("spike_yaw",
       [&](const KeyValueEntry& e) { fault.spike_yaw = Real(f, e); });
  r.On("max_iterations", [&](const KeyValueEntry& e) {
    fault.max_iterations = f.ToInt(e);
    if (fault.max_iterations < 0) f.Fail(e, "must be >= 0");
  });
  for (const KeyValueEntry& e : entries) r.Read(e);
  r.Require({"kind", "first_frame", "frames"}, header_line);
  s->faults.push_back(fault);
  s->fault_lines.push_back(header_line);
}

[[noreturn]] void FailAt(const Scenario& s,
                         int line,
                         const std::string& field,
                         const std::string& message) {
  throw ParseError(s.path + ":" + std::to_string(line) + ": " + field + ": " +
                   message);
}

void CheckPoseFree(const Scenario& s,
                   const OccupancyGrid& map,
                   const PlanarPose& p,
                   double radius,
                   int line,
                   const std::string& field) {
  if (!map.InBounds(map.CellRow(p.y), map.CellCol(p.x))) {
    FailAt(s,
           line,
           field,
           "(" + Num(p.x) + ", " + Num(p.y) + ") is outside the map");
  }
  if (DiscHitsOccupied(map, p.x, p.y, radius)) {
    FailAt(s,
           line,
           field,
           "(" + Num(p.x) + ", " + Num(p.y) +
               ") is inside an obstacle (a footprint of radius " + Num(radius) +
               " m overlaps an occupied cell)");
  }
}

// True if a disc of `radius` fits everywhere on the segment a -> b (checked
// every quarter cell).
bool SegmentFree(const OccupancyGrid& map,
                 const Waypoint& a,
                 const Waypoint& b,
                 double radius) {
  const double len = std::hypot(b.x - a.x, b.y - a.y);
  const double steps = std::ceil(len / (0.25 * map.resolution));
  // Callers check both ends inside the map first, so steps is bounded by the
  // map's size; a segment longer than 1e8 quarter cells cannot be in a map.
  if (!(steps <= 1e8)) return false;
  const int n = std::max(1, static_cast<int>(steps));
  for (int q = 0; q <= n; ++q) {
    const double t = static_cast<double>(q) / n;
    if (DiscHitsOccupied(
            map, a.x + t * (b.x - a.x), a.y + t * (b.y - a.y), radius)) {
      return false;
    }
  }
  return true;
}

}  // namespace

Scenario ParseScenario(const std::string& text, const std::string& path) {
  const KeyValueFile f = KeyValueFile::Parse(text, path);
  Scenario s;
  s.path = path;
  SimulatorConfig& c = s.config;
  std::string map_value;
  SectionReader r(f, "");
  r.On("name", [&](const KeyValueEntry& e) { s.name = e.value; });
  r.On("description", [&](const KeyValueEntry& e) { s.description = e.value; });
  r.On("map", [&](const KeyValueEntry& e) {
    if (e.value.empty()) f.Fail(e, "empty map path");
    map_value = e.value;
    s.map_line = e.line;
  });
  r.On("seed", [&](const KeyValueEntry& e) {
    const int seed = f.ToInt(e);
    if (seed < 0) f.Fail(e, "must be >= 0");
    c.seed = static_cast<std::uint32_t>(seed);
  });
  r.On("dt", [&](const KeyValueEntry& e) { c.dt = Positive(f, e); });
  r.On("max_steps", [&](const KeyValueEntry& e) {
    c.max_steps = f.ToInt(e);
    if (c.max_steps <= 0) f.Fail(e, "must be > 0");
  });
  r.On("substeps", [&](const KeyValueEntry& e) {
    c.substeps = f.ToInt(e);
    if (c.substeps < 1 || c.substeps > 1000) f.Fail(e, "must be in [1, 1000]");
  });
  r.On("goal_tolerance",
       [&](const KeyValueEntry& e) { c.goal_tolerance = Positive(f, e); });
  r.On("ego_start", [&](const KeyValueEntry& e) {
    c.ego_start = Pose(f, e);
    s.ego_start_line = e.line;
  });
  r.On("ego_goal", [&](const KeyValueEntry& e) {
    c.ego_goal = Pose(f, e);
    s.ego_goal_line = e.line;
  });
  r.On("ego_route", [&](const KeyValueEntry& e) {
    s.ego_route = Waypoints(f, e);
    s.ego_route_line = e.line;
  });
  r.On("ego_radius",
       [&](const KeyValueEntry& e) { c.ego.radius = Positive(f, e); });
  r.On("ego_max_speed",
       [&](const KeyValueEntry& e) { c.ego.max_speed = Positive(f, e); });
  r.On("ego_max_yaw_rate",
       [&](const KeyValueEntry& e) { c.ego.max_yaw_rate = Positive(f, e); });
  Eigen::Vector3d camera_position = c.camera.T_body_camera.translation();
  double camera_tilt = 0.0;
  r.On("camera_position", [&](const KeyValueEntry& e) {
    const std::vector<double> v = Reals(f, e, 3);
    camera_position = Eigen::Vector3d(v[0], v[1], v[2]);
  });
  r.On("camera_tilt", [&](const KeyValueEntry& e) {
    camera_tilt = Real(f, e);
    if (std::abs(camera_tilt) >= M_PI / 2)
      f.Fail(e, "must be in (-pi/2, pi/2)");
  });
  auto fov = [&](const KeyValueEntry& e) {
    const double deg = Real(f, e);
    if (!(deg > 0.0 && deg < 180.0)) f.Fail(e, "must be in (0, 180) degrees");
    return deg * kDegToRad;
  };
  r.On("camera_hfov_deg",
       [&](const KeyValueEntry& e) { c.camera.horizontal_fov = fov(e); });
  r.On("camera_vfov_deg",
       [&](const KeyValueEntry& e) { c.camera.vertical_fov = fov(e); });
  int depth_line = 0;
  r.On("camera_min_depth", [&](const KeyValueEntry& e) {
    c.camera.min_depth = Positive(f, e);
    depth_line = e.line;
  });
  r.On("camera_max_depth", [&](const KeyValueEntry& e) {
    c.camera.max_depth = Positive(f, e);
    depth_line = e.line;
  });
  r.On("depth_sigma", [&](const KeyValueEntry& e) {
    c.camera.depth_sigma = NonNegative(f, e);
  });
  r.On("landmark_spacing", [&](const KeyValueEntry& e) {
    c.landmarks.spacing = Positive(f, e);
    if (c.landmarks.spacing < 0.01) f.Fail(e, "must be >= 0.01 m");
  });
  r.On("landmark_heights", [&](const KeyValueEntry& e) {
    c.landmarks.heights = Reals(f, e);
    if (c.landmarks.heights.empty()) f.Fail(e, "needs at least one height");
  });
  PoseSensorParams& ps = c.pose_sensors;
  r.On("odometry_sigma_translation", [&](const KeyValueEntry& e) {
    ps.odometry_sigma_translation = NonNegative(f, e);
  });
  r.On("odometry_sigma_rotation", [&](const KeyValueEntry& e) {
    ps.odometry_sigma_rotation = NonNegative(f, e);
  });
  r.On("gps_rate",
       [&](const KeyValueEntry& e) { ps.gps_rate = NonNegative(f, e); });
  r.On("gps_sigma_position", [&](const KeyValueEntry& e) {
    ps.gps_sigma_position = NonNegative(f, e);
  });
  r.On("gps_sigma_yaw",
       [&](const KeyValueEntry& e) { ps.gps_sigma_yaw = NonNegative(f, e); });

  const std::vector<KeyValueEntry>& entries = f.entries();
  for (size_t i = 0; i < entries.size(); ++i) {
    const KeyValueEntry& e = entries[i];
    if (e.indent > 0) {
      f.Fail(e,
             "unexpected indentation (indented keys belong in an "
             "'object:' section)");
    }
    if (e.key == "object") {
      if (!e.value.empty()) f.Fail(e, "a section header takes no value");
      std::vector<KeyValueEntry> section;
      while (i + 1 < entries.size() && entries[i + 1].indent > 0) {
        section.push_back(entries[++i]);
      }
      ParseObject(f, section, e.line, &s);
      continue;
    }
    if (e.key == "fault") {
      if (!e.value.empty()) f.Fail(e, "a section header takes no value");
      std::vector<KeyValueEntry> section;
      while (i + 1 < entries.size() && entries[i + 1].indent > 0) {
        section.push_back(entries[++i]);
      }
      ParseFault(f, section, e.line, &s);
      continue;
    }
    r.Read(e);
  }
  r.Require({"map", "seed", "max_steps", "ego_start", "ego_goal"}, 0);
  for (size_t j = 0; j < s.faults.size(); ++j) {
    const FaultSpec& fault = s.faults[j];
    if (fault.kind != FaultKind::kObjectOcclusion || fault.object_id < 0) {
      continue;
    }
    bool known = false;
    for (const ObjectSpec& o : c.objects)
      known = known || o.id == fault.object_id;
    if (!known) {
      throw ParseError(path + ":" + std::to_string(s.fault_lines[j]) +
                       ": fault: object: no object with id " +
                       std::to_string(fault.object_id));
    }
  }
  if (c.camera.min_depth >= c.camera.max_depth) {
    throw ParseError(path + ":" + std::to_string(depth_line) +
                     ": camera_min_depth: must be < camera_max_depth");
  }
  c.camera.T_body_camera =
      CameraModel::MountedCamera(camera_position, camera_tilt);
  s.map_path = map_value.front() == '/' ? map_value
                                        : DirectoryOf(path) + "/" + map_value;
  return s;
}

Scenario ReadScenario(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ParseError(path + ": cannot open file");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return ParseScenario(buffer.str(), path);
}

void ValidateScenario(const Scenario& s, const OccupancyGrid& map) {
  const SimulatorConfig& c = s.config;
  CheckPoseFree(
      s, map, c.ego_start, c.ego.radius, s.ego_start_line, "ego_start");
  CheckPoseFree(s, map, c.ego_goal, c.ego.radius, s.ego_goal_line, "ego_goal");
  // Every point first (a point far outside the map would make its segment
  // check needlessly long), then the segments.
  for (size_t i = 0; i < s.ego_route.size(); ++i) {
    PlanarPose p;
    p.x = s.ego_route[i].x;
    p.y = s.ego_route[i].y;
    CheckPoseFree(s,
                  map,
                  p,
                  c.ego.radius,
                  s.ego_route_line,
                  "ego_route point " + std::to_string(i));
  }
  for (size_t i = 0; i + 1 < s.ego_route.size(); ++i) {
    if (!SegmentFree(map, s.ego_route[i], s.ego_route[i + 1], c.ego.radius)) {
      FailAt(s,
             s.ego_route_line,
             "ego_route",
             "the segment from point " + std::to_string(i) + " to " +
                 std::to_string(i + 1) + " passes through an obstacle");
    }
  }
  for (size_t j = 0; j < c.objects.size(); ++j) {
    const ObjectSpec& o = c.objects[j];
    const int line = s.object_waypoint_lines[j];
    for (size_t i = 0; i < o.waypoints.size(); ++i) {
      const Waypoint& w = o.waypoints[i];
      const std::string where = "object " + std::to_string(o.id) +
                                " waypoint " + std::to_string(i) + " (" +
                                Num(w.x) + ", " + Num(w.y) + ")";
      if (!map.InBounds(map.CellRow(w.y), map.CellCol(w.x))) {
        FailAt(s, line, "waypoints", where + " is outside the map");
      }
      if (DiscHitsOccupied(map, w.x, w.y, o.radius)) {
        FailAt(s,
               line,
               "waypoints",
               where + " is inside a wall (a body of radius " + Num(o.radius) +
                   " m overlaps an occupied cell)");
      }
    }
    for (size_t i = 0; i + 1 < o.waypoints.size(); ++i) {
      if (!SegmentFree(map, o.waypoints[i], o.waypoints[i + 1], o.radius)) {
        FailAt(s,
               line,
               "waypoints",
               "object " + std::to_string(o.id) +
                   ": the segment from waypoint " + std::to_string(i) + " to " +
                   std::to_string(i + 1) + " passes through an obstacle");
      }
    }
    if (DiscsOverlap(c.ego_start.x,
                     c.ego_start.y,
                     c.ego.radius,
                     o.waypoints[0].x,
                     o.waypoints[0].y,
                     o.radius)) {
      FailAt(s,
             line,
             "waypoints",
             "object " + std::to_string(o.id) +
                 " starts overlapping the ego robot's start");
    }
  }
}

Scenario LoadScenario(const std::string& path, OccupancyGrid* map) {
  Scenario s = ReadScenario(path);
  try {
    *map = LoadOccupancyGrid(s.map_path);
  } catch (const ParseError& error) {
    FailAt(s, s.map_line, "map", std::string("cannot load: ") + error.what());
  }
  ValidateScenario(s, *map);
  return s;
}

}  // namespace sim
}  // namespace dynojepp
