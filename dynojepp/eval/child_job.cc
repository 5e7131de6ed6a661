#include "dynojepp/eval/child_job.h"

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <utility>

extern char** environ;

namespace dynojepp {

ChildJob::~ChildJob() { RemoveFile(); }

ChildJob::ChildJob(ChildJob&& other) noexcept { *this = std::move(other); }

ChildJob& ChildJob::operator=(ChildJob&& other) noexcept {
  if (this != &other) {
    RemoveFile();
    state_ = other.state_;
    pid_ = other.pid_;
    status_ = other.status_;
    waitpid_failed_ = other.waitpid_failed_;
    csv_ = std::move(other.csv_);
    start_ = other.start_;
    other.csv_.clear();
    other.state_ = State::kNotStarted;
  }
  return *this;
}

void ChildJob::RemoveFile() {
  if (!csv_.empty()) std::remove(csv_.c_str());
  csv_.clear();
}

ChildJob::State ChildJob::Start(const std::string& executable,
                                const std::vector<std::string>& args,
                                const std::string& key,
                                const std::string& temp_pattern) {
  RemoveFile();
  std::string pattern = temp_pattern;
  const int fd = mkstemp(pattern.data());
  if (fd < 0) return state_ = State::kNoTempFile;
  close(fd);
  csv_ = pattern;
  std::vector<std::string> all = {executable};
  all.insert(all.end(), args.begin(), args.end());
  all.push_back("--job=" + key);
  all.push_back("--job_csv=" + csv_);
  std::vector<char*> argv;
  for (std::string& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  start_ = std::chrono::steady_clock::now();
  if (posix_spawn(&pid_, argv[0], nullptr, nullptr, argv.data(), environ) !=
      0) {
    RemoveFile();
    return state_ = State::kSpawnFailed;
  }
  return state_ = State::kRunning;
}

ChildJob::State ChildJob::Wait(bool block, double timeout_seconds) {
  if (state_ != State::kRunning) return state_;
  pid_t done = waitpid(pid_, &status_, block ? 0 : WNOHANG);
  if (done == 0 && timeout_seconds > 0 && elapsed_seconds() > timeout_seconds) {
    kill(pid_, SIGKILL);
    done = waitpid(pid_, &status_, 0);
    return state_ = State::kKilled;
  }
  if (done == 0) return state_;
  waitpid_failed_ = done != pid_;
  return state_ = State::kExited;
}

bool ChildJob::succeeded() const {
  return state_ == State::kExited && !waitpid_failed_ && WIFEXITED(status_) &&
         WEXITSTATUS(status_) == 0;
}

std::string ChildJob::FailureText() const {
  if (waitpid_failed_) return "waitpid failed";
  if (WIFSIGNALED(status_)) {
    return "killed by signal " + std::to_string(WTERMSIG(status_));
  }
  return "exit status " + std::to_string(WEXITSTATUS(status_));
}

double ChildJob::elapsed_seconds() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() -
                                       start_)
      .count();
}

}  // namespace dynojepp
