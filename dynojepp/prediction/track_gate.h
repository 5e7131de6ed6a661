// When an object's estimated motion may be rolled forward (issue #6).
//
// The constant-velocity prediction (object_predictor.h) rolls the last
// frame-to-frame motion W = H_f H_{f-1}^{-1} forward N = 30 frames, so any
// error in W is multiplied thirty-fold. A fresh track is where W is worst:
// an object that comes out from behind a shelf is first seen by two or three
// nearly collinear points (a sliver of its side), which fix its motion only
// up to a rotation about that line; on exp04_crossing the first two frames'
// motion had a 141 degree rotation error, and its roll-out swung the
// prediction away from where the object was going.
//
// TrackGate records, frame by frame, how well every object was observed:
// a frame is "well observed" when it has at least min_trusted_points points
// of the object whose second principal standard deviation (of the point
// cloud in the camera frame) is at least min_point_spread, i.e. the points
// do not lie on a line (a rotation about a line through collinear points is
// unobservable). An object's motion is trusted at frame f when its current
// track (the frames it was seen in without a gap, f the last) has at least
// min_trusted_frames well-observed frames (three: the first at which an
// estimation smoothing factor links the motions). Once trusted, a track
// stays trusted while it continues, also through poorly observed frames
// (an object passing the ego leaves the field of view by a sliver): its
// motion is then held by the earlier frames and the smoothing factors. A gap
// starts a new track (the estimator starts a new keyframe too). An untrusted
// object is predicted conservatively: MakeConservativeAnchor
// (object_predictor.h).
#ifndef DYNOJEPP_PREDICTION_TRACK_GATE_H_
#define DYNOJEPP_PREDICTION_TRACK_GATE_H_

#include <cstdint>
#include <map>
#include <vector>

#include "Eigen/Core"
#include "dynojepp/estimation/estimator.h"

namespace dynojepp {

struct TrackGateConfig {
  int min_trusted_frames = 3;
  // The simulator's objects (3 rings of 12 points on a 0.3 m radius, 0.6 m
  // high cylinder, test/prediction/track_gate_test.cc) seen whole from the
  // side show 20 points with a second principal spread of 0.13 m; what comes
  // out first from behind a shelf edge is one column of points (spread ~0),
  // then two (4 points, 0.05 m), then three (8 points, 0.11 m).
  int min_trusted_points = 6;
  // m: the cloud's second principal standard deviation.
  double min_point_spread = 0.05;
};

// How one object was observed in one frame.
struct ObjectObservationQuality {
  int num_points = 0;
  // Principal standard deviations of the points, largest first (m).
  Eigen::Vector3d spread = Eigen::Vector3d::Zero();
};

// The quality of a point set (camera or any frame: it is rigid-invariant).
ObjectObservationQuality AssessObservation(
    const std::vector<Eigen::Vector3d>& points);

bool WellObserved(const TrackGateConfig& config,
                  const ObjectObservationQuality& q);

class TrackGate {
 public:
  explicit TrackGate(const TrackGateConfig& config = TrackGateConfig())
      : config_(config) {}

  // Records the frame's object observations (call once per frame fed, in
  // frame order). Objects not in the frame end their track; what they had
  // when last seen is kept for Trusted().
  void Observe(const FrameInput& frame);

  // Whether the object's motion at frame f (its last observed frame) may be
  // rolled forward: its track up to f has min_trusted_frames well-observed
  // frames. False for an unknown object or frame.
  bool Trusted(int64_t object, int64_t f) const;

  // The well-observed frames of the object's current track, whether its last
  // observed frame was well observed, and that frame (-1 if unknown).
  int WellObservedFrames(int64_t object) const;
  bool LastFrameWellObserved(int64_t object) const;
  int64_t LastObservedFrame(int64_t object) const;

  const TrackGateConfig& config() const { return config_; }

 private:
  struct State {
    int64_t last_frame = 0;
    int good_frames = 0;  // in the current track
    bool last_good = false;
  };
  TrackGateConfig config_;
  bool has_frame_ = false;
  int64_t last_frame_fed_ = 0;
  std::map<int64_t, State> objects_;
};

}  // namespace dynojepp

#endif  // DYNOJEPP_PREDICTION_TRACK_GATE_H_
