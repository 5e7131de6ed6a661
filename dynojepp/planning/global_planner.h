// Global path for the local planner's carrot (paper Sec. VII-A: a Dijkstra
// reference path from Nav2, passing near obstacles).
//
// A* (with an admissible octile heuristic, so the path is a Dijkstra-optimal
// one) over an inflated cost grid in the style of Nav2's inflation layer and
// NavFn:
//   d(cell)   = the exact ESDF at the cell centre (map/esdf.h)
//   lethal      if d < robot_radius (the robot's disc would touch a wall)
//   cost(cell)  = 1 + inflation_weight * exp(-cost_scaling * (d -
//   robot_radius))
//                 if d < inflation_radius, else 1
// A move between 8-connected neighbours costs its length (m) times the mean
// cost of its two cells. Diagonal moves need both side cells traversable, so a
// path never cuts a corner between occupied cells.
//
// Path utilities: resampling at a fixed arc-length spacing, projection of the
// robot onto the path, and the local goal ("carrot") a lookahead distance
// further along the path.
#ifndef DYNOJEPP_PLANNING_GLOBAL_PLANNER_H_
#define DYNOJEPP_PLANNING_GLOBAL_PLANNER_H_

#include <string>
#include <vector>

#include "Eigen/Core"
#include "dynojepp/map/esdf.h"

namespace dynojepp {

struct GlobalPlannerOptions {
  // Cells closer than this to an obstacle (ESDF, m) are not traversable.
  double robot_radius = 0.25;
  // Beyond this distance (m) a cell costs 1.
  double inflation_radius = 1.0;
  // Extra cost of a cell at robot_radius, and its decay rate (1/m), as Nav2's
  // inflation layer (cost_scaling_factor).
  double inflation_weight = 10.0;
  double cost_scaling = 3.0;
};

struct GlobalPlanResult {
  bool ok = false;
  std::string message;                // why there is no path, if !ok
  std::vector<Eigen::Vector2d> path;  // world points, start ... goal
  double cost = 0.0;                  // sum of the move costs
  double length = 0.0;                // metres
};

class GlobalPlanner {
 public:
  // The Esdf is not owned and must outlive the planner.
  GlobalPlanner(const Esdf* esdf, const GlobalPlannerOptions& options = {});

  // A minimum-cost path from start to goal (world coordinates). The first and
  // last points are start and goal themselves, the others cell centres. Fails
  // (ok = false, message says why) if start or goal is outside the map or not
  // traversable, or no path connects them.
  GlobalPlanResult Plan(const Eigen::Vector2d& start,
                        const Eigen::Vector2d& goal) const;

  // The cost of a cell (>= 1), or +inf if it is lethal or outside the map.
  double CellCost(int row, int col) const;

  const GlobalPlannerOptions& options() const { return options_; }

 private:
  const Esdf* esdf_;
  GlobalPlannerOptions options_;
};

// Arc length of a polyline.
double PathLength(const std::vector<Eigen::Vector2d>& path);

// Points along `path` every `spacing` metres of arc length, starting at the
// first point and always ending with the last one (the last gap may be
// shorter). spacing must be positive.
std::vector<Eigen::Vector2d> ResamplePath(
    const std::vector<Eigen::Vector2d>& path, double spacing);

struct PathProjection {
  Eigen::Vector2d point;  // closest point on the path
  double arc_length = 0;  // of that point from the path's start
  double distance = 0;    // from the query point
};

// The closest point of `path` to p among the points whose arc length lies in
// [min_arc, max_arc].
PathProjection ProjectOntoPath(const std::vector<Eigen::Vector2d>& path,
                               const Eigen::Vector2d& p,
                               double min_arc = 0.0,
                               double max_arc = 1e300);

// The point of `path` at arc length s (clamped to [0, length]) and the
// heading of the path there.
Eigen::Vector3d PathPoseAt(const std::vector<Eigen::Vector2d>& path, double s);

struct LocalGoal {
  Eigen::Vector3d pose;     // (x, y, heading of the path)
  double arc_length = 0.0;  // of the carrot
  double progress = 0.0;    // arc length of the robot's projection
  bool is_final = false;    // the carrot is the path's end
};

// The carrot: the robot is projected onto the path, and the local goal is
// `lookahead` metres further along it (the path's end at most). If progress
// is non-null it carries the robot's progress from call to call: the
// projection is searched only in [*progress - lookahead, *progress +
// 3 lookahead] (so a path passing by itself does not make the carrot jump)
// and *progress never decreases.
LocalGoal SelectLocalGoal(const std::vector<Eigen::Vector2d>& path,
                          const Eigen::Vector2d& robot,
                          double lookahead,
                          double* progress = nullptr);

// The carrot in sight: `carrot` (SelectLocalGoal) pulled back along the path
// toward the robot's projection (carrot.progress), in steps of `step` (m),
// until the straight segment from the robot to it keeps the ESDF at or above
// min(clearance, ESDF at the robot) (sampled every resolution / 2). A robot
// that left its path (swerving around an object) can have the carrot behind
// a wall: the MPC's goal factor then pulls it into the wall, a local minimum
// (measured in the randomised sweep, session 3: a stopped robot next to a
// shelf end with the final goal 1.4 m away through it, timed out). If no
// point of the arc is in sight, `carrot` unchanged. is_final is kept only if
// the carrot stays the path's end.
LocalGoal VisibleLocalGoal(const std::vector<Eigen::Vector2d>& path,
                           const Eigen::Vector2d& robot,
                           const LocalGoal& carrot,
                           const Esdf& esdf,
                           double clearance,
                           double step = 0.1);

}  // namespace dynojepp

#endif  // DYNOJEPP_PLANNING_GLOBAL_PLANNER_H_
