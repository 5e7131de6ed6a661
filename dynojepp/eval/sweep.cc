#include "dynojepp/eval/sweep.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <thread>

#include "dynojepp/eval/child_job.h"
#include "dynojepp/eval/run_record.h"
#include "dynojepp/io/csv_table.h"
#include "dynojepp/io/key_value_file.h"
#include "dynojepp/io/text_file.h"
#include "dynojepp/map/map_io.h"
#include "dynojepp/sim/run_controllers.h"

namespace dynojepp {
namespace {

std::string Clean(std::string s) {
  for (char& c : s) {
    if (c == ',' || c == '\n' || c == '\r' || c == '|') c = ';';
  }
  return s.empty() ? "-" : s;
}

std::string Num(double v) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.17g", v);
  return buffer;
}

struct LoadedMap {
  OccupancyGrid grid;
  std::unique_ptr<Esdf> esdf;
};

// Maps by path, loaded once per process.
const LoadedMap* GetMap(const std::string& path, std::string* error) {
  static std::map<std::string, std::unique_ptr<LoadedMap>> cache;
  auto it = cache.find(path);
  if (it != cache.end()) return it->second.get();
  auto m = std::make_unique<LoadedMap>();
  try {
    m->grid = LoadOccupancyGrid(path);
  } catch (const ParseError& e) {
    *error = e.what();
    return nullptr;
  }
  m->esdf = std::make_unique<Esdf>(m->grid);
  return (cache[path] = std::move(m)).get();
}

int OutcomeRank(SweepOutcome o) {
  switch (o) {
    case SweepOutcome::kCrash:
      return 0;
    case SweepOutcome::kCollision:
      return 1;
    case SweepOutcome::kKilled:
      return 2;
    case SweepOutcome::kTimeout:
      return 3;
    case SweepOutcome::kSuccess:
      return 4;
    case SweepOutcome::kNoScenario:
      return 5;
  }
  return 6;
}

double Clearance(const SweepRow& r) {
  return std::min(r.min_object_clearance, r.min_static_clearance);
}

SweepRow FailedRow(const SweepJob& job,
                   SweepOutcome outcome,
                   const std::string& detail,
                   double seconds) {
  SweepRow row;
  row.job = job;
  row.outcome = outcome;
  row.detail = Clean(detail);
  row.object_kinds = "-";
  row.min_object_clearance = std::numeric_limits<double>::quiet_NaN();
  row.min_static_clearance = std::numeric_limits<double>::quiet_NaN();
  row.wall_seconds = seconds;
  return row;
}

// Fills the scenario's fields of a row whose child left none (killed or
// crashed): generated here, it is the same scenario (map, seed).
void DescribeScenario(const SweepJob& job,
                      const SweepOptions& options,
                      SweepRow* row) {
  std::string error;
  const LoadedMap* map = GetMap(job.map_path, &error);
  RandomScenario rs;
  if (map == nullptr || !GenerateRandomScenario(map->grid,
                                                *map->esdf,
                                                job.map_path,
                                                job.seed,
                                                options.base,
                                                options.generator,
                                                &rs,
                                                &error)) {
    return;
  }
  row->max_steps = rs.scenario.config.max_steps;
  row->num_objects = static_cast<int>(rs.scenario.config.objects.size());
  row->global_path_length = rs.global_path_length;
  row->object_kinds.clear();
  for (RandomObjectKind k : rs.object_kinds) {
    row->object_kinds +=
        (row->object_kinds.empty() ? "" : "+") + RandomObjectKindName(k);
  }
  if (row->object_kinds.empty()) row->object_kinds = "-";
}

std::string Percent(int k, int n) {
  if (n == 0) return "-";
  const Interval ci = WilsonInterval(k, n);
  char buffer[96];
  std::snprintf(buffer,
                sizeof(buffer),
                "%d (%.1f%% [%.1f, %.1f])",
                k,
                100.0 * k / n,
                100.0 * ci.lo,
                100.0 * ci.hi);
  return buffer;
}

}  // namespace

std::string SweepJob::Key() const {
  return config + "|" + std::to_string(seed) + "|" + map_path;
}

