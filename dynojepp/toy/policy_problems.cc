#include "dynojepp/toy/policy_problems.h"

#include <array>
#include <cmath>
#include <cstdio>
#include <random>

#include "ceres/autodiff_cost_function.h"
#include "dynojepp/geometry/se2.h"
#include "dynojepp/geometry/se3.h"
#include "dynojepp/toy/toy_factors.h"

namespace dynojepp {
namespace {

// ---- SE(3) estimation factors (DESIGN.md §3, whitened per component) ------

// Pose prior:  r = W Log(Z^{-1} P)                                   [6]
// Blocks: P [7].
struct PosePriorFactor {
  template <typename T>
  bool operator()(const T* p, T* r) const {
    const Eigen::Matrix<T, 6, 1> xi =
        (z.cast<T>().inverse() * SE3<T>::FromArray(p)).Log();
    for (int i = 0; i < 6; ++i) r[i] = xi[i] / T(i < 3 ? sigma_t : sigma_r);
    return true;
  }
  SE3d z;
  double sigma_t;
  double sigma_r;
};

// Odometry:  r = W Log(Z^{-1} A^{-1} B)                               [6]
// Blocks: A [7], B [7].
struct PoseOdometryFactor {
  template <typename T>
  bool operator()(const T* a, const T* b, T* r) const {
    const SE3<T> A = SE3<T>::FromArray(a);
    const SE3<T> B = SE3<T>::FromArray(b);
    const Eigen::Matrix<T, 6, 1> xi =
        (z.cast<T>().inverse() * (A.inverse() * B)).Log();
    for (int i = 0; i < 6; ++i) r[i] = xi[i] / T(i < 3 ? sigma_t : sigma_r);
    return true;
  }
  SE3d z;
  double sigma_t;
  double sigma_r;
};

// Position fix:  r = (t(P) - z) / sigma                               [3]
// Blocks: P [7].
struct PositionFixFactor {
  template <typename T>
  bool operator()(const T* p, T* r) const {
    for (int i = 0; i < 3; ++i) r[i] = (p[i] - T(z[i])) / T(sigma);
    return true;
  }
  std::array<double, 3> z;
  double sigma;
};

// ---- Planar planning factors ------------------------------------------------

// Body-frame constant-velocity step from planar pose a to b:
//   r = [ (R(-theta_a) (p_b - p_a) - [step, 0]) / sigma_p ;
//         wrap(theta_b - theta_a) / sigma_theta ]                     [3]
template <typename T>
void BodyStepResidual(const Eigen::Matrix<T, 3, 1>& a,
                      const T* b,
                      double step,
                      double sigma_p,
                      double sigma_theta,
                      T* r) {
  using std::cos;
  using std::sin;
  const T dx = b[0] - a[0];
  const T dy = b[1] - a[1];
  const T c = cos(a[2]);
  const T s = sin(a[2]);
  r[0] = (c * dx + s * dy - T(step)) / T(sigma_p);
  r[1] = (-s * dx + c * dy) / T(sigma_p);
  r[2] = WrapAngle(b[2] - a[2]) / T(sigma_theta);
}

// Blocks: a [3], b [3].
struct PlanarStepFactor {
  template <typename T>
  bool operator()(const T* a, const T* b, T* r) const {
    BodyStepResidual(Eigen::Matrix<T, 3, 1>(a[0], a[1], a[2]),
                     b,
                     step,
                     sigma_p,
                     sigma_theta,
                     r);
    return true;
  }
  double step;
  double sigma_p;
  double sigma_theta;
};

// The first planned step from the estimated pose X_k (paper Sec. V-D; the
// factor the flow policy directs). Blocks: X_k [7], x_{k+1} [3].
struct FirstStepFactor {
  template <typename T>
  bool operator()(const T* pose, const T* b, T* r) const {
    BodyStepResidual(
        ToPlanar(SE3<T>::FromArray(pose)), b, step, sigma_p, sigma_theta, r);
    return true;
  }
  double step;
  double sigma_p;
  double sigma_theta;
};

// Velocity continuity: the first planned body-frame step repeats the last
// estimated one:
//   r = (R(-theta_k) (p_{k+1} - p_k) - R(-theta_k) (p_k - p_{k-1})) / sigma [2]
// Blocks: X_{k-1} [7], X_k [7], x_{k+1} [3].
struct VelocityContinuityFactor {
  template <typename T>
  bool operator()(const T* prev, const T* pose, const T* next, T* r) const {
    using std::cos;
    using std::sin;
    const Eigen::Matrix<T, 3, 1> a = ToPlanar(SE3<T>::FromArray(prev));
    const Eigen::Matrix<T, 3, 1> b = ToPlanar(SE3<T>::FromArray(pose));
    const T c = cos(b[2]);
    const T s = sin(b[2]);
    const T ux = next[0] - b[0] - (b[0] - a[0]);
    const T uy = next[1] - b[1] - (b[1] - a[1]);
    r[0] = (c * ux + s * uy) / T(sigma);
    r[1] = (-s * ux + c * uy) / T(sigma);
    return true;
  }
  double sigma;
};

// Goal:  r = (p - g) / sigma                                          [2]
// Blocks: x [3].
struct PlanarGoalFactor {
  template <typename T>
  bool operator()(const T* x, T* r) const {
    r[0] = (x[0] - T(g[0])) / T(sigma);
    r[1] = (x[1] - T(g[1])) / T(sigma);
    return true;
  }
  std::array<double, 2> g;
  double sigma;
};

// Disc obstacle hinge on a planar pose's position (DiscHingeFactor<2> on the
// first two coordinates). Blocks: x [3].
struct PlanarDiscHingeFactor {
  template <typename T>
  bool operator()(const T* x, T* r) const {
    return DiscHingeFactor<2>{o, d, sigma}(x, r);
  }
  std::array<double, 2> o;
  double d;
  double sigma;
};

SE3d ExpNoise(std::mt19937* rng, double sigma_t, double sigma_r) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Vector6d xi;
  for (int i = 0; i < 6; ++i) {
    xi[i] = normal(*rng) * (i < 3 ? sigma_t : sigma_r);
  }
  return SE3d::Exp(xi);
}

std::vector<double> PoseArray(const SE3d& pose) {
  std::vector<double> p(7);
  pose.ToArray(p.data());
  return p;
}

}  // namespace

