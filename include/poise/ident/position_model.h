/// @file
/// A position-dependent model of a flexible stage from experiments at several positions of the
/// disturbance input d and the performance output z (a moving point of interest under a moving
/// hood), after Voorhoeve, de Rozario, Aangenent and Oomen, "Identifying position-dependent
/// mechanical systems: a modal approach applied to a flexible wafer stage", IEEE Trans. Control
/// Syst. Technol. 29(1), 2021 (docs/method.md §9). Two steps:
///
///   1. One modal fit over all positions with shared poles. The actuators u and the sensors y do
///      not move, so the sensor rows of the K experiments at positions ρ_1 … ρ_K form one FRF
///      y × [u; d(ρ_1); …; d(ρ_K)] (P̂_yu averaged over the positions), every element of it
///      measured: fit_modal on it gives the shared mode frequencies and damping, the shared
///      sensor vectors c_y,j and actuator vectors b_u,j of every mode j (the r rigid-body modes
///      of rank M_inv first; a mode that the actuators do not excite but the hood does is found
///      too), the position-wise input entries b_d,j(ρ_k) and compliances D_yd(ρ_k). With those
///      fixed, the z-row of experiment k, [P̂_zu P̂_zd](ρ_k), is linear in the position-wise
///      output entries c_z,j(ρ_k) and the compliances D_zu(ρ_k), D_zd(ρ_k):
///
///          P_zi(ρ_k, f) = Σ_j c_z,j(ρ_k) β_j(f) b_i,j + D_zi(ρ_k),   i ∈ {u_1 … u_nu, d(ρ_k)},
///
///      β_j the (ZOH-sampled, FitOptions::sampled_zoh) basis 1/s² of a rigid mode or
///      1/(s² + 2ζ_jω_j s + ω_j²) of a flexible one; solved by weighted real least squares over
///      the fit band, each line weighted by (f_1/f)/‖[P̂_zu P̂_zd](f)‖ (the fit's first-pass
///      weight).
///   2. Interpolation. Every position-wise entry θ(ρ) ∈ {c_z,j, D_zu,i, b_d,j, D_yd,i, D_zd} is
///      a tensor-product polynomial Σ_{a ≤ n_x, b ≤ n_y} α_ab T_a(x̃) T_b(ỹ) in the coordinates
///      scaled to [−1, 1] over the identified positions (T the Chebyshev polynomials), fitted by
///      least squares to the K values (exact interpolation on an (n_x+1)×(n_y+1) grid).
///
/// P(ρ) is realized in coordinates that do not depend on ρ: a 2-state block per mode (position,
/// velocity), inputs into the velocity, outputs from the position, so that only B_d(ρ), C_z(ρ)
/// and the feedthroughs D_zu(ρ), D_yd(ρ), D_zd(ρ) move: a state estimate carries over from one
/// position's observer to another's (poise/observer/scheduled.h).
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "poise/core/standard_plant.h"
#include "poise/ident/fit.h"
#include "poise/ident/frf_estimate.h"
#include "poise/ident/model_order.h"

