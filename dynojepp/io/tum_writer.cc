#include "dynojepp/io/tum_writer.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <vector>

#include "dynojepp/io/key_value_file.h"

namespace dynojepp {

std::string TumText(const std::map<int64_t, SE3d>& trajectory, double dt) {
  std::string out = "# timestamp tx ty tz qx qy qz qw\n";
  char buf[256];
  for (const auto& [k, T] : trajectory) {
    const Eigen::Quaterniond& q = T.rotation();
    const Eigen::Vector3d& t = T.translation();
    std::snprintf(buf,
                  sizeof(buf),
                  "%.6f %.9g %.9g %.9g %.9g %.9g %.9g %.9g\n",
                  static_cast<double>(k) * dt,
                  t.x(),
                  t.y(),
                  t.z(),
                  q.x(),
                  q.y(),
                  q.z(),
                  q.w());
    out += buf;
  }
  return out;
}

bool WriteTumFile(const std::string& path,
                  const std::map<int64_t, SE3d>& trajectory,
                  double dt,
                  std::string* error) {
  std::ofstream file(path);
  if (!file) {
    *error = path + ": cannot open for writing";
    return false;
  }
  file << TumText(trajectory, dt);
  if (!file) {
    *error = path + ": write failed";
    return false;
  }
  return true;
}

std::vector<TumPose> ParseTum(const std::string& text,
                              const std::string& path) {
  std::vector<TumPose> poses;
  std::istringstream in(text);
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    const size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    const std::string where = path + ":" + std::to_string(line_number) + ": ";
    std::istringstream fields(line);
    std::vector<double> v;
    std::string token;
    while (fields >> token) {
      char* end = nullptr;
      const double x = std::strtod(token.c_str(), &end);
      if (end == token.c_str() || *end != '\0') {
        throw ParseError(where + "'" + token + "' is not a number");
      }
      if (!std::isfinite(x)) {
        throw ParseError(where + "'" + token + "' is not finite");
      }
      v.push_back(x);
    }
    if (v.size() != 8) {
      throw ParseError(where +
                       "expected 8 numbers (timestamp tx ty tz qx qy "
                       "qz qw), found " +
                       std::to_string(v.size()));
    }
    Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
    if (std::abs(q.norm() - 1.0) > 1e-3) {
      throw ParseError(where + "quaternion norm " + std::to_string(q.norm()) +
                       " is not 1");
    }
    q.normalize();
    if (!poses.empty() && v[0] <= poses.back().time) {
      throw ParseError(where + "timestamp " + std::to_string(v[0]) +
                       " does not increase");
    }
    poses.push_back({v[0], SE3d(q, Eigen::Vector3d(v[1], v[2], v[3]))});
  }
  return poses;
}

std::vector<TumPose> ReadTumFile(const std::string& path) {
  std::ifstream file(path);
  if (!file) throw ParseError(path + ": cannot open");
  std::stringstream buffer;
  buffer << file.rdbuf();
  return ParseTum(buffer.str(), path);
}

}  // namespace dynojepp
