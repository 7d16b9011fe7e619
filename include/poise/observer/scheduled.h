/// @file
/// A position-scheduled augmented observer for a moving point of interest (docs/method.md §9):
/// the observer of poise/observer/observer.h designed at every point of a rectangular grid of
/// positions ρ of the hood force and the POI, from a model P(ρ) whose state coordinates do not
/// depend on ρ (only B_d(ρ), C_z(ρ) and the feedthroughs move, as in
/// poise/ident/position_model.h), so that all designs estimate the same state.
///
/// Schedule: the runtime uses the design at the grid point nearest to the current ρ. When ρ
/// has moved more than half a grid spacing along an axis from the design in use (the
/// documented tolerance, tolerance_x_m() and tolerance_y_m()), the estimate x̂(k−1) is handed
/// to the nearest design (ObserverRuntime::set_state, in the shared coordinates) and that one
/// runs on. The step is the fixed observer's step plus one rounding per axis; a hand-over adds
/// one transformation of the state (n² multiply–adds in the modal realization). Nothing is
/// allocated after construction.
///
/// The LPV caveat: every design is stable for its frozen position, which does not prove that
/// the switched, moving system is stable; poise checks it along the scan by simulation at the
/// maximum scan speed (poise/pipeline/scan.h), not by a common Lyapunov function.
#pragma once

#include <functional>
#include <span>
#include <vector>

#include "poise/observer/observer.h"

namespace poise {

/// The designs on the grid (x fastest: design i + nx·j at (grid_x(i), grid_y(j))).
struct ScheduledObserverDesign {
  /// @var grid_x
  /// Positions x of the grid (m): strictly increasing, evenly spaced, ≥ 1 point.
  Vector grid_x, grid_y;                      ///< grid_y: positions y of the grid (m), likewise
  std::vector<ObserverDesign> designs;        ///< nx()·ny_grid() designs, x fastest
  Index nx() const { return grid_x.size(); }  ///< points along x
  Index ny_grid() const { return grid_y.size(); }  ///< points along y (ny is the sensor count)
};

/// Designs the observer at every grid point from @p plant_at(x, y) (continuous, the same
/// states, inputs and sensors at every point) with one disturbance model and tuning. Throws
/// ObserverDesignError naming the grid point when a design fails, InvalidArgument for a grid
/// that is not evenly spaced or plants whose sizes differ.
ScheduledObserverDesign design_scheduled_observer(
    const std::function<StandardPlant(double, double)>& plant_at, const Vector& grid_x,
    const Vector& grid_y, const DisturbanceModel& model, const ObserverTuning& tuning, double ts);

/// The real-time scheduled observer (file comment): preallocated, step() never allocates.
class ScheduledObserverRuntime {
 public:
  /// One ObserverRuntime with @p realization per design; x̂ = 0, the design at the first grid
  /// point in use. Throws InvalidArgument unless there is one design per point of an evenly
  /// spaced grid, and as the ObserverRuntime constructor for each design.
  explicit ScheduledObserverRuntime(const ScheduledObserverDesign& design,
                                    ObserverRealization realization = ObserverRealization::kAuto);
  /// x̂ = 0 (or @p x0, num_states entries, the shared coordinates), the design nearest to
  /// (x, y) in use.
  void reset(double x_m, double y_m, std::span<const double> x0 = {});
  /// One sample at the position (x_m, y_m) of the hood and the POI now: the schedule first,
  /// then the step of the design in use. Sizes are checked as in ObserverRuntime::step; a
  /// position that is not finite is refused (InvalidArgument).
  void step(std::span<const double> u_prev, std::span<const double> y, double x_m, double y_m);
  /// ẑ(k) of the last step, from the design in use (a view, as ObserverRuntime::z_hat()).
  Eigen::Map<const Vector> z_hat() const { return runtimes_[current_].z_hat(); }
  /// d̂(k) of the last step, from the design in use (a view, as ObserverRuntime::d_hat()).
  Eigen::Map<const Vector> d_hat() const { return runtimes_[current_].d_hat(); }
  /// x̂(k) in the shared coordinates.
  const Vector& state() const { return runtimes_[current_].state(); }
  /// Hand-overs since reset.
  Index switches() const { return switches_; }
  /// Index of the design in use (i + nx·j).
  Index current() const { return static_cast<Index>(current_); }
  /// How far (m) x may move from the design in use before a hand-over: half the grid spacing
  /// along x (0 for a single point).
  double tolerance_x_m() const { return 0.5 * hx_; }
  /// The same along y (m).
  double tolerance_y_m() const { return 0.5 * hy_; }
  /// Runs over a record: u (N×nu, u(k) applied over [t_k, t_k+1)), y (N×ny), positions
  /// (N×2); returns [ẑ d̂] (N×(nz+nd)) with u(k−1) at step k (u(−1) = 0), from x̂ = 0 at
  /// the first position.
  Matrix run(const Matrix& u, const Matrix& y, const Matrix& positions);

 private:
  std::size_t nearest(double x_m, double y_m) const;
  std::vector<ObserverRuntime> runtimes_;
  Index nx_ = 1, ny_grid_ = 1;
  double x0_ = 0.0, y0_ = 0.0, hx_ = 0.0, hy_ = 0.0;
  std::size_t current_ = 0;
  Index switches_ = 0;
  Vector handover_;  // x̂ between two runtimes
};

}  // namespace poise
