#include "dynojepp/io/measurement_dataset.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include "dynojepp/io/text_file.h"

namespace dynojepp {
namespace {

constexpr double kUnitQuaternionTolerance = 1e-6;

// ---------------------------------------------------------------- writing --

std::string Num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}

std::string PoseText(const SE3d& T) {
  const Eigen::Vector3d& t = T.translation();
  const Eigen::Quaterniond& q = T.rotation();
  return Num(t.x()) + " " + Num(t.y()) + " " + Num(t.z()) + " " + Num(q.x()) +
         " " + Num(q.y()) + " " + Num(q.z()) + " " + Num(q.w());
}

// "key: value" such that the header reader gives `value` back exactly: as
// is, else in single or double quotes (a '#' would start a comment, outer
// quotes would be stripped); std::invalid_argument if no form does.
std::string HeaderLine(const std::string& key, const std::string& value) {
  for (const std::string& form :
       {value, "'" + value + "'", "\"" + value + "\""}) {
    const std::string line = key + ": " + form + "\n";
    try {
      const KeyValueFile f = KeyValueFile::Parse(line, "dataset.yaml");
      if (f.entries().size() == 1 && f.entries()[0].value == value) {
        return line;
      }
    } catch (const ParseError&) {
    }
  }
  throw std::invalid_argument("WriteMeasurementDataset: " + key + " '" + value +
                              "' cannot be written in dataset.yaml");
}

// ---------------------------------------------------------------- reading --

// One data line of a line file, split into columns.
class LineFile {
 public:
  LineFile(const std::string& dir, const std::string& name, bool required)
      : name_(name) {
    const std::string path = dir + "/" + name;
    std::ifstream in(path, std::ios::binary);
    if (!in) {
      if (required) throw ParseError(name + ": missing (" + path + ")");
      return;
    }
    exists_ = true;
    std::string line;
    int number = 0;
    while (std::getline(in, line)) {
      ++number;
      if (!line.empty() && line.back() == '\r') line.pop_back();
      const size_t first = line.find_first_not_of(" \t");
      if (first == std::string::npos || line[first] == '#') continue;
      std::istringstream ss(line);
      std::vector<std::string> columns;
      std::string c;
      while (ss >> c) columns.push_back(c);
      lines_.push_back({number, std::move(columns)});
    }
    if (!in.eof()) throw ParseError(name + ": read error");
  }

  struct Line {
    int number = 0;
    std::vector<std::string> columns;
  };
  bool exists() const { return exists_; }
  const std::string& name() const { return name_; }
  const std::vector<Line>& lines() const { return lines_; }

  [[noreturn]] void Fail(const Line& l, const std::string& message) const {
    throw ParseError(name_ + ":" + std::to_string(l.number) + ": " + message);
  }
  [[noreturn]] void FailColumn(const Line& l,
                               int column,
                               const std::string& label,
                               const std::string& message) const {
    Fail(l,
         "column " + std::to_string(column + 1) + " (" + label +
             "): " + message);
  }

  void CheckColumns(const Line& l, const std::string& layout) const {
    std::istringstream ss(layout);
    int expected = 0;
    std::string w;
    while (ss >> w) ++expected;
    if (static_cast<int>(l.columns.size()) != expected) {
      Fail(l,
           "expected " + std::to_string(expected) + " columns (" + layout +
               "), found " + std::to_string(l.columns.size()));
    }
  }

  // A finite number; |v| <= kMaxDatasetValue unless `bounded` is false
  // (times).
  double Double(const Line& l,
                int column,
                const std::string& label,
                bool bounded = true) const {
    const std::string& s = l.columns[column];
    errno = 0;
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    if (end == s.c_str() || *end != '\0') {
      FailColumn(l, column, label, "expected a number, found '" + s + "'");
    }
    if (!std::isfinite(v)) {
      FailColumn(l, column, label, "not finite ('" + s + "')");
    }
    static_assert(kMaxDatasetValue == 1e6, "update the message");
    if (bounded && std::abs(v) > kMaxDatasetValue) {
      FailColumn(
          l, column, label, "'" + s + "' is beyond the bound |value| <= 1e6");
    }
    return v;
  }

  int64_t Int(const Line& l, int column, const std::string& label) const {
    const std::string& s = l.columns[column];
    errno = 0;
    char* end = nullptr;
    const long long v = std::strtoll(s.c_str(), &end, 10);
    if (end == s.c_str() || *end != '\0' || errno == ERANGE) {
      FailColumn(l, column, label, "expected an integer, found '" + s + "'");
    }
    return static_cast<int64_t>(v);
  }

