#include "src/model/params.h"

#include <stdexcept>

namespace simucal {

const std::array<ParamInfo, kNumParams>& ParamTable() {
  static const std::array<ParamInfo, kNumParams> table = {{
      {"acc_bias_x", Sensor::kAcc, Field::kBias, 0},
      {"acc_bias_y", Sensor::kAcc, Field::kBias, 1},
      {"acc_bias_z", Sensor::kAcc, Field::kBias, 2},
      {"acc_scale_x", Sensor::kAcc, Field::kScale, 0},
      {"acc_scale_y", Sensor::kAcc, Field::kScale, 1},
      {"acc_scale_z", Sensor::kAcc, Field::kScale, 2},
      {"acc_misalign_yx", Sensor::kAcc, Field::kMisalign, kYX},
      {"acc_misalign_zx", Sensor::kAcc, Field::kMisalign, kZX},
      {"acc_misalign_zy", Sensor::kAcc, Field::kMisalign, kZY},
      {"gyro_bias_x", Sensor::kGyro, Field::kBias, 0},
      {"gyro_bias_y", Sensor::kGyro, Field::kBias, 1},
      {"gyro_bias_z", Sensor::kGyro, Field::kBias, 2},
      {"gyro_scale_x", Sensor::kGyro, Field::kScale, 0},
      {"gyro_scale_y", Sensor::kGyro, Field::kScale, 1},
      {"gyro_scale_z", Sensor::kGyro, Field::kScale, 2},
      {"gyro_misalign_xy", Sensor::kGyro, Field::kMisalign, kXY},
      {"gyro_misalign_xz", Sensor::kGyro, Field::kMisalign, kXZ},
      {"gyro_misalign_yx", Sensor::kGyro, Field::kMisalign, kYX},
      {"gyro_misalign_yz", Sensor::kGyro, Field::kMisalign, kYZ},
      {"gyro_misalign_zx", Sensor::kGyro, Field::kMisalign, kZX},
      {"gyro_misalign_zy", Sensor::kGyro, Field::kMisalign, kZY},
  }};
  return table;
}

double& ParamRef(Params& p, int i) {
  const ParamInfo& info = ParamTable().at(i);
  Triad& t = info.sensor == Sensor::kAcc ? p.acc : p.gyro;
  switch (info.field) {
    case Field::kBias:
      return t.bias[info.index];
    case Field::kScale:
      return t.scale[info.index];
    case Field::kMisalign:
      break;
  }
  return t.misalign[info.index];
}

double ParamValue(const Params& p, int i) {
  return ParamRef(const_cast<Params&>(p), i);
}

std::map<std::string, double> ToNameMap(const Params& p) {
  std::map<std::string, double> m;
  for (int i = 0; i < kNumParams; ++i) m[ParamTable()[i].name] = ParamValue(p, i);
  return m;
}

Params FromNameMap(const std::map<std::string, double>& m) {
  Params p;
  for (int i = 0; i < kNumParams; ++i) {
    auto it = m.find(ParamTable()[i].name);
    if (it == m.end()) {
      throw std::invalid_argument(std::string("missing parameter '") +
                                  ParamTable()[i].name + "'");
    }
    ParamRef(p, i) = it->second;
  }
  return p;
}

void AccToBlock(const Triad& t, double* p) {
  for (int i = 0; i < 3; ++i) {
    p[i] = t.bias[i];
    p[3 + i] = t.scale[i];
  }
  p[6] = t.misalign[kYX];
  p[7] = t.misalign[kZX];
  p[8] = t.misalign[kZY];
}

void GyroToBlock(const Triad& t, double* p) {
  for (int i = 0; i < 3; ++i) {
    p[i] = t.bias[i];
    p[3 + i] = t.scale[i];
  }
  for (int i = 0; i < 6; ++i) p[6 + i] = t.misalign[i];
}

}  // namespace simucal
