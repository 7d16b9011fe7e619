/// @file
/// A stabilization diagram from a linear-in-the-parameters estimator: the poles of every model
/// order in one pass, clustered across orders into the physical modes (docs/identification.md,
/// "Model order from the data").
///
/// Purpose. The number of modes k of the structured fit (fit_modal) is what modal analysis reads
/// off a stabilization diagram: the poles of rational models of increasing order, of which the
/// physical ones stay put (frequency, damping, mode shape) while those that fit noise or the
/// background wander. This file builds that diagram with the polyreference least-squares
/// complex-frequency-domain estimator (pLSCF, "PolyMAX") [1], [2].
///
/// Model (right matrix fraction, [1] eq. (2)). With m_r references (the smaller side of the
/// p × m FRF: the inputs when m ≤ p, else the outputs, by transposing) and z = e^{jωΔt},
///
///     H(ω) = B(z) A(z)⁻¹,   A(z) = Σ_{r=0}^{n} z^r α_r (α_r ∈ ℝ^{m_r×m_r}),
///     B_o(z) = Σ_{r=0}^{n} z^r β_{o,r} (β_{o,r} ∈ ℝ^{1×m_r}) for every output o,
///
/// with Δt = 1 / (2·1.05 f_L) (f_L the highest line), which spreads the lines over the upper
/// half of the unit circle, the conditioning that the z-domain basis is chosen for ([1] §2);
/// poles above 1.02 f_L are not physical in the diagram (they would alias; a mode above the band
/// is tested by the order search, model_order.h). The model order (number of poles) is n·m_r,
/// with n ≤ 100.
///
/// Cost (linearized, [1] eqs. (4)–(9)): Σ_o Σ_k w_o(k)² ‖B_o(z_k) − H_o(z_k) A(z_k)‖², with
/// the weight w_o(k) = 1/σ_o(k), σ_o² the mean variance of output o's entries (the FRF's
/// covariance), or 1/‖H_o(f_k)‖ without covariance. Eliminating the numerators gives the reduced
/// normal equations
///
///     M = Σ_o (T_o − S_oᵀ R_o⁻¹ S_o),   R_o = Re(X_oᴴX_o), S_o = Re(X_oᴴY_o), T_o = Re(Y_oᴴY_o),
///
/// whose entries are Toeplitz in the power index (they depend on z_k^{s−r} only), so they are
/// formed once for the highest order from 2n + 1 sums over the lines, and every lower order
/// takes their leading blocks. With α_n = I (the constraint that removes the scale; [1] eq.
/// (10)), α_{0…n−1} = −M_aa⁻¹ M_an, and the poles are the eigenvalues μ of the block companion
/// matrix of A(z), λ = ln(μ)/Δt, f = |λ|/2π, ζ = −Re λ / |λ|; the first block of each
/// eigenvector is the pole's participation vector l (its mode shape on the references).
/// Cost: O(K·n·m_r²·p) for the sums, O(n⁴ m_r³ / …) for the orders (one (n m_r)³ eigenvalue
/// problem per order).
///
/// Diagram and clusters. A pole of order n is *physical* when it lies in the allowed band
/// [f_1 (1 + band_margin), min(1.02 f_L, f_L·max_extrapolation, fs/2)) (f_1, f_L the lowest and
/// highest fitted line, fs the records' sample rate: no mode at or above Nyquist) with
/// min_damping ≤ ζ ≤ max_damping. It is *stable* when a physical pole of order n − 1 (or
/// n − 2: one order may miss it) agrees within freq_tolerance (relative) in frequency,
/// damping_tolerance (relative) in damping and has MAC(l, l') ≥ min_mac; each pole links to at
/// most one predecessor and each predecessor to at most one pole, the closest pairs first (so
/// two close modes keep two chains). A chain of linked poles is a cluster; a cluster is a mode
/// when it holds at least min_cluster_size poles (default max(4, ¼ of the orders)). Two mode
/// clusters that agree within freq_tolerance and have MAC ≥ min_mac at a common order are one
/// mode (a pole split in two), the longer kept. A mode's frequency and damping are the medians
/// of the upper half of its chain (the highest orders, where the estimates have settled).
///
/// Failure. Throws InvalidArgument for bad options or fewer than 4 lines in the band. An order
/// whose normal equations are singular is skipped (StabilizationOrder::ok false).
///
/// [1] B. Peeters, H. Van der Auweraer, P. Guillaume, J. Leuridan, "The PolyMAX frequency-domain
///     method: a new standard for modal parameter estimation?", Shock and Vibration 11(3–4),
///     2004, doi:10.1155/2004/523692.
/// [2] P. Guillaume, P. Verboven, S. Vanlanduit, H. Van der Auweraer, B. Peeters, "A
///     poly-reference implementation of the least-squares complex frequency-domain estimator",
///     Proc. IMAC XXI, 2003.
#pragma once