  // Seven columns tx ty tz qx qy qz qw from `first`; the quaternion must be
  // unit within kUnitQuaternionTolerance.
  SE3d Pose(const Line& l, int first) const {
    static const char* kLabels[7] = {"tx", "ty", "tz", "qx", "qy", "qz", "qw"};
    double v[7];
    for (int i = 0; i < 7; ++i) v[i] = Double(l, first + i, kLabels[i]);
    const Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
    const double n = q.norm();
    if (std::abs(n - 1.0) > kUnitQuaternionTolerance) {
      FailColumn(l,
                 first + 3,
                 "qx qy qz qw",
                 "quaternion is not unit (norm " + Num(n) + ")");
    }
    return SE3d(q, Eigen::Vector3d(v[0], v[1], v[2]));
  }

 private:
  std::string name_;
  bool exists_ = false;
  std::vector<Line> lines_;
};

// Fails unless x is finite and |x| <= kMaxDatasetValue.
void CheckBound(const KeyValueFile& kv, const KeyValueEntry& e, double x) {
  static_assert(kMaxDatasetValue == 1e6, "update the messages");
  if (!std::isfinite(x)) kv.Fail(e, "not finite");
  if (std::abs(x) > kMaxDatasetValue) {
    char buf[32];
    std::snprintf(buf, sizeof(buf), "%g", x);
    kv.Fail(e, std::string(buf) + " is beyond the bound |value| <= 1e6");
  }
}

SE3d HeaderPose(const KeyValueFile& kv, const KeyValueEntry& e) {
  const std::vector<double> v = kv.ToDoubles(e, 7);
  for (double x : v) CheckBound(kv, e, x);
  const Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
  if (std::abs(q.norm() - 1.0) > kUnitQuaternionTolerance) {
    kv.Fail(e, "quaternion is not unit (norm " + Num(q.norm()) + ")");
  }
  return SE3d(q, Eigen::Vector3d(v[0], v[1], v[2]));
}

double NonNegative(const KeyValueFile& kv, const std::string& key) {
  const KeyValueEntry& e = kv.Require(key);
  const double v = kv.ToDouble(e);
  if (!std::isfinite(v) || v < 0.0) kv.Fail(e, "expected a number >= 0");
  CheckBound(kv, e, v);
  return v;
}

std::optional<Eigen::Vector3d> OptionalPlanar(const KeyValueFile& kv,
                                              const std::string& key) {
  const KeyValueEntry* e = kv.Find(key);
  if (e == nullptr) return std::nullopt;
  const std::vector<double> v = kv.ToDoubles(*e, 3);
  for (double x : v) CheckBound(kv, *e, x);
  return Eigen::Vector3d(v[0], v[1], v[2]);
}

void ReadHeader(const std::string& dir, MeasurementDataset* d) {
  // Errors name "dataset.yaml:line", not the full path.
  std::ifstream in(dir + "/dataset.yaml", std::ios::binary);
  if (!in) throw ParseError("dataset.yaml: missing (" + dir + "/dataset.yaml)");
  std::stringstream text;
  text << in.rdbuf();
  const KeyValueFile h = KeyValueFile::Parse(text.str(), "dataset.yaml");
  const KeyValueEntry& format = h.Require("format");
  if (format.value != "dynojepp_measurements") {
    h.Fail(format,
           "expected 'dynojepp_measurements', found '" + format.value + "'");
  }
  const KeyValueEntry& version = h.Require("version");
  if (h.ToInt(version) != 1) h.Fail(version, "unsupported version");
  if (const KeyValueEntry* e = h.Find("name")) d->name = e->value;
  const KeyValueEntry& dt = h.Require("dt");
  d->dt = h.ToDouble(dt);
  if (!std::isfinite(d->dt) || d->dt <= 0.0) h.Fail(dt, "expected dt > 0");
  CheckBound(h, dt, d->dt);
  d->T_body_camera = HeaderPose(h, h.Require("T_body_camera"));
  d->initial_pose = HeaderPose(h, h.Require("initial_pose"));
  d->noise.depth_sigma = NonNegative(h, "depth_sigma");
  d->noise.lateral_sigma = NonNegative(h, "lateral_sigma");
  d->noise.odometry_sigma_translation =
      NonNegative(h, "odometry_sigma_translation");
  d->noise.odometry_sigma_rotation = NonNegative(h, "odometry_sigma_rotation");
  d->noise.gps_sigma_position = NonNegative(h, "gps_sigma_position");
  d->noise.gps_sigma_yaw = NonNegative(h, "gps_sigma_yaw");
  if (d->noise.depth_sigma <= 0.0 && d->noise.lateral_sigma <= 0.0) {
    h.Fail(h.Require("lateral_sigma"),
           "depth_sigma and lateral_sigma are both 0 (singular covariance)");
  }
  const KeyValueEntry& objects = h.Require("objects");
  d->object_ids.clear();
  if (objects.value != "none") {
    for (double v : h.ToDoubles(objects)) {
      if (!std::isfinite(v) || v < 0 || v != std::floor(v)) {
        h.Fail(objects, "expected integer ids >= 0 or 'none'");
      }
      // Read as doubles: beyond 2^53 an id is not exact (and past 2^63 not
      // an int64_t at all).
      if (v > 9007199254740992.0) {
        h.Fail(objects, "object id too large (at most 2^53)");
      }
      d->object_ids.push_back(static_cast<int64_t>(v));
    }
    std::vector<int64_t> sorted = d->object_ids;
    std::sort(sorted.begin(), sorted.end());
    if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end()) {
      h.Fail(objects, "duplicate object id");
    }
    d->object_ids = sorted;
  }
  d->has_ground_truth = h.ToBool(h.Require("ground_truth"));
  if (const KeyValueEntry* e = h.Find("map")) d->map = e->value;
  d->start = OptionalPlanar(h, "start");
  d->goal = OptionalPlanar(h, "goal");
  for (const auto& [key, value] :
       {std::make_pair("ego_radius", &d->ego_radius),
        std::make_pair("ego_max_speed", &d->ego_max_speed),
        std::make_pair("ego_max_yaw_rate", &d->ego_max_yaw_rate)}) {
    if (h.Find(key) != nullptr) *value = NonNegative(h, key);
  }
  d->object_radii.clear();
  if (const KeyValueEntry* e = h.Find("object_radii")) {
    const std::vector<double> r =
        h.ToDoubles(*e, static_cast<int>(d->object_ids.size()));
    for (size_t i = 0; i < r.size(); ++i) {
      if (!std::isfinite(r[i]) || r[i] <= 0.0) {
        h.Fail(*e, "expected radii > 0, one per object");
      }
      CheckBound(h, *e, r[i]);
      d->object_radii[d->object_ids[i]] = r[i];
    }
  }
}

