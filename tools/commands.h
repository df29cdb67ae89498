// The subcommands of the simucal command line. Each lives in its own file
// with its flags at the top; tools/ is the only layer that reads flags.
#pragma once

#include <string>
#include <vector>

#include "src/data/io/campaign_io.h"
#include "src/report/report.h"
#include "src/data/measurements.h"
#include "src/data/segmentation.h"
#include "src/sim/simulator.h"

namespace simucal::tools {

struct Command {
  const char* name;
  const char* summary;
  const char* source_file;  // the file whose flags belong to the command
  std::vector<std::string> shared_flags;  // flags of other files it uses
  int (*run)();             // after flags are parsed; throws InputError
};

const std::vector<Command>& Commands();

int RunSimulate();
int RunConsistency();
int RunStudy();

// The simulator options the simulate flags describe (shared by the studies).
SimulatorOptions SimulatorOptionsFromFlags();
int RunCalibrate();
int RunReportCommand();
int RunExport();

// A whole campaign calibrated as `simucal calibrate` does it (its flags:
// --campaign, --run, --iterations, --robust_loss, --pooled, ...), with the
// method given: the report, the text it prints and the convergence CSV.
struct CampaignCalibration {
  Report report;
  std::string text;
  std::string convergence_csv;
};
CampaignCalibration CalibrateCampaign(const std::string& method);
int RunSegment();
int RunImportImuTk();
int RunApply();
int RunSummarize();
int RunPlanEvaluate();
int RunPlanRequire();
int RunPlanMake();

// The segmentation options the seg_* flags describe (tools/segment_cmd.cc).
SegmentationOptions SegmentationOptionsFromFlags();
// The measurement options of the gap and knock flags; with --knock
// downweight the knocks inside the statics of `segments` are left out
// (FindKnocks), said in notes.
MeasurementOptions MeasurementOptionsFromFlags(const ImuLog& log, const Segments& segments, const Plan* plan,
                                               const std::string& imu_path, std::vector<std::string>* notes);

// LoadCampaign(--campaign) with the --cache_dir cache; prints the loader's
// warnings (tools/common_flags.cc).
Campaign LoadCampaignFromFlags();

// Prints the usage of a command: its flags with type, default and meaning.
void PrintCommandHelp(const Command& command);
void PrintTopHelp();

}  // namespace simucal::tools
