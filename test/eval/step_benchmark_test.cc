// The step benchmark's tooling (eval/step_benchmark.h): statistics and fits
// against hand-computed values, the bench scene against its specification,
// and the forked-child runner against the in-process one (in a re-executed
// copy of the binary, so it is safe however the tests are run). No timing is
// asserted (the machine is shared).
#include "dynojepp/eval/step_benchmark.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

#include "gtest/gtest.h"

namespace dynojepp {
namespace {

TEST(StepBenchmark, NearestRankPercentiles) {
  // 1..100 shuffled: the p-th percentile is ceil(100 p).
  std::vector<double> v;
  for (int i = 100; i >= 1; --i) v.push_back(i);
  EXPECT_EQ(Percentile(v, 0.5), 50.0);
  EXPECT_EQ(Percentile(v, 0.95), 95.0);
  EXPECT_EQ(Percentile(v, 0.99), 99.0);
  EXPECT_EQ(Percentile(v, 1.0), 100.0);
  EXPECT_EQ(Percentile(v, 0.0), 1.0);
  EXPECT_EQ(Percentile({}, 0.5), 0.0);
  const TimeSummary s = Summarize({3.0, 1.0, 2.0, 10.0});
  EXPECT_EQ(s.median, 2.0);
  EXPECT_EQ(s.p99, 10.0);
  EXPECT_EQ(s.max, 10.0);
  EXPECT_DOUBLE_EQ(s.mean, 4.0);
}

TEST(StepBenchmark, FitLineRecoversSlopeAndExponent) {
  std::vector<double> x = {10, 20, 30, 40, 60}, lin, quad;
  for (double xi : x) {
    lin.push_back(2.0 + 3.0 * xi);
    quad.push_back(5.0 * xi * xi);
  }
  const LineFit a = FitLine(x, lin);
  EXPECT_NEAR(a.intercept, 2.0, 1e-9);
  EXPECT_NEAR(a.slope, 3.0, 1e-12);
  EXPECT_LT(a.exponent, 1.0);  // an offset makes growth sub-linear in log-log
  const LineFit b = FitLine(x, quad);
  EXPECT_NEAR(b.exponent, 2.0, 1e-12);
  // x = 0 is left out of the log-log fit only.
  const LineFit c = FitLine({0, 1, 2}, {1, 2, 4});
  EXPECT_NEAR(c.slope, 1.5, 1e-12);
  EXPECT_NEAR(c.exponent, 1.0, 1e-12);
  EXPECT_TRUE(std::isnan(FitLine({1}, {1}).slope));
}

TEST(StepBenchmark, SceneKeepsEveryObjectInView) {
  for (int n : {0, 3, 8}) {
    BenchSceneOptions o;
    o.frames = 30;
    o.num_objects = n;
    const BenchScene scene = MakeBenchScene(o);
    ASSERT_EQ(scene.frames.size(), 30u) << scene.end_status;
    EXPECT_EQ(scene.sim_config.objects.size(), static_cast<size_t>(n));
    // Every object is seen in every frame (its points face the camera).
    EXPECT_NEAR(scene.mean_objects_in_view, n, 1e-12) << n;
    EXPECT_GT(scene.mean_static_points, 100.0);
    if (n == 0) {
      EXPECT_EQ(scene.mean_object_points, 0.0);
    } else {
      EXPECT_GT(scene.mean_object_points, 5.0 * n);
    }
  }
}

TEST(StepBenchmark, LandmarkSpacingSetsTrackedPoints) {
  BenchSceneOptions o;
  o.frames = 10;
  o.num_objects = 0;
  o.landmark_spacing = 0.5;
  const double sparse = MakeBenchScene(o).mean_static_points;
  o.landmark_spacing = 0.25;
  const double dense = MakeBenchScene(o).mean_static_points;
  // Half the spacing, about twice the points.
  EXPECT_NEAR(dense / sparse, 2.0, 0.2);
}

TEST(StepBenchmark, RejectsBadSceneOptions) {
  BenchSceneOptions o;
  o.num_objects = 9;
  EXPECT_THROW(MakeBenchScene(o), std::invalid_argument);
  o.num_objects = 1;
  o.frames = 0;
  EXPECT_THROW(MakeBenchScene(o), std::invalid_argument);
  o.frames = 5;
  o.landmark_spacing = 0.0;
  EXPECT_THROW(MakeBenchScene(o), std::invalid_argument);
}

// The child process runs the same computation and sends everything back.
// (The step is not bitwise reproducible across processes - pointer-dependent
// orderings - so iteration counts may differ and are not compared.)
// Checks a forked-child run against an in-process run of the same scene;
// returns the mismatches, empty if they agree.
std::string CompareChildAndInProcessRuns() {
  BenchSceneOptions so;
  so.frames = 7;
  so.num_objects = 1;
  so.landmark_spacing = 1.0;
  const BenchScene scene = MakeBenchScene(so);
  BenchRunOptions ro;
  ro.window = 3;
  ro.horizon = 5;
  const BenchRunResult child = RunBenchInChild(scene, ro);
  const BenchRunResult here = RunBench(scene, ro);
  std::string bad;
  auto expect = [&](bool ok, const std::string& what) {
    if (!ok) bad += what + "\n";
  };
  expect(here.steps == 4, "here.steps == 4");
  expect(!here.in_child, "!here.in_child");
  expect(child.in_child, "child.in_child (" + child.first_failure + ")");
  expect(child.steps == here.steps, "child.steps == here.steps");
  expect(child.failed_steps == here.failed_steps,
         "child.failed_steps == here.failed_steps");
  for (const BenchRunResult* r : {&here, &child}) {
    const std::string who = r == &here ? "here" : "child";
    if (r->step_ms.size() != 4u || r->latency_ms.size() != 4u ||
        r->cpu_ms.size() != 4u || r->iterations.size() != 4u ||
        r->rounds.size() != 4u) {
      expect(false, who + ": 4 entries per per-step series");
      continue;
    }
    for (size_t i = 0; i < 4; ++i) {
      expect(r->step_ms[i] > 0.0, who + ": step_ms > 0");
      // The cycle is Step and then FinishPendingWork.
      expect(r->latency_ms[i] > 0.0 && r->latency_ms[i] <= r->step_ms[i],
             who + ": 0 < latency_ms <= step_ms");
      expect(r->iterations[i] > 0, who + ": iterations > 0");
      expect(r->rounds[i] >= 1, who + ": rounds >= 1");
    }
  }
  expect(child.peak_rss_mb > 1.0, "child.peak_rss_mb > 1");
  expect(child.peak_rss_mb >= child.start_rss_mb,
         "child.peak_rss_mb >= child.start_rss_mb");
  return bad;
}

TEST(StepBenchmark, ChildRunMatchesInProcessRun) {
  // GNU OpenMP is not fork-safe: a fork after this process's solves started
  // CHOLMOD's OpenMP team deadlocks the child in libgomp. When the whole
  // test binary runs in one process, earlier tests have done such solves,
  // so the comparison runs in a freshly executed copy of this binary (the
  // "threadsafe" death-test style re-executes it with only this test).
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        const std::string bad = CompareChildAndInProcessRuns();
        std::fprintf(stderr, "%s", bad.empty() ? "agree\n" : bad.c_str());
        std::fflush(stderr);
        std::_Exit(bad.empty() ? 0 : 1);
      },
      testing::ExitedWithCode(0),
      "agree");
}