std::string IdList(const std::vector<int64_t>& ids) {
  if (ids.empty()) return "none";
  std::string s;
  for (int64_t id : ids) s += (s.empty() ? "" : " ") + std::to_string(id);
  return s;
}

// Checks that `frame` (column 0 of l) is a frame of frames.txt and not
// before the previous line's frame; returns its index.
size_t FrameIndex(const LineFile& f,
                  const LineFile::Line& l,
                  const MeasurementDataset& d,
                  int64_t* previous,
                  bool strictly_increasing) {
  const int64_t k = f.Int(l, 0, "frame");
  const int64_t first = d.frames.front().frame;
  const int64_t last = d.frames.back().frame;
  if (k < first || k > last) {
    f.FailColumn(l,
                 0,
                 "frame",
                 "frame " + std::to_string(k) + " is not in frames.txt (" +
                     std::to_string(first) + ".." + std::to_string(last) + ")");
  }
  if (k < *previous || (strictly_increasing && k == *previous)) {
    f.FailColumn(l,
                 0,
                 "frame",
                 "frame " + std::to_string(k) + " out of order (after frame " +
                     std::to_string(*previous) + ")");
  }
  *previous = k;
  return static_cast<size_t>(k - first);
}

MeasurementDataset Read(const std::string& dir) {
  MeasurementDataset d;
  ReadHeader(dir, &d);
  const std::set<int64_t> objects(d.object_ids.begin(), d.object_ids.end());
  const std::string declared =
      "(dataset.yaml declares objects " + IdList(d.object_ids) + ")";

  // frames.txt
  {
    const LineFile f(dir, "frames.txt", true);
    for (const LineFile::Line& l : f.lines()) {
      f.CheckColumns(l, "frame time");
      DatasetFrame frame;
      frame.frame = f.Int(l, 0, "frame");
      // Keeps frame +- 1 representable everywhere below.
      constexpr int64_t kMaxFrame = int64_t{1} << 62;
      if (frame.frame < -kMaxFrame || frame.frame > kMaxFrame) {
        f.FailColumn(l, 0, "frame", "out of range (|frame| <= 2^62)");
      }
      frame.time = f.Double(l, 1, "time", /*bounded=*/false);
      if (!d.frames.empty()) {
        const DatasetFrame& prev = d.frames.back();
        if (frame.frame <= prev.frame) {
          f.FailColumn(l,
                       0,
                       "frame",
                       "frame " + std::to_string(frame.frame) +
                           " out of order (after frame " +
                           std::to_string(prev.frame) + ")");
        }
        if (frame.frame != prev.frame + 1) {
          f.FailColumn(l,
                       0,
                       "frame",
                       "frames " + std::to_string(prev.frame + 1) + ".." +
                           std::to_string(frame.frame - 1) + " missing");
        }
        if (!(frame.time > prev.time)) {
          f.FailColumn(l, 1, "time", "time does not increase");
        }
      }
      d.frames.push_back(frame);
    }
    if (d.frames.empty()) throw ParseError("frames.txt: no frames");
  }

  // odometry.txt: one line per frame after the first, in order.
  {
    const LineFile f(dir, "odometry.txt", true);
    int64_t previous = d.frames.front().frame;
    for (const LineFile::Line& l : f.lines()) {
      f.CheckColumns(l, "frame tx ty tz qx qy qz qw");
      const int64_t expected = previous + 1;
      const size_t i = FrameIndex(f, l, d, &previous, true);
      if (d.frames[i].frame != expected) {
        f.FailColumn(l,
                     0,
                     "frame",
                     "odometry of frame " + std::to_string(expected) +
                         " missing (found frame " +
                         std::to_string(d.frames[i].frame) + ")");
      }
      d.frames[i].odometry = f.Pose(l, 1);
    }
    if (previous != d.frames.back().frame) {
      throw ParseError("odometry.txt: truncated: odometry of frame " +
                       std::to_string(previous + 1) + " missing (frames.txt " +
                       "ends at frame " +
                       std::to_string(d.frames.back().frame) + ")");
    }
  }

  // points.txt
  {
    const LineFile f(dir, "points.txt", true);
    int64_t previous = d.frames.front().frame;
    std::map<int64_t, int64_t> track_object;
    std::set<int64_t> tracks_in_frame;
    int64_t tracks_frame = previous - 1;
    for (const LineFile::Line& l : f.lines()) {
      f.CheckColumns(l, "frame track object x y z");
      const size_t i = FrameIndex(f, l, d, &previous, false);
      DatasetPoint p;
      p.track_id = f.Int(l, 1, "track");
      p.object_id = f.Int(l, 2, "object");
      if (p.object_id != kStaticObject && objects.count(p.object_id) == 0) {
        f.FailColumn(l,
                     2,
                     "object",
                     "unknown object id " + std::to_string(p.object_id) + " " +
                         declared);
      }
      const auto it = track_object.emplace(p.track_id, p.object_id).first;
      if (it->second != p.object_id) {
        f.FailColumn(l,
                     2,
                     "object",
                     "track " + std::to_string(p.track_id) +
                         " changes object (was " + std::to_string(it->second) +
                         ")");
      }
      if (d.frames[i].frame != tracks_frame) {
        tracks_in_frame.clear();
        tracks_frame = d.frames[i].frame;
      }
      if (!tracks_in_frame.insert(p.track_id).second) {
        f.FailColumn(l,
                     1,
                     "track",
                     "track " + std::to_string(p.track_id) +
                         " observed twice in frame " +
                         std::to_string(tracks_frame));
      }
      p.p_camera = Eigen::Vector3d(
          f.Double(l, 3, "x"), f.Double(l, 4, "y"), f.Double(l, 5, "z"));
      d.frames[i].points.push_back(p);
    }
  }

  // gps.txt (optional)
  {
    const LineFile f(dir, "gps.txt", false);
    int64_t previous = d.frames.front().frame - 1;
    for (const LineFile::Line& l : f.lines()) {
      f.CheckColumns(l, "frame x y z yaw");
      const size_t i = FrameIndex(f, l, d, &previous, true);
      DatasetGlobalPose g;
      g.p_world = Eigen::Vector3d(
          f.Double(l, 1, "x"), f.Double(l, 2, "y"), f.Double(l, 3, "z"));
      g.yaw = f.Double(l, 4, "yaw");
      d.frames[i].global_pose = g;
    }
  }

  // velocity.txt (optional; then every frame)
  {
    const LineFile f(dir, "velocity.txt", false);
    int64_t previous = d.frames.front().frame - 1;
    for (const LineFile::Line& l : f.lines()) {
      f.CheckColumns(l, "frame v omega");
      const int64_t expected = previous + 1;
      const size_t i = FrameIndex(f, l, d, &previous, true);
      if (d.frames[i].frame != expected) {
        f.FailColumn(
            l,
            0,
            "frame",
            "velocity of frame " + std::to_string(expected) + " missing");
      }
      d.frames[i].velocity =
          Eigen::Vector2d(f.Double(l, 1, "v"), f.Double(l, 2, "omega"));
    }
    if (f.exists() && previous != d.frames.back().frame) {
      throw ParseError("velocity.txt: truncated: velocity of frame " +
                       std::to_string(previous + 1) + " missing");
    }
  }

  // groundtruth.txt and objects_gt.txt
  {
    const LineFile f(dir, "groundtruth.txt", d.has_ground_truth);
    if (f.exists() && !d.has_ground_truth) {
      throw ParseError(
          "groundtruth.txt: present but dataset.yaml says ground_truth: false");
    }
    int64_t previous = d.frames.front().frame - 1;
    for (const LineFile::Line& l : f.lines()) {
      f.CheckColumns(l, "frame tx ty tz qx qy qz qw");
      const int64_t expected = previous + 1;
      const size_t i = FrameIndex(f, l, d, &previous, true);
      if (d.frames[i].frame != expected) {
        f.FailColumn(
            l,
            0,
            "frame",
            "ground truth of frame " + std::to_string(expected) + " missing");
      }
      d.frames[i].T_world_body = f.Pose(l, 1);
    }
    if (d.has_ground_truth && previous != d.frames.back().frame) {
      throw ParseError("groundtruth.txt: truncated: ground truth of frame " +
                       std::to_string(previous + 1) + " missing (frames.txt " +
                       "ends at frame " +
                       std::to_string(d.frames.back().frame) + ")");
    }
  }
  {
    const LineFile f(dir, "objects_gt.txt", false);
    if (f.exists() && !d.has_ground_truth) {
      throw ParseError(
          "objects_gt.txt: present but dataset.yaml says ground_truth: false");
    }
    int64_t previous = d.frames.front().frame;
    int64_t seen_frame = previous - 1;
    std::set<int64_t> seen;
    for (const LineFile::Line& l : f.lines()) {
      f.CheckColumns(l, "frame object tx ty tz qx qy qz qw");
      const size_t i = FrameIndex(f, l, d, &previous, false);
      DatasetObjectPose o;
      o.object_id = f.Int(l, 1, "object");
      if (objects.count(o.object_id) == 0) {
        f.FailColumn(l,
                     1,
                     "object",
                     "unknown object id " + std::to_string(o.object_id) + " " +
                         declared);
      }
      if (d.frames[i].frame != seen_frame) {
        seen.clear();
        seen_frame = d.frames[i].frame;
      }
      if (!seen.insert(o.object_id).second) {
        f.FailColumn(l,
                     1,
                     "object",
                     "object " + std::to_string(o.object_id) +
                         " twice in frame " + std::to_string(seen_frame));
      }
      o.T_world_object = f.Pose(l, 2);
      d.frames[i].objects.push_back(o);
    }
  }
  return d;
}

}  // namespace

