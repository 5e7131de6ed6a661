#include "dynojepp/prediction/map_aware_roll_out.h"

#include <algorithm>

#include "dynojepp/prediction/object_predictor.h"
#include "dynojepp/prediction/turn_end_smoothing_factor.h"

namespace dynojepp {
namespace {

// The first index whose CoM has esdf < clearance, or -1.
int FirstBlocked(const Esdf& esdf,
                 const SE3d& L_e,
                 const std::vector<SE3d>& motions,
                 double clearance) {
  for (size_t i = 0; i < motions.size(); ++i) {
    const Eigen::Vector3d c = motions[i] * L_e.translation();
    if (!(esdf.Sample(c.x(), c.y()) >= clearance)) return static_cast<int>(i);
  }
  return -1;
}

// The length of the straight run from `from` along the planar direction of
// `direction` that keeps esdf >= clearance, marched in steps of the ESDF
// resolution, at most max_run; 0 for a zero direction.
double FreeRun(const Esdf& esdf,
               const Eigen::Vector3d& from,
               const Eigen::Vector3d& direction,
               double clearance,
               double max_run) {
  Eigen::Vector2d u = direction.head<2>();
  if (!(u.norm() > 1e-12)) return 0.0;
  u.normalize();
  const double step = esdf.resolution();
  double run = 0.0;
  while (run + step <= max_run) {
    const Eigen::Vector2d p = from.head<2>() + (run + step) * u;
    if (!(esdf.Sample(p.x(), p.y()) >= clearance)) break;
    run += step;
  }
  return run;
}

}  // namespace

std::vector<SE3d> RollOutMotionWithTurnEnd(const SE3d& L_e,
                                           const SE3d& H_prev,
                                           const SE3d& H_last,
                                           int n,
                                           int turn_end) {
  if (turn_end < 0 || turn_end >= n) return RollOutMotion(H_prev, H_last, n);
  const SE3d L_e_inv = L_e.inverse();
  const SE3d D = (H_prev * L_e).inverse() * (H_last * L_e);
  const SE3d D_straight = StraightenedIncrement(D);
  std::vector<SE3d> out;
  out.reserve(n);
  SE3d L = H_last * L_e;
  for (int i = 0; i < n; ++i) {
    L = L * (i < turn_end ? D : D_straight);
    out.push_back(L * L_e_inv);
  }
  return out;
}

MapAwareRollOut RollOutMotionRespectingMap(const Esdf& esdf,
                                           const SE3d& L_e,
                                           const SE3d& H_prev,
                                           const SE3d& H_last,
                                           int n,
                                           double d_os,
                                           double max_turn,
                                           double max_run) {
  MapAwareRollOut out;
  out.motions = RollOutMotion(H_prev, H_last, n);
  const Eigen::Vector3d c_f = H_last * L_e.translation();
  const double clearance = std::min(d_os, esdf.Sample(c_f.x(), c_f.y()));
  const int blocked = FirstBlocked(esdf, L_e, out.motions, clearance);
  const SE3d D = (H_prev * L_e).inverse() * (H_last * L_e);
  const double turn = n * Eigen::AngleAxisd(D.rotation().normalized()).angle();
  const bool turns_around = turn > max_turn;
  if (blocked < 0 && !turns_around) return out;
  const int last = blocked >= 0 ? blocked : n - 1;
  // The first clear candidate, then on while the free run grows.
  int chosen = -1;
  double chosen_run = 0.0;
  std::vector<SE3d> chosen_motions;
  for (int j = 0; j <= last; ++j) {
    std::vector<SE3d> candidate =
        RollOutMotionWithTurnEnd(L_e, H_prev, H_last, n, j);
    if (FirstBlocked(esdf, L_e, candidate, clearance) >= 0) {
      if (chosen >= 0) break;
      continue;
    }
    const Eigen::Vector3d from =
        (j == 0 ? H_last : candidate[j - 1]) * L_e.translation();
    const Eigen::Vector3d to = candidate[j] * L_e.translation();
    const double run = FreeRun(esdf, from, to - from, clearance, max_run);
    if (chosen >= 0 && !(run > chosen_run + esdf.resolution())) break;
    chosen = j;
    chosen_run = run;
    chosen_motions = std::move(candidate);
  }
  if (chosen >= 0) {
    out.motions = std::move(chosen_motions);
    out.turn_end = chosen;
  }
  return out;  // without a clear turn end: the constant twist (file comment)
}

}  // namespace dynojepp
