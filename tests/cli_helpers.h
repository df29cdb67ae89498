// Running the simucal binary from a test, as a user does, and scratch
// folders for it (the tests that drive the command line share these).
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>

namespace simucal::testing_cli {

struct Result {
  int code = -1;
  std::string out;  // stdout and stderr
};

// A shell command's exit code and its stdout and stderr together.
inline Result RunShell(const std::string& command) {
  Result r;
  const std::string cmd = command + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof(buf), p)) > 0) r.out.append(buf, n);
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

inline Result RunSimucal(const std::string& args) { return RunShell(std::string(SIMUCAL_BINARY) + " " + args); }

// TMP/PREFIX_PID/name, removed if present; its parent exists.
inline std::filesystem::path TempPath(const std::string& prefix, const std::string& name) {
  const std::filesystem::path p =
      std::filesystem::temp_directory_path() / (prefix + "_" + std::to_string(getpid())) / name;
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p.parent_path());
  return p;
}

}  // namespace simucal::testing_cli
