/// @file
/// The rigid-body rank and the number of flexible modes of the structured model, chosen from
/// the data (docs/method.md §7, docs/identification.md "Model order from the data").
///
/// Purpose. fit_modal needs k, the number of resonant modes, and the rank r of M_inv. Modal
/// analysis reads k off a stabilization diagram: the poles of a linear estimator at every order,
/// of which the physical ones stay put as the order grows. On high-SNR data no low-order model
/// lies inside the 95 % bounds everywhere, so a goodness-of-fit test alone would keep adding
/// modes; and a greedy search that adds one mode at a time (at the largest residual peak) can
/// stall on close pairs. Here the diagram proposes all modes at once and the structured fit
/// refines them together.
///
/// Method.
///   1. The stabilization diagram (stabilization_diagram, pLSCF over every order up to what the
///      lines allow, weighted by the FRF's variance): its mode clusters, in the physical band
///      (never at or above fs/2), are the candidate modes, with their frequency and damping.
///   2. The rigid-body rank (FitOptions::rigid_rank unset): the linear fits at the candidate
///      poles (fit_at_poles) of rank r = 0, 1, …, min(p, m), scored by the bound-normalized
///      cost χ²(r) (below) on the lines below half the first mode when there are enough (≥ 5 and
///      a tenth of the band), else on all; the rank is the smallest r that no higher rank r' beats
///      by χ²(r') ≤ max_cost_ratio·χ²(r). A 1/s² direction the model lacks leaves its whole
///      low-frequency response as misfit, so the rule finds a clear rigid body at a
///      signal-to-noise ratio where a test on the whitened singular values of M̂ does not.
///   3. The structured fit: fit_modal with the candidates as start values (frequency and
///      damping) and the rank of step 2: variable projection refines all modes together, with
///      the covariance weights of FitOptions. Modes that the refinement moves out of the physical
///      band, or onto each other (within merge_tolerance), are dropped and the fit repeated.
///   3b. A mode above the band (not with a fixed order): the diagram cannot see a resonance
///      above the highest line f_L (only its quasi-static tail 1/(f_i² − f²) reaches the band,
///      and the lines do not determine its damping), yet near the band the compliance D cannot
///      follow that tail. Twelve frequencies in (1.02 f_L, allowed_hi] are tried at fixed poles
///      (linear fits); the best is refined with the others and kept when χ² drops to at most
///      max_cost_ratio of the model without it and every mode stays physical; at most two.
///   4. P1 = fit_rigid_compliance at the same rank, and the table: P1 and the chosen model.
///
///     χ²(model) = Σ_lines Σ_ij |P̂_ij(f_l) − P_ij(f_l)|² / var(P̂_ij(f_l)),
///
/// the misfit in units of the FRF's own noise variance (with no covariance: the relative misfit
/// |P̂_ij − P_ij|² / |P̂_ij|²), compared in the domain the model was fitted in (its ZOH
/// discretization at the FRF's sample rate when FitOptions::sampled_zoh).
///
/// A fixed order (num_modes set): the longest chains of the diagram (modes first), then
/// fit_modal's own grid search for what the diagram does not supply.
///
/// Failure. Throws what the fits and the diagram throw (InvalidArgument for bad options or an
/// FRF without groups u/y). A refinement that fails falls back to the linear fit at the
/// candidate poles, with its status in the table.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "poise/ident/fit.h"
#include "poise/ident/stabilization.h"

namespace poise {

/// Options of the order search; see the file comment for the rule.
struct OrderSearchOptions {
  /// At most this many modes are kept (the longest chains of the diagram); 0: no limit.
  Index max_modes = 0;
  /// A fixed number of modes instead of the diagram's choice (unset: from the data).
  std::optional<Index> num_modes;
  FitOptions fit;  ///< band, weights, rank; num_modes and the start values are set by the search
  /// The diagram's options; its band is FitOptions' band.
  StabilizationOptions diagram;
  double max_cost_ratio = 0.5;    ///< rank rule: a higher rank must reach this χ² ratio
  double merge_tolerance = 1e-3;  ///< refined modes closer than this (relative) are one
  /// Throws InvalidArgument naming the field when an option is out of range.
  void validate() const;
};

/// One row of the table: a fit of the search.
struct OrderCandidate {
  Index num_modes = 0;                       ///< k, the flexible modes of the fit
  FitStatus status = FitStatus::kConverged;  ///< how the fit ended
  double normalized_cost = 0.0;              ///< χ² (see the file comment)
  double cost_ratio = 0.0;                   ///< χ² over the previous row's (0 for the first)
  /// Share of all elements and lines where |P̂ − P| is within the 95 % radius (0 without
  /// covariance).
  double fraction_within_bound = 0.0;
  std::vector<FittedMode> modes;  ///< k modes, by increasing frequency
  /// Per mode: in the physical band with physical damping.
  std::vector<bool> physical;
  /// Per mode: on a mode cluster of the diagram (within its frequency tolerance).
  std::vector<bool> stable;
  bool accepted = false;  ///< the chosen model
  std::string verdict;    ///< one line: what the row is
};

/// The rank rule's scores: χ² of the linear fit at the candidate poles for r = 0 … max.
struct RankScore {
  Index rank = 0;                ///< r
  double normalized_cost = 0.0;  ///< χ²(r) of the linear fit at the candidate poles
  double cost_ratio = 0.0;       ///< χ²(r)/χ²(r − 1) (0 for r = 0)
  bool accepted = false;         ///< the chosen rank
};

/// What the search found.
struct OrderSearchResult {
  Index chosen_modes = 0;              ///< k of the chosen model
  Index rigid_rank = 0;                ///< the rank used by every fit
  StabilizationDiagram diagram;        ///< the poles of every order, the clusters, the modes
  std::vector<RankScore> rank_scores;  ///< empty when the rank was given
  std::string rank_decision;           ///< one line: the rank and why
  std::vector<OrderCandidate> table;   ///< P1, then the chosen model (when k ≥ 1)
  std::vector<FitResult> fits;         ///< the fits of the table, same order
  std::string rule;                    ///< the rule with its numbers, one line
  std::string decision;                ///< one line: the chosen order and why
  double band_hz[2] = {0.0, 0.0};      ///< the fitted lines' band
  /// P1 (fits.front()).
  const FitResult& p1() const { return fits.front(); }
  /// The chosen fit (fits.back(); P1 when no mode was chosen).
  const FitResult& chosen() const { return fits.back(); }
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
