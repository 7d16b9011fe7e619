/// @file
/// The number of flexible modes of the structured model, chosen from the data (docs/method.md
/// §7, docs/identification.md "Model order from the data").
///
/// Purpose. fit_modal needs k, the number of resonant modes. On high-SNR data no low-order
/// model lies inside the 95 % bounds everywhere (the modes above the band, the sampled
/// actuator and sensor dynamics), so a plain goodness-of-fit test would keep adding modes; and
/// an added "mode" can always absorb part of that systematic misfit. A physical mode is
/// recognized the way a stabilization diagram in modal analysis does it: it lowers the misfit
/// decisively, it lies inside the measured band as a lightly damped resonance, and it stays put
/// when the model order grows.
///
/// Method. Fits of k = 0, 1, …, K + 1 modes (K = max_modes; k = 0 is P1 = M_inv/s² + D of
/// fit_rigid_compliance, k ≥ 1 fit_modal), all with the rigid-body rank of the k = 0 fit (chosen
/// from the data there unless given). The fits are nested: fit k starts from the modes of fit
/// k − 1 and one new mode at the largest residual peak of fit k − 1 that is none of them (fit 1
/// starts from fit_modal's own grid search). Each fit is scored by its bound-normalized cost
///
///     χ²(k) = Σ_lines Σ_ij |P̂_ij(f_l) − P_ij(f_l; θ_k)|² / var(P̂_ij(f_l)),
///
/// the misfit in units of the FRF's own noise variance (with no covariance: the relative
/// misfit |P̂_ij − P_ij|² / |P̂_ij|²). The model is compared in the domain it was fitted in (its
/// ZOH discretization at the FRF's sample rate when FitOptions::sampled_zoh). Order k is
/// accepted over k − 1 when all of
///
///   1. (significance) χ²(k) ≤ max_cost_ratio · χ²(k − 1): the added mode removes at least
///      that share of the misfit (default: half). A mode fitted to noise lowers χ² by about its
///      number of parameters, 2 + p + m − 1 out of 2·L·p·m, far from a halving;
///   2. (physical) every mode of fit k lies in [f_1·(1 + band_margin), f_L·max_extrapolation]
///      (f_1, f_L the lowest and highest fitted line), with min_damping ≤ ζ ≤ max_damping: an
///      overdamped pole that shapes the background, or an undamped one that fits a single
///      line, is not a mode. A mode may lie a little above the band: the quasi-static tail of a
///      resonance at f_i varies over the band as 1/(f_i² − f²), which the constant compliance D
///      cannot follow while f_i is near f_L (at f_i = 1.5 f_L the tail still changes by about
///      80 % over the band); further out it is indistinguishable from D and is not kept;
///   3. (stable) every mode of fit k is found again in fit k + 1 within freq_tolerance in
///      frequency and damping_tolerance (relative) in damping, as the poles of a stabilization
///      diagram that persist across orders;
///
/// and the chosen order is the last accepted one of the sequence k = 1, 2, … (the search stops
/// at the first rejected order). Fit K + 1 only checks the stability of order K.
///
/// Failure. Throws what the fits throw (InvalidArgument for bad options or an FRF without
/// groups u/y). A fit that fails (FitStatus::kFailed) rejects its order.
#pragma once

#include <string>
#include <vector>

#include "poise/ident/fit.h"

namespace poise {

/// Options of the order search; see the file comment for the rule.
struct OrderSearchOptions {
  Index max_modes = 6;             ///< K: orders 0 … K can be chosen (K + 1 is fitted too)
  FitOptions fit;                  ///< band, weights, rank; num_modes is set by the search
  double max_cost_ratio = 0.5;     ///< rule 1: χ²(k)/χ²(k − 1) at most this
  double max_damping = 0.2;        ///< rule 2: ζ at most this
  double min_damping = 1e-4;       ///< rule 2: ζ at least this
  double band_margin = 0.02;       ///< rule 2: relative margin above the lowest line
  double max_extrapolation = 1.5;  ///< rule 2: modes up to this multiple of the highest line
  double freq_tolerance = 0.01;    ///< rule 3: relative frequency change across orders
  double damping_tolerance = 0.5;  ///< rule 3: relative damping change across orders
  /// Throws InvalidArgument naming the field when an option is out of range.
  void validate() const;
};

/// One row of the stabilization table: the fit with k modes.
struct OrderCandidate {
  Index num_modes = 0;                       ///< k, the flexible modes of the fit
  FitStatus status = FitStatus::kConverged;  ///< how the fit ended
  double normalized_cost = 0.0;              ///< χ²(k) (see the file comment)
  double cost_ratio = 0.0;                   ///< χ²(k)/χ²(k − 1) (0 for k = 0)
  /// Share of all elements and lines where |P̂ − P| is within the 95 % radius (0 without
  /// covariance).
  double fraction_within_bound = 0.0;
  std::vector<FittedMode> modes;  ///< k modes, by increasing frequency
  /// Per mode: in the allowed range of frequency and damping (rule 2).
  std::vector<bool> physical;
  /// Per mode: found again in fit k + 1 (rule 3); false in the last row.
  std::vector<bool> stable;
  bool accepted = false;  ///< this order passed rules 1–3 (k = 0 is always accepted)
  std::string verdict;    ///< one line: why it was accepted or rejected
};

/// What the search found.
struct OrderSearchResult {
  Index chosen_modes = 0;             ///< k of the chosen model
  Index rigid_rank = 0;               ///< the rank used by every fit
  std::vector<OrderCandidate> table;  ///< k = 0 … K + 1 (the stabilization table)
  std::vector<FitResult> fits;        ///< the fits of the table, same order
  std::string rule;                   ///< the rule with its numbers, one line
  std::string decision;               ///< one line: the chosen order and why
  double band_hz[2] = {0.0, 0.0};     ///< the fitted lines' band
  /// The chosen fit (fits[chosen_modes]).
  const FitResult& chosen() const { return fits[static_cast<size_t>(chosen_modes)]; }
};

/// χ²(k) of a fitted model against the FRF on the lines FitOptions selects (see the file
/// comment); also returns the share of elements and lines within the 95 % radius in
/// @p fraction_within_bound when not null.
double normalized_fit_cost(const FrfEstimate& frf, const StandardPlant& model,
                           const FitOptions& options, double* fraction_within_bound = nullptr);

/// The order search of the file comment.
OrderSearchResult select_model_order(const FrfEstimate& frf,
                                     const OrderSearchOptions& options = {});

}  // namespace poise