TEST(StepBenchmark, ResultRoundTripIsExact) {
  BenchRunResult r;
  r.steps = 2;
  r.failed_steps = 1;
  r.first_failure = "step 7: no global path\nsecond line";
  r.step_ms = {1.0 / 3.0, 2.5};
  r.latency_ms = {0.25, 1.0 / 7.0};
  r.cpu_ms = {0.1, 1e-9};
  r.solve_ms = {0.2, 2.0};
  r.marginalize_ms = {0.0, 0.3};
  r.iterations = {5, 17};
  r.rejected = {0, 3};
  r.rounds = {1, 2};
  r.peak_rss_mb = 37.125;
  r.start_rss_mb = 12.5;
  BenchRunResult back;
  ASSERT_TRUE(ParseBenchRunResult(SerializeBenchRunResult(r), &back));
  EXPECT_EQ(back.steps, r.steps);
  EXPECT_EQ(back.failed_steps, r.failed_steps);
  EXPECT_EQ(back.first_failure, r.first_failure);
  EXPECT_EQ(back.step_ms, r.step_ms);
  EXPECT_EQ(back.latency_ms, r.latency_ms);
  EXPECT_EQ(back.cpu_ms, r.cpu_ms);
  EXPECT_EQ(back.solve_ms, r.solve_ms);
  EXPECT_EQ(back.marginalize_ms, r.marginalize_ms);
  EXPECT_EQ(back.iterations, r.iterations);
  EXPECT_EQ(back.rejected, r.rejected);
  EXPECT_EQ(back.rounds, r.rounds);
  EXPECT_EQ(back.peak_rss_mb, r.peak_rss_mb);
  EXPECT_EQ(back.start_rss_mb, r.start_rss_mb);
  BenchRunResult bad;
  EXPECT_FALSE(ParseBenchRunResult("2 1 3.0", &bad));
  EXPECT_FALSE(ParseBenchRunResult("1 0 1 1 2\n1 1 1 1 1 1 1\n", &bad));
}

TEST(StepBenchmark, ConfigFollowsRunOptions) {
  BenchSceneOptions so;
  so.frames = 2;
  const BenchScene scene = MakeBenchScene(so);
  BenchRunOptions ro;
  ro.flow = FlowConfig::kDecoupled;
  ro.window = 7;
  ro.horizon = 12;
  const DynoJeppConfig c = BenchConfig(scene, ro);
  EXPECT_EQ(c.flow, FlowConfig::kDecoupled);
  EXPECT_EQ(c.estimator.window_size, 7);
  EXPECT_EQ(c.mpc.horizon, 12);
}

TEST(StepBenchmark, FactorTimingsArePositive) {
  const FactorEvaluationTimes t = TimeFactorEvaluations(1000);
  for (double ns : {t.static_point_analytic_ns,
                    t.static_point_autodiff_ns,
                    t.hybrid_motion_analytic_ns,
                    t.hybrid_motion_autodiff_ns,
                    t.object_smoothing_analytic_ns,
                    t.object_smoothing_autodiff_ns,
                    t.odometry_analytic_ns,
                    t.odometry_autodiff_ns,
                    t.dynamic_obstacle_analytic_ns,
                    t.dynamic_obstacle_autodiff_ns,
                    t.unicycle_motion_analytic_ns,
                    t.unicycle_motion_autodiff_ns}) {
    EXPECT_GT(ns, 0.0);
    EXPECT_LT(ns, 1e8);
  }
}

TEST(StepBenchmark, CpuModelAndMemory) {
  EXPECT_GT(CurrentRssMb(), 0.0);
  EXPECT_GE(PeakRssMb(), CurrentRssMb());
}

}  // namespace
}  // namespace dynojepp
