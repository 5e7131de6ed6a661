#include "job_flags.h"

DEFINE_string(shard, "0/1", "i/n: run only jobs j with j mod n == i");
DEFINE_bool(dry_run, false, "list this shard's jobs and exit");
DEFINE_string(job, "", "internal (child process): run the job with this key");
DEFINE_string(job_csv,
              "",
              "internal (child process): where --job writes its row");
