// The observer runtime's step kernels behind one narrow interface (private to poise_observer).
//
// The runtime (runtime.cc) computes the coefficients of a realization of the discrete current
// estimator; a kernel set packs them into one aligned buffer, with the state and the outputs,
// and steps that buffer. With v = [u(k−1); y(k)] and o = [ẑ(k); d̂(k)]:
//
//   modal:  x̃(k) = Λ x̃(k−1) + G v,        o = C x̃(k−1) + H v
//           (Λ real block diagonal: the 2×2 blocks [a b; −b a] of the complex pairs first, at
//           even positions, then the real poles)
//   dense:  [x̂(k); o] = K [u(k−1); y(k); x̂(k−1)]
//
// Two sets exist. The reference kernels (reference_kernels.cc) are portable C++ on Eigen's
// products and always compiled. The custom kernels (custom_kernels.cc: register-blocked
// products and the modal step on Eigen's packet layer, with AVX-512, AVX, SSE2 and NEON
// intrinsics where a packet needs a lane permutation) are compiled unless the CMake option
// POISE_NO_CUSTOM_KERNELS is on. build_kernels() is the set the runtime uses.
#pragma once

#include <string>

#include "poise/core/types.h"

namespace poise::observer_internal {

/// The sizes of one step.
struct StepSizes {
  Index n = 0, nu = 0, ny = 0, nz = 0, nd = 0;
  Index inputs() const { return nu + ny; }   ///< the entries of v = [u(k−1); y(k)]
  Index outputs() const { return nz + nd; }  ///< the entries of o = [ẑ(k); d̂(k)]
};

/// The modal realization's coefficients.
struct ModalCoefficients {
  StepSizes sizes;
  Index pairs = 0;     ///< complex pairs: Λ's 2×2 blocks on the states 0 … 2·pairs − 1
  Vector lambda_diag;  ///< n: Λ's diagonal
  Vector lambda_off;   ///< n: Λ(i, i xor 1) for i < 2·pairs, else 0
  Matrix G;            ///< n × (nu + ny): x̃'s columns of v
  Matrix H;            ///< (nz + nd) × (nu + ny): the outputs' columns of v
  Matrix C;            ///< (nz + nd) × n: the outputs' coefficients of x̃(k−1)
};

/// The dense realization's coefficients: K, (n + nz + nd) × (nu + ny + n), columns u, y, x̂.
struct DenseCoefficients {
  StepSizes sizes;
  Matrix K;
};

/// One step on a packed buffer (coefficients, state and outputs in @p work).
using StepFn = void (*)(double* work, const double* u_prev, const double* y);

/// A packed realization. work is aligned to Eigen's packet size; copying a PackedStep copies a
/// runtime (the offsets are relative).
struct PackedStep {
  Vector work;              ///< coefficients, then the state, then the outputs, then padding
  Index state_offset = 0;   ///< the state (x̃ or x̂, n entries) in work
  Index output_offset = 0;  ///< ẑ(k) then d̂(k) in work
  StepFn step = nullptr;    ///< the kernel
  std::string kernel;       ///< which kernel, for diagnostics ("custom split modal, n = 9")
};

/// A set of kernels.
struct KernelSet {
  const char* name;  ///< "reference" or "custom (AVX-512)" …
  /// Packs the modal form into @p out; false (out untouched) when no kernel of the set takes
  /// these sizes.
  bool (*pack_modal)(const ModalCoefficients& c, PackedStep& out);
  /// Packs the dense form (every size).
  PackedStep (*pack_dense)(const DenseCoefficients& c);
};

/// The portable kernels: the modal form for n + nz + nd ≤ kMaxModalRows, the dense form for any
/// size.
const KernelSet& reference_kernels();
/// The set the runtime uses: the custom kernels (which hand sizes beyond their own to the
/// reference kernels, so both sets take the same sizes), or the reference ones when the build
/// has POISE_NO_CUSTOM_KERNELS.
const KernelSet& build_kernels();

/// The largest n + nz + nd of a modal realization in either set: four packets of eight doubles,
/// the register budget of the custom modal step on AVX-512.
inline constexpr Index kMaxModalRows = 32;

}  // namespace poise::observer_internal
