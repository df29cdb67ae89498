// ROS 2 bags of the sqlite3 storage (rosbag2_storage_default_plugins):
//   topics(id INTEGER PRIMARY KEY, name TEXT, type TEXT, serialization_format TEXT, ...)
//   messages(id INTEGER PRIMARY KEY, topic_id INTEGER, timestamp INTEGER, data BLOB)
// timestamp is the receive time in nanoseconds; data the CDR bytes
// (DecodeCdrImu). Opened read-only; the file is never written.
#include <sqlite3.h>

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "src/base/error.h"
#include "src/data/io/imu_bag.h"

namespace simucal {

namespace {

constexpr char kImuType[] = "sensor_msgs/msg/Imu";

struct DbCloser {
  void operator()(sqlite3* db) const { sqlite3_close(db); }
};
struct StatementCloser {
  void operator()(sqlite3_stmt* s) const { sqlite3_finalize(s); }
};
using Db = std::unique_ptr<sqlite3, DbCloser>;
using Statement = std::unique_ptr<sqlite3_stmt, StatementCloser>;

Db Open(const std::string& file) {
  sqlite3* raw = nullptr;
  const int rc = sqlite3_open_v2(file.c_str(), &raw, SQLITE_OPEN_READONLY, nullptr);
  Db db(raw);
  if (rc != SQLITE_OK) {
    throw InputError(file, 0, std::string("cannot open the ROS 2 bag (sqlite3): ") +
                                  (raw ? sqlite3_errmsg(raw) : sqlite3_errstr(rc)));
  }
  return db;
}

Statement Prepare(sqlite3* db, const std::string& file, const char* sql) {
  sqlite3_stmt* raw = nullptr;
  if (sqlite3_prepare_v2(db, sql, -1, &raw, nullptr) != SQLITE_OK) {
    throw InputError(file, 0, std::string("not a ROS 2 bag (sqlite3): ") + sqlite3_errmsg(db) + " in '" + sql +
                                  "'");
  }
  return Statement(raw);
}

std::string Text(sqlite3_stmt* s, int column) {
  const unsigned char* t = sqlite3_column_text(s, column);
  return t ? reinterpret_cast<const char*>(t) : "";
}

struct Topic {
  int64_t id = 0;
  std::string type;
  std::string serialization;
};

}  // namespace

BagImu ReadRos2ImuBag(const std::string& path, const std::vector<std::string>& files,
                      const std::string& topic) {
  BagImu out;
  out.path = path;
  out.format = "ROS 2 bag (sqlite3)";
  out.topic = topic;
  out.type = kImuType;
  // Topics by name over every file of the bag (ids are per file).
  std::map<std::string, BagTopicInfo> listed;
  std::vector<std::pair<std::string, Topic>> per_file;  // file -> the topic's row there
  for (const std::string& file : files) {
    Db db = Open(file);
    Statement topics = Prepare(db.get(), file,
                               "SELECT t.id, t.name, t.type, t.serialization_format, "
                               "(SELECT COUNT(*) FROM messages m WHERE m.topic_id = t.id) FROM topics t");
    int rc;
    while ((rc = sqlite3_step(topics.get())) == SQLITE_ROW) {
      const std::string name = Text(topics.get(), 1);
      BagTopicInfo& info = listed[name];
      info.name = name;
      info.type = Text(topics.get(), 2);
      info.messages += sqlite3_column_int64(topics.get(), 4);
      if (name == topic) {
        per_file.push_back({file, Topic{sqlite3_column_int64(topics.get(), 0), info.type,
                                        Text(topics.get(), 3)}});
      }
    }
    if (rc != SQLITE_DONE) throw InputError(file, 0, std::string("cannot read topics: ") + sqlite3_errmsg(db.get()));
  }
  std::vector<BagTopicInfo> all;
  for (const auto& [name, info] : listed) all.push_back(info);
  if (per_file.empty()) throw InputError(path, 0, "no topic '" + topic + "'; " + DescribeBagTopics(all));
  for (const auto& [file, t] : per_file) {
    if (t.type != kImuType) {
      throw InputError(file, 0, "topic '" + topic + "' holds " + t.type + ", not " + kImuType + "; " +
                                    DescribeBagTopics(all));
    }
    if (t.serialization != "cdr") {
      throw InputError(file, 0, "topic '" + topic + "' is serialised as '" + t.serialization +
                                    "'; only cdr is read");
    }
  }
  size_t index = 0;
  for (const auto& [file, t] : per_file) {
    Db db = Open(file);
    Statement messages = Prepare(db.get(), file,
                                 "SELECT timestamp, data FROM messages WHERE topic_id = ? ORDER BY timestamp, id");
    sqlite3_bind_int64(messages.get(), 1, t.id);
    int rc;
    while ((rc = sqlite3_step(messages.get())) == SQLITE_ROW) {
      ++index;
      BagImuMessage msg;
      msg.receive_ns = sqlite3_column_int64(messages.get(), 0);
      const auto* data = static_cast<const uint8_t*>(sqlite3_column_blob(messages.get(), 1));
      const size_t size = static_cast<size_t>(sqlite3_column_bytes(messages.get(), 1));
      std::string frame_id, problem;
      if (!DecodeCdrImu(data, size, &msg, &frame_id, &problem)) {
        throw InputError(file, 0, "topic '" + topic + "', message " + std::to_string(index) + ": " + problem);
      }
      if (index == 1) out.frame_id = frame_id;
      const std::string change = FrameChange(out.frame_id, frame_id, index, topic);
      if (!change.empty()) throw InputError(file, 0, change);
      out.messages.push_back(msg);
    }
    if (rc != SQLITE_DONE) {
      throw InputError(file, 0, std::string("cannot read messages: ") + sqlite3_errmsg(db.get()));
    }
  }
  return out;
}

}  // namespace simucal
