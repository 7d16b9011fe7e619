// Shared helpers of the io unit tests: a scratch directory per test file and the message of a
// refused input.
#pragma once

#include <cstdint>
#include <filesystem>
#include <random>
#include <string>
#include <utility>

#include "poise/core/error.h"
#include "poise/core/types.h"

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

/// Random observer inputs: u (N×nu, unit normal) and y (N×ny, 1e-6 · unit normal), drawn in
/// that order from a std::mt19937_64 seeded with @p seed (what the observer sees does not need
/// to be physical).
inline std::pair<Matrix, Matrix> random_observer_inputs(Index N, Index nu, Index ny,
                                                        std::uint64_t seed) {
  std::mt19937_64 g(seed);
  std::normal_distribution<double> nd;
  Matrix u(N, nu), y(N, ny);
  for (Index i = 0; i < u.size(); ++i) u.data()[i] = nd(g);
  for (Index i = 0; i < y.size(); ++i) y.data()[i] = 1e-6 * nd(g);
  return {u, y};
}

}  // namespace poise::test
