// Numbers printed into strings for messages and tables: by a printf
// format ("%.3g"), or as the shortest text that reads back as the value.
#pragma once

#include <charconv>
#include <cstdio>
#include <string>
#include <system_error>

#include <glog/logging.h>

namespace simucal {

inline std::string Num(const char* format, double x) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), format, x);
  return buf;
}

// The shortest text that reads back as exactly v (a value echoed as given).
inline std::string FormatShortest(double v) {
  char buf[64];
  const std::to_chars_result r = std::to_chars(buf, buf + sizeof(buf), v);
  CHECK(r.ec == std::errc()) << "cannot format " << v;
  return std::string(buf, r.ptr);
}

}  // namespace simucal
