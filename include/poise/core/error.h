/// @file
/// Errors and argument checks shared by every layer.
///
/// Caller mistakes (wrong shapes, non-finite data, a bad option) throw poise::InvalidArgument,
/// whose message names the argument, says what was expected and what came. Outcomes that depend
/// on the data (not stabilizable, no convergence) are reported in result structs with a status;
/// the convenience wrappers turn a failed status into poise::ComputationError.
#pragma once

#include <stdexcept>
#include <string>

#include "poise/core/types.h"

namespace poise {

/// A caller mistake: an argument of the wrong shape or value. Derived from
/// std::invalid_argument (Python: ValueError).
class InvalidArgument : public std::invalid_argument {
 public:
  /// @p what: the message, naming the argument, what was expected and what came.
  explicit InvalidArgument(const std::string& what) : std::invalid_argument(what) {}
};

/// A computation that could not deliver a valid result for the data it was given
/// (Python: RuntimeError). Specific failures derive from it.
class ComputationError : public std::runtime_error {
 public:
  /// @p what: the message, saying what failed and why.
  explicit ComputationError(const std::string& what) : std::runtime_error(what) {}
};

/// Throws InvalidArgument with @p message when @p condition is false.
#define POISE_THROW_UNLESS(condition, message)                 \
  do {                                                         \
    if (!(condition)) throw ::poise::InvalidArgument(message); \
  } while (false)

/// "3×4": the shape of a matrix for error messages.
std::string shape_string(Index rows, Index cols);

/// Throws InvalidArgument "NAME: expected R×C, got r×c" unless @p m has the given shape.
/// A negative @p rows or @p cols accepts any size in that dimension.
void require_shape(const std::string& name, const Matrix& m, Index rows, Index cols);
/// Throws InvalidArgument unless @p m is square; returns its size.
Index require_square(const std::string& name, const Matrix& m);
/// Throws InvalidArgument naming @p name unless every entry of @p m is finite.
void require_finite(const std::string& name, const Matrix& m);
/// The same for a complex matrix: both parts of every entry finite.
void require_finite(const std::string& name, const CMatrix& m);
/// Throws InvalidArgument unless @p m is symmetric to relative tolerance @p rtol
/// (‖m − mᵀ‖₁ ≤ rtol·‖m‖₁).
void require_symmetric(const std::string& name, const Matrix& m, double rtol = 1e-10);

}  // namespace poise
