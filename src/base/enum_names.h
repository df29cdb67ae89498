// The names of an enum whose enumerators count from 0 in declaration
// order, from one table in that order: one line a name instead of a
// switch per enum.
#pragma once

#include <cstddef>
#include <string>

namespace simucal {

template <typename E, std::size_t N>
const char* EnumName(E value, const char* const (&names)[N]) {
  const auto i = static_cast<std::size_t>(value);
  return i < N ? names[i] : "?";
}

// The enumerator whose name is `name`, or false.
template <typename E, std::size_t N>
bool EnumFromName(const std::string& name, const char* const (&names)[N], E* value) {
  for (std::size_t i = 0; i < N; ++i) {
    if (name == names[i]) {
      *value = static_cast<E>(i);
      return true;
    }
  }
  return false;
}

}  // namespace simucal
