// The real Xsens handheld log of imu_tk (../shared/datasets/xsens-imutk),
// read and converted to SI as its campaign.yaml would (raw counts, the
// datasheet's nominal conversion, the authors' local g), for the tests
// that check a method against real data and skip without it.
#pragma once

#include <filesystem>
#include <optional>

#include "src/data/campaign.h"
#include "src/data/io/imutk_import.h"
#include "src/data/sensor_units.h"

namespace simucal {

struct XsensLog {
  ImuLog log;             // SI
  CampaignConfig config;  // counts, nominal conversion, gravity
};

// The folder holding xsens_acc.mat beside the source tree (../shared) or,
// from a worktree (/work/wt/NAME), two levels up; nothing when absent.
inline std::optional<std::filesystem::path> XsensDataDir() {
  namespace fs = std::filesystem;
  for (const fs::path& up : {fs::path(".."), fs::path("..") / ".."}) {
    const fs::path d = fs::path(SIMUCAL_SOURCE_DIR) / up / "shared" / "datasets" / "xsens-imutk";
    if (fs::exists(d / "xsens_acc.mat")) return d;
  }
  return std::nullopt;
}

inline std::optional<XsensLog> ReadXsensLog() {
  const std::optional<std::filesystem::path> dir = XsensDataDir();
  if (!dir) return std::nullopt;
  XsensLog x;
  x.log = ReadImuTk((*dir / "xsens_acc.mat").string(), (*dir / "xsens_gyro.mat").string());
  x.config.gravity_mps2 = 9.81744;  // the authors' local g (README)
  x.config.gyro_unit = x.config.acc_unit = "counts";
  NominalConversion n;
  n.gyro_offset = n.acc_offset = {32768, 32768, 32768};
  n.gyro_scale = {4770, 4770, 4770};
  n.acc_scale = {414, 414, 414};
  x.config.nominal = n;
  ConvertLogToSi(x.config, &x.log);
  return x;
}

}  // namespace simucal