bool ParseSweepJobKey(const std::string& key,
                      SweepJob* job,
                      std::string* error) {
  const size_t a = key.find('|');
  const size_t b = a == std::string::npos ? a : key.find('|', a + 1);
  if (b == std::string::npos) {
    *error = "sweep job key '" + key + "': expected config|seed|map";
    return false;
  }
  const std::string seed = key.substr(a + 1, b - a - 1);
  char* end = nullptr;
  const unsigned long s = std::strtoul(seed.c_str(), &end, 10);
  if (seed.empty() || *end != '\0' || s > 0xffffffffUL || a == 0 ||
      b + 1 >= key.size()) {
    *error = "sweep job key '" + key + "': expected config|seed|map";
    return false;
  }
  job->config = key.substr(0, a);
  job->seed = static_cast<std::uint32_t>(s);
  job->map_path = key.substr(b + 1);
  return true;
}

std::vector<SweepJob> SweepJobs(const std::vector<std::string>& maps,
                                int runs,
                                std::uint32_t first_seed,
                                const std::vector<std::string>& configs) {
  std::vector<SweepJob> jobs;
  if (maps.empty()) return jobs;
  for (int r = 0; r < runs; ++r) {
    for (const std::string& config : configs) {
      SweepJob j;
      j.config = config;
      j.seed = first_seed + static_cast<std::uint32_t>(r);
      j.map_path = maps[r % maps.size()];
      jobs.push_back(j);
    }
  }
  return jobs;
}

std::vector<SweepJob> ShardSweepJobs(const std::vector<SweepJob>& jobs,
                                     int index,
                                     int count) {
  std::vector<SweepJob> out;
  for (size_t j = 0; j < jobs.size(); ++j) {
    if (count > 0 && static_cast<int>(j % count) == index)
      out.push_back(jobs[j]);
  }
  return out;
}

std::string SweepOutcomeName(SweepOutcome outcome) {
  switch (outcome) {
    case SweepOutcome::kSuccess:
      return "success";
    case SweepOutcome::kCollision:
      return "collision";
    case SweepOutcome::kTimeout:
      return "timeout";
    case SweepOutcome::kKilled:
      return "killed";
    case SweepOutcome::kCrash:
      return "crash";
    case SweepOutcome::kNoScenario:
      return "no_scenario";
  }
  return "unknown";
}

bool ParseSweepOutcome(const std::string& name, SweepOutcome* outcome) {
  for (SweepOutcome o : {SweepOutcome::kSuccess,
                         SweepOutcome::kCollision,
                         SweepOutcome::kTimeout,
                         SweepOutcome::kKilled,
                         SweepOutcome::kCrash,
                         SweepOutcome::kNoScenario}) {
    if (SweepOutcomeName(o) == name) {
      *outcome = o;
      return true;
    }
  }
  return false;
}

std::string SweepCsvHeader() {
  return "config,seed,map,outcome,detail,steps,max_steps,num_objects,"
         "object_kinds,global_path_length,path_length,min_object_clearance,"
         "min_static_clearance,final_ego_speed,brake_steps,invalid_commands,"
         "wall_seconds\n";
}

std::string SweepRowCsv(const SweepRow& r) {
  std::ostringstream o;
  o << r.job.config << "," << r.job.seed << "," << r.job.map_path << ","
    << SweepOutcomeName(r.outcome) << "," << Clean(r.detail) << "," << r.steps
    << "," << r.max_steps << "," << r.num_objects << ","
    << Clean(r.object_kinds) << "," << Num(r.global_path_length) << ","
    << Num(r.path_length) << "," << Num(r.min_object_clearance) << ","
    << Num(r.min_static_clearance) << "," << Num(r.final_ego_speed) << ","
    << r.brake_steps << "," << r.invalid_commands << "," << Num(r.wall_seconds)
    << "\n";
  return o.str();
}

std::vector<SweepRow> ParseSweepCsv(const std::string& text,
                                    const std::string& path) {
  const CsvTable table(text, path, SweepCsvHeader(), "sweep");
  constexpr int64_t kIntMax = 2147483647;
  std::vector<SweepRow> rows;
  for (const CsvRow& f : table.rows()) {
    const auto integer = [&f](int c) {
      return static_cast<int>(f.Integer(c, 0, kIntMax));  // counts
    };
    SweepRow r;
    r.job.config = f.Text(0);
    // An unsigned 32-bit seed ("-1" used to wrap around).
    r.job.seed = static_cast<std::uint32_t>(f.Integer(1, 0, 4294967295));
    r.job.map_path = f.Text(2);
    if (!ParseSweepOutcome(f.Text(3), &r.outcome)) {
      f.Fail(3, "unknown outcome '" + f.Text(3) + "'");
    }
    r.detail = f.Text(4);
    r.steps = integer(5);
    r.max_steps = integer(6);
    r.num_objects = integer(7);
    r.object_kinds = f.Text(8);
    r.global_path_length = f.Number(9);
    r.path_length = f.Number(10);
    r.min_object_clearance = f.Number(11);
    r.min_static_clearance = f.Number(12);
    r.final_ego_speed = f.Number(13);
    r.brake_steps = integer(14);
    r.invalid_commands = integer(15);
    r.wall_seconds = f.Number(16);
    rows.push_back(r);
  }
  return rows;
}

