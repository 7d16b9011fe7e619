/// @file
/// Finite-element model of a free-free rectangular Kirchhoff plate with conforming
/// Bogner–Fox–Schmit (BFS) rectangles, and its modal solution.
///
/// Each node carries four degrees of freedom (w, ∂w/∂x, ∂w/∂y, ∂²w/∂x∂y); the element
/// displacement is the tensor product of cubic Hermite polynomials in x and y (16 dofs), which is
/// C¹-conforming on rectangular meshes, so the Rayleigh–Ritz frequencies converge from above.
///
///   strain energy   U = ½ ∫ κᵀ D κ dA,   κ = (w_xx, w_yy, 2 w_xy),
///                   D = E h³ / (12 (1 − ν²)) · [[1, ν, 0], [ν, 1, 0], [0, 0, (1 − ν)/2]]
///   kinetic energy  T = ½ ∫ ρ h ẇ² dA  (+ ½ ∫ ρ h³/12 (ẇ_x² + ẇ_y²) dA with rotary inertia)
///
/// References:
/// [1] F. K. Bogner, R. L. Fox, L. A. Schmit, "The generation of interelement-compatible
///     stiffness and mass matrices by the use of interpolation formulas", Proc. Conf. Matrix
///     Methods in Structural Mechanics, Wright-Patterson AFB, 1965, pp. 397–443.
/// [2] A. W. Leissa, "Vibration of Plates", NASA SP-160, 1969, §4.4 (completely free plates).
#pragma once

#include <Eigen/SparseCore>
#include <array>
#include <string>

#include "poise/core/types.h"
#include "poise/stage/stage_config.h"

namespace poise {

/// Sparse real matrix (Eigen, column-major) of the FE stiffness and mass matrices.
using SparseMatrix = Eigen::SparseMatrix<double>;

/// Geometry, material and mesh of a rectangular plate centred at the origin.
struct PlateModelSpec {
  /// @var length_x_m
  /// Side along x (m).
  /// @var length_y_m
  /// Side along y (m).
  /// @var thickness_m
  /// Thickness h (m).
  double length_x_m = 0.6, length_y_m = 0.6, thickness_m = 0.06;
  /// @var youngs_modulus_pa
  /// Young's modulus E (Pa).
  /// @var poisson_ratio
  /// Poisson's ratio ν.
  /// @var density_kg_m3
  /// Density ρ (kg/m³).
  double youngs_modulus_pa = 7.0e8, poisson_ratio = 0.3, density_kg_m3 = 580.0;
  bool rotary_inertia = true;  ///< include the rotary inertia ρ h³/12 in the mass matrix
  /// @var elements_x
  /// Number of elements along x (≥ 2).
  /// @var elements_y
  /// Number of elements along y (≥ 2).
  int elements_x = 16, elements_y = 16;

  /// The [plate] and [mesh] part of a StageConfig.
  static PlateModelSpec from_config(const StageConfig& config);
  /// Bending stiffness D = E h³ / (12 (1 − ν²)) (N·m).
  double bending_stiffness() const;
  /// Mass ρ h Lx Ly (kg).
  double mass_kg() const { return density_kg_m3 * thickness_m * length_x_m * length_y_m; }
};

/// The assembled FE model: stiffness K and consistent mass M (n×n, sparse, symmetric,
/// n = 4 (elements_x + 1)(elements_y + 1)), and the interpolation of nodal vectors.
class PlateModel {
 public:
  /// Assembles K and M. Throws InvalidArgument for non-positive sizes or fewer than 2 elements
  /// per side.
  explicit PlateModel(const PlateModelSpec& spec);

  /// The spec the model was assembled from.
  const PlateModelSpec& spec() const { return spec_; }
  /// Number of degrees of freedom n = 4 (elements_x + 1)(elements_y + 1).
  Index num_dofs() const { return K_.rows(); }
  /// Stiffness matrix K (n×n, sparse, symmetric).
  const SparseMatrix& K() const { return K_; }
  /// Consistent mass matrix M (n×n, sparse, symmetric).
  const SparseMatrix& M() const { return M_; }

  /// Row vector N(x, y) (1×n, as a dense vector of length n) with w(x, y) = N(x, y)·q for a
  /// nodal vector q. Throws InvalidArgument when (x, y) is off the plate (with a tolerance of
  /// 1e-12 relative).
  Vector interpolation_row(PlatePoint p) const;
  /// w(x, y) for each column of the nodal matrix @p Q (n×k): a vector of length k.
  Vector interpolate(const Matrix& Q, PlatePoint p) const;

  /// The element that holds a point and the values there of its 16 Bogner–Fox–Schmit shape
  /// functions: w(p) = Σ_k N[k] q[dofs[k]] for a nodal vector q.
  struct ElementInterpolation {
    std::array<Index, 16> dofs{};  ///< global indices of the element's 16 dofs
    std::array<double, 16> N{};    ///< shape-function values at the point, one per dof
  };
  /// The element and shape-function values at @p p, without allocating (the moving point of a
  /// scan evaluates it every sample). Throws InvalidArgument when p is off the plate.
  ElementInterpolation element_interpolation(PlatePoint p) const;

  /// The three exact rigid-body shapes as nodal vectors (n×3): heave w = 1, roll w = y
  /// (rotation Rx), pitch w = −x (rotation Ry), not normalized.
  Matrix rigid_shapes() const;

 private:
  PlateModelSpec spec_;
  SparseMatrix K_, M_;
};

/// Status of the modal solution.
enum class ModalStatus {
  kSuccess,            ///< all modes found, rigid modes replaced by the exact shapes
  kNotConverged,       ///< the eigen-solver did not converge
  kRigidModesMismatch  ///< not exactly three modes below the rigid-body threshold
};

/// The modal solution of a free-free plate: rigid modes first, then flexible modes by
/// increasing frequency; shapes M-orthonormal (Φᵀ M Φ = I, Φᵀ K Φ = diag(ω²)).
struct ModalSolution {
  ModalStatus status = ModalStatus::kSuccess;  ///< kSuccess, or why the solve failed
  std::string message;                         ///< what went wrong; empty on success
  Index num_rigid = 0;                         ///< 3 on success
  Vector omega2;        ///< eigenvalues ω² (rad²/s²), rigid entries set to exactly 0
  Matrix shapes;        ///< n × (num_rigid + num_flexible) nodal mode shapes
  Vector raw_rigid_hz;  ///< the solver's frequencies of the rigid modes before replacement
};

/// Solves K φ = ω² M φ for the three rigid-body modes and the lowest @p num_flexible flexible
/// modes.
///
/// Method: Spectra's SymGEigsShiftSolver in shift-and-invert mode with a sparse LDLᵀ of
/// K − σM; K is singular (free plate), so the shift σ lies below zero. Exactly three
/// eigenpairs must have frequencies below 1e-3 times the first flexible frequency, and they
/// must lie in the span of the exact rigid shapes (M-norm projection residual < 1e-6); they
/// are then replaced by the exact rigid shapes,
/// M-orthonormalized (heave, roll, pitch), and the flexible shapes are M-orthogonalized against
/// them. Each shape's sign is fixed so that its largest-magnitude w entry is positive.
/// For models with at most @p dense_limit dofs a dense LAPACK generalized symmetric solver is
/// used instead (all modes).
ModalSolution solve_modes(const PlateModel& model, Index num_flexible, Index dense_limit = 0);

/// Frequency parameter λ = ω a² √(ρ h / D) of a plate with side a = length_x_m.
double frequency_parameter(const PlateModelSpec& spec, double omega_rad_s);

}  // namespace poise
