// The window keys of the estimation variables (graph/window.h).
#ifndef DYNOJEPP_ESTIMATION_KEYS_H_
#define DYNOJEPP_ESTIMATION_KEYS_H_

#include <cstdint>

#include "dynojepp/graph/window.h"

namespace dynojepp {

// X_k = T_world_body at frame k.
inline Key PoseKey(int64_t frame) { return Key{'x', frame, 0}; }
// H_k = ^W_e H_k of an object at frame k (relative to its keyframe e).
inline Key MotionKey(int64_t object, int64_t frame) {
  return Key{'h', object, frame};
}
// m^W of a static track.
inline Key StaticPointKey(int64_t track) { return Key{'l', track, 0}; }
// m^L of a dynamic track, in the embedded frame of the object keyframe
// `keyframe` (a track re-acquired after its object's gap is a new variable).
inline Key DynamicPointKey(int64_t track, int64_t keyframe) {
  return Key{'m', track, keyframe};
}

}  // namespace dynojepp

#endif  // DYNOJEPP_ESTIMATION_KEYS_H_