namespace poise {

/// The FRF measured with the identification actuator (input d) and sensor (output z) at one
/// position: inputs [u; d] (nd = 1), outputs [y; z] (nz = 1), the same lines at every position.
struct PositionFrf {
  /// x of the position (m).
  double x_m = 0.0, y_m = 0.0;  ///< y of the position (m)
  FrfEstimate frf;              ///< the FRF measured there
};

/// Options of fit_position_model.
struct PositionFitOptions {
  /// The shared modal fit: num_modes (k ≥ 0; 0 fits rigid body + compliance), band, rank.
  FitOptions fit;
  /// Polynomial degree per axis; −1: the number of distinct x (y) positions − 1, at most 3.
  Index degree_x = -1, degree_y = -1;  ///< the degree in y, as degree_x
};

/// The parts of a PositionModel as a file stores them (docs/formats.md,
/// "Position-dependent model"); PositionModel::from_parts checks and assembles them.
struct PositionModelParts {
  Index rigid_rank = 0;  ///< r, the number of rigid-body modes
  /// Flexible mode frequencies (Hz), one per flexible mode.
  Vector freq_hz, damping;       ///< damping ratios ζ_j, as freq_hz
  Matrix Cy;                     ///< shared sensor vectors c_y,j (ny × modes), rigid first
  Matrix Bu;                     ///< shared actuator vectors b_u,j as rows (modes × nu)
  Matrix Dyu;                    ///< D_yu (ny × nu)
  Matrix positions;              ///< the identified positions (K × 2, m)
  Matrix identified_parameters;  ///< the entries fitted there (K × parameters)
  Index degree_x = 0;            ///< degree n_x of the interpolation in x
  Index degree_y = 0;            ///< degree n_y of the interpolation in y
  /// Interpolation coefficients ((n_x + 1)(n_y + 1) × parameters, term a + (n_x + 1)·b).
  Matrix coefficients;
  /// The scaling {c_x, s_x, c_y, s_y} (m), s_x and s_y > 0.
  std::array<double, 4> scaling{0.0, 1.0, 0.0, 1.0};
  FitReport shared_fit;  ///< the shared fit's report, as far as it is known
};

/// The fitted position-dependent model; immutable.
class PositionModel {
 public:
  PositionModel() = default;
  /// A model from its stored parts. Throws InvalidArgument naming the part when a size does
  /// not match the others (modes = rigid_rank + freq_hz entries; parameters = 2·modes + nu +
  /// ny + 1), an entry is not finite, a frequency or damping is not > 0 / ≥ 0, a degree is
  /// outside 0 … 8 or a scale is not > 0.
  static PositionModel from_parts(const PositionModelParts& parts);
  /// The parts of this model (from_parts(parts()) gives the same model).
  PositionModelParts parts() const;
  Index nu() const { return Bu_.cols(); }           ///< actuator inputs u
  Index ny() const { return Cy_.rows(); }           ///< sensor outputs y
  Index rigid_rank() const { return rigid_rank_; }  ///< r, the number of rigid-body modes
  /// Modes of the model, rigid first: rigid_rank() + num_flexible().
  Index num_modes() const { return Cy_.cols(); }
  Index num_flexible() const { return num_modes() - rigid_rank_; }  ///< flexible modes
  /// Flexible mode frequencies (Hz) and damping ratios, shared by every position.
  const Vector& freq_hz() const { return freq_hz_; }
  const Vector& damping() const { return damping_; }  ///< damping ratios ζ_j, as freq_hz()
  /// The shared sensor vectors c_y,j (ny × modes) and actuator vectors b_u,j (modes × nu) and
  /// the sensor compliance D_yu (ny × nu).
  const Matrix& Cy() const { return Cy_; }
  const Matrix& Bu() const { return Bu_; }    ///< b_u,j as rows (modes × nu)
  const Matrix& Dyu() const { return Dyu_; }  ///< D_yu (ny × nu)
  /// The position-wise entries, in the order [c_z (modes); D_zu (nu); b_d (modes); D_yd (ny);
  /// D_zd]: num_parameters() of them.
  Index num_parameters() const { return 2 * num_modes() + nu() + ny() + 1; }
  /// The entries at (x, y) from the interpolation.
  Vector parameters_at(double x_m, double y_m) const;
  /// The entries fitted at the identified positions (K × num_parameters()), before
  /// interpolation.
  const Matrix& identified_parameters() const { return identified_; }
  /// The identified positions (K × 2, m).
  const Matrix& positions() const { return positions_; }
  /// The interpolation: coefficients (terms × num_parameters(), term a + (n_x + 1)·b for
  /// T_a(x̃) T_b(ỹ)) and the scaling x̃ = (x − c_x)/s_x, ỹ = (y − c_y)/s_y as {c_x, s_x, c_y, s_y}.
  const Matrix& coefficients() const { return coefficients_; }
  /// The scaling {c_x, s_x, c_y, s_y} (m).
  std::array<double, 4> scaling() const { return {cx_, sx_, cy_, sy_}; }
  /// Degrees n_x, n_y of the interpolating polynomials.
  Index degree_x() const { return dx_; }
  Index degree_y() const { return dy_; }  ///< n_y
  /// The continuous model at (x, y): inputs [u; d], outputs [y; z], 2·num_modes() states in
  /// coordinates shared by every position (file comment).
  StandardPlant plant_at(double x_m, double y_m) const;
  /// The same from given entries (num_parameters()).
  StandardPlant plant_from(const Vector& parameters) const;
  /// The shared fit of step 1 (its report: cost, rank decision, modes).
  const FitReport& shared_fit() const { return shared_fit_; }