#include <string>
#include <vector>

#include "poise/ident/frf_estimate.h"

namespace poise {

/// Options of the stabilization diagram.
struct StabilizationOptions {
  /// Highest model order (number of poles n·m_r). 0: what the lines allow, n·m_r ≤ K/2 (K lines
  /// in the band: two lines per pole), at most kDefaultMaxPoles.
  Index max_order = 0;
  double f_min_hz = 0.0;           ///< lowest line used (≤ 0: no limit)
  double f_max_hz = 0.0;           ///< highest line used (≤ 0: no limit)
  double band_margin = 0.02;       ///< physical: f ≥ f_1 (1 + band_margin)
  double max_extrapolation = 1.5;  ///< physical: f ≤ f_L · max_extrapolation (and < fs/2)
  double min_damping = 1e-4;       ///< physical: ζ ≥ min_damping
  double max_damping = 0.2;        ///< physical: ζ ≤ max_damping
  double freq_tolerance = 0.01;    ///< stable: relative frequency change across orders
  double damping_tolerance = 0.3;  ///< stable: relative damping change across orders
  double min_mac = 0.9;            ///< stable: MAC of the participation vectors
  /// A cluster with at least this many poles is a mode; 0: max(4, ⌈orders/4⌉).
  Index min_cluster_size = 0;
  /// Throws InvalidArgument naming the field when an option is out of range.
  void validate() const;
};

/// The default cap on the model order (poles) of the diagram: 160, i.e. up to 80 modes.
inline constexpr Index kDefaultMaxPoles = 160;

/// One pole of the diagram.
struct DiagramPole {
  Index order = 0;        ///< model order n·m_r of the model it belongs to
  double freq_hz = 0.0;   ///< |λ|/2π
  double damping = 0.0;   ///< −Re λ/|λ|
  bool physical = false;  ///< in the physical band with physical damping (file comment)
  bool stable = false;    ///< linked to a pole of a lower order
  Index cluster = -1;     ///< index into StabilizationDiagram::clusters, −1: in none
  CVector participation;  ///< l (m_r), unit norm
};

/// A chain of poles linked across orders.
struct PoleCluster {
  double freq_hz = 0.0;      ///< median over the upper half of the chain
  double damping = 0.0;      ///< median over the upper half of the chain
  Index first_order = 0;     ///< the lowest model order of the chain
  Index last_order = 0;      ///< the highest model order of the chain
  Index size = 0;            ///< poles in the chain
  bool mode = false;         ///< size ≥ min_cluster_size (and not merged into another)
  std::vector<Index> poles;  ///< indices into StabilizationDiagram::poles, by order
};

/// The orders the diagram holds.
struct StabilizationOrder {
  Index order = 0;  ///< n·m_r
  bool ok = true;   ///< the normal equations could be solved
};

/// The diagram: every pole of every order, the clusters and the modes.
struct StabilizationDiagram {
  Index references = 0;                    ///< m_r
  bool transposed = false;                 ///< the outputs were the references
  double dt = 0.0;                         ///< Δt of z = e^{jωΔt} (s)
  double band_hz[2] = {0.0, 0.0};          ///< lowest and highest line used
  double allowed_hz[2] = {0.0, 0.0};       ///< the physical band
  Index min_cluster_size = 0;              ///< the rule's threshold
  std::vector<StabilizationOrder> orders;  ///< the orders n·m_r, n = 1 … N
  std::vector<DiagramPole> poles;          ///< every pole (Im λ > 0) of every order, by order
  std::vector<PoleCluster> clusters;       ///< the chains of linked physical poles
  /// Indices into clusters of the modes, by increasing frequency.
  std::vector<Index> modes;
  std::string rule;  ///< the rule with its numbers, one line
};

/// The diagram of the file comment.
StabilizationDiagram stabilization_diagram(const FrfEstimate& frf,
                                           const StabilizationOptions& options = {});

}  // namespace poise
