// One number printed into a string by a printf format ("%.3g"): the
// messages' and tables' numbers.
#pragma once

#include <cstdio>
#include <string>

namespace simucal {

inline std::string Num(const char* format, double x) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), format, x);
  return buf;
}

}  // namespace simucal