ToyGraph MakeLineToyGraph() {
  ToyGraph graph("line_1d");
  const Module kEst = Module::kEstimation;
  const Module kPlan = Module::kPlanning;
  const int x0 = graph.AddBlock("x0", kEst, {0.2});
  const int x1 = graph.AddBlock("x1", kEst, {0.7});
  const int x2 = graph.AddBlock("x2", kPlan, {1.9});
  const int x3 = graph.AddBlock("x3", kPlan, {2.8});
  // A landmark at 5 m measured from x0 and x1 (range = 5 - x); as priors.
  graph.AddFactor("prior",
                  kEst,
                  [] { return PointPriorFactor<1>::Create({0.0}, 0.1); },
                  {x0});
  graph.AddFactor("odometry",
                  kEst,
                  [] { return PointBetweenFactor<1>::Create({1.0}, 0.1); },
                  {x0, x1});
  graph.AddFactor("landmark_0",
                  kEst,
                  [] { return PointPriorFactor<1>::Create({5.0 - 5.05}, 0.2); },
                  {x0});
  graph.AddFactor("landmark_1",
                  kEst,
                  [] { return PointPriorFactor<1>::Create({5.0 - 3.9}, 0.2); },
                  {x1});
  graph.AddFactor("motion_12",
                  kPlan,
                  [] { return PointBetweenFactor<1>::Create({1.0}, 0.1); },
                  {x1, x2});
  graph.AddFactor("motion_23",
                  kPlan,
                  [] { return PointBetweenFactor<1>::Create({1.0}, 0.1); },
                  {x2, x3});
  graph.AddFactor("obstacle_2",
                  kPlan,
                  [] { return DiscHingeFactor<1>::Create({2.2}, 0.5, 0.05); },
                  {x2});
  graph.AddFactor("obstacle_3",
                  kPlan,
                  [] { return DiscHingeFactor<1>::Create({3.3}, 0.4, 0.05); },
                  {x3});
  return graph;
}