std::vector<SweepRow> ReadSweepCsv(const std::string& path) {
  return ParseSweepCsv(ReadTextFile(path), path);
}

bool SweepScenario(const SweepJob& job,
                   const SweepOptions& options,
                   RandomScenario* scenario,
                   std::string* error) {
  const LoadedMap* map = GetMap(job.map_path, error);
  if (map == nullptr) return false;
  return GenerateRandomScenario(map->grid,
                                *map->esdf,
                                job.map_path,
                                job.seed,
                                options.base,
                                options.generator,
                                scenario,
                                error);
}

SweepRow RunSweepJob(const SweepJob& job, const SweepOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  const auto seconds = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
        .count();
  };
  try {
    std::string error;
    const LoadedMap* map = GetMap(job.map_path, &error);
    if (map == nullptr) {
      return FailedRow(job, SweepOutcome::kCrash, error, seconds());
    }
    RandomScenario rs;
    if (!GenerateRandomScenario(map->grid,
                                *map->esdf,
                                job.map_path,
                                job.seed,
                                options.base,
                                options.generator,
                                &rs,
                                &error)) {
      return FailedRow(job, SweepOutcome::kNoScenario, error, seconds());
    }
    sim::Simulator simulator(rs.scenario.config, map->grid);
    std::unique_ptr<sim::ReportingController> controller =
        sim::MakeController(job.config, &simulator, rs.scenario, 0.1, &error);
    if (!controller) {
      return FailedRow(job, SweepOutcome::kCrash, error, seconds());
    }
    SweepRow row;
    row.job = job;
    RecordOptions record_options;
    record_options.on_step = [&row](const RunRecord&,
                                    const sim::StepTelemetry& t) {
      if (t.status != "ok") ++row.brake_steps;
    };
    const RunRecord record =
        RecordEpisode(&simulator, controller.get(), record_options);
    const sim::EpisodeSummary& e = record.episode;
    switch (e.status) {
      case sim::EpisodeStatus::kReachedGoal:
        row.outcome = SweepOutcome::kSuccess;
        break;
      case sim::EpisodeStatus::kStaticCollision:
      case sim::EpisodeStatus::kObjectCollision:
        row.outcome = SweepOutcome::kCollision;
        break;
      case sim::EpisodeStatus::kTimeout:
        row.outcome = SweepOutcome::kTimeout;
        break;
      case sim::EpisodeStatus::kRunning:
        row.outcome = SweepOutcome::kCrash;
        break;
    }
    row.detail = sim::ToString(e.status);
    row.steps = e.steps;
    row.max_steps = rs.scenario.config.max_steps;
    row.num_objects = static_cast<int>(rs.scenario.config.objects.size());
    row.object_kinds.clear();
    for (RandomObjectKind k : rs.object_kinds) {
      row.object_kinds +=
          (row.object_kinds.empty() ? "" : "+") + RandomObjectKindName(k);
    }
    if (row.object_kinds.empty()) row.object_kinds = "-";
    row.global_path_length = rs.global_path_length;
    row.path_length = e.path_length;
    row.min_object_clearance = e.min_object_clearance;
    row.min_static_clearance = e.min_static_clearance;
    row.invalid_commands = e.invalid_commands;
    if (!record.ground_truth.empty()) {
      row.final_ego_speed = std::abs(record.ground_truth.back().ego_twist.v);
    }
    row.wall_seconds = seconds();
    return row;
  } catch (const std::exception& e) {
    return FailedRow(job,
                     SweepOutcome::kCrash,
                     std::string("exception: ") + e.what(),
                     seconds());
  }
}

