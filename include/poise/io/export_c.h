/// @file
/// The discrete observer as a dependency-free C header for a real-time target
/// (`poise export --c observer.h`).
///
/// The header holds the observer as static const double arrays (row-major) and one function,
///
///     void <prefix>_step(double state[N], const double u_prev[NU], const double y[NY],
///                        double z_hat[NZ], double d_hat[ND]);
///
/// that performs the step of poise::ObserverRuntime in its dense realization
/// (ObserverRealization::kDense, include/poise/observer/observer.h; the default modal
/// realization agrees with it to rounding):
///
///     x̂(k) = [Φ Γ M] [x̂(k−1); u(k−1); y(k)],  Φ = (I − M C̃y) Ad,  Γ = (I − M C̃y) Bd − M D̃yu,
///     ẑ(k) = C̃z x̂(k) + D̃zu u(k−1),  d̂(k) = C_d x̂(k).
///
/// `state` holds x̂ (N entries, start with zeros) and is updated in place. The header needs only
/// a C89 compiler (no libm, no allocation); sizes are given as macros `<PREFIX>_N`, `_NU`,
/// `_NY`, `_NZ`, `_ND` and the sample time as `<PREFIX>_TS` (s). Numbers are written with 17
/// significant digits, so the C arrays equal the library's doubles.
#pragma once

#include <filesystem>
#include <string>

#include "poise/observer/observer.h"
#include "poise/observer/scheduled.h"

namespace poise {

/// Returns the C header text for @p design. @p prefix names the arrays, the function
/// (`<prefix>_step`) and, upper-cased, the macros; it must be a C identifier.
/// Throws InvalidArgument when the design failed, is not discrete (ts ≤ 0 or no M), or the
/// prefix is not a C identifier.
std::string observer_c_header(const ObserverDesign& design,
                              const std::string& prefix = "poise_observer");

/// Writes observer_c_header(@p design, @p prefix) to @p path atomically.
void write_observer_c_header(const ObserverDesign& design, const std::filesystem::path& path,
                             const std::string& prefix = "poise_observer");

/// A position-scheduled observer (poise/observer/scheduled.h, `poise export --c` of a file from
/// `poise design --position-model`) as one dependency-free C89 header: the gain tables of every
/// design, W_g = [Φ_g Γ_g M_g] (designs × N × (N + NU + NY)), [C̃z; C_d]_g and D̃zu,g, row-major
/// and x fastest over the grid (design i + GRID_NX·j at (X0 + i·HX, Y0 + j·HY)), and
///
///     typedef struct { double x[N]; int design; long switches; } <prefix>_state;
///     void <prefix>_reset(<prefix>_state* s, double px, double py);
///     void <prefix>_step(<prefix>_state* s, const double u_prev[NU], const double y[NY],
///                        double px, double py, double z_hat[NZ], double d_hat[ND]);
///     int <prefix>_nearest(double px, double py);
///
/// The step is the library's ScheduledObserverRuntime::step: the design nearest to (px, py)
/// (rounding per axis, clamped to the grid; no libm), a hand-over that keeps x̂ (the designs
/// share their coordinates) and counts it, then the step of that design as in the fixed
/// observer's header. Nothing is allocated; the state lives in the caller's struct. Macros
/// `<PREFIX>_N`, `_NU`, `_NY`, `_NZ`, `_ND`, `_TS`, `_GRID_NX`, `_GRID_NY`, `_DESIGNS`, `_X0`,
/// `_Y0`, `_HX`, `_HY` (m). Throws InvalidArgument for an empty or uneven grid, a failed or
/// continuous design, designs of different sizes, or a prefix that is not a C identifier.
std::string scheduled_observer_c_header(const ScheduledObserverDesign& design,
                                        const std::string& prefix = "poise_scheduled");
/// Writes scheduled_observer_c_header(@p design, @p prefix) to @p path atomically.
void write_scheduled_observer_c_header(const ScheduledObserverDesign& design,
                                       const std::filesystem::path& path,
                                       const std::string& prefix = "poise_scheduled");

/// A discrete controller (e.g. inferential_controller_u: inputs [y; r_z], outputs u) as a C
/// header with one function
///
///     void <prefix>_step(double state[N], const double in[NIN], double out[NOUT]);
///
/// that computes out = C x + D in, then x ← A x + B in (dense, row-major arrays). Macros
/// `<PREFIX>_N`, `_NIN`, `_NOUT` and `_TS`; the channel names are listed in the header's comment.
/// Throws InvalidArgument for a continuous system or a prefix that is not a C identifier.
std::string controller_c_header(const StateSpace& controller,
                                const std::string& prefix = "poise_controller");
/// Writes controller_c_header(@p controller, @p prefix) to @p path atomically.
void write_controller_c_header(const StateSpace& controller, const std::filesystem::path& path,
                               const std::string& prefix = "poise_controller");

}  // namespace poise