ToyGraph MakePoseChainToyGraph(unsigned seed) {
  constexpr int kNumPoses = 6;
  constexpr int kNumPlanned = 8;
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);

  std::vector<SE3d> truth;
  for (int i = 0; i < kNumPoses; ++i) {
    if (i == 0) {
      truth.push_back(FromPlanar(0.0, 0.0, 0.0));
    } else {
      truth.push_back(truth.back() * FromPlanar(1.0, 0.0, 0.08));
    }
  }
  const double odo_t = 0.05, odo_r = 0.02;
  std::vector<SE3d> odometry;
  for (int i = 1; i < kNumPoses; ++i) {
    odometry.push_back(truth[i - 1].inverse() * truth[i] *
                       ExpNoise(&rng, odo_t, odo_r));
  }
  const SE3d prior = truth[0] * ExpNoise(&rng, 0.01, 0.005);

  ToyGraph graph("se3_chain");
  const Module kEst = Module::kEstimation;
  const Module kPlan = Module::kPlanning;
  // Initial guess: dead reckoning, each pose perturbed.
  std::vector<int> poses;
  SE3d guess = prior;
  for (int i = 0; i < kNumPoses; ++i) {
    if (i > 0) guess = guess * odometry[i - 1];
    poses.push_back(graph.AddBlock("X" + std::to_string(i),
                                   kEst,
                                   PoseArray(guess * ExpNoise(&rng, 0.2, 0.1)),
                                   /*se3=*/true));
  }
  graph.AddFactor(
      "prior",
      kEst,
      [prior] {
        return new ceres::AutoDiffCostFunction<PosePriorFactor, 6, 7>(
            new PosePriorFactor{prior, 0.01, 0.005});
      },
      {poses[0]});
  for (int i = 1; i < kNumPoses; ++i) {
    const SE3d z = odometry[i - 1];
    graph.AddFactor(
        "odometry_" + std::to_string(i),
        kEst,
        [z, odo_t, odo_r] {
          return new ceres::AutoDiffCostFunction<PoseOdometryFactor, 6, 7, 7>(
              new PoseOdometryFactor{z, odo_t, odo_r});
        },
        {poses[i - 1], poses[i]});
  }
  for (int i : {2, 5}) {
    std::array<double, 3> z;
    for (int k = 0; k < 3; ++k) {
      z[k] = truth[i].translation()[k] + 0.2 * normal(rng);
    }
    graph.AddFactor(
        "position_fix_" + std::to_string(i),
        kEst,
        [z] {
          return new ceres::AutoDiffCostFunction<PositionFixFactor, 3, 7>(
              new PositionFixFactor{z, 0.2});
        },
        {poses[i]});
  }

  // Planning, in the frame of the true last pose: goal 8 m ahead and 2 m to
  // the left; two discs near the straight line.
  const SE3d& last = truth.back();
  auto world = [&last](double x, double y) {
    const Eigen::Vector3d p = last * Eigen::Vector3d(x, y, 0.0);
    return std::array<double, 2>{p.x(), p.y()};
  };
  const SE3d start =
      SE3d::FromArray(graph.blocks()[poses.back()].initial.data());
  const Eigen::Vector3d start_planar = ToPlanar(start);
  std::vector<int> planned;
  for (int i = 1; i <= kNumPlanned; ++i) {
    planned.push_back(
        graph.AddBlock("x" + std::to_string(kNumPoses - 1 + i),
                       kPlan,
                       {start_planar.x() + i * std::cos(start_planar.z()),
                        start_planar.y() + i * std::sin(start_planar.z()),
                        start_planar.z()}));
  }
  const double step = 1.0, sigma_p = 0.2, sigma_theta = 0.1;
  graph.AddFactor(
      "first_step",
      kPlan,
      [=] {
        return new ceres::AutoDiffCostFunction<FirstStepFactor, 3, 7, 3>(
            new FirstStepFactor{step, sigma_p, sigma_theta});
      },
      {poses.back(), planned[0]});
  graph.AddFactor(
      "velocity_continuity",
      kPlan,
      [] {
        return new ceres::
            AutoDiffCostFunction<VelocityContinuityFactor, 2, 7, 7, 3>(
                new VelocityContinuityFactor{0.3});
      },
      {poses[kNumPoses - 2], poses.back(), planned[0]});
  for (int i = 1; i < kNumPlanned; ++i) {
    graph.AddFactor(
        "step_" + std::to_string(i),
        kPlan,
        [=] {
          return new ceres::AutoDiffCostFunction<PlanarStepFactor, 3, 3, 3>(
              new PlanarStepFactor{step, sigma_p, sigma_theta});
        },
        {planned[i - 1], planned[i]});
  }
  const std::array<double, 2> goal = world(8.0, 2.0);
  graph.AddFactor(
      "goal",
      kPlan,
      [goal] {
        return new ceres::AutoDiffCostFunction<PlanarGoalFactor, 2, 3>(
            new PlanarGoalFactor{goal, 0.2});
      },
      {planned.back()});
  const std::array<std::array<double, 2>, 2> discs = {world(3.0, 0.2),
                                                      world(6.0, 1.4)};
  for (int i = 0; i < kNumPlanned; ++i) {
    for (const auto& o : discs) {
      graph.AddFactor(
          "obstacle_" + std::to_string(i),
          kPlan,
          [o] {
            return new ceres::AutoDiffCostFunction<PlanarDiscHingeFactor, 1, 3>(
                new PlanarDiscHingeFactor{o, 0.7, 0.05});
          },
          {planned[i]});
    }
  }
  return graph;
}

