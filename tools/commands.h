// The subcommands of the simucal command line. Each lives in its own file
// with its flags at the top; tools/ is the only layer that reads flags.
#pragma once

#include <string>
#include <vector>

#include "problems/campaign_calibration.h"
#include "src/data/io/campaign_io.h"
#include "src/report/report.h"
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

// The campaign calibration the calibrate flags describe (--iterations,
// --robust_loss, --run, --pooled, --threads, the closed-form and seg_*
// flags), checked; `report` uses it too.
CampaignCalibrationOptions CampaignCalibrationOptionsFromFlags(CalibrationMethod method);
// --campaign loaded (with --cache_dir) and calibrated with those options,
// progress on stderr.
CampaignCalibration CalibrateCampaignFromFlags(CalibrationMethod method);
int RunSegment();
int RunImportImuTk();
int RunImportBag();
int RunApply();
int RunSummarize();
int RunPlanEvaluate();
int RunPlanRequire();
int RunPlanMake();

// The segmentation options the seg_* flags describe (tools/segment_cmd.cc).
SegmentationOptions SegmentationOptionsFromFlags();

// LoadCampaign(--campaign) with the --cache_dir cache; prints the loader's
// warnings (tools/common_flags.cc).
Campaign LoadCampaignFromFlags();

// Prints the usage of a command: its flags with type, default and meaning.
void PrintCommandHelp(const Command& command);
void PrintTopHelp();

}  // namespace simucal::tools