void WriteMeasurementDataset(const MeasurementDataset& d,
                             const std::string& dir) {
  if (d.frames.empty()) {
    throw std::invalid_argument("WriteMeasurementDataset: no frames");
  }
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error(dir + ": cannot create: " + ec.message());

  std::string h;
  h += "# dynojepp measurement dataset (README: \"Recorded datasets\")\n";
  h += "format: dynojepp_measurements\n";
  h += "version: 1\n";
  if (!d.name.empty()) h += HeaderLine("name", d.name);
  h += "dt: " + Num(d.dt) + "\n";
  h += "T_body_camera: " + PoseText(d.T_body_camera) + "\n";
  h += "initial_pose: " + PoseText(d.initial_pose) + "\n";
  h += "depth_sigma: " + Num(d.noise.depth_sigma) + "\n";
  h += "lateral_sigma: " + Num(d.noise.lateral_sigma) + "\n";
  h +=
      "odometry_sigma_translation: " + Num(d.noise.odometry_sigma_translation) +
      "\n";
  h +=
      "odometry_sigma_rotation: " + Num(d.noise.odometry_sigma_rotation) + "\n";
  h += "gps_sigma_position: " + Num(d.noise.gps_sigma_position) + "\n";
  h += "gps_sigma_yaw: " + Num(d.noise.gps_sigma_yaw) + "\n";
  std::vector<int64_t> ids = d.object_ids;
  std::sort(ids.begin(), ids.end());
  h += "objects: " + IdList(ids) + "\n";
  h += std::string("ground_truth: ") + (d.has_ground_truth ? "true" : "false") +
       "\n";
  if (!d.map.empty()) h += HeaderLine("map", d.map);
  auto planar = [](const Eigen::Vector3d& v) {
    return Num(v.x()) + " " + Num(v.y()) + " " + Num(v.z());
  };
  if (d.start) h += "start: " + planar(*d.start) + "\n";
  if (d.goal) h += "goal: " + planar(*d.goal) + "\n";
  if (d.ego_radius > 0) h += "ego_radius: " + Num(d.ego_radius) + "\n";
  if (d.ego_max_speed > 0) {
    h += "ego_max_speed: " + Num(d.ego_max_speed) + "\n";
  }
  if (d.ego_max_yaw_rate > 0) {
    h += "ego_max_yaw_rate: " + Num(d.ego_max_yaw_rate) + "\n";
  }
  if (!d.object_radii.empty()) {
    h += "object_radii:";
    for (int64_t id : ids) {
      const auto it = d.object_radii.find(id);
      if (it == d.object_radii.end()) {
        throw std::invalid_argument(
            "WriteMeasurementDataset: no radius for object " +
            std::to_string(id));
      }
      h += " " + Num(it->second);
    }
    h += "\n";
  }

  std::string frames = "# frame time\n";
  std::string odometry = "# frame tx ty tz qx qy qz qw (T_prev_curr)\n";
  std::string points =
      "# frame track object x y z (camera frame; object -1 = "
      "static)\n";
  std::string gps = "# frame x y z yaw\n";
  std::string velocity = "# frame v omega (executed over the last step)\n";
  const bool has_velocity = d.frames.front().velocity.has_value();
  std::string gt = "# frame tx ty tz qx qy qz qw (T_world_body)\n";
  std::string objects_gt =
      "# frame object tx ty tz qx qy qz qw (T_world_object)\n";
  bool any_gps = false;
  bool any_objects_gt = false;
  for (size_t i = 0; i < d.frames.size(); ++i) {
    const DatasetFrame& f = d.frames[i];
    const std::string k = std::to_string(f.frame);
    frames += k + " " + Num(f.time) + "\n";
    if (i > 0) {
      if (!f.odometry) {
        throw std::invalid_argument("WriteMeasurementDataset: frame " + k +
                                    " has no odometry");
      }
      odometry += k + " " + PoseText(*f.odometry) + "\n";
    }
    for (const DatasetPoint& p : f.points) {
      points += k + " " + std::to_string(p.track_id) + " " +
                std::to_string(p.object_id) + " " + Num(p.p_camera.x()) + " " +
                Num(p.p_camera.y()) + " " + Num(p.p_camera.z()) + "\n";
    }
    if (f.global_pose) {
      any_gps = true;
      const DatasetGlobalPose& g = *f.global_pose;
      gps += k + " " + Num(g.p_world.x()) + " " + Num(g.p_world.y()) + " " +
             Num(g.p_world.z()) + " " + Num(g.yaw) + "\n";
    }
    if (f.velocity.has_value() != has_velocity) {
      throw std::invalid_argument(
          "WriteMeasurementDataset: velocity given for some frames only");
    }
    if (has_velocity) {
      velocity +=
          k + " " + Num(f.velocity->x()) + " " + Num(f.velocity->y()) + "\n";
    }
    if (d.has_ground_truth) {
      if (!f.T_world_body) {
        throw std::invalid_argument("WriteMeasurementDataset: frame " + k +
                                    " has no ground truth");
      }
      gt += k + " " + PoseText(*f.T_world_body) + "\n";
      for (const DatasetObjectPose& o : f.objects) {
        any_objects_gt = true;
        objects_gt += k + " " + std::to_string(o.object_id) + " " +
                      PoseText(o.T_world_object) + "\n";
      }
    }
  }
  WriteTextFileOrThrow(dir + "/dataset.yaml", h);
  WriteTextFileOrThrow(dir + "/frames.txt", frames);
  WriteTextFileOrThrow(dir + "/odometry.txt", odometry);
  WriteTextFileOrThrow(dir + "/points.txt", points);
  std::filesystem::remove(dir + "/gps.txt", ec);
  std::filesystem::remove(dir + "/velocity.txt", ec);
  if (has_velocity) WriteTextFileOrThrow(dir + "/velocity.txt", velocity);
  std::filesystem::remove(dir + "/groundtruth.txt", ec);
  std::filesystem::remove(dir + "/objects_gt.txt", ec);
  if (any_gps) WriteTextFileOrThrow(dir + "/gps.txt", gps);
  if (d.has_ground_truth) WriteTextFileOrThrow(dir + "/groundtruth.txt", gt);
  if (any_objects_gt) WriteTextFileOrThrow(dir + "/objects_gt.txt", objects_gt);
  // The writer promises a readable dataset: check it with the reader.
  try {
    Read(dir);
  } catch (const ParseError& e) {
    throw std::invalid_argument(std::string("WriteMeasurementDataset: ") +
                                e.what());
  }
}

