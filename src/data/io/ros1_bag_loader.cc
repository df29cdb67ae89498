// ReadRos1ImuBag in simucal: the reader itself lives in the module
// libsimucal_ros1.so (ros1_bag_module.cc), loaded on the first ROS 1 bag,
// so that no other command pays for loading the ROS libraries. The module
// is looked for beside the running program, then where the build put it.
#include <dlfcn.h>
#include <unistd.h>

#include <climits>
#include <mutex>
#include <stdexcept>
#include <string>

#include "src/data/io/file_util.h"
#include "src/data/io/imu_bag.h"

namespace simucal {

namespace {

constexpr char kModule[] = "libsimucal_ros1.so";
using ReadFn = void (*)(const std::string&, const std::string&, BagImu*);

// The folder of the running executable ("" when unknown).
std::string ProgramDir() {
  char buf[PATH_MAX];
  const ssize_t n = ::readlink("/proc/self/exe", buf, sizeof(buf) - 1);
  if (n <= 0) return "";
  const std::string exe(buf, static_cast<size_t>(n));
  return exe.substr(0, exe.rfind('/'));
}

ReadFn LoadModule() {
  std::string tried, why;
  for (const std::string& dir : {ProgramDir(), std::string(SIMUCAL_MODULE_DIR)}) {
    if (dir.empty()) continue;
    const std::string path = JoinPath(dir, kModule);
    tried += (tried.empty() ? "" : ", ") + path;
    if (!PathExists(path)) continue;
    void* handle = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (handle == nullptr) {
      why = ::dlerror();
      continue;
    }
    if (void* f = ::dlsym(handle, "SimucalReadRos1ImuBag")) return reinterpret_cast<ReadFn>(f);
    why = path + " has no SimucalReadRos1ImuBag";
  }
  throw std::runtime_error("cannot load the ROS 1 bag reader " + std::string(kModule) + " (looked for " + tried +
                           (why.empty() ? "" : "; " + why) + "): build it with simucal (cmake --build build)");
}

}  // namespace

BagImu ReadRos1ImuBag(const std::string& path, const std::string& topic) {
  static std::once_flag once;
  static ReadFn read = nullptr;
  std::call_once(once, [] { read = LoadModule(); });  // throws again on the next call when it failed
  BagImu out;
  read(path, topic, &out);
  return out;
}

}  // namespace simucal
