// Bit-for-bit reproducibility of closed-loop runs (issue #6): a run must
// depend only on (scenario, config, weight, repetition), never on where the
// heap puts its blocks. Each test runs the same short job twice in one
// process with the heap perturbed in between (a random number of kept blocks
// of random sizes, with holes), so that every block and factor of the second
// run lives at another address and every pointer-keyed hash container
// iterates in another order, and asserts that every per-step output (ego
// estimate, object estimates, command, plan, predictions, iterations) is
// bitwise equal.
#include <cstdint>
#include <cstring>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "dynojepp/eval/run_scenario.h"
#include "gtest/gtest.h"
#include "short_scenario.h"

namespace dynojepp {
namespace {

// Every double a step produced, in a fixed order, as raw bits.
struct StepFingerprint {
  std::vector<uint64_t> bits;
  std::string status;
  int iterations = 0;

  void Add(double x) {
    uint64_t b;
    std::memcpy(&b, &x, sizeof(b));
    bits.push_back(b);
  }
  void Add(const SE3d& T) {
    for (int i = 0; i < 3; ++i) Add(T.translation()[i]);
    const Eigen::Quaterniond& q = T.rotation();
    Add(q.x());
    Add(q.y());
    Add(q.z());
    Add(q.w());
  }
};

std::vector<StepFingerprint> Run(const RunSpec& base, RunOutput* out) {
  std::vector<StepFingerprint> steps;
  RunSpec spec = base;
  spec.record.on_step = [&](const RunRecord& record,
                            const sim::StepTelemetry& t) {
    StepFingerprint f;
    f.status = t.status;
    f.iterations = t.iterations;
    if (t.T_world_body) f.Add(*t.T_world_body);
    for (const auto& [id, L] : t.object_poses) {
      f.Add(static_cast<double>(id));
      f.Add(L);
    }
    for (const Eigen::Vector3d& x : t.ego_plan) {
      for (int i = 0; i < 3; ++i) f.Add(x[i]);
    }
    for (const auto& [id, centres] : t.predictions) {
      f.Add(static_cast<double>(id));
      for (const Eigen::Vector2d& c : centres) {
        f.Add(c.x());
        f.Add(c.y());
      }
    }
    const sim::EgoCommand& u = record.steps.back().command;
    f.Add(u.linear);
    f.Add(u.angular);
    steps.push_back(std::move(f));
  };
  std::string error;
  EXPECT_TRUE(RunScenario(spec, out, &error)) << error;
  return steps;
}

// Allocates (and keeps until the test ends) a random number of blocks of
// random sizes, freeing every third one to leave holes of assorted sizes.
std::vector<std::unique_ptr<char[]>> PerturbHeap(uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> count(500, 1500);
  std::uniform_int_distribution<int> size(8, 600);
  std::vector<std::unique_ptr<char[]>> kept;
  const int n = count(rng);
  for (int i = 0; i < n; ++i) {
    kept.emplace_back(new char[size(rng)]);
    kept.back()[0] = static_cast<char>(i);
  }
  for (size_t i = 0; i < kept.size(); i += 3) kept[i].reset();
  return kept;
}

void ExpectBitwiseEqualRuns(const std::string& config, double weight) {
  RunSpec spec;
  // The cart is first seen at about k = 30; from then on the cooperative
  // config adds planning -> prediction factors.
  spec.scenario = ShortScenario("exp03_reactive", 70, "exp03_reactive_short");
  spec.config = config;
  spec.cooperation_weight = weight;
  RunOutput a, b;
  const std::vector<StepFingerprint> first = Run(spec, &a);
  const auto kept = PerturbHeap(7);
  const std::vector<StepFingerprint> second = Run(spec, &b);
  ASSERT_EQ(first.size(), 70u);
  ASSERT_EQ(first.size(), second.size());
  // The cart is estimated and predicted during the run (else the
  // cooperative factors would never have been built).
  ASSERT_FALSE(a.record.last.predictions.empty());
  for (size_t k = 0; k < first.size(); ++k) {
    const std::vector<uint64_t>& x = first[k].bits;
    const std::vector<uint64_t>& y = second[k].bits;
    ASSERT_EQ(x.size(), y.size()) << config << ": step " << k;
    size_t i = 0;
    while (i < x.size() && x[i] == y[i]) ++i;
    ASSERT_EQ(i, x.size()) << config << ": step " << k << " is the first "
                           << "that differs (value " << i << " of " << x.size()
                           << ")";
    ASSERT_EQ(first[k].iterations, second[k].iterations) << "step " << k;
    ASSERT_EQ(first[k].status, second[k].status) << "step " << k;
  }
  EXPECT_EQ(a.summary.ate, b.summary.ate);
  EXPECT_EQ(a.summary.me_t, b.summary.me_t);
}

TEST(Reproducibility, CooperativeRunIsBitwiseIndependentOfTheHeap) {
  ExpectBitwiseEqualRuns("cooperative", 0.01);
}

TEST(Reproducibility, DirectedRunIsBitwiseIndependentOfTheHeap) {
  ExpectBitwiseEqualRuns("directed", 0.0);
}

TEST(Reproducibility, DecoupledRunIsBitwiseIndependentOfTheHeap) {
  ExpectBitwiseEqualRuns("decoupled", 0.0);
}

TEST(Reproducibility, UndirectedRunIsBitwiseIndependentOfTheHeap) {
  ExpectBitwiseEqualRuns("undirected", 0.0);
}

}  // namespace
}  // namespace dynojepp
