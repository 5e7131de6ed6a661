// One job in a child process, as the experiment runner (--isolate) and the
// randomised sweep run them: `<executable> <args...> --job=<key>
// --job_csv=<temporary file>`; the child runs the job in-process and writes
// its result row to the file, the parent waits (optionally with a
// wall-time limit), then reads the file. The temporary file is removed when
// the ChildJob is destroyed.
#ifndef DYNOJEPP_EVAL_CHILD_JOB_H_
#define DYNOJEPP_EVAL_CHILD_JOB_H_

#include <sys/types.h>

#include <chrono>
#include <string>
#include <vector>

namespace dynojepp {

class ChildJob {
 public:
  enum class State {
    kNotStarted,
    kNoTempFile,  // mkstemp failed
    kSpawnFailed,
    kRunning,
    kExited,  // see succeeded() and status()
    kKilled,  // over the wall-time limit (SIGKILL)
  };

  ChildJob() = default;
  ~ChildJob();
  ChildJob(ChildJob&& other) noexcept;
  ChildJob& operator=(ChildJob&& other) noexcept;
  ChildJob(const ChildJob&) = delete;
  ChildJob& operator=(const ChildJob&) = delete;

  // Creates the temporary file from `temp_pattern` (mkstemp, ends in
  // XXXXXX) and spawns the child. State afterwards: kRunning, kNoTempFile
  // or kSpawnFailed.
  State Start(const std::string& executable,
              const std::vector<std::string>& args,
              const std::string& key,
              const std::string& temp_pattern);

  // Waits for a running child: blocking, or (block false) only checks.
  // A child running longer than timeout_seconds (> 0) is killed. Returns
  // the state (kRunning while it is still running).
  State Wait(bool block, double timeout_seconds = 0.0);

  State state() const { return state_; }
  // kExited with exit status 0.
  bool succeeded() const;
  // The raw waitpid status.
  int status() const { return status_; }
  // Why a finished child did not succeed: "waitpid failed", "killed by
  // signal N" or "exit status N".
  std::string FailureText() const;
  // Where the child writes its row.
  const std::string& csv_path() const { return csv_; }
  double elapsed_seconds() const;

 private:
  void RemoveFile();

  State state_ = State::kNotStarted;
  pid_t pid_ = 0;
  int status_ = 0;
  bool waitpid_failed_ = false;
  std::string csv_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace dynojepp

#endif  // DYNOJEPP_EVAL_CHILD_JOB_H_
