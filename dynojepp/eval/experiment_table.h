// The experiment sweep of the paper's Sec. VII and its tables: the job list
// (ten experiments x configurations x repetitions, and C-DynoJEPP vs
// DynoJEPP on the reactive experiment over the cooperation weights),
// sharding for cluster schedulers, result rows as CSV (written per shard,
// merged), aggregation over repetitions (mean and sample standard
// deviation) and markdown tables laid out like Table II.
#ifndef DYNOJEPP_EVAL_EXPERIMENT_TABLE_H_
#define DYNOJEPP_EVAL_EXPERIMENT_TABLE_H_

#include <map>
#include <string>
#include <tuple>
#include <vector>

#include "dynojepp/eval/run_summary.h"

namespace dynojepp {

// The paper's ten cooperation weights (Sec. VII-C).
const std::vector<double>& PaperCooperationWeights();
// exp01 ... exp10 as in data/scenarios/.
const std::vector<std::string>& TableIIScenarios();
// The experiment number of a scenario name "expNN_..." (0 if none).
int ExperimentNumber(const std::string& scenario);

struct ExperimentJob {
  std::string group;  // "table" (Table II) or "cooperation"
  std::string scenario;
  std::string config;
  double cooperation_weight = 0.0;
  int repetition = 0;
  // A stable key, e.g. "table/exp03_head_on/directed/w0/r0".
  std::string Key() const;
};

// Inverse of ExperimentJob::Key() (the scenario may contain '/'); false
// with *error for a malformed key.
bool ParseJobKey(const std::string& key,
                 ExperimentJob* job,
                 std::string* error);

struct ExperimentPlan {
  int repetitions = 1;
  bool table = true;
  bool cooperation = true;
  std::vector<std::string> scenarios = TableIIScenarios();
  std::vector<std::string> configs = {"undirected", "directed", "decoupled"};
  std::string cooperation_scenario = "exp03_reactive";
  std::string cooperation_baseline = "directed";  // DynoJEPP
  std::vector<double> weights = PaperCooperationWeights();
};

// In a fixed order: the table jobs (scenario, config, repetition), then the
// baseline and cooperative jobs of the cooperation comparison.
std::vector<ExperimentJob> ExperimentJobs(const ExperimentPlan& plan);

// Parses "i/n" (0 <= i < n); false with *error otherwise.
bool ParseShard(const std::string& text,
                int* index,
                int* count,
                std::string* error);
// Job j belongs to shard j mod count: the shards partition the list.
std::vector<ExperimentJob> ShardJobs(const std::vector<ExperimentJob>& jobs,
                                     int index,
                                     int count);

struct ResultRow {
  ExperimentJob job;
  int experiment = 0;
  unsigned sim_seed = 0;
  std::string status;
  bool success = false;
  int steps = 0;
  double me_r_deg = 0.0;  // NaN: no object motion estimate (n/a)
  double me_t = 0.0;
  double ate = 0.0;
  double min_object_clearance = 0.0;
  double min_static_clearance = 0.0;
  double path_length = 0.0;
  double step_ms_median = 0.0;
  double step_ms_p95 = 0.0;
  double step_ms_max = 0.0;
  double wall_seconds = 0.0;  // not deterministic; not aggregated
};

ResultRow MakeResultRow(const ExperimentJob& job,
                        const RunSummary& summary,
                        double wall_seconds);

std::string ResultsCsvHeader();                  // with a trailing newline
std::string ResultRowCsv(const ResultRow& row);  // one line, with newline
// Parses a results CSV (the header line first). Throws ParseError naming
// path, line and column on a wrong header, field count or number.
std::vector<ResultRow> ParseResultsCsv(const std::string& text,
                                       const std::string& path);
std::vector<ResultRow> ReadResultsCsv(const std::string& path);
// Concatenates shard results in job-key order. Rows with the same key must
// agree on every deterministic field (else ParseError naming the key), and
// are kept once.
std::vector<ResultRow> MergeResults(
    const std::vector<std::vector<ResultRow>>& shards);

// Mean and sample standard deviation (0 for a single value) of the finite
// values; n counts them.
struct MeanSpread {
  double mean = 0.0;
  double spread = 0.0;
  int n = 0;
};
MeanSpread ComputeMeanSpread(const std::vector<double>& values);

struct CellAggregate {
  int runs = 0;
  int successes = 0;
  MeanSpread me_r_deg;
  MeanSpread me_t;
  MeanSpread steps;
  MeanSpread min_object_clearance;
  MeanSpread step_ms_median;
  int failures_collision = 0;  // static or object collisions
};
// Key: (group, scenario, config, weight).
using AggregateKey = std::tuple<std::string, std::string, std::string, double>;
std::map<AggregateKey, CellAggregate> AggregateResults(
    const std::vector<ResultRow>& rows);

// Table II: rows ME_r, ME_t, Success, Steps per configuration, columns the
// experiments 1-10 ("mean ± sd" over repetitions; Success "k/n"; a Steps
// cell with runs that did not reach the goal is marked "(c)" if one
// collided, "(t)" if one timed out: the paper's red numbers).
std::string TableIIMarkdown(const std::vector<ResultRow>& rows,
                            const std::vector<std::string>& configs);
// C-DynoJEPP vs DynoJEPP on the reactive experiment: one row per weight
// and the baseline, and the fastest/mean steps of each method.
std::string CooperationMarkdown(const std::vector<ResultRow>& rows);

}  // namespace dynojepp

#endif  // DYNOJEPP_EVAL_EXPERIMENT_TABLE_H_
