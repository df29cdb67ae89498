// Import of imu_tk's two-file logs (an accelerometer and a gyro file, each
// whitespace-separated "t x y z" lines with the same time stamps, raw
// counts): the samples as a rate log in the file's units.
#pragma once

#include <string>

#include "src/data/campaign.h"

namespace simucal {

// Throws InputError naming the file and line: a line without four numbers,
// a non-finite value, time not ascending, files of different lengths or
// time stamps.
ImuLog ReadImuTk(const std::string& acc_path, const std::string& gyro_path);

}  // namespace simucal
