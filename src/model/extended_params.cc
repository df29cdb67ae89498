#include "src/model/extended_params.h"

#include <string>

#include "src/base/enum_names.h"

namespace simucal {

namespace {

const char* const kAxes[] = {"x", "y", "z"};

struct Table {
  std::array<std::string, kNumExtParams> names;  // storage of info[i].name
  std::array<ExtParamInfo, kNumExtParams> info;
};

}  // namespace

const std::array<ExtParamInfo, kNumExtParams>& ExtendedParamTable() {
  // Never destroyed: the names stay valid for any thread until exit.
  static const Table* const table = [] {
    Table* t = new Table;
    int n = 0;
    auto add = [&](const std::string& name, ExtGroup g, const char* unit) {
      t->names[n] = name;
      t->info[n] = {t->names[n].c_str(), g, unit};
      ++n;
    };
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        add(std::string("gyro_gsens_") + kAxes[i] + kAxes[j], ExtGroup::kGyroGSens, "rad/s/(m/s^2)");
      }
    }
    for (int i = 0; i < 3; ++i) add(std::string("acc_k2_") + kAxes[i], ExtGroup::kAccK2, "1/(m/s^2)");
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        add(std::string("acc_lever_") + kAxes[i] + "_m_" + kAxes[j], ExtGroup::kAccLever, "m");
      }
    }
    add("time_offset_s", ExtGroup::kTimeOffset, "s");
    return t;
  }();
  return table->info;
}

const char* ExtGroupName(ExtGroup g) {
  static const char* const kNames[] = {"gyro g-sensitivity", "accelerometer second-order scale",
                                       "accelerometer size effect", "gyro-accelerometer time offset"};
  return EnumName(g, kNames);
}

}  // namespace simucal
