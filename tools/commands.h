// The subcommands of the simucal command line. Each lives in its own file
// with its flags at the top; tools/ is the only layer that reads flags.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "problems/campaign_calibration.h"
#include "src/data/io/campaign_io.h"
#include "src/report/report.h"
#include "src/data/measurements.h"
#include "src/data/segmentation.h"
#include "src/sim/simulator.h"

namespace simucal::tools {

// A flag of a command as its --help shows it.
struct CommandFlag {
  const char* name;
  // What the flag means for this command; null: the flag's own description
  // (its DEFINE_), for flags one command owns or that mean the same for all.
  const char* description = nullptr;
};

struct Command {
  const char* name;  // one word, or two for a group ("plan evaluate")
  const char* summary;
  std::vector<CommandFlag> flags;  // every flag the command reads, in --help order
  int (*run)();                    // after flags are parsed; throws InputError
};

const std::vector<Command>& Commands();

int RunSimulate();
int RunConsistency();
int RunModelStudy();

// --model and --model_false_alarm into the joint options (calibrate_cmd.cc).
void ModelFromFlags(CalibrationMethod method, JointOptions* o);
int RunStudy();

// --output (increment | rate) of the simulators.
OutputKind OutputKindFromFlag();
// "a,b,..." as numbers (simulate's lists, plan's temperatures); InputError
// naming --flag otherwise (tools/simulate_cmd.cc).
std::vector<double> Numbers(const std::string& text, const std::string& flag);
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
// progress on stderr; with a profile, the CPU time of every stage added to it.
CampaignCalibration CalibrateCampaignFromFlags(CalibrationMethod method, StageProfile* profile = nullptr);
// The exit status of a calibration written (calibrate, report) by its
// verdict and the pooled refit's (--pooled): 0 ok (and misfit without
// --strict), 4 failed, 5 misfit with --strict (tools/simucal_main.cc lists
// them all); the reason on stderr.
int VerdictExitStatus(const Report& report, const char* command);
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
// The gap limits the max_*_gap_samples flags describe (tools/segment_cmd.cc).
MeasurementOptions MeasurementOptionsFromFlags();

// LoadCampaign(--campaign) with the --cache_dir cache; prints the loader's
// warnings (tools/common_flags.cc); profile and stream_min_bytes as
// LoadOptions' (calibrate's --stream_min_mb).
Campaign LoadCampaignFromFlags(StageProfile* profile = nullptr, int64_t stream_min_bytes = -1);
// The site of --latitude_deg and --height_m (when given, or always with
// latitude_always) and --gravity_mps2 (when not 0), checked as campaign.yaml's
// site is, so that what a command writes is a campaign calibrate reads:
// a latitude within -90 .. 90, a finite height, and a positive g some site
// has (ImplausibleGravity; any latitude's window without one). The rest of
// the config is its defaults.
CampaignConfig SiteFromFlags(bool latitude_always);

// The Python that draws figures: --python, else $SIMUCAL_PYTHON, else
// /usr/bin/python3 (tools/report_cmd.cc).
std::string PythonInterpreter();
// Runs `python script args...`; throws InputError when it cannot start or
// fails, ending the message with not_written (what was not written).
void RunPythonScript(const std::string& python, const std::string& script, const std::vector<std::string>& args,
                     const std::string& not_written);

int RunNoise();
int RunSimulateStatic();

// Prints the usage of a command: its flags with type, default (a double in
// its shortest form that reads back the same) and meaning.
void PrintCommandHelp(const Command& command);
void PrintTopHelp();
// The commands of a group ("plan": evaluate, require, make); empty when
// `group` is not the first word of a two-word command.
std::vector<const Command*> GroupCommands(const std::string& group);
void PrintGroupHelp(const std::string& group);
// The flags given on the command line that are not flags of the command
// (tools/ flags only; glog's and gflags' own are always accepted).
std::vector<std::string> ForeignFlagsGiven(const Command& command);

}  // namespace simucal::tools
