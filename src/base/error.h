// One error policy (docs/design.md): anything the data can cause is an
// InputError whose message names the file, the line (when there is one)
// and the problem; a computation on accepted input that cannot give a
// usable result (a solve Ceres ends with an unusable solution) is a
// NumericalError. tools/ print either on one line and exit non-zero (2 and
// 3, tools/simucal_main.cc). Programmer errors are glog CHECKs.
#pragma once

#include <stdexcept>
#include <string>

namespace simucal {

class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
  // "FILE:LINE: message" (line 0: "FILE: message").
  InputError(const std::string& file, int line, const std::string& message)
      : std::runtime_error(Format(file, line, message)) {}

  static std::string Format(const std::string& file, int line, const std::string& message) {
    if (line > 0) return file + ":" + std::to_string(line) + ": " + message;
    return file + ": " + message;
  }
};

// Not bad input: the numbers went wrong on input that passed every check.
class NumericalError : public std::runtime_error {
 public:
  explicit NumericalError(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace simucal
