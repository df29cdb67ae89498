// simucal report: a campaign calibrated by the joint method (as
// `simucal calibrate` does it) and a self-contained report.html a person
// reads: the calibration table with sigmas, the cross-check of methods
// (the paper's Table 1 layout), and figures drawn by matplotlib.
//
// The C++ side writes everything the figures need into the report folder
// (REPORT.json with its extensions, units.csv, convergence.csv, the
// campaign's truth.json and the study CSVs when present); tools/report/simucal_report.py reads only those files
// and writes figures/*.png and report.html with the figures embedded.
// The folder is built beside --out and renamed into place: no partial
// report is left behind.
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include <gflags/gflags.h>

#include "src/base/error.h"
#include "src/data/io/campaign_io.h"
#include "src/data/io/file_util.h"
#include "src/report/report.h"
#include "tools/commands.h"

#ifndef SIMUCAL_REPORT_SCRIPT
#define SIMUCAL_REPORT_SCRIPT "tools/report/simucal_report.py"
#endif

extern char** environ;

DEFINE_string(study_csv, "",
              "optional: the CSV of `simucal study --csv`; adds the figure of the errors against table roughness");
DEFINE_string(consistency_csv, "",
              "optional: the CSV of `simucal consistency --csv`; adds the histograms of the normalised errors "
              "(error / sigma) against N(0, 1)");
DEFINE_string(python, "",
              "the Python 3 with matplotlib and numpy that draws the figures (default: $SIMUCAL_PYTHON, else "
              "/usr/bin/python3, Debian's, where scripts/setup installs python3-matplotlib)");
DEFINE_string(report_script, SIMUCAL_REPORT_SCRIPT, "the figure and HTML script (tools/report/simucal_report.py)");
DECLARE_string(campaign);
DECLARE_string(out);

namespace simucal::tools {

namespace {

namespace fs = std::filesystem;

// A CSV given by flag, checked by its header and copied into the report.
void CopyCsv(const std::string& path, const std::string& flag, const std::string& header, const fs::path& to) {
  const FileContents contents(path);
  const std::string_view text = contents.view();
  if (text.substr(0, header.size()) != header) {
    throw InputError(path, 1, "not the CSV of " + flag + ": the header must start with '" + header + "'");
  }
  WriteFileAtomic(to.string(), text);
}

}  // namespace

std::string PythonInterpreter() {
  if (!FLAGS_python.empty()) return FLAGS_python;
  const char* env = std::getenv("SIMUCAL_PYTHON");
  if (env != nullptr && *env != '\0') return env;
  return "/usr/bin/python3";
}

void RunPythonScript(const std::string& python, const std::string& script, const std::vector<std::string>& args,
                     const std::string& not_written) {
  std::vector<std::string> all = {python, script};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int err = posix_spawnp(&pid, python.c_str(), nullptr, nullptr, argv.data(), environ);
  if (err != 0) {
    throw InputError("cannot run the Python '" + python + "' (" + std::strerror(err) +
                     "): install python3-matplotlib (scripts/setup), or name one with --python or SIMUCAL_PYTHON");
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    throw InputError(script + " failed (" +
                     (WIFEXITED(status) ? "exit " + std::to_string(WEXITSTATUS(status)) : std::string("killed")) +
                     ") with " + python + ": see its message above; " + not_written);
  }
}

int RunReportCommand() {
  if (FLAGS_campaign.empty()) throw InputError("--campaign is required (the campaign folder)");
  if (FLAGS_out.empty()) throw InputError("--out is required (the report folder to write)");
  const std::string python = PythonInterpreter();
  if (!PathExists(FLAGS_report_script)) {
    throw InputError(FLAGS_report_script, 0, "the report script is missing (--report_script)");
  }
  const fs::path target = fs::absolute(FLAGS_out).lexically_normal();
  if (fs::exists(target)) {
    if (!fs::is_directory(target)) throw InputError(FLAGS_out, 0, "is a file; --out is a folder");
    // Only an earlier report is replaced, never another folder's files.
    if (!fs::is_empty(target) && !fs::exists(target / "report.html")) {
      throw InputError(FLAGS_out, 0, "holds files that are not a simucal report; choose another --out");
    }
  }
  const CampaignCalibration c = CalibrateCampaignFromFlags(CalibrationMethod::kJoint);

  const fs::path tmp = target.parent_path() / (target.filename().string() + ".partial." + std::to_string(getpid()));
  std::error_code ec;
  fs::remove_all(tmp, ec);
  try {
    fs::create_directories(tmp);
    WriteReportJson(c.report, (tmp / "REPORT.json").string());
    WriteFileAtomic((tmp / "units.csv").string(), NaturalUnitsCsv());
    WriteFileAtomic((tmp / "convergence.csv").string(), c.convergence_csv);
    WriteFileAtomic((tmp / "calibrate.txt").string(), c.text);
    // A simulated campaign's truth (already read and checked by the
    // calibration): the report compares every estimate with it.
    const std::string truth = JoinPath(FLAGS_campaign, "truth.json");
    if (PathExists(truth)) WriteFileAtomic((tmp / "truth.json").string(), FileContents(truth).view());
    // The unit's noise characterisation (imu.noise_json, already read by the
    // calibration): the report draws its Allan deviation.
    const CampaignConfig config = ReadCampaignYaml(JoinPath(FLAGS_campaign, "campaign.yaml"));
    if (!config.noise_json.empty()) {
      WriteFileAtomic((tmp / "noise.json").string(), FileContents(PathFrom(FLAGS_campaign, config.noise_json)).view());
    }
    if (!FLAGS_study_csv.empty()) {
      CopyCsv(FLAGS_study_csv, "simucal study --csv", "roughness_deg,method,iteration,parameter", tmp / "study.csv");
    }
    if (!FLAGS_consistency_csv.empty()) {
      CopyCsv(FLAGS_consistency_csv, "simucal consistency --csv", "section,parameter,unit,column,value",
              tmp / "consistency.csv");
    }
    std::fprintf(stderr, "drawing the figures with %s ...\n", python.c_str());
    RunPythonScript(python, FLAGS_report_script, {tmp.string()}, "no report written");
    if (!fs::exists(tmp / "report.html")) throw InputError(FLAGS_report_script + " wrote no report.html");
    if (fs::exists(target)) fs::remove_all(target);
    fs::rename(tmp, target);
  } catch (const fs::filesystem_error& e) {
    fs::remove_all(tmp, ec);
    throw InputError(FLAGS_out, 0, std::string("cannot write the report: ") + e.what());
  } catch (...) {
    fs::remove_all(tmp, ec);
    throw;
  }
  int figures = 0;
  for (const auto& entry : fs::directory_iterator(target / "figures")) figures += entry.path().extension() == ".png";
  std::printf("wrote %s: %d figures embedded; REPORT.json and the CSVs the figures come from beside it\n",
              (target / "report.html").c_str(), figures);
  std::fflush(stdout);
  return VerdictExitStatus(c.report, "report");
}

}  // namespace simucal::tools