 private:
  friend PositionModel fit_position_model(const std::vector<PositionFrf>&,
                                          const PositionFitOptions&);
  Index rigid_rank_ = 0, dx_ = 0, dy_ = 0;
  Vector freq_hz_, damping_;
  Matrix Cy_, Bu_, Dyu_;
  Matrix positions_, identified_, coefficients_;      // coefficients: terms × parameters
  double cx_ = 0.0, sx_ = 1.0, cy_ = 0.0, sy_ = 1.0;  // x̃ = (x − cx)/sx
  FitReport shared_fit_;
};

/// Fits the model of the file comment. Throws InvalidArgument naming the position when the
/// FRFs differ in their lines or channels, have more than one d or z, or when the positions do
/// not determine the polynomials (fewer distinct positions than terms, or collinear ones).
PositionModel fit_position_model(const std::vector<PositionFrf>& frfs,
                                 const PositionFitOptions& options = {});

/// The number of modes of the shared fit, from the data: the modes that the stabilization rules
/// of select_model_order accept in the full FRF of the position nearest the centre of the
/// positions, or in the hood's column [P̂_yd; P̂_zd] of any position (one input: rigid-body
/// rank 1). A mode that the actuators do not excite, or that has a node at one position, is
/// seen where the hood excites it. A one-column fit places a mode less precisely (it absorbs
/// its neighbours), so modes within kPositionModeMerge of the lowest of a group are one start
/// value, the group's median; a group is kept when the centre's full FRF has it or the hood
/// columns of at least two positions do (a chain that one column's noise forms is not a mode:
/// in the portable build one position's column once gave nine); the shared fit then places
/// them. (A search on step 1's stacked
/// FRF instead finds too few: on the default stage its residual's largest peak lies at the
/// lowest line, where the nested fit places a spurious mode, and the misfit of all columns hides
/// a mode that lives in a few; docs/method.md §9.)
inline constexpr double kPositionModeMerge = 0.05;
/// The modes that choose_position_modes chose for the shared fit, with the searches behind them.
struct PositionOrder {
  Index centre = 0;                 ///< index of the position whose full FRF was searched
  Index rigid_rank = 0;             ///< the centre search's rigid-body rank
  std::vector<Index> per_position;  ///< the order chosen in each position's hood column
  Vector freq_hz;                   ///< the merged modes: the shared fit's start values (Hz)
  std::string centre_decision;      ///< the centre search's decision, one line
};
/// @p centre, when given, is the search already done on the centre position's full FRF (the
/// measured-data chain's) and is not repeated.
PositionOrder choose_position_modes(const std::vector<PositionFrf>& frfs,
                                    const OrderSearchOptions& options = {},
                                    const OrderSearchResult* centre = nullptr);

/// The median relative error |P̂_ij − P_ij| / |P̂_ij| of @p model against @p measured (the
/// position-wise elements P_zu, P_yd and P_zd at the measurement's position) over its lines in
/// [f_min_hz, f_max_hz], the model ZOH-sampled at the FRF's rate (as measured) when fs_hz > 0.
/// Also gives every element's error per line in @p errors when not null.
double position_model_error(const PositionModel& model, const PositionFrf& measured,
                            double f_min_hz, double f_max_hz,
                            std::vector<double>* errors = nullptr);

}  // namespace poise
