// The process noise of the observer's design (observer.h): its intensity from the tuning and its
// discrete covariance over one sample (Van Loan). design_observer and the noise estimate from
// the innovations (als.h) both form it here.
#pragma once

#include "poise/observer/observer.h"

namespace poise::observer_internal {

/// Qn = B̃w Q B̃wᵀ + q_s B̃u B̃uᵀ of the augmented plant @p a, made symmetric.
Matrix process_noise_intensity(const AugmentedPlant& a, const Matrix& Q, double q_s);

/// The ZOH state matrix and the process noise covariance of x' = A x + w, w of intensity Qn,
/// over @p ts: exp([[−A, Qn], [0, Aᵀ]] Ts) = [[·, F12], [0, F22]], Ad = F22ᵀ, Qd = Ad F12.
struct DiscreteNoise {
  Matrix Ad;  ///< e^{A Ts}
  Matrix Qd;  ///< ∫₀^Ts e^{Aτ} Qn e^{Aᵀτ} dτ, symmetric
};
DiscreteNoise van_loan(const Matrix& A, const Matrix& Qn, double ts);

}  // namespace poise::observer_internal
