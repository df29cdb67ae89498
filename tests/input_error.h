// The message of the InputError a piece of code throws, for the tests of
// bad input (one helper instead of a copy per test file).
#pragma once

#include <functional>
#include <string>

#include <gtest/gtest.h>

#include "src/base/error.h"

namespace simucal::testing_errors {

// The message of the InputError that f throws ("" and a failure if none).
inline std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError thrown";
  return "";
}

}  // namespace simucal::testing_errors