bool MeasurePolicies(const ToyGraph& graph,
                     std::vector<PolicyMeasurement>* measurements) {
  BlockValues reference;
  if (!SolveSequential(graph, &reference)) return false;
  const double initial_gradient =
      DownstreamGradient(graph, graph.InitialValues());
  for (const bool tight : {false, true}) {
    for (const DirectedPolicy policy : {DirectedPolicy::kPlainLM,
                                        DirectedPolicy::kNonmonotonic,
                                        DirectedPolicy::kFrozenAtLinearisation,
                                        DirectedPolicy::kFrozenPerSolve}) {
      ToyInstance instance(graph, Flow::kDirected, policy);
      ceres::Solver::Options options;
      if (tight) {
        options = TightSolverOptions();
      } else {
        DirectedSolver recommended(policy);
        options = recommended.SolverOptions();
        options.linear_solver_type = ceres::DENSE_QR;
      }
      PolicyMeasurement m;
      m.problem = graph.name();
      m.tolerances = tight ? "tight" : "ceres_default";
      m.report = instance.Solve(options);
      m.estimation_error = EstimationError(graph, instance.values(), reference);
      m.downstream_error = DownstreamError(graph, instance.values(), reference);
      m.downstream_gradient = DownstreamGradient(graph, instance.values());
      m.downstream_gradient_initial = initial_gradient;
      measurements->push_back(m);
    }
  }
  return true;
}

std::string PolicyTable(const std::vector<PolicyMeasurement>& measurements) {
  std::string table =
      "problem    tolerances     policy                  rounds iters accepted "
      "rejected termination     est_err    down_err   down_grad  final_cost   "
      "ms\n";
  char line[512];
  for (const PolicyMeasurement& m : measurements) {
    std::snprintf(line,
                  sizeof(line),
                  "%-10s %-14s %-23s %6d %5d %8d %8d %-15s %-10.2e %-10.2e "
                  "%-10.2e %-12.6e %.2f\n",
                  m.problem.c_str(),
                  m.tolerances.c_str(),
                  DirectedPolicyName(m.report.policy),
                  m.report.rounds,
                  m.report.iterations,
                  m.report.successful_steps,
                  m.report.unsuccessful_steps,
                  ceres::TerminationTypeToString(m.report.termination),
                  m.estimation_error,
                  m.downstream_error,
                  m.downstream_gradient,
                  m.report.final_cost,
                  1e3 * m.report.time_seconds);
    table += line;
  }
  return table;
}

JsonValue PolicyJson(const std::vector<PolicyMeasurement>& measurements) {
  JsonValue array = JsonValue::Array();
  for (const PolicyMeasurement& m : measurements) {
    JsonValue entry = JsonValue::Object();
    entry.Set("problem", m.problem)
        .Set("tolerances", m.tolerances)
        .Set("policy", DirectedPolicyName(m.report.policy))
        .Set("rounds", m.report.rounds)
        .Set("iterations", m.report.iterations)
        .Set("successful_steps", m.report.successful_steps)
        .Set("rejected_steps", m.report.unsuccessful_steps)
        .Set("termination",
             ceres::TerminationTypeToString(m.report.termination))
        .Set("estimation_error", m.estimation_error)
        .Set("downstream_error", m.downstream_error)
        .Set("downstream_gradient", m.downstream_gradient)
        .Set("downstream_gradient_initial", m.downstream_gradient_initial)
        .Set("final_cost", m.report.final_cost)
        .Set("time_seconds", m.report.time_seconds);
    array.Append(std::move(entry));
  }
  return array;
}

}  // namespace dynojepp
