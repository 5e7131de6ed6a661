// Checks a recorded measurement dataset (io/measurement_dataset.h) and prints
// the first problem with its file and line, or a one-line summary.
// Usage: dynojepp_validate_dataset DIR
#include <cstdio>

#include "dynojepp/io/measurement_dataset.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s DATASET_DIR\n", argv[0]);
    return 2;
  }
  try {
    const dynojepp::MeasurementDataset d =
        dynojepp::ReadMeasurementDataset(argv[1]);
    long points = 0;
    int gps = 0;
    for (const auto& f : d.frames) {
      points += static_cast<long>(f.points.size());
      gps += f.global_pose ? 1 : 0;
    }
    std::printf(
        "%s: OK: %zu frames (%lld..%lld), %ld points, %d GPS fixes, "
        "%zu objects, ground truth %s, map %s\n",
        argv[1],
        d.frames.size(),
        static_cast<long long>(d.frames.front().frame),
        static_cast<long long>(d.frames.back().frame),
        points,
        gps,
        d.object_ids.size(),
        d.has_ground_truth ? "yes" : "no",
        d.map.empty() ? "none" : d.map.c_str());
    return 0;
  } catch (const dynojepp::ParseError& e) {
    std::fprintf(stderr, "%s: %s\n", argv[1], e.what());
    return 1;
  }
}