MeasurementDataset ReadMeasurementDataset(const std::string& dir) {
  return Read(dir);
}

Status ValidateMeasurementDataset(const std::string& dir) {
  try {
    Read(dir);
  } catch (const ParseError& e) {
    return Status::Error(e.what());
  }
  return Status::Ok();
}

std::string ResolveDatasetMap(const MeasurementDataset& dataset,
                              const std::string& dir) {
  if (dataset.map.empty()) return "";
  const std::filesystem::path p(dataset.map);
  if (p.is_absolute()) return p.string();
  return (std::filesystem::path(dir) / p).lexically_normal().string();
}

EstimatorOptions DatasetEstimatorOptions(const MeasurementDataset& dataset) {
  EstimatorOptions options;
  options.T_body_camera = dataset.T_body_camera;
  options.initial_pose = dataset.initial_pose;
  return options;
}

Eigen::Matrix3d DatasetPointCovariance(const DatasetNoise& noise,
                                       const Eigen::Vector3d& p) {
  // The depth z moves the point along its ray p / z.
  const Eigen::Vector3d u = p / std::max(p.z(), 1e-6);
  return noise.depth_sigma * noise.depth_sigma * u * u.transpose() +
         noise.lateral_sigma * noise.lateral_sigma *
             Eigen::Matrix3d::Identity();
}

