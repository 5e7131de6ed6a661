// Flags shared by the apps that run jobs in shards and child processes
// (dynojepp_experiments, dynojepp_sweep); defined in job_flags.cc.
#ifndef DYNOJEPP_APPS_JOB_FLAGS_H_
#define DYNOJEPP_APPS_JOB_FLAGS_H_

#include "gflags/gflags.h"

DECLARE_string(shard);  // "i/n": run only jobs j with j mod n == i
DECLARE_bool(dry_run);  // list this shard's jobs and exit
DECLARE_string(job);    // internal (child process): run the job with this key
DECLARE_string(
    job_csv);  // internal (child process): where --job writes its row

#endif  // DYNOJEPP_APPS_JOB_FLAGS_H_
