// The centre of an object from points on its visible surface, in the ground
// plane: a pure function, no estimator state (estimator.h uses it for the
// object-centre estimate the planner and prediction work at).
//
// Why: the estimator's embedded frame L_e sits at the centroid of the first
// observed points, but a sensor sees only the near side of an object, so
// that centroid is about one radius short of the centre (the paper's objects
// are spheres/cylinders whose frame is their centre, DESIGN.md §3). This
// fits a circle to the points instead.
//
// Model selection, given points p_i and the sensor positions v_i they were
// seen from:
//  * kCircle: Gauss-Newton (`iterations` steps) on sum_i (|p_i - c| - r)^2,
//    r known, or (c, r) jointly when the radius is unknown (bounded to
//    [min_radius, max_radius]; an out-of-bounds fit is redone with r at the
//    bound). Started from: centroid + r * (mean direction away from the
//    sensors), centroid +- r * n (n: the normal of the points' line, the
//    smallest principal axis) and, r unknown, the algebraic (Kasa) fit.
//    A start's result is kept only if it is finite, within
//    max_offset_factor * r of the centroid, and the surface it implies faces
//    the sensors (for most points (p_i - c) . (v_i - p_i) > 0: a sensor sees
//    the near side). The lowest cost wins; ties (within 1e-9 relative) go to
//    the centre farther from the sensors.
//  * kFlatFace: the circle does not explain the points significantly better
//    than a line (a likelihood-ratio test: SSR_line - SSR_circle <=
//    circle_evidence * SSR_circle / (n - 3), SSR the sums of squared
//    residuals), or no circle start survives: the centre is behind the face,
//    away from the sensors, at distance r along its normal: centroid + r n.
//    n is the normal of the points' line when the points are elongated
//    (principal standard deviations differing by > 3x), else the direction
//    away from the sensors (a noise blob has no line); also when n is more
//    than 60 deg off that direction (a few points spread along the ray by
//    depth noise look like a face seen edge-on). For a short noisy arc
//    (sagitta within the noise) this is also the better estimate: the
//    circle's position along the arc is then unobservable.
//  * kFewPoints: fewer than 3 points: centroid + r * (direction away from
//    the sensors).
// Unknown radius and no circle: r falls back to half the points' extent
// along the face, clamped to [min_radius, max_radius].
//
// Errors (a Status naming the field): no points, a non-finite point or
// sensor position, viewpoints not of size 1 or points.size(), bad options.
#ifndef DYNOJEPP_ESTIMATION_OBJECT_CENTRE_H_
#define DYNOJEPP_ESTIMATION_OBJECT_CENTRE_H_

#include <optional>
#include <vector>

#include "Eigen/Core"
#include "dynojepp/estimation/status.h"

namespace dynojepp {

struct ObjectCentreOptions {
  // Known radius (m); unset: fit it too.
  std::optional<double> radius;
  // Bounds of a fitted radius (m).
  double min_radius = 0.05;
  double max_radius = 2.0;
  int iterations = 20;  // Gauss-Newton steps per start
  // A fitted centre farther than this times the radius from the centroid of
  // the points is rejected (a sensor sees at most a half circle's depth).
  double max_offset_factor = 1.5;
  // The circle must lower the squared residuals below the line's by more than
  // this many times the circle's residual variance (about a chi-square
  // threshold: 9 ~ "3 sigma"), else the flat-face model is used.
  double circle_evidence = 9.0;
};

enum class ObjectCentreModel { kCircle, kFlatFace, kFewPoints };

const char* ObjectCentreModelName(ObjectCentreModel model);

struct ObjectCentreEstimate {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  double radius = 0.0;  // the known one, or the fitted / fallback one
  bool radius_fitted = false;
  ObjectCentreModel model = ObjectCentreModel::kFewPoints;
  int num_points = 0;
  // RMS over the points of |p_i - centre| - radius (m).
  double rms = 0.0;
  // RMS distance of the points to their best line (m).
  double line_rms = 0.0;
  // True unless model == kCircle (the centre then rests on the assumption
  // that the object is radius deep behind its visible surface).
  bool degenerate = true;
};

// `viewpoints`: one sensor position for all points, or one per point.
Result<ObjectCentreEstimate> EstimateObjectCentre(
    const std::vector<Eigen::Vector2d>& points,
    const std::vector<Eigen::Vector2d>& viewpoints,
    const ObjectCentreOptions& options = ObjectCentreOptions());

}  // namespace dynojepp

#endif  // DYNOJEPP_ESTIMATION_OBJECT_CENTRE_H_
