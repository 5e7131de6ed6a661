#include "dynojepp/io/vdo_dataset.h"

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "Eigen/Geometry"
#include "opencv2/imgcodecs.hpp"

namespace dynojepp {
namespace {

namespace fs = std::filesystem;

constexpr double kPi = 3.14159265358979323846;

std::string FrameName(int i) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%06d", i);
  return buffer;
}

std::string Where(const std::string& path, int line) {
  return path + ":" + std::to_string(line) + ": ";
}

std::string ReadWholeFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ParseError(path + ": cannot open file");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

// Whitespace-separated tokens of one line.
std::vector<std::string> Tokens(const std::string& line) {
  std::vector<std::string> tokens;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i])))
      ++i;
    const size_t begin = i;
    while (i < line.size() &&
           !std::isspace(static_cast<unsigned char>(line[i])))
      ++i;
    if (i > begin) tokens.push_back(line.substr(begin, i - begin));
  }
  return tokens;
}

double ParseNumber(const std::string& token,
                   const std::string& path,
                   int line,
                   int index) {
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(token.c_str(), &end);
  if (token.empty() || end == token.c_str() || *end != '\0' ||
      errno == ERANGE || !std::isfinite(v)) {
    throw ParseError(Where(path, line) + "token " + std::to_string(index + 1) +
                     " ('" + token + "') is not a finite number");
  }
  return v;
}

// A finite number of at most kMaxVdoValue (1e6) in magnitude: pose and
// object values (m, rad, pixels); a finite 1e300 would overflow later.
constexpr double kMaxVdoValue = 1e6;
double ParseBounded(const std::string& token,
                    const std::string& path,
                    int line,
                    int index) {
  const double v = ParseNumber(token, path, line, index);
  if (std::fabs(v) > kMaxVdoValue) {
    throw ParseError(Where(path, line) + "token " + std::to_string(index + 1) +
                     " ('" + token + "') is beyond the bound |value| <= 1e6");
  }
  return v;
}

int ParseIntegral(const std::string& token,
                  const std::string& path,
                  int line,
                  int index,
                  const std::string& what) {
  const double v = ParseNumber(token, path, line, index);
  if (v != std::floor(v) || std::fabs(v) > 2147483647.0) {
    throw ParseError(Where(path, line) + what + " '" + token +
                     "' is not an integer");
  }
  return static_cast<int>(v);
}

// The non-empty lines of a text file with their 1-based line numbers.
struct Line {
  int number;
  std::vector<std::string> tokens;
};
std::vector<Line> ReadLines(const std::string& path) {
  const std::string text = ReadWholeFile(path);
  if (text.find('\0') != std::string::npos) {
    throw ParseError(path + ": binary data in a text file");
  }
  std::vector<Line> lines;
  std::istringstream in(text);
  std::string raw;
  int number = 0;
  while (std::getline(in, raw)) {
    ++number;
    std::vector<std::string> tokens = Tokens(raw);
    if (!tokens.empty()) lines.push_back(Line{number, std::move(tokens)});
  }
  return lines;
}

std::string Relative(const std::string& root, const std::string& path) {
  return fs::path(path).lexically_relative(root).string();
}

