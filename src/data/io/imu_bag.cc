// Which bag a path is, and the checks of its stamps (src/data/io/imu_bag.h).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "src/base/error.h"
#include "src/data/io/imu_bag.h"

namespace simucal {

namespace {

namespace fs = std::filesystem;

enum class BagKind { kRos1, kSqlite, kMcap, kZstd, kUnknown };

BagKind KindOfFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, 0, "cannot open the bag");
  char head[16] = {};
  in.read(head, sizeof(head));
  const std::string_view h(head, static_cast<size_t>(in.gcount()));
  if (h.substr(0, 9) == "#ROSBAG V") return BagKind::kRos1;
  if (h.size() == 16 && std::memcmp(head, "SQLite format 3\0", 16) == 0) return BagKind::kSqlite;
  if (h.substr(0, 5) == "\x89MCAP") return BagKind::kMcap;
  if (h.substr(0, 4) == "\x28\xb5\x2f\xfd") return BagKind::kZstd;
  return BagKind::kUnknown;
}

[[noreturn]] void RefuseMcap(const std::string& path) {
  throw InputError(path, 0,
                   "an MCAP bag: not read, since Debian 12 packages no MCAP reader; convert it to the "
                   "sqlite3 storage on a ROS 2 machine (ros2 bag convert, storage_id: sqlite3) or record "
                   "with --storage sqlite3");
}

// metadata.yaml of a ROS 2 bag folder: the storage and its files, in order.
struct Ros2Metadata {
  std::string storage;             // sqlite3, mcap
  std::vector<std::string> files;  // relative to the folder
  std::string compression;         // empty, or the format and mode
};

void RefuseCompressed(const std::string& metadata_path, const Ros2Metadata& m) {
  if (m.compression.empty()) return;
  throw InputError(metadata_path, 0,
                   "a compressed ROS 2 bag (" + m.compression +
                       "): not read; for mode FILE decompress each file with zstd -d and give the .db3");
}

Ros2Metadata ReadRos2Metadata(const std::string& path) {
  Ros2Metadata m;
  try {
    const YAML::Node root = YAML::LoadFile(path);
    const YAML::Node info = root["rosbag2_bagfile_information"];
    if (!info.IsMap()) throw InputError(path, 0, "no map 'rosbag2_bagfile_information': not a ROS 2 bag's metadata");
    if (info["storage_identifier"]) m.storage = info["storage_identifier"].as<std::string>();
    if (info["relative_file_paths"]) {
      for (const YAML::Node& f : info["relative_file_paths"]) m.files.push_back(f.as<std::string>());
    }
    const std::string compression =
        info["compression_format"] ? info["compression_format"].as<std::string>() : std::string();
    const std::string mode = info["compression_mode"] ? info["compression_mode"].as<std::string>() : std::string();
    if (!compression.empty() || (!mode.empty() && mode != "NONE")) m.compression = compression + ", mode " + mode;
  } catch (const YAML::Exception& e) {
    throw InputError(path, e.mark.line + 1, std::string("cannot read the ROS 2 bag's metadata: ") + e.msg);
  }
  return m;
}

// The .db3 files of the ROS 2 bag in folder dir.
std::vector<std::string> Ros2FilesOfFolder(const std::string& dir) {
  const fs::path metadata = fs::path(dir) / "metadata.yaml";
  std::vector<std::string> files;
  if (fs::exists(metadata)) {
    const Ros2Metadata m = ReadRos2Metadata(metadata.string());
    if (m.storage == "mcap") RefuseMcap(metadata.string());
    RefuseCompressed(metadata.string(), m);
    if (!m.storage.empty() && m.storage != "sqlite3") {
      throw InputError(metadata.string(), 0, "storage '" + m.storage + "': only sqlite3 is read");
    }
    if (m.files.empty()) throw InputError(metadata.string(), 0, "lists no files (relative_file_paths)");
    for (const std::string& f : m.files) files.push_back((fs::path(dir) / f).string());
    return files;
  }
  std::vector<std::string> mcap, other;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string ext = entry.path().extension().string();
    if (ext == ".db3") files.push_back(entry.path().string());
    if (ext == ".mcap") mcap.push_back(entry.path().string());
  }
  if (files.empty() && !mcap.empty()) RefuseMcap(mcap.front());
  if (files.size() != 1) {
    throw InputError(dir, 0, "a folder without metadata.yaml must hold exactly one .db3 file, not " +
                                 std::to_string(files.size()) + "; give the bag file itself");
  }
  return files;
}

