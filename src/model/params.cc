#include "src/model/params.h"

#include <string>

namespace simucal {

namespace {

const char* const kAxisNames[] = {"x", "y", "z"};
const char* const kAngleNames[] = {"xy", "xz", "yx", "yz", "zx", "zy"};  // MisalignIndex order

struct Table {
  std::array<std::string, kNumParams> names;  // storage of info[i].name
  std::array<ParamInfo, kNumParams> info;
  int size = 0;

  void Add(const std::string& name, Sensor sensor, Field field, int index) {
    names[size] = name;
    info[size] = {names[size].c_str(), sensor, field, index};
    ++size;
  }

  // One sensor's entries in block order: biases, scale factors, the block's
  // angles; named "<prefix>_bias_x", ..., "<prefix>_misalign_yx", ...
  template <Sensor kSensor>
  void AddSensor(const std::string& prefix) {
    for (int i = 0; i < 3; ++i) Add(prefix + "_bias_" + kAxisNames[i], kSensor, Field::kBias, i);
    for (int i = 0; i < 3; ++i) Add(prefix + "_scale_" + kAxisNames[i], kSensor, Field::kScale, i);
    for (int j = 0; j < kBlockAngles<kSensor>; ++j) {
      const MisalignIndex a = BlockAngle<kSensor>(j);
      Add(prefix + "_misalign_" + kAngleNames[a], kSensor, Field::kMisalign, a);
    }
  }
};

}  // namespace

const std::array<ParamInfo, kNumParams>& ParamTable() {
  // Built from the block layouts (params.h), so that the accelerometer block
  // then the gyro block is this order by construction. Never destroyed: the
  // names stay valid for any thread until exit.
  static const Table* const table = [] {
    Table* t = new Table;
    t->AddSensor<Sensor::kAcc>("acc");
    t->AddSensor<Sensor::kGyro>("gyro");
    return t;
  }();
  return table->info;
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

}  // namespace simucal
