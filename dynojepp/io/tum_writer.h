// Trajectories in the TUM RGB-D format (as read by evo and the TUM benchmark
// tools): one pose per line,
//   timestamp tx ty tz qx qy qz qw
// (seconds; translation in metres; unit quaternion, x y z w), space
// separated, '#' comment lines allowed. Frames k are written at time k * dt.
#ifndef DYNOJEPP_IO_TUM_WRITER_H_
#define DYNOJEPP_IO_TUM_WRITER_H_

#include <cstdint>
#include <map>
#include <string>

#include "dynojepp/geometry/se3.h"

namespace dynojepp {

// The text of a trajectory (frame k -> pose), with a leading comment line.
std::string TumText(const std::map<int64_t, SE3d>& trajectory, double dt);
// Writes it; false with a message in *error on failure.
bool WriteTumFile(const std::string& path,
                  const std::map<int64_t, SE3d>& trajectory,
                  double dt,
                  std::string* error);

struct TumPose {
  double time = 0.0;
  SE3d pose;
};
// Parses TUM text named path. Throws ParseError ("path:line: ...") on a line
// without exactly 8 numbers, a non-finite value, a quaternion whose norm is
// not within 1e-3 of 1 (it is normalised otherwise) or timestamps that do
// not increase.
std::vector<TumPose> ParseTum(const std::string& text, const std::string& path);
std::vector<TumPose> ReadTumFile(const std::string& path);

}  // namespace dynojepp

#endif  // DYNOJEPP_IO_TUM_WRITER_H_
