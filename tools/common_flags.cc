// Flags that several subcommands share (gflags names are global).
#include <gflags/gflags.h>

DEFINE_string(out, "",
              "what to write (required): the campaign folder (simulate), REPORT.json (calibrate)");
DEFINE_string(campaign, "", "campaign folder (campaign.yaml, plan.yaml, RUN/imu.csv, RUN/segments.csv)");
DEFINE_int32(threads, 2, "worker threads: runs (calibrate) or trials (studies) in parallel; results do not depend on it");