// The files of the bag that file is part of: the list of a metadata.yaml
// beside it that names it, else the file alone.
std::vector<std::string> Ros2FilesOf(const std::string& file) {
  const fs::path p(file);
  const fs::path metadata = p.parent_path() / "metadata.yaml";
  if (fs::exists(metadata)) {
    const Ros2Metadata m = ReadRos2Metadata(metadata.string());
    if (std::find(m.files.begin(), m.files.end(), p.filename().string()) != m.files.end()) {
      RefuseCompressed(metadata.string(), m);
      std::vector<std::string> files;
      for (const std::string& f : m.files) files.push_back((p.parent_path() / f).string());
      return files;
    }
  }
  return {file};
}

std::string Seconds(int64_t ns) {
  char buf[48];
  const int64_t s = ns >= 0 ? ns / 1000000000 : -((-ns + 999999999) / 1000000000);
  std::snprintf(buf, sizeof(buf), "%lld.%09lld s", static_cast<long long>(s),
                static_cast<long long>(ns - s * 1000000000));
  return buf;
}

std::string Short(double s) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.6g s", s);
  return buf;
}

}  // namespace

BagImu ReadImuBag(const std::string& path, const std::string& topic) {
  if (!fs::exists(path)) throw InputError(path, 0, "no such bag");
  if (fs::is_directory(path)) return ReadRos2ImuBag(path, Ros2FilesOfFolder(path), topic);
  switch (KindOfFile(path)) {
    case BagKind::kRos1:
      return ReadRos1ImuBag(path, topic);
    case BagKind::kSqlite:
      return ReadRos2ImuBag(path, Ros2FilesOf(path), topic);
    case BagKind::kMcap:
      RefuseMcap(path);
    case BagKind::kZstd:
      throw InputError(path, 0, "zstd-compressed (a ROS 2 bag of compression mode FILE): decompress it with "
                                "zstd -d and give the .db3");
    case BagKind::kUnknown:
      break;
  }
  throw InputError(path, 0,
                   "not a ROS bag: a ROS 1 bag starts with '#ROSBAG V2.0', a ROS 2 bag is an SQLite "
                   "database (.db3) or its folder");
}

