// The real Xsens log of the shared datasets (SIMUCAL_DATASETS_DIR/xsens-imutk,
// imu_tk's MATLAB text files), converted to SI with its datasheet counts,
// for the tests that use it.
#pragma once

#include <filesystem>
#include <optional>

#include "src/data/campaign.h"
#include "src/data/io/imutk_import.h"
#include "src/data/segmentation.h"
#include "src/data/sensor_units.h"

namespace simucal {

struct XsensLog {
  ImuLog log;             // SI
  CampaignConfig config;  // the authors' local g, the datasheet counts
  Segments found;         // the statics FindSegments finds (no plan)
};

// nullopt when the dataset is absent (the test then skips).
inline std::optional<XsensLog> LoadXsensLog() {
  const std::filesystem::path data = std::filesystem::path(SIMUCAL_DATASETS_DIR) / "xsens-imutk";
  if (!std::filesystem::exists(data / "xsens_acc.mat")) return std::nullopt;
  XsensLog x;
  x.log = ReadImuTk((data / "xsens_acc.mat").string(), (data / "xsens_gyro.mat").string());
  x.config.gravity_mps2 = 9.81744;  // the authors' local g (README)
  x.config.gyro_unit = x.config.acc_unit = "counts";
  NominalConversion n;
  n.gyro_offset = n.acc_offset = {32768, 32768, 32768};
  n.gyro_scale = {4770, 4770, 4770};
  n.acc_scale = {414, 414, 414};
  x.config.nominal = n;
  ConvertLogToSi(x.config, &x.log);
  x.found = FindSegments(x.log, nullptr, SegmentationOptions{}, "xsens");
  return x;
}

}  // namespace simucal
