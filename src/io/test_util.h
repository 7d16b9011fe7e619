// Shared helpers of the io unit tests: a scratch directory per test file and the message of a
// refused input.
#pragma once

#include <filesystem>
#include <string>

#include "poise/core/error.h"

namespace poise::test {

/// POISE_BINARY_DIR/test_tmp/<name>, created if missing.
inline std::filesystem::path scratch_dir(const std::string& name) {
  const std::filesystem::path d = std::filesystem::path(POISE_BINARY_DIR) / "test_tmp" / name;
  std::filesystem::create_directories(d);
  return d;
}

/// The message of the InvalidArgument that @p f throws, or @p none when it throws nothing.
template <class F>
std::string invalid_argument_message(F&& f, const std::string& none = "") {
  try {
    f();
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return none;
}

}  // namespace poise::test
