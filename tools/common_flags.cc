// Flags that several subcommands share (gflags names are global).
#include <gflags/gflags.h>

DEFINE_string(out, "",
              "what to write (required): the campaign folder (simulate), REPORT.json (calibrate)");
DEFINE_string(campaign, "", "campaign folder (campaign.yaml, plan.yaml, RUN/imu.csv, RUN/segments.csv)");