bool RunSweepIsolated(const std::vector<SweepJob>& jobs,
                      const SweepOptions& options,
                      const std::string& csv_path,
                      std::vector<SweepRow>* rows,
                      std::string* error) {
  std::ofstream csv;
  if (!csv_path.empty()) {
    csv.open(csv_path);
    if (!csv) {
      *error = csv_path + ": cannot open for writing";
      return false;
    }
    csv << SweepCsvHeader() << std::flush;
  }
  struct Child {
    size_t index = 0;
    ChildJob job;
  };
  std::vector<std::optional<SweepRow>> results(jobs.size());
  std::vector<Child> running;
  size_t next = 0;
  int finished = 0;
  const int parallel = std::max(1, options.parallel);
  const auto finish = [&](size_t index, SweepRow row) {
    if (csv.is_open()) csv << SweepRowCsv(row) << std::flush;
    results[index] = row;
    ++finished;
    if (options.on_result) {
      options.on_result(finished, static_cast<int>(jobs.size()), row);
    }
  };
  while (next < jobs.size() || !running.empty()) {
    while (next < jobs.size() && static_cast<int>(running.size()) < parallel) {
      Child c;
      c.index = next++;
      switch (c.job.Start(options.executable,
                          options.args,
                          jobs[c.index].Key(),
                          "/tmp/dynojepp_sweep_XXXXXX")) {
        case ChildJob::State::kNoTempFile:
          finish(c.index,
                 FailedRow(jobs[c.index],
                           SweepOutcome::kCrash,
                           "cannot create a temporary file",
                           0.0));
          continue;
        case ChildJob::State::kSpawnFailed:
          finish(c.index,
                 FailedRow(jobs[c.index],
                           SweepOutcome::kCrash,
                           "cannot start " + options.executable,
                           0.0));
          continue;
        default:
          break;
      }
      running.push_back(std::move(c));
    }
    bool progressed = false;
    for (size_t i = 0; i < running.size();) {
      Child& c = running[i];
      const ChildJob::State state =
          c.job.Wait(/*block=*/false, options.timeout_seconds);
      if (state == ChildJob::State::kRunning) {
        ++i;
        continue;
      }
      const double elapsed = c.job.elapsed_seconds();
      SweepRow row;
      if (state == ChildJob::State::kKilled) {
        char buffer[96];
        std::snprintf(buffer,
                      sizeof(buffer),
                      "wall-time limit %.0f s",
                      options.timeout_seconds);
        row = FailedRow(jobs[c.index], SweepOutcome::kKilled, buffer, elapsed);
      } else if (!c.job.succeeded()) {
        row = FailedRow(
            jobs[c.index], SweepOutcome::kCrash, c.job.FailureText(), elapsed);
      } else {
        try {
          const std::vector<SweepRow> r = ReadSweepCsv(c.job.csv_path());
          if (r.size() != 1 || r[0].job.Key() != jobs[c.index].Key()) {
            row = FailedRow(jobs[c.index],
                            SweepOutcome::kCrash,
                            "the child wrote no row for the job",
                            elapsed);
          } else {
            row = r[0];
          }
        } catch (const ParseError& e) {
          row =
              FailedRow(jobs[c.index], SweepOutcome::kCrash, e.what(), elapsed);
        }
      }
      if (row.outcome == SweepOutcome::kKilled ||
          row.outcome == SweepOutcome::kCrash) {
        DescribeScenario(jobs[c.index], options, &row);
      }
      const size_t index = c.index;
      running.erase(running.begin() + static_cast<long>(i));
      finish(index, row);
      progressed = true;
    }
    if (!progressed && !running.empty()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  for (const std::optional<SweepRow>& r : results) rows->push_back(*r);
  return true;
}

Interval WilsonInterval(int k, int n, double z) {
  Interval out;
  if (n <= 0) return out;
  const double p = static_cast<double>(k) / n;
  const double z2 = z * z;
  const double denom = 1.0 + z2 / n;
  const double centre = (p + z2 / (2.0 * n)) / denom;
  const double half =
      z * std::sqrt(p * (1.0 - p) / n + z2 / (4.0 * n * n)) / denom;
  out.lo = std::max(0.0, centre - half);
  out.hi = std::min(1.0, centre + half);
  return out;
}

std::vector<SweepConfigStats> SummarizeSweep(
    const std::vector<SweepRow>& rows,
    const std::vector<std::string>& configs) {
  std::vector<SweepConfigStats> out;
  for (const std::string& config : configs) {
    SweepConfigStats s;
    s.config = config;
    double wall = 0.0, steps = 0.0;
    for (const SweepRow& r : rows) {
      if (r.job.config != config) continue;
      switch (r.outcome) {
        case SweepOutcome::kSuccess:
          ++s.success;
          break;
        case SweepOutcome::kCollision:
          ++s.collision;
          break;
        case SweepOutcome::kTimeout:
          ++s.timeout;
          break;
        case SweepOutcome::kKilled:
          ++s.killed;
          break;
        case SweepOutcome::kCrash:
          ++s.crash;
          break;
        case SweepOutcome::kNoScenario:
          ++s.no_scenario;
          continue;
      }
      ++s.runs;
      wall += r.wall_seconds;
      steps += r.steps;
    }
    if (s.runs > 0) {
      s.mean_wall_seconds = wall / s.runs;
      s.mean_steps = steps / s.runs;
    }
    out.push_back(s);
  }
  return out;
}

std::vector<SweepRow> WorstSweepRows(const std::vector<SweepRow>& rows, int n) {
  std::vector<SweepRow> sorted;
  for (const SweepRow& r : rows) {
    if (r.outcome != SweepOutcome::kNoScenario) sorted.push_back(r);
  }
  std::stable_sort(
      sorted.begin(), sorted.end(), [](const SweepRow& a, const SweepRow& b) {
        const int ra = OutcomeRank(a.outcome), rb = OutcomeRank(b.outcome);
        if (ra != rb) return ra < rb;
        const double ca = Clearance(a), cb = Clearance(b);
        if (std::isnan(ca) != std::isnan(cb)) return std::isnan(ca);
        return ca < cb;
      });
  if (n >= 0 && static_cast<int>(sorted.size()) > n) sorted.resize(n);
  return sorted;
}

std::string ReproduceCommand(const SweepJob& job, const std::string& program) {
  return program + " --replay --config=" + job.config +
         " --seed=" + std::to_string(job.seed) + " --map=" + job.map_path;
}

std::string SweepMarkdown(const std::vector<SweepRow>& rows,
                          const std::vector<std::string>& configs,
                          const std::string& program,
                          int worst) {
  std::ostringstream o;
  o << "| config | runs | success | collision | timeout | killed | crash | "
       "mean steps | s/run |\n";
  o << "|---|---|---|---|---|---|---|---|---|\n";
  for (const SweepConfigStats& s : SummarizeSweep(rows, configs)) {
    char tail[64];
    std::snprintf(
        tail, sizeof(tail), "%.1f | %.1f", s.mean_steps, s.mean_wall_seconds);
    o << "| " << s.config << " | " << s.runs << " | "
      << Percent(s.success, s.runs) << " | " << Percent(s.collision, s.runs)
      << " | " << Percent(s.timeout, s.runs) << " | "
      << Percent(s.killed, s.runs) << " | " << Percent(s.crash, s.runs) << " | "
      << tail << " |\n";
  }
  o << "\nRates with 95 % Wilson score intervals (in %). ";
  int no_scenario = 0;
  for (const SweepRow& r : rows) {
    if (r.outcome == SweepOutcome::kNoScenario) ++no_scenario;
  }
  o << no_scenario << " job(s) had no scenario (not counted).\n";
  const std::vector<SweepRow> w = WorstSweepRows(rows, worst);
  if (!w.empty()) {
    o << "\n### Worst runs\n\n";
    o << "| config | seed | map | outcome | detail | steps | objects | min "
         "gap (m) | final v (m/s) | re-run |\n";
    o << "|---|---|---|---|---|---|---|---|---|---|\n";
    for (const SweepRow& r : w) {
      char gap[64];
      std::snprintf(
          gap, sizeof(gap), "%.3f | %.2f", Clearance(r), r.final_ego_speed);
      // The map's folder and file ("nav2/warehouse.yaml").
      const std::string& path = r.job.map_path;
      const size_t file = path.find_last_of('/');
      const size_t dir = file == std::string::npos || file == 0
                             ? std::string::npos
                             : path.find_last_of('/', file - 1);
      const std::string map =
          dir == std::string::npos ? path : path.substr(dir + 1);
      o << "| " << r.job.config << " | " << r.job.seed << " | " << map << " | "
        << SweepOutcomeName(r.outcome) << " | " << Clean(r.detail) << " | "
        << r.steps << "/" << r.max_steps << " | " << Clean(r.object_kinds)
        << " | " << gap << " | `" << ReproduceCommand(r.job, program)
        << "` |\n";
    }
  }
  return o.str();
}

}  // namespace dynojepp
