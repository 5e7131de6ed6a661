#include "dynojepp/eval/experiment_table.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

#include "dynojepp/io/csv_table.h"
#include "dynojepp/io/key_value_file.h"
#include "dynojepp/io/text_file.h"

namespace dynojepp {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string Num(double x) {
  if (std::isnan(x)) return "nan";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.9g", x);
  return buf;
}

const char* const kColumns[] = {"group",
                                "experiment",
                                "scenario",
                                "config",
                                "weight",
                                "repetition",
                                "sim_seed",
                                "status",
                                "success",
                                "steps",
                                "me_r_deg",
                                "me_t_m",
                                "ate_m",
                                "min_object_clearance_m",
                                "min_static_clearance_m",
                                "path_length_m",
                                "step_ms_median",
                                "step_ms_p95",
                                "step_ms_max",
                                "wall_seconds"};
constexpr int kNumColumns = sizeof(kColumns) / sizeof(kColumns[0]);

bool SameDeterministic(const ResultRow& a, const ResultRow& b) {
  const auto same = [](double x, double y) {
    return (std::isnan(x) && std::isnan(y)) || x == y;
  };
  return a.experiment == b.experiment && a.sim_seed == b.sim_seed &&
         a.status == b.status && a.success == b.success && a.steps == b.steps &&
         same(a.me_r_deg, b.me_r_deg) && same(a.me_t, b.me_t) &&
         same(a.ate, b.ate) &&
         same(a.min_object_clearance, b.min_object_clearance) &&
         same(a.min_static_clearance, b.min_static_clearance) &&
         same(a.path_length, b.path_length);
}

std::string Fixed(double x, int digits) {
  if (std::isnan(x)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", digits, x);
  return buf;
}

std::string MeanSpreadText(const MeanSpread& m, int digits, int runs) {
  if (m.n == 0) return "n/a";
  std::string s = Fixed(m.mean, digits);
  if (runs > 1) s += " ± " + Fixed(m.spread, digits);
  if (m.n < runs)
    s += " (" + std::to_string(m.n) + "/" + std::to_string(runs) + ")";
  return s;
}

}  // namespace

const std::vector<double>& PaperCooperationWeights() {
  static const std::vector<double> weights = {
      1e-4, 1e-3, 1e-2, 5e-2, 1.5e-1, 2e-1, 2.3e-1, 2.5e-1, 3.6e-1, 5e-1};
  return weights;
}

const std::vector<std::string>& TableIIScenarios() {
  static const std::vector<std::string> names = {"exp01_static_boxes",
                                                 "exp02_static_aisle",
                                                 "exp03_head_on",
                                                 "exp04_crossing",
                                                 "exp05_overtaking",
                                                 "exp06_stopping",
                                                 "exp07_turn_into_aisle",
                                                 "exp08_two_objects",
                                                 "exp09_three_objects",
                                                 "exp10_wait_crossing"};
  return names;
}

int ExperimentNumber(const std::string& scenario) {
  const size_t slash = scenario.find_last_of('/');
  const std::string base =
      slash == std::string::npos ? scenario : scenario.substr(slash + 1);
  if (base.size() < 4 || base.compare(0, 3, "exp") != 0) return 0;
  int n = 0;
  size_t i = 3;
  while (i < base.size() && std::isdigit(static_cast<unsigned char>(base[i]))) {
    n = 10 * n + (base[i] - '0');
    ++i;
  }
  return i > 3 ? n : 0;
}

std::string ExperimentJob::Key() const {
  return group + "/" + scenario + "/" + config + "/w" +
         Num(cooperation_weight) + "/r" + std::to_string(repetition);
}

bool ParseJobKey(const std::string& key,
                 ExperimentJob* job,
                 std::string* error) {
  const size_t first = key.find('/');
  const size_t r = key.rfind('/');
  const size_t w = r == std::string::npos || r == 0 ? std::string::npos
                                                    : key.rfind('/', r - 1);
  const size_t c = w == std::string::npos || w == 0 ? std::string::npos
                                                    : key.rfind('/', w - 1);
  if (first == std::string::npos || c == std::string::npos || c <= first ||
      key.compare(r + 1, 1, "r") != 0 || key.compare(w + 1, 1, "w") != 0) {
    *error = "job key '" + key + "': expected group/scenario/config/wW/rR";
    return false;
  }
  ExperimentJob j;
  j.group = key.substr(0, first);
  j.scenario = key.substr(first + 1, c - first - 1);
  j.config = key.substr(c + 1, w - c - 1);
  const std::string weight = key.substr(w + 2, r - w - 2);
  const std::string rep = key.substr(r + 2);
  char* end = nullptr;
  j.cooperation_weight = std::strtod(weight.c_str(), &end);
  const bool weight_ok = !weight.empty() && *end == '\0';
  const long repetition = std::strtol(rep.c_str(), &end, 10);
  if (!weight_ok || rep.empty() || *end != '\0' || repetition < 0 ||
      repetition > 2147483647 || j.group.empty() || j.scenario.empty() ||
      j.config.empty()) {
    *error = "job key '" + key + "': expected group/scenario/config/wW/rR";
    return false;
  }
  j.repetition = static_cast<int>(repetition);
  *job = j;
  return true;
}

std::vector<ExperimentJob> ExperimentJobs(const ExperimentPlan& plan) {
  std::vector<ExperimentJob> jobs;
  if (plan.table) {
    for (const std::string& scenario : plan.scenarios) {
      for (const std::string& config : plan.configs) {
        for (int r = 0; r < plan.repetitions; ++r) {
          jobs.push_back({"table", scenario, config, 0.0, r});
        }
      }
    }
  }
  if (plan.cooperation) {
    for (int r = 0; r < plan.repetitions; ++r) {
      jobs.push_back({"cooperation",
                      plan.cooperation_scenario,
                      plan.cooperation_baseline,
                      0.0,
                      r});
    }
    for (double w : plan.weights) {
      for (int r = 0; r < plan.repetitions; ++r) {
        jobs.push_back(
            {"cooperation", plan.cooperation_scenario, "cooperative", w, r});
      }
    }
  }
  return jobs;
}

bool ParseShard(const std::string& text,
                int* index,
                int* count,
                std::string* error) {
  const size_t slash = text.find('/');
  char* end = nullptr;
  if (slash == std::string::npos) {
    *error = "shard '" + text + "': expected i/n";
    return false;
  }
  const std::string a = text.substr(0, slash), b = text.substr(slash + 1);
  const long i = std::strtol(a.c_str(), &end, 10);
  const bool a_ok = !a.empty() && *end == '\0';
  const long n = std::strtol(b.c_str(), &end, 10);
  const bool b_ok = !b.empty() && *end == '\0';
  if (!a_ok || !b_ok || n < 1 || i < 0 || i >= n) {
    *error = "shard '" + text + "': expected i/n with 0 <= i < n";
    return false;
  }
  *index = static_cast<int>(i);
  *count = static_cast<int>(n);
  return true;
}

std::vector<ExperimentJob> ShardJobs(const std::vector<ExperimentJob>& jobs,
                                     int index,
                                     int count) {
  std::vector<ExperimentJob> shard;
  for (size_t j = 0; j < jobs.size(); ++j) {
    if (static_cast<int>(j % count) == index) shard.push_back(jobs[j]);
  }
  return shard;
}

ResultRow MakeResultRow(const ExperimentJob& job,
                        const RunSummary& s,
                        double wall_seconds) {
  ResultRow row;
  row.job = job;
  row.experiment = ExperimentNumber(job.scenario);
  row.sim_seed = s.seed;
  row.status = s.status;
  row.success = s.success;
  row.steps = s.steps;
  row.me_r_deg = s.me_r_deg;
  row.me_t = s.me_t;
  row.ate = s.ate;
  row.min_object_clearance = s.min_object_clearance;
  row.min_static_clearance = s.min_static_clearance;
  row.path_length = s.path_length;
  row.step_ms_median = s.step_ms.median;
  row.step_ms_p95 = s.step_ms.p95;
  row.step_ms_max = s.step_ms.max;
  row.wall_seconds = wall_seconds;
  return row;
}

std::string ResultsCsvHeader() {
  std::string h;
  for (int i = 0; i < kNumColumns; ++i) {
    if (i > 0) h += ",";
    h += kColumns[i];
  }
  return h + "\n";
}

std::string ResultRowCsv(const ResultRow& r) {
  std::ostringstream out;
  out << r.job.group << "," << r.experiment << "," << r.job.scenario << ","
      << r.job.config << "," << Num(r.job.cooperation_weight) << ","
      << r.job.repetition << "," << r.sim_seed << "," << r.status << ","
      << (r.success ? 1 : 0) << "," << r.steps << "," << Num(r.me_r_deg) << ","
      << Num(r.me_t) << "," << Num(r.ate) << "," << Num(r.min_object_clearance)
      << "," << Num(r.min_static_clearance) << "," << Num(r.path_length) << ","
      << Num(r.step_ms_median) << "," << Num(r.step_ms_p95) << ","
      << Num(r.step_ms_max) << "," << Num(r.wall_seconds) << "\n";
  return out.str();
}

std::vector<ResultRow> ParseResultsCsv(const std::string& text,
                                       const std::string& path) {
  const CsvTable table(text, path, ResultsCsvHeader(), "results");
  constexpr int64_t kIntMax = 2147483647;
  std::vector<ResultRow> rows;
  for (const CsvRow& f : table.rows()) {
    ResultRow r;
    r.job.group = f.Text(0);
    r.experiment = static_cast<int>(f.Integer(1, -kIntMax, kIntMax));
    r.job.scenario = f.Text(2);
    r.job.config = f.Text(3);
    r.job.cooperation_weight = f.Number(4);
    r.job.repetition = static_cast<int>(f.Integer(5, 0, kIntMax));
    // An unsigned 32-bit seed: a negative one used to wrap around.
    r.sim_seed = static_cast<unsigned>(f.Integer(6, 0, 4294967295));
    r.status = f.Text(7);
    r.success = f.Integer(8, 0, 1) == 1;
    r.steps = static_cast<int>(f.Integer(9, 0, kIntMax));
    r.me_r_deg = f.Number(10);
    r.me_t = f.Number(11);
    r.ate = f.Number(12);
    r.min_object_clearance = f.Number(13);
    r.min_static_clearance = f.Number(14);
    r.path_length = f.Number(15);
    r.step_ms_median = f.Number(16);
    r.step_ms_p95 = f.Number(17);
    r.step_ms_max = f.Number(18);
    r.wall_seconds = f.Number(19);
    if (r.job.group.empty() || r.job.scenario.empty() || r.job.config.empty()) {
      f.FailRow("group, scenario and config must not be empty");
    }
    rows.push_back(r);
  }
  return rows;
}

std::vector<ResultRow> ReadResultsCsv(const std::string& path) {
  return ParseResultsCsv(ReadTextFile(path), path);
}

std::vector<ResultRow> MergeResults(
    const std::vector<std::vector<ResultRow>>& shards) {
  std::map<std::string, ResultRow> by_key;
  for (const auto& shard : shards) {
    for (const ResultRow& row : shard) {
      auto [it, inserted] = by_key.emplace(row.job.Key(), row);
      if (!inserted && !SameDeterministic(it->second, row)) {
        throw ParseError("results for " + row.job.Key() +
                         " disagree between shards (runs must be "
                         "deterministic)");
      }
    }
  }
  std::vector<ResultRow> rows;
  for (auto& [key, row] : by_key) rows.push_back(row);
  return rows;
}

MeanSpread ComputeMeanSpread(const std::vector<double>& values) {
  MeanSpread m;
  double sum = 0.0;
  for (double x : values) {
    if (!std::isfinite(x)) continue;
    sum += x;
    ++m.n;
  }
  if (m.n == 0) return m;
  m.mean = sum / m.n;
  if (m.n > 1) {
    double ss = 0.0;
    for (double x : values) {
      if (std::isfinite(x)) ss += (x - m.mean) * (x - m.mean);
    }
    m.spread = std::sqrt(ss / (m.n - 1));
  }
  return m;
}

std::map<AggregateKey, CellAggregate> AggregateResults(
    const std::vector<ResultRow>& rows) {
  std::map<AggregateKey, std::vector<const ResultRow*>> groups;
  for (const ResultRow& r : rows) {
    groups
        [{r.job.group, r.job.scenario, r.job.config, r.job.cooperation_weight}]
            .push_back(&r);
  }
  std::map<AggregateKey, CellAggregate> out;
  for (const auto& [key, list] : groups) {
    CellAggregate a;
    std::vector<double> me_r, me_t, steps, gap, ms;
    for (const ResultRow* r : list) {
      ++a.runs;
      a.successes += r->success ? 1 : 0;
      if (r->status == "static_collision" || r->status == "object_collision") {
        ++a.failures_collision;
      }
      me_r.push_back(r->me_r_deg);
      me_t.push_back(r->me_t);
      steps.push_back(r->steps);
      gap.push_back(r->min_object_clearance);
      ms.push_back(r->step_ms_median);
    }
    a.me_r_deg = ComputeMeanSpread(me_r);
    a.me_t = ComputeMeanSpread(me_t);
    a.steps = ComputeMeanSpread(steps);
    a.min_object_clearance = ComputeMeanSpread(gap);
    a.step_ms_median = ComputeMeanSpread(ms);
    out[key] = a;
  }
  return out;
}

std::string TableIIMarkdown(const std::vector<ResultRow>& rows,
                            const std::vector<std::string>& configs) {
  // Experiment number -> scenario, from the rows of the table group.
  std::map<int, std::string> scenario_of;
  std::map<int, bool> is_static;
  std::map<AggregateKey, std::vector<const ResultRow*>> runs;
  for (const ResultRow& r : rows) {
    if (r.job.group != "table") continue;
    scenario_of[r.experiment] = r.job.scenario;
    if (r.job.scenario.find("static") != std::string::npos)
      is_static[r.experiment] = true;
    runs[{r.job.group, r.job.scenario, r.job.config, 0.0}].push_back(&r);
  }
  const std::map<AggregateKey, CellAggregate> agg = AggregateResults(rows);
  std::ostringstream out;
  out << "| | config |";
  for (const auto& [n, scenario] : scenario_of) {
    out << " " << n << (is_static.count(n) ? " (S)" : " (D)") << " |";
  }
  out << "\n|---|---|";
  for (size_t i = 0; i < scenario_of.size(); ++i) out << "---|";
  out << "\n";
  const auto cell = [&](int n,
                        const std::string& config) -> const CellAggregate* {
    auto it = agg.find({"table", scenario_of[n], config, 0.0});
    return it == agg.end() ? nullptr : &it->second;
  };
  const char* metrics[] = {"ME_r (deg)", "ME_t (m)", "Success", "Steps"};
  for (int m = 0; m < 4; ++m) {
    for (const std::string& config : configs) {
      out << "| " << metrics[m] << " | " << config << " |";
      for (const auto& [n, scenario] : scenario_of) {
        const CellAggregate* a = cell(n, config);
        std::string text = "-";
        if (a != nullptr) {
          switch (m) {
            case 0:
              text = MeanSpreadText(a->me_r_deg, 2, a->runs);
              break;
            case 1:
              text = MeanSpreadText(a->me_t, 3, a->runs);
              break;
            case 2:
              text =
                  std::to_string(a->successes) + "/" + std::to_string(a->runs);
              break;
            case 3: {
              text = MeanSpreadText(a->steps, a->runs > 1 ? 1 : 0, a->runs);
              bool collided = false, timed_out = false;
              for (const ResultRow* r :
                   runs[{"table", scenario, config, 0.0}]) {
                collided |= r->status == "static_collision" ||
                            r->status == "object_collision";
                timed_out |= r->status == "timeout";
              }
              if (collided) text += " (c)";
              if (timed_out) text += " (t)";
              break;
            }
          }
        }
        out << " " << text << " |";
      }
      out << "\n";
    }
  }
  return out.str();
}

std::string CooperationMarkdown(const std::vector<ResultRow>& rows) {
  std::map<std::pair<std::string, double>, std::vector<const ResultRow*>> by;
  for (const ResultRow& r : rows) {
    if (r.job.group != "cooperation") continue;
    by[{r.job.config, r.job.cooperation_weight}].push_back(&r);
  }
  std::ostringstream out;
  out << "| method | weight | runs | success | steps | min object gap (m) | "
         "ME_t (m) |\n|---|---|---|---|---|---|---|\n";
  std::map<std::string, std::vector<double>> success_steps;
  for (const auto& [key, list] : by) {
    std::vector<double> steps, gap, me_t;
    int successes = 0;
    for (const ResultRow* r : list) {
      steps.push_back(r->steps);
      gap.push_back(r->min_object_clearance);
      me_t.push_back(r->me_t);
      if (r->success) {
        ++successes;
        success_steps[key.first].push_back(r->steps);
      }
    }
    const int n = static_cast<int>(list.size());
    const bool coop = key.first == "cooperative";
    out << "| " << (coop ? "C-DynoJEPP" : "DynoJEPP (" + key.first + ")")
        << " | " << (coop ? Num(key.second) : "-") << " | " << n << " | "
        << successes << "/" << n << " | "
        << MeanSpreadText(ComputeMeanSpread(steps), n > 1 ? 1 : 0, n) << " | "
        << MeanSpreadText(ComputeMeanSpread(gap), 3, n) << " | "
        << MeanSpreadText(ComputeMeanSpread(me_t), 3, n) << " |\n";
  }
  out << "\n";
  for (const auto& [config, steps] : success_steps) {
    const double fastest = *std::min_element(steps.begin(), steps.end());
    out << "* "
        << (config == "cooperative" ? "C-DynoJEPP"
                                    : "DynoJEPP (" + config + ")")
        << ": fastest successful run " << Fixed(fastest, 0) << " steps, mean "
        << Fixed(ComputeMeanSpread(steps).mean, 1) << " over " << steps.size()
        << " successful runs\n";
  }
  return out.str();
}

}  // namespace dynojepp