SE3d PoseFromMatrix(const Eigen::Matrix4d& m,
                    const std::string& path,
                    int line) {
  const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
  const double bottom_error =
      (m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff();
  if (bottom_error > 1e-6) {
    throw ParseError(Where(path, line) + "last matrix row must be '0 0 0 1'");
  }
  const double orthogonality =
      (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (orthogonality > 1e-3 || r.determinant() <= 0.0) {
    throw ParseError(Where(path, line) +
                     "the 3x3 block is not a rotation matrix (|R^T R - I| = " +
                     std::to_string(orthogonality) + ")");
  }
  Eigen::Quaterniond q(r);
  q.normalize();
  return SE3d(q, m.topRightCorner<3, 1>());
}

Eigen::Matrix3d RotationY(double a) {
  Eigen::Matrix3d r;
  r << std::cos(a), 0, std::sin(a), 0, 1, 0, -std::sin(a), 0, std::cos(a);
  return r;
}

std::string Number(double v) {
  char buffer[40];
  std::snprintf(buffer, sizeof(buffer), "%.17g", v);
  return buffer;
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw std::runtime_error(path + ": cannot write");
  out << text;
  if (!out) throw std::runtime_error(path + ": write failed");
}

cv::Mat ReadImage(const std::string& root, const std::string& path, int flags) {
  if (!fs::exists(path)) throw ParseError(Relative(root, path) + ": missing");
  cv::Mat image = cv::imread(path, flags);
  if (image.empty()) {
    throw ParseError(Relative(root, path) + ": cannot decode image");
  }
  return image;
}

std::string SizeText(const cv::Mat& m) {
  return std::to_string(m.cols) + "x" + std::to_string(m.rows);
}

}  // namespace

// ---- Calibration -----------------------------------------------------------

VdoCalibration VdoCalibration::Read(const std::string& path) {
  const KeyValueFile file = KeyValueFile::Read(path);
  VdoCalibration c;
  c.fx = file.ToDouble(file.Require("Camera.fx"));
  c.fy = file.ToDouble(file.Require("Camera.fy"));
  c.cx = file.ToDouble(file.Require("Camera.cx"));
  c.cy = file.ToDouble(file.Require("Camera.cy"));
  if (const auto* e = file.Find("Camera.width")) c.width = file.ToInt(*e);
  if (const auto* e = file.Find("Camera.height")) c.height = file.ToInt(*e);
  if (const auto* e = file.Find("Camera.bf")) c.bf = file.ToDouble(*e);
  c.depth_map_factor = file.ToDouble(file.Require("DepthMapFactor"));
  if (const auto* e = file.Find("depth_encoding")) {
    if (e->value == "depth") {
      c.encoding = VdoDepthEncoding::kDepth;
    } else if (e->value == "disparity") {
      c.encoding = VdoDepthEncoding::kDisparity;
    } else {
      file.Fail(*e, "expected 'depth' or 'disparity', got '" + e->value + "'");
    }
  } else if (const auto* e = file.Find("ChooseData")) {
    c.encoding = file.ToInt(*e) == 2 ? VdoDepthEncoding::kDisparity
                                     : VdoDepthEncoding::kDepth;
  }
  if (!(c.fx > 0.0) || !(c.fy > 0.0)) {
    throw ParseError(path + ": Camera.fx and Camera.fy must be > 0");
  }
  if (!(c.depth_map_factor > 0.0)) {
    throw ParseError(path + ": DepthMapFactor must be > 0");
  }
  if (c.encoding == VdoDepthEncoding::kDisparity && !(c.bf > 0.0)) {
    throw ParseError(path +
                     ": disparity depth needs Camera.bf (baseline * fx) > 0");
  }
  if (c.width < 0 || c.height < 0) {
    throw ParseError(path + ": Camera.width/height must be >= 0");
  }
  return c;
}

void VdoCalibration::Write(const std::string& path) const {
  std::string text =
      "%YAML:1.0\n# Written by dynojepp (VDO-SLAM settings keys)\n";
  text += "Camera.fx: " + Number(fx) + "\n";
  text += "Camera.fy: " + Number(fy) + "\n";
  text += "Camera.cx: " + Number(cx) + "\n";
  text += "Camera.cy: " + Number(cy) + "\n";
  text += "Camera.width: " + std::to_string(width) + "\n";
  text += "Camera.height: " + std::to_string(height) + "\n";
  text += "Camera.bf: " + Number(bf) + "\n";
  text += "DepthMapFactor: " + Number(depth_map_factor) + "\n";
  text += std::string("depth_encoding: ") +
          (encoding == VdoDepthEncoding::kDepth ? "depth" : "disparity") + "\n";
  WriteText(path, text);
}

double VdoCalibration::ToMetres(double raw) const {
  if (!(raw > 0.0)) return 0.0;
  if (encoding == VdoDepthEncoding::kDepth) return raw / depth_map_factor;
  return bf / (raw / depth_map_factor);
}

unsigned short VdoCalibration::ToRaw(double z) const {
  if (!(z > 0.0) || !std::isfinite(z)) return 0;
  const double raw = encoding == VdoDepthEncoding::kDepth
                         ? z * depth_map_factor
                         : bf / z * depth_map_factor;
  const double rounded = std::round(raw);
  if (rounded < 1.0 || rounded > 65535.0) return 0;
  return static_cast<unsigned short>(rounded);
}

// ---- Object poses ----------------------------------------------------------

SE3d KittiObjectPose(const Eigen::Vector3d& t_camera, double r1) {
  Eigen::Quaterniond q(RotationY(r1 + kPi / 2));
  q.normalize();
  return SE3d(q, t_camera);
}

bool ToKittiObjectPose(const SE3d& T_camera_object,
                       Eigen::Vector3d* t_camera,
                       double* r1,
                       double tolerance) {
  const Eigen::Matrix3d r = T_camera_object.rotation().toRotationMatrix();
  const double a = std::atan2(r(0, 2), r(0, 0));
  if ((r - RotationY(a)).cwiseAbs().maxCoeff() > tolerance) return false;
  double yaw = a - kPi / 2;
  if (yaw <= -kPi) yaw += 2 * kPi;
  *r1 = yaw;
  *t_camera = T_camera_object.translation();
  return true;
}

// ---- Masks -----------------------------------------------------------------

cv::Mat ReadVdoTextMask(const std::string& path, int width, int height) {
  const std::string text = ReadWholeFile(path);
  cv::Mat mask(height, width, CV_32SC1, cv::Scalar(0));
  int row = 0;
  int number = 0;
  size_t pos = 0;
  while (pos < text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    ++number;
    const char* p = text.data() + pos;
    const char* line_end = text.data() + end;
    pos = end + 1;
    // Skip blank lines, as VDO-SLAM and DynoSAM do.
    const char* q = p;
    while (q < line_end && std::isspace(static_cast<unsigned char>(*q))) ++q;
    if (q == line_end) continue;
    if (row >= height) {
      throw ParseError(
          Where(path, number) + "more than " + std::to_string(height) +
          " rows (the mask must match the " + std::to_string(width) + "x" +
          std::to_string(height) + " image)");
    }
    int* out = mask.ptr<int>(row);
    int col = 0;
    while (true) {
      while (p < line_end && std::isspace(static_cast<unsigned char>(*p))) ++p;
      if (p >= line_end) break;
      const char* token_end = p;
      while (token_end < line_end &&
             !std::isspace(static_cast<unsigned char>(*token_end)))
        ++token_end;
      errno = 0;
      char* parsed_end = nullptr;
      const long v = std::strtol(p, &parsed_end, 10);
      if (parsed_end != token_end || errno == ERANGE || v < -2147483647L ||
          v > 2147483647L) {
        throw ParseError(Where(path, number) + "token " +
                         std::to_string(col + 1) + " ('" +
                         std::string(p, token_end) + "') is not an integer");
      }
      if (col < width) out[col] = static_cast<int>(v);
      ++col;
      p = token_end;
    }
    if (col != width) {
      throw ParseError(
          Where(path, number) + "expected " + std::to_string(width) +
          " labels (the image width), found " + std::to_string(col));
    }
    ++row;
  }
  if (row != height) {
    throw ParseError(path + ": expected " + std::to_string(height) +
                     " rows (the image height), found " + std::to_string(row));
  }
  return mask;
}

// ---- Dataset ---------------------------------------------------------------

std::string VdoDataset::RgbPath(int i) const {
  return root_ + "/image_0/" + FrameName(i) + ".png";
}
std::string VdoDataset::DepthPath(int i) const {
  return root_ + "/depth/" + FrameName(i) + ".png";
}
std::string VdoDataset::MaskPath(int i) const {
  const std::string base = mask_dir_ + "/" + FrameName(i);
  if (fs::exists(base + ".txt")) return base + ".txt";
  return base + ".png";
}

VdoDataset VdoDataset::Open(const std::string& root, const Options& options) {
  VdoDataset d;
  d.root_ = root;
  d.options_ = options;
  if (!fs::is_directory(root)) throw ParseError(root + ": not a directory");

  d.calibration_ = VdoCalibration::Read(options.calibration_path.empty()
                                            ? root + "/calibration.yaml"
                                            : options.calibration_path);

  // times.txt defines the frames (as in both loaders).
  const std::string times_path = root + "/times.txt";
  for (const Line& line : ReadLines(times_path)) {
    if (line.tokens.size() != 1) {
      throw ParseError(Where(times_path, line.number) +
                       "expected one timestamp, found " +
                       std::to_string(line.tokens.size()) + " tokens");
    }
    const double t = ParseNumber(line.tokens[0], times_path, line.number, 0);
    if (!d.timestamps_.empty() && !(t > d.timestamps_.back())) {
      throw ParseError(Where(times_path, line.number) + "timestamp " +
                       line.tokens[0] + " is not after the previous one");
    }
    d.timestamps_.push_back(t);
  }
  if (d.timestamps_.empty()) throw ParseError(times_path + ": no timestamps");
  const int n = d.size();

  if (options.load_masks) {
    if (!options.mask_folder.empty()) {
      d.mask_dir_ = root + "/" + options.mask_folder;
    } else if (fs::is_directory(root + "/semantic")) {
      d.mask_dir_ = root + "/semantic";
    } else {
      d.mask_dir_ = root + "/motion";
    }
    if (!fs::is_directory(d.mask_dir_)) {
      throw ParseError(d.mask_dir_ +
                       ": missing mask folder (semantic/ or motion/)");
    }
  }
  // Every frame's files must exist: fail now rather than half-way through.
  for (int i = 0; i < n; ++i) {
    const std::string reason = " (frame " + std::to_string(i) + " of " +
                               std::to_string(n) + " listed in times.txt)";
    if (!fs::exists(d.RgbPath(i))) {
      throw ParseError(Relative(root, d.RgbPath(i)) + ": missing" + reason);
    }
    if (!fs::exists(d.DepthPath(i))) {
      throw ParseError(Relative(root, d.DepthPath(i)) + ": missing" + reason);
    }
    if (options.load_masks && !fs::exists(d.MaskPath(i))) {
      throw ParseError(Relative(root, d.mask_dir_) + "/" + FrameName(i) +
                       ".txt (or .png): missing" + reason);
    }
  }

  const std::string pose_path = root + "/pose_gt.txt";
  const std::string object_path = root + "/object_pose.txt";
  if (!options.require_ground_truth && !fs::exists(pose_path)) return d;

  for (const Line& line : ReadLines(pose_path)) {
    if (line.tokens.size() != 17) {
      throw ParseError(Where(pose_path, line.number) +
                       "expected 17 numbers (frame id and the 4x4 matrix "
                       "row by row), found " +
                       std::to_string(line.tokens.size()));
    }
    const int frame =
        ParseIntegral(line.tokens[0], pose_path, line.number, 0, "frame id");
    if (d.poses_.empty()) d.first_frame_id_ = frame;
    // In 64 bits: first id + count may pass INT_MAX (then no int id fits).
    const int64_t expected =
        int64_t{d.first_frame_id_} + static_cast<int64_t>(d.poses_.size());
    if (frame != expected) {
      throw ParseError(Where(pose_path, line.number) + "frame id " +
                       std::to_string(frame) + ", expected " +
                       std::to_string(expected) +
                       " (frame ids must be consecutive)");
    }
    Eigen::Matrix4d m;
    for (int k = 0; k < 16; ++k) {
      m(k / 4, k % 4) =
          ParseBounded(line.tokens[k + 1], pose_path, line.number, k + 1);
    }
    d.poses_.push_back(PoseFromMatrix(m, pose_path, line.number));
  }
  if (static_cast<int>(d.poses_.size()) != n) {
    throw ParseError(pose_path + ": " + std::to_string(d.poses_.size()) +
                     " poses for " + std::to_string(n) +
                     " frames in times.txt");
  }

  d.objects_.assign(n, {});
  if (fs::exists(object_path) || options.require_ground_truth) {
    for (const Line& line : ReadLines(object_path)) {
      if (line.tokens.size() != 10) {
        throw ParseError(Where(object_path, line.number) +
                         "expected 10 numbers (frame object B1 B2 B3 B4 t1 t2 "
                         "t3 r1), found " +
                         std::to_string(line.tokens.size()));
      }
      double v[10];
      for (int k = 0; k < 10; ++k) {
        v[k] = ParseBounded(line.tokens[k], object_path, line.number, k);
      }
      VdoObjectPose o;
      o.frame_id = ParseIntegral(
          line.tokens[0], object_path, line.number, 0, "frame id");
      o.object_id = ParseIntegral(
          line.tokens[1], object_path, line.number, 1, "object id");
      const int64_t index = int64_t{o.frame_id} - d.first_frame_id_;
      if (index < 0 || index >= n) {
        throw ParseError(Where(object_path, line.number) + "frame id " +
                         std::to_string(o.frame_id) + " outside [" +
                         std::to_string(d.first_frame_id_) + ", " +
                         std::to_string(int64_t{d.first_frame_id_} + n) +
                         ") (the frames of pose_gt.txt)");
      }
      for (const VdoObjectPose& other : d.objects_[index]) {
        if (other.object_id == o.object_id) {
          throw ParseError(Where(object_path, line.number) + "object " +
                           std::to_string(o.object_id) +
                           " appears twice in frame " +
                           std::to_string(o.frame_id));
        }
      }
      for (int k = 0; k < 4; ++k) o.bbox[k] = v[2 + k];
      o.t_camera = Eigen::Vector3d(v[6], v[7], v[8]);
      o.r1 = v[9];
      o.T_camera_object = KittiObjectPose(o.t_camera, o.r1);
      o.T_world_object = d.poses_[index] * o.T_camera_object;
      d.objects_[index].push_back(o);
    }
  }

  if (options.align_to_first_frame) {
    const SE3d T_0_world = d.poses_[0].inverse();
    for (SE3d& pose : d.poses_) pose = T_0_world * pose;
    for (auto& frame_objects : d.objects_) {
      for (VdoObjectPose& o : frame_objects) {
        o.T_world_object = T_0_world * o.T_world_object;
      }
    }
  }
  return d;
}

VdoFrame VdoDataset::Load(int i) const {
  if (i < 0 || i >= size()) {
    throw std::out_of_range("VdoDataset::Load: frame " + std::to_string(i) +
                            " outside [0, " + std::to_string(size()) + ")");
  }
  VdoFrame f;
  f.index = i;
  f.timestamp = timestamps_[i];
  f.rgb = ReadImage(root_, RgbPath(i), cv::IMREAD_UNCHANGED);
  if (f.rgb.depth() != CV_8U) {
    throw ParseError(Relative(root_, RgbPath(i)) + ": expected an 8-bit image");
  }
  f.depth_raw = ReadImage(root_, DepthPath(i), cv::IMREAD_UNCHANGED);
  if (f.depth_raw.type() != CV_16UC1) {
    throw ParseError(Relative(root_, DepthPath(i)) +
                     ": expected a single-channel 16-bit PNG");
  }
  if (f.depth_raw.size() != f.rgb.size()) {
    throw ParseError(Relative(root_, DepthPath(i)) + ": image is " +
                     SizeText(f.depth_raw) + " but " +
                     Relative(root_, RgbPath(i)) + " is " + SizeText(f.rgb));
  }
  f.depth_m.create(f.depth_raw.size(), CV_32FC1);
  for (int r = 0; r < f.depth_raw.rows; ++r) {
    const unsigned short* in = f.depth_raw.ptr<unsigned short>(r);
    float* out = f.depth_m.ptr<float>(r);
    for (int c = 0; c < f.depth_raw.cols; ++c) {
      out[c] = static_cast<float>(calibration_.ToMetres(in[c]));
    }
  }
  if (options_.load_masks) {
    const std::string mask_path = MaskPath(i);
    if (mask_path.size() > 4 &&
        mask_path.compare(mask_path.size() - 4, 4, ".txt") == 0) {
      f.mask = ReadVdoTextMask(mask_path, f.rgb.cols, f.rgb.rows);
    } else {
      const cv::Mat png = ReadImage(root_, mask_path, cv::IMREAD_UNCHANGED);
      if (png.type() != CV_16UC1 && png.type() != CV_8UC1) {
        throw ParseError(Relative(root_, mask_path) +
                         ": expected a single-channel 8- or 16-bit PNG mask");
      }
      if (png.size() != f.rgb.size()) {
        throw ParseError(Relative(root_, mask_path) + ": mask is " +
                         SizeText(png) + " but " + Relative(root_, RgbPath(i)) +
                         " is " + SizeText(f.rgb));
      }
      png.convertTo(f.mask, CV_32S);
    }
  }
  if (has_ground_truth()) {
    f.has_pose = true;
    f.T_world_camera = poses_[i];
    f.objects = objects_[i];
  }
  return f;
}

// ---- Writer ----------------------------------------------------------------

VdoSequenceWriter::VdoSequenceWriter(const std::string& root,
                                     const VdoCalibration& calibration,
                                     const Options& options)
    : root_(root), calibration_(calibration), options_(options) {
  fs::create_directories(root_ + "/image_0");
  fs::create_directories(root_ + "/depth");
  fs::create_directories(root_ + "/" + options_.mask_folder);
}

void VdoSequenceWriter::WriteFrame(double timestamp,
                                   const cv::Mat& bgr,
                                   const cv::Mat& depth_m,
                                   const cv::Mat& labels,
                                   const SE3d& T_world_camera,
                                   const std::vector<VdoObjectPose>& objects) {
  if (bgr.empty() || depth_m.type() != CV_32FC1 || labels.type() != CV_32SC1 ||
      depth_m.size() != bgr.size() || labels.size() != bgr.size()) {
    throw std::invalid_argument(
        "VdoSequenceWriter: need a non-empty image, CV_32FC1 depth and "
        "CV_32SC1 labels of the same size");
  }
  const std::string name = FrameName(frames_);
  if (!cv::imwrite(root_ + "/image_0/" + name + ".png", bgr)) {
    throw std::runtime_error(root_ + "/image_0/" + name + ".png: cannot write");
  }
  cv::Mat raw(depth_m.size(), CV_16UC1);
  for (int r = 0; r < raw.rows; ++r) {
    for (int c = 0; c < raw.cols; ++c) {
      raw.at<unsigned short>(r, c) =
          calibration_.ToRaw(depth_m.at<float>(r, c));
    }
  }
  if (!cv::imwrite(root_ + "/depth/" + name + ".png", raw)) {
    throw std::runtime_error(root_ + "/depth/" + name + ".png: cannot write");
  }
  const std::string mask_base = root_ + "/" + options_.mask_folder + "/" + name;
  if (options_.text_masks) {
    std::string text;
    text.reserve(static_cast<size_t>(labels.total()) * 2);
    for (int r = 0; r < labels.rows; ++r) {
      const int* row = labels.ptr<int>(r);
      for (int c = 0; c < labels.cols; ++c) {
        if (c > 0) text += ' ';
        text += std::to_string(row[c]);
      }
      text += '\n';
    }
    WriteText(mask_base + ".txt", text);
  } else {
    double lo = 0.0;
    double hi = 0.0;
    cv::minMaxLoc(labels, &lo, &hi);
    if (lo < 0 || hi > 65535) {
      throw std::invalid_argument(
          "VdoSequenceWriter: PNG masks hold labels in [0, 65535]");
    }
    cv::Mat png;
    labels.convertTo(png, CV_16U);
    if (!cv::imwrite(mask_base + ".png", png)) {
      throw std::runtime_error(mask_base + ".png: cannot write");
    }
  }

  times_ += Number(timestamp) + "\n";
  const Eigen::Matrix3d rot = T_world_camera.rotation().toRotationMatrix();
  const Eigen::Vector3d& t = T_world_camera.translation();
  poses_ += std::to_string(frames_);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) poses_ += " " + Number(rot(r, c));
    poses_ += " " + Number(t(r));
  }
  poses_ += " 0 0 0 1\n";
  for (const VdoObjectPose& o : objects) {
    Eigen::Vector3d location;
    double r1 = 0.0;
    if (!ToKittiObjectPose(o.T_camera_object, &location, &r1, 1e-9)) {
      throw std::invalid_argument(
          "VdoSequenceWriter: object " + std::to_string(o.object_id) +
          " in frame " + std::to_string(frames_) +
          " is not rotated about the camera y axis; object_pose.txt (KITTI "
          "format) cannot hold it");
    }
    object_poses_ +=
        std::to_string(frames_) + " " + std::to_string(o.object_id);
    for (int k = 0; k < 4; ++k) object_poses_ += " " + Number(o.bbox[k]);
    for (int k = 0; k < 3; ++k) object_poses_ += " " + Number(location(k));
    object_poses_ += " " + Number(r1) + "\n";
  }
  ++frames_;
}

void VdoSequenceWriter::Finish() {
  WriteText(root_ + "/times.txt", times_);
  WriteText(root_ + "/pose_gt.txt", poses_);
  WriteText(root_ + "/object_pose.txt", object_poses_);
  calibration_.Write(root_ + "/calibration.yaml");
}

}  // namespace dynojepp