FrameInput ToFrameInput(const DatasetNoise& noise, const DatasetFrame& frame) {
  FrameInput in;
  in.frame = frame.frame;
  if (frame.odometry) {
    OdometryMeasurement odo;
    odo.T_prev_curr = *frame.odometry;
    const double st = std::max(noise.odometry_sigma_translation, 1e-4);
    const double sr = std::max(noise.odometry_sigma_rotation, 1e-5);
    Vector6d d;
    d << st * st, st * st, st * st, sr * sr, sr * sr, sr * sr;
    odo.covariance = d.asDiagonal();
    in.odometry = odo;
  }
  in.points.reserve(frame.points.size());
  for (const DatasetPoint& p : frame.points) {
    PointObservation o;
    o.track_id = p.track_id;
    o.object_id = p.object_id;
    o.p_camera = p.p_camera;
    o.covariance = DatasetPointCovariance(noise, p.p_camera);
    in.points.push_back(o);
  }
  if (frame.global_pose) {
    GlobalPoseMeasurement g;
    g.p_world = frame.global_pose->p_world;
    const double sp = std::max(noise.gps_sigma_position, 1e-4);
    g.position_covariance = sp * sp * Eigen::Matrix3d::Identity();
    g.has_yaw = noise.gps_sigma_yaw > 0.0;
    g.yaw = frame.global_pose->yaw;
    g.yaw_sigma = std::max(noise.gps_sigma_yaw, 1e-4);
    in.global_pose = g;
  }
  return in;
}

}  // namespace dynojepp
