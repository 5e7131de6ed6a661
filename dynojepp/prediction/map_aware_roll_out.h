// Map-aware initial roll-out of an object prediction (issue #6).
//
// The paper's prediction (Sec. V-C, Eq. 7) continues the object's last
// body-frame velocity D = L_{f-1}^{-1} L_f: a turning object is predicted on
// a circle. Where that circle runs into the static map, the static obstacle
// factor only stops the CoM at d_os from the wall and lets it slide along it;
// an object that turns into an aisle is then predicted to keep turning
// across the aisle (measured on exp07: predicted along the far wall of the
// aisle, 0.6 m off the object's straight run down its middle). Before that,
// in the corner itself, the turn rate estimated there (0.13 rad per 0.1 s
// frame) is extrapolated over the whole 3 s horizon: a 0.4 m circle in free
// space, the object turning back where it came from.
//
// The rule here: objects cannot move through occupied space, do not turn
// around (a goal-directed object does not drive in circles), and a turning
// object that would do either stops turning once its heading points down
// the free space. Given the constant-twist roll-out L_{f+i} = L_f D^i
// (i = 1..n), D = (R, s):
//   * if every predicted CoM keeps the clearance esdf(t(L)) >= c, with
//     c = min(d_os, esdf(t(L_f))) (an object already closer to a wall than
//     d_os is not blocked by keeping its clearance), and the roll-out turns
//     by at most max_turn (pi: it does not turn the object around) over the
//     horizon, n * angle(R) <= max_turn, the prediction is the
//     constant-twist one, unchanged (turn_end = -1);
//   * otherwise, with b the first blocked frame index (n - 1 if only the
//     turn is too large), a turn end j in 0..b is chosen: the turning
//     object stops turning where its heading points down the free space
//     (an aisle's axis): among the candidates whose roll-out keeps the
//     clearance at every frame, from the first such j on, j grows while
//     the free straight run (CoM clearance >= c, marched along the straight
//     direction, at most max_run) of the next candidate is longer by more
//     than one ESDF cell. Candidate j:
//     D_i = D for i < j, D_j = S(D) = (I, R^T s) (straightened,
//     prediction/turn_end_smoothing_factor.h), D_i = S(D) after that, i.e.
//     the object turns for j frames and then drives straight along the chord
//     of its last turning step at the same speed;
//   * if no such j exists (e.g. an object driving straight at a wall), the
//     constant-twist roll-out is kept (turn_end = -1) and the static obstacle
//     factors handle the wall as before.
// AddObjectPrediction (object_predictor.h) builds the matching factor graph:
// the smoothing factor of frame f+1+turn_end is a TurnEndSmoothingFactor, all
// others are the paper's ObjectSmoothingFactor, so the returned roll-out is
// that graph's optimum when it is clear of the walls.
#ifndef DYNOJEPP_PREDICTION_MAP_AWARE_ROLL_OUT_H_
#define DYNOJEPP_PREDICTION_MAP_AWARE_ROLL_OUT_H_

#include <vector>

#include "dynojepp/geometry/se3.h"
#include "dynojepp/map/esdf.h"

namespace dynojepp {

struct MapAwareRollOut {
  std::vector<SE3d> motions;  // H_{f+1}, ..., H_{f+n}
  // Index i (frame f+1+i) whose smoothing factor is the turn end; -1: none.
  int turn_end = -1;
};

// The roll-out for a given turn end (file comment); turn_end < 0 (or >= n)
// returns RollOutMotion(H_prev, H_last, n) exactly.
std::vector<SE3d> RollOutMotionWithTurnEnd(const SE3d& L_e,
                                           const SE3d& H_prev,
                                           const SE3d& H_last,
                                           int n,
                                           int turn_end);

// The map-aware roll-out (file comment): the clearance is checked on the
// CoM t(H L_e) against `esdf` with the object's d_os (radius + margin, as in
// its static obstacle factors).
MapAwareRollOut RollOutMotionRespectingMap(const Esdf& esdf,
                                           const SE3d& L_e,
                                           const SE3d& H_prev,
                                           const SE3d& H_last,
                                           int n,
                                           double d_os,
                                           double max_turn,
                                           double max_run);

}  // namespace dynojepp

#endif  // DYNOJEPP_PREDICTION_MAP_AWARE_ROLL_OUT_H_
