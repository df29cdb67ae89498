// The subcommands of the simucal command line. Each lives in its own file
// with its flags at the top; tools/ is the only layer that reads flags.
#pragma once

#include <string>
#include <vector>

#include "src/segmentation.h"
#include "src/simulator.h"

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
int RunSegment();
int RunImportImuTk();
int RunApply();
int RunPlanEvaluate();
int RunPlanRequire();
int RunPlanMake();

// The segmentation options the seg_* flags describe (tools/segment_cmd.cc).
SegmentationOptions SegmentationOptionsFromFlags();

// Prints the usage of a command: its flags with type, default and meaning.
void PrintCommandHelp(const Command& command);
void PrintTopHelp();

}  // namespace simucal::tools
