#include "dynojepp/toy/toy_example.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "ceres/covariance.h"
#include "ceres/crs_matrix.h"
#include "dynojepp/toy/toy_factors.h"

namespace dynojepp {
namespace {

std::array<double, 2> A2(const Eigen::Vector2d& v) { return {v.x(), v.y()}; }

// Distance from p to the segment [a, b].
double SegmentDistance(const Eigen::Vector2d& p,
                       const Eigen::Vector2d& a,
                       const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t =
      len2 > 0.0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

Eigen::Vector2d V2(const std::vector<double>& v) { return {v[0], v[1]}; }

JsonValue Vec(const Eigen::Vector2d& v) {
  return JsonValue::Numbers({v.x(), v.y()});
}

JsonValue Mat(const Eigen::MatrixXd& m) {
  JsonValue rows = JsonValue::Array();
  for (int i = 0; i < m.rows(); ++i) {
    std::vector<double> row(m.cols());
    for (int j = 0; j < m.cols(); ++j) row[j] = m(i, j);
    rows.Append(JsonValue::Numbers(row));
  }
  return rows;
}

const char* kBlockNames[kNumToyBlocks] = {
    "m0", "X_k-1", "X_k", "X_k+1", "X_k+2"};

}  // namespace

ToyGraph MakeToyExampleGraph(const ToyExampleConfig& c, bool obstacle_factors) {
  ToyGraph graph(obstacle_factors ? "toy_with_obstacle" : "toy_no_obstacle");
  const Module kEst = Module::kEstimation;
  const Module kPlan = Module::kPlanning;
  // Initial values: m0 from the first measurement, poses by dead reckoning
  // and the velocity model (the plan of a naive controller).
  const Eigen::Vector2d xkm1 = c.prior;
  const Eigen::Vector2d xk = xkm1 + c.odometry;
  const Eigen::Vector2d m0 = xkm1 + c.point_from_km1;
  graph.AddBlock("m0", kEst, {m0.x(), m0.y()});
  graph.AddBlock("X_k-1", kEst, {xkm1.x(), xkm1.y()});
  graph.AddBlock("X_k", kEst, {xk.x(), xk.y()});
  const Eigen::Vector2d xkp1 = xk + c.step;
  const Eigen::Vector2d xkp2 = xkp1 + c.step;
  graph.AddBlock("X_k+1", kPlan, {xkp1.x(), xkp1.y()});
  graph.AddBlock("X_k+2", kPlan, {xkp2.x(), xkp2.y()});

  const auto prior = A2(c.prior);
  const auto odo = A2(c.odometry);
  const auto step = A2(c.step);
  const auto z_km1 = A2(c.point_from_km1);
  const auto z_k = A2(c.point_from_k);
  const auto o = A2(c.obstacle_center);
  const double d = c.obstacle_radius + c.safety_margin;
  graph.AddFactor(
      "r1 prior",
      kEst,
      [=] { return PointPriorFactor<2>::Create(prior, c.sigma_prior); },
      {kXkm1});
  graph.AddFactor(
      "r2 odometry",
      kEst,
      [=] { return PointBetweenFactor<2>::Create(odo, c.sigma_odometry); },
      {kXkm1, kXk});
  graph.AddFactor(
      "r3 motion",
      kPlan,
      [=] { return PointBetweenFactor<2>::Create(step, c.sigma_motion); },
      {kXk, kXkp1});
  graph.AddFactor(
      "r4 motion",
      kPlan,
      [=] { return PointBetweenFactor<2>::Create(step, c.sigma_motion); },
      {kXkp1, kXkp2});
  graph.AddFactor(
      "r5 point",
      kEst,
      [=] { return PointBetweenFactor<2>::Create(z_km1, c.sigma_point); },
      {kXkm1, kM0});
  graph.AddFactor(
      "r6 point",
      kEst,
      [=] { return PointBetweenFactor<2>::Create(z_k, c.sigma_point); },
      {kXk, kM0});
  if (obstacle_factors) {
    graph.AddFactor(
        "r7 obstacle",
        kPlan,
        [=] { return DiscHingeFactor<2>::Create(o, d, c.sigma_obstacle); },
        {kXkp1});
    graph.AddFactor(
        "r8 obstacle",
        kPlan,
        [=] { return DiscHingeFactor<2>::Create(o, d, c.sigma_obstacle); },
        {kXkp2});
  }
  return graph;
}

Eigen::MatrixXd EvaluateJacobian(ToyInstance* instance,
                                 std::vector<int>* row_factor) {
  const ToyGraph& graph = instance->graph();
  ceres::Problem::EvaluateOptions options;
  std::vector<int> factors;
  for (size_t f = 0; f < graph.factors().size(); ++f) {
    if (instance->residual_block(f) != nullptr) {
      options.residual_blocks.push_back(instance->residual_block(f));
      factors.push_back(static_cast<int>(f));
    }
  }
  std::vector<int> column_offset;
  int num_cols = 0;
  for (size_t b = 0; b < graph.blocks().size(); ++b) {
    options.parameter_blocks.push_back(instance->block(b));
    column_offset.push_back(num_cols);
    num_cols += static_cast<int>(graph.blocks()[b].initial.size());
  }
  ceres::CRSMatrix crs;
  double cost = 0.0;
  if (!instance->problem().Evaluate(options, &cost, nullptr, nullptr, &crs)) {
    return Eigen::MatrixXd();
  }
  Eigen::MatrixXd jacobian = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int r = 0; r < crs.num_rows; ++r) {
    for (int k = crs.rows[r]; k < crs.rows[r + 1]; ++k) {
      jacobian(r, crs.cols[k]) = crs.values[k];
    }
  }
  if (row_factor != nullptr) {
    row_factor->clear();
    for (int f : factors) {
      const int rows =
          instance->problem()
              .GetCostFunctionForResidualBlock(instance->residual_block(f))
              ->num_residuals();
      row_factor->insert(row_factor->end(), rows, f);
    }
  }
  return jacobian;
}

bool SolveToyExample(const ToyExampleConfig& config,
                     ToyExampleResults* results,
                     std::string* error) {
  results->config = config;
  const ToyGraph plain = MakeToyExampleGraph(config, false);
  const ToyGraph with_obstacle = MakeToyExampleGraph(config, true);
  struct Spec {
    const char* label;
    const char* title;
    const ToyGraph* graph;
    Flow flow;
  };
  const Spec specs[3] = {
      {"a", "(a) planning without obstacle factors", &plain, Flow::kUndirected},
      {"c",
       "(c) obstacle factors, undirected",
       &with_obstacle,
       Flow::kUndirected},
      {"e", "(e) obstacle factors, directed", &with_obstacle, Flow::kDirected},
  };
  const double radius = config.obstacle_radius;
  for (int i = 0; i < 3; ++i) {
    const Spec& spec = specs[i];
    ToyCaseResult& out = results->cases[i];
    out.label = spec.label;
    out.title = spec.title;
    out.obstacle_factors = spec.graph == &with_obstacle;
    out.flow = spec.flow;
    ToyInstance instance(*spec.graph, spec.flow);
    out.report = instance.Solve(TightSolverOptions());
    if (!out.report.usable()) {
      if (error != nullptr) {
        *error = std::string("case (") + spec.label +
                 ") failed to solve: " + out.report.message;
      }
      return false;
    }
    out.values = instance.values();

    ceres::Covariance::Options covariance_options;
    covariance_options.algorithm_type = ceres::DENSE_SVD;
    ceres::Covariance covariance(covariance_options);
    std::vector<std::pair<const double*, const double*>> pairs;
    for (int b = 0; b < kNumEstimatedToyBlocks; ++b) {
      pairs.emplace_back(instance.block(b), instance.block(b));
    }
    out.covariance_ok = covariance.Compute(pairs, &instance.problem());
    if (!out.covariance_ok) {
      if (error != nullptr) {
        *error = std::string("case (") + spec.label +
                 "): the covariance computation failed";
      }
      return false;
    }
    for (int b = 0; b < kNumEstimatedToyBlocks; ++b) {
      double cov[4];
      covariance.GetCovarianceBlock(instance.block(b), instance.block(b), cov);
      out.covariances[b] << cov[0], cov[1], cov[2], cov[3];
    }

    const Eigen::Vector2d o = config.obstacle_center;
    const Eigen::Vector2d xk = V2(out.values[kXk]);
    const Eigen::Vector2d xkp1 = V2(out.values[kXkp1]);
    const Eigen::Vector2d xkp2 = V2(out.values[kXkp2]);
    out.clearance =
        std::min(SegmentDistance(o, xk, xkp1), SegmentDistance(o, xkp1, xkp2)) -
        radius;
    out.waypoint_clearance =
        std::min((xkp1 - o).norm(), (xkp2 - o).norm()) - radius;
    out.jacobian = EvaluateJacobian(&instance, &out.row_factor);
    if (spec.flow == Flow::kDirected) {
      ToyInstance undirected(
          *spec.graph, Flow::kUndirected, kDefaultDirectedPolicy, &out.values);
      results->undirected_jacobian_at_e =
          EvaluateJacobian(&undirected, nullptr);
    }
  }
  return true;
}

JsonValue ToyExampleSummary(const ToyExampleResults& results) {
  const ToyExampleConfig& c = results.config;
  JsonValue config = JsonValue::Object();
  config.Set("prior", Vec(c.prior))
      .Set("sigma_prior", c.sigma_prior)
      .Set("odometry", Vec(c.odometry))
      .Set("sigma_odometry", c.sigma_odometry)
      .Set("point_from_km1", Vec(c.point_from_km1))
      .Set("point_from_k", Vec(c.point_from_k))
      .Set("sigma_point", c.sigma_point)
      .Set("step", Vec(c.step))
      .Set("sigma_motion", c.sigma_motion)
      .Set("obstacle_center", Vec(c.obstacle_center))
      .Set("obstacle_radius", c.obstacle_radius)
      .Set("safety_margin", c.safety_margin)
      .Set("sigma_obstacle", c.sigma_obstacle);

  JsonValue cases = JsonValue::Object();
  for (const ToyCaseResult& r : results.cases) {
    JsonValue estimates = JsonValue::Object();
    JsonValue covariances = JsonValue::Object();
    for (int b = 0; b < kNumEstimatedToyBlocks; ++b) {
      estimates.Set(kBlockNames[b], Vec(V2(r.values[b])));
      covariances.Set(kBlockNames[b], Mat(r.covariances[b]));
    }
    JsonValue plan = JsonValue::Object();
    for (int b = kXkp1; b <= kXkp2; ++b) {
      plan.Set(kBlockNames[b], Vec(V2(r.values[b])));
    }
    JsonValue solver = JsonValue::Object();
    solver.Set("policy", DirectedPolicyName(r.report.policy))
        .Set("rounds", r.report.rounds)
        .Set("iterations", r.report.iterations)
        .Set("successful_steps", r.report.successful_steps)
        .Set("rejected_steps", r.report.unsuccessful_steps)
        .Set("termination",
             ceres::TerminationTypeToString(r.report.termination))
        .Set("message", r.report.message)
        .Set("initial_cost", r.report.initial_cost)
        .Set("final_cost", r.report.final_cost)
        .Set("time_seconds", r.report.time_seconds);
    JsonValue entry = JsonValue::Object();
    entry.Set("title", r.title)
        .Set("obstacle_factors", r.obstacle_factors)
        .Set("flow", FlowName(r.flow))
        .Set("estimates", std::move(estimates))
        .Set("covariances", std::move(covariances))
        .Set("plan", std::move(plan))
        .Set("plan_clearance_m", r.clearance)
        .Set("waypoint_clearance_m", r.waypoint_clearance)
        .Set("solver", std::move(solver));
    cases.Set(r.label, std::move(entry));
  }
  JsonValue root = JsonValue::Object();
  root.Set("example", "DynoJEPP paper Sec. IV static 2D toy example")
      .Set("config", std::move(config))
      .Set("cases", std::move(cases));
  return root;
}

}  // namespace dynojepp
