// Solve time per MPC step versus the horizon N, in closed loop: the exact
// unicycle drives through the synthetic warehouse, replanning every step
// (warm-started) toward a carrot on the global path. Prints median / p95 /
// max solve time and iterations per N and linear solver.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "dynojepp/map/esdf.h"
#include "dynojepp/map/synthetic_maps.h"
#include "dynojepp/planning/global_planner.h"
#include "dynojepp/planning/mpc_planner.h"
#include "gflags/gflags.h"

DEFINE_string(horizons, "10,30,60", "comma-separated horizons N");
// Dense solvers are O(N^3) (DENSE_QR ~100 ms per step at N = 30 here), so
// the default list has the sparse one only.
DEFINE_string(solvers,
              "SPARSE_NORMAL_CHOLESKY",
              "comma-separated Ceres linear solvers");
DEFINE_int32(steps, 600, "closed-loop steps per configuration (at most)");
DEFINE_double(v_min, -0.3, "lower linear velocity limit (m/s)");
DEFINE_int32(trace_every, 0, "print the state every this many steps (0: off)");
DEFINE_double(lookahead_fraction,
              0.8,
              "carrot distance as a fraction of the horizon's reach "
              "v_max N dt (the goal sits on the last planned pose)");

namespace {

std::vector<std::string> Split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ',')) out.push_back(item);
  return out;
}

Eigen::Vector3d ExactUnicycle(const Eigen::Vector3d& x,
                              const Eigen::Vector2d& v,
                              double dt) {
  const double w = v[1];
  if (std::abs(w) < 1e-9) {
    return {x[0] + v[0] * dt * std::cos(x[2]),
            x[1] + v[0] * dt * std::sin(x[2]),
            x[2]};
  }
  return {x[0] + v[0] / w * (std::sin(x[2] + w * dt) - std::sin(x[2])),
          x[1] - v[0] / w * (std::cos(x[2] + w * dt) - std::cos(x[2])),
          x[2] + w * dt};
}

double Percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  const size_t rank = static_cast<size_t>(std::ceil(p * v.size()));
  return v[std::min(v.size() - 1, rank > 0 ? rank - 1 : 0)];
}

}  // namespace

int main(int argc, char** argv) {
  gflags::ParseCommandLineFlags(&argc, &argv, true);
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  using namespace dynojepp;
  const OccupancyGrid grid = MakeSyntheticWarehouse();
  const Esdf esdf(grid);
  GlobalPlannerOptions gopt;
  gopt.robot_radius = 0.35;
  const GlobalPlanner global(&esdf, gopt);
  const Eigen::Vector3d start(1.5, 1.5, 0.0);
  const Eigen::Vector2d goal(18.0, 12.5);
  const GlobalPlanResult path = global.Plan(start.head<2>(), goal);
  if (!path.ok) {
    std::fprintf(stderr, "global planner: %s\n", path.message.c_str());
    return 1;
  }
  const std::vector<Eigen::Vector2d> ref = ResamplePath(path.path, 0.1);
  std::printf("global path %.2f m\n", path.length);
  std::printf("%-24s %4s %6s %8s %10s %10s %10s %7s %6s %14s\n",
              "linear_solver",
              "N",
              "steps",
              "reached",
              "median_ms",
              "p95_ms",
              "max_ms",
              "iters",
              "fails",
              "end_xy");
  for (const std::string& solver_name : Split(FLAGS_solvers)) {
    ceres::LinearSolverType solver;
    if (!ceres::StringToLinearSolverType(solver_name, &solver)) {
      std::fprintf(stderr, "unknown linear solver %s\n", solver_name.c_str());
      return 1;
    }
    for (const std::string& n_text : Split(FLAGS_horizons)) {
      MpcConfig config;
      config.horizon = std::stoi(n_text);
      config.linear_solver = solver;
      config.velocity_min[0] = FLAGS_v_min;
      const double lookahead = FLAGS_lookahead_fraction *
                               config.velocity_max[0] * config.horizon *
                               config.dt;
      MpcPlanner planner(config, &esdf);
      Eigen::Vector3d x = start;
      Eigen::Vector2d v = Eigen::Vector2d::Zero();
      Eigen::Vector2d a = Eigen::Vector2d::Zero();
      double progress = 0.0;
      std::vector<double> ms;
      double iterations = 0.0;
      int failures = 0;
      bool reached = false;
      for (int k = 0; k < FLAGS_steps; ++k) {
        const LocalGoal carrot =
            SelectLocalGoal(ref, x.head<2>(), lookahead, &progress);
        const MpcResult r = planner.Plan(x, v, a, carrot.pose, carrot.is_final);
        ms.push_back(1e3 * r.solve_seconds);
        iterations += r.iterations;
        failures += !r.ok();
        if (FLAGS_trace_every > 0 && k % FLAGS_trace_every == 0) {
          std::printf(
              "  k %4d x %6.2f %6.2f %6.2f v %5.2f %5.2f carrot %6.2f %6.2f "
              "progress %5.2f %s\n",
              k,
              x.x(),
              x.y(),
              x.z(),
              v.x(),
              v.y(),
              carrot.pose.x(),
              carrot.pose.y(),
              progress,
              r.reason.c_str());
        }
        x = ExactUnicycle(x, r.velocity, config.dt);
        v = r.velocity;
        a = r.acceleration;
        if ((x.head<2>() - goal).norm() < 0.1 && v.norm() < 0.1) {
          reached = true;
          break;
        }
      }
      std::printf(
          "%-24s %4d %6zu %8s %10.2f %10.2f %10.2f %7.1f %6d %6.2f,%6.2f\n",
          solver_name.c_str(),
          config.horizon,
          ms.size(),
          reached ? "yes" : "no",
          Percentile(ms, 0.5),
          Percentile(ms, 0.95),
          *std::max_element(ms.begin(), ms.end()),
          iterations / ms.size(),
          failures,
          x.x(),
          x.y());
    }
  }
  return 0;
}