BagStampCheck CheckBagStamps(const BagImu& bag) {
  const std::vector<BagImuMessage>& m = bag.messages;
  const std::string where = "topic '" + bag.topic + "': ";
  const auto fail = [&](const std::string& problem) { throw InputError(bag.path, 0, where + problem); };
  const auto name = [&](size_t i) { return "message " + std::to_string(i + 1); };
  if (m.size() < 2) fail(std::to_string(m.size()) + " message(s); at least two are needed");
  for (size_t i = 0; i < m.size(); ++i) {
    if (!std::all_of(m[i].v.begin(), m[i].v.end(), [](double x) { return std::isfinite(x); })) {
      fail(name(i) + " (stamp " + Seconds(m[i].stamp_ns) + ") has a value that is not finite");
    }
    if (m[i].gyro_covariance0 == -1.0) {
      fail(name(i) + " says it has no angular velocity (angular_velocity_covariance[0] = -1)");
    }
    if (m[i].acc_covariance0 == -1.0) {
      fail(name(i) + " says it has no linear acceleration (linear_acceleration_covariance[0] = -1)");
    }
  }
  if (m[0].stamp_ns == 0 && m[1].stamp_ns == 0) {
    fail("header stamps are zero (messages 1 and 2): the driver does not stamp its messages");
  }
  // Stamps must ascend in the order received: name the first that does not.
  int back = 0, same = 0;
  size_t first_bad = 0;
  for (size_t i = 1; i < m.size(); ++i) {
    if (m[i].stamp_ns > m[i - 1].stamp_ns) continue;
    if (back + same == 0) first_bad = i;
    (m[i].stamp_ns < m[i - 1].stamp_ns ? back : same) += 1;
  }
  if (back + same > 0) {
    const size_t i = first_bad;
    const bool dup = m[i].stamp_ns == m[i - 1].stamp_ns;
    std::string what = name(i) + " of " + std::to_string(m.size()) + " (header stamp " + Seconds(m[i].stamp_ns) +
                       ", received " + Seconds(m[i].receive_ns) + ") ";
    what += dup ? "has the same header stamp as " + name(i - 1) + ": a duplicate"
                : "is stamped before " + name(i - 1) + " (" + Seconds(m[i - 1].stamp_ns) + ", received " +
                      Seconds(m[i - 1].receive_ns) + "): reordered";
    what += "; " + std::to_string(back) + " stamp(s) go back and " + std::to_string(same) +
            " repeat in all; the samples must have ascending time stamps";
    fail(what);
  }
  BagStampCheck check;
  std::vector<int64_t> dt(m.size() - 1);
  for (size_t i = 1; i < m.size(); ++i) dt[i - 1] = m[i].stamp_ns - m[i - 1].stamp_ns;
  std::vector<int64_t> sorted = dt;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double median = static_cast<double>(sorted[sorted.size() / 2]);
  check.median_dt_s = median * 1e-9;
  std::vector<std::string> gaps;
  size_t worst_jitter = 0;
  for (size_t k = 0; k < dt.size(); ++k) {
    const double d = static_cast<double>(dt[k]);
    if (d > 1.5 * median) {
      ++check.gaps;
      if (gaps.size() < 5) {
        char buf[96];
        std::snprintf(buf, sizeof(buf), " after %s (%.1f intervals)", Short(d * 1e-9).c_str(), d / median);
        gaps.push_back(name(k + 1) + " at " + Seconds(m[k + 1].stamp_ns) + buf);
      }
    } else if (std::abs(d - median) > 0.25 * median) {
      if (check.jittered == 0 || std::abs(d - median) > std::abs(static_cast<double>(dt[worst_jitter]) - median)) {
        worst_jitter = k;
      }
      ++check.jittered;
    }
  }
  if (check.gaps > 0) {
    std::string w = std::to_string(check.gaps) + " gap(s) in the header stamps (an interval over 1.5 times the "
                    "median " + Short(check.median_dt_s) + "): ";
    for (size_t i = 0; i < gaps.size(); ++i) w += (i ? "; " : "") + gaps[i];
    if (check.gaps > 5) w += "; ...";
    w += " (a gap inside a step fails calibrate, between steps it is skipped)";
    check.warnings.push_back(where + w);
  }
  if (check.jittered > 0) {
    const size_t k = worst_jitter;
    check.warnings.push_back(where + std::to_string(check.jittered) +
                             " interval(s) between header stamps differ from the median " +
                             Short(check.median_dt_s) + " by more than 25 %; the largest: " + name(k + 1) + " at " +
                             Seconds(m[k + 1].stamp_ns) + ", " + Short(static_cast<double>(dt[k]) * 1e-9) +
                             " after " + name(k) + " (a rate sample stands for its interval: check the "
                             "driver's stamps)");
  }
  std::vector<int64_t> latency(m.size());
  size_t earliest = 0;
  for (size_t i = 0; i < m.size(); ++i) {
    latency[i] = m[i].receive_ns - m[i].stamp_ns;
    if (latency[i] < latency[earliest]) earliest = i;
  }
  check.latency_min_s = static_cast<double>(*std::min_element(latency.begin(), latency.end())) * 1e-9;
  check.latency_max_s = static_cast<double>(*std::max_element(latency.begin(), latency.end())) * 1e-9;
  std::nth_element(latency.begin(), latency.begin() + latency.size() / 2, latency.end());
  check.latency_median_s = static_cast<double>(latency[latency.size() / 2]) * 1e-9;
  if (check.latency_min_s < 0.0) {
    check.warnings.push_back(where + name(earliest) + " was received " + Short(-check.latency_min_s) +
                             " before its header stamp " + Seconds(m[earliest].stamp_ns) +
                             ": the driver's clock and the recorder's differ (the header stamps are used)");
  }
  return check;
}

}  // namespace simucal
