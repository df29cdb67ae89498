// simucal: thin main. Picks the subcommand, parses its flags, runs it, and
// turns an error into one line on stderr. Exit status: 0 success (or what
// the command returns); 1 any other failure; 2 bad input or usage (an
// InputError: file, line, problem; an unknown command or argument); 3 a
// numerical failure on accepted input (a NumericalError, e.g. a joint
// solve whose solution Ceres cannot use). calibrate and report return, by
// the campaign's verdict and the pooled refit's (src/report/verdict.h,
// README "When a fit fails"): 0 ok, and misfit without --strict; 4 failed (REPORT.json is
// still written and says why); 5 misfit with --strict.
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include <gflags/gflags.h>
#include <glog/logging.h>

#include "src/base/error.h"
#include "src/base/huge_page_allocator.h"
#include "tools/commands.h"

int main(int argc, char** argv) {
  // 128 MiB of address space for the heap on huge pages: a page fault costs
  // about 11 us on the machines this runs on (src/base/huge_page_allocator.h).
  simucal::ReserveHugePageHeap(size_t{128} << 20);
  using simucal::tools::Command;
  using simucal::tools::Commands;
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0 ||
      std::strcmp(argv[1], "help") == 0) {
    simucal::tools::PrintTopHelp();
    return argc < 2 ? 2 : 0;
  }
  const Command* command = nullptr;
  int first_flag = 2;
  for (const Command& c : Commands()) {
    if (std::strcmp(argv[1], c.name) == 0) command = &c;
  }
  // A command of two words ("plan evaluate").
  if (command == nullptr && argc >= 3) {
    const std::string two = std::string(argv[1]) + " " + argv[2];
    for (const Command& c : Commands()) {
      if (two == c.name) command = &c, first_flag = 3;
    }
  }
  if (command == nullptr && !simucal::tools::GroupCommands(argv[1]).empty()) {
    // A group without a subcommand of it ("simucal plan", "simucal plan --help").
    const bool help = argc >= 3 && (std::strcmp(argv[2], "--help") == 0 || std::strcmp(argv[2], "-h") == 0 ||
                                    std::strcmp(argv[2], "-help") == 0);
    if (argc >= 3 && !help) {
      std::fprintf(stderr, "simucal %s: unknown subcommand '%s'\n\n", argv[1], argv[2]);
    }
    simucal::tools::PrintGroupHelp(argv[1]);
    return help ? 0 : 2;
  }
  if (command == nullptr) {
    std::fprintf(stderr, "simucal: unknown command '%s' (simucal --help lists them)\n", argv[1]);
    return 2;
  }
  // argv without the command name, for gflags.
  std::vector<char*> args = {argv[0]};
  for (int i = first_flag; i < argc; ++i) {
    if (std::strcmp(argv[i], "--help") == 0 || std::strcmp(argv[i], "-h") == 0 ||
        std::strcmp(argv[i], "-help") == 0) {
      simucal::tools::PrintCommandHelp(*command);
      return 0;
    }
    args.push_back(argv[i]);
  }
  int n = static_cast<int>(args.size());
  char** a = args.data();
  gflags::SetUsageMessage(std::string("simucal ") + command->name + " --help");
  gflags::ParseCommandLineFlags(&n, &a, /*remove_flags=*/true);
  if (n > 1) {
    std::fprintf(stderr, "simucal %s: unexpected argument '%s' (flags are --name=value)\n",
                 command->name, a[1]);
    return 2;
  }
  for (const std::string& name : simucal::tools::ForeignFlagsGiven(*command)) {
    std::fprintf(stderr, "simucal %s: warning: --%s is not a flag of %s, ignored (simucal %s --help lists them)\n",
                 command->name, name.c_str(), command->name, command->name);
  }
  FLAGS_logtostderr = true;
  google::InitGoogleLogging(argv[0]);
  try {
    return command->run();
  } catch (const simucal::InputError& e) {
    std::fprintf(stderr, "simucal %s: error: %s\n", command->name, e.what());
    return 2;
  } catch (const simucal::NumericalError& e) {
    std::fprintf(stderr, "simucal %s: error: %s\n", command->name, e.what());
    return 3;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "simucal %s: error: %s\n", command->name, e.what());
    return 1;
  }
}
