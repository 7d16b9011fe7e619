// A moving point of interest on measured data (see moving.h).
#include "poise/pipeline/moving.h"

#include <Eigen/QR>
#include <algorithm>
#include <cmath>

#include "poise/core/error.h"
#include "poise/core/format.h"
#include "poise/validate/validate.h"

namespace poise {

Vector schedule_axis(double lo_m, double hi_m, double spacing_m) {
  POISE_THROW_UNLESS(std::isfinite(spacing_m) && spacing_m > 0.0,
                     "schedule spacing: expected > 0 m, got " + format_number(spacing_m));
  POISE_THROW_UNLESS(std::isfinite(lo_m) && std::isfinite(hi_m) && hi_m >= lo_m,
                     "schedule axis: expected finite bounds lo ≤ hi, got [" + format_number(lo_m) +
                         ", " + format_number(hi_m) + "]");
  const double n_f = std::ceil((hi_m - lo_m) / spacing_m - 1e-9) + 1.0;
  POISE_THROW_UNLESS(n_f <= 100000.0, "schedule axis: more than 100000 points at a spacing of " +
                                          format_number(spacing_m) + " m");
  const Index n = std::max<Index>(1, static_cast<Index>(n_f));
  Vector v(n);
  if (n == 1) {
    v(0) = 0.5 * (lo_m + hi_m);
    return v;
  }
  for (Index i = 0; i < n; ++i)
    v(i) = lo_m + (hi_m - lo_m) * static_cast<double>(i) / static_cast<double>(n - 1);
  return v;
}

ScheduledObserverDesign design_position_schedule(const PositionModel& model, double spacing_m,
                                                 const DisturbanceModel& disturbance,
                                                 const ObserverTuning& tuning, double ts) {
  const Matrix& P = model.positions();
  POISE_THROW_UNLESS(P.rows() >= 1, "position model: no identified positions");
  const Vector gx = schedule_axis(P.col(0).minCoeff(), P.col(0).maxCoeff(), spacing_m);
  const Vector gy = schedule_axis(P.col(1).minCoeff(), P.col(1).maxCoeff(), spacing_m);
  POISE_THROW_UNLESS(gx.size() * gy.size() <= 100000,
                     "scheduled observer: " + std::to_string(gx.size() * gy.size()) +
                         " grid points at a spacing of " + format_number(spacing_m) +
                         " m, more than 100000");
  return design_scheduled_observer([&](double x, double y) { return model.plant_at(x, y); }, gx, gy,
                                   disturbance, tuning, ts);
}

std::array<double, 2> schedule_centre(const ScheduledObserverDesign& s) {
  POISE_THROW_UNLESS(s.nx() >= 1 && s.ny_grid() >= 1, "scheduled observer: an empty grid");
  return {0.5 * (s.grid_x(0) + s.grid_x(s.nx() - 1)),
          0.5 * (s.grid_y(0) + s.grid_y(s.ny_grid() - 1))};
}

MovingEstimates estimate_moving(const PositionModel& model, const ObserverDesign& fixed,
                                const ScheduledObserverDesign& schedule, const TimeRecord& rec,
                                const Matrix& pos) {
  const Index N = rec.num_samples(), nu = rec.u.cols(), nm = model.num_modes();
  const Index r = model.rigid_rank();
  require_shape("positions", pos, N, 2);
  POISE_THROW_UNLESS(nu == model.nu(), "u: expected " + std::to_string(model.nu()) +
                                           " actuator columns (the position model's), got " +
                                           std::to_string(nu));
  POISE_THROW_UNLESS(rec.y.cols() == model.ny(),
                     "y: expected " + std::to_string(model.ny()) +
                         " sensor columns (the position model's), got " +
                         std::to_string(rec.y.cols()));
  POISE_THROW_UNLESS(fixed.nu() == nu && fixed.ny() == model.ny() && fixed.num_states() >= 2 * nm &&
                         fixed.nd() == 1,
                     "fixed observer: expected a design on the position model (" +
                         std::to_string(nu) + " u, " + std::to_string(model.ny()) + " y, one d)");
  POISE_THROW_UNLESS(
      !schedule.designs.empty() && schedule.designs.front().nu() == nu &&
          schedule.designs.front().ny() == model.ny(),
      "scheduled observer: expected designs with the position model's u and y channels");
  // ẑ_RB(ρ) = c_z,rigid(ρ)ᵀ G y with G = (C_y,rigid)⁺ (r × ny).
  const Matrix G =
      Eigen::CompleteOrthogonalDecomposition<Matrix>(model.Cy().leftCols(r)).pseudoInverse();
  MovingEstimates e;
  e.rb.resize(N);
  e.fixed.resize(N);
  ObserverRuntime rt(fixed);
  const Matrix& Cd = fixed.plant.Cd;
  Vector u_prev = Vector::Zero(nu), yk(rec.y.cols());
  for (Index k = 0; k < N; ++k) {
    const Vector th = model.parameters_at(pos(k, 0), pos(k, 1));
    yk = rec.y.row(k).transpose();
    e.rb(k) = th.head(r).dot(G * yk);
    rt.step(u_prev, yk);
    const Vector& x = rt.state();
    double z = (Cd * x)(0) * th(2 * nm + nu + model.ny());  // D_zd d̂
    for (Index j = 0; j < nm; ++j) z += th(j) * x(2 * j);
    z += th.segment(nm, nu).dot(u_prev);
    e.fixed(k) = z;
    u_prev = rec.u.row(k).transpose();
  }
  ScheduledObserverRuntime srt(schedule);
  e.scheduled = srt.run(rec.u, rec.y, pos).col(0);
  e.switches = srt.switches();
  return e;
}

MovingValidation validate_moving(const PositionModel& model, const ObserverDesign& fixed,
                                 const ScheduledObserverDesign& schedule, const TimeRecord& rec,
                                 const MovingValidationOptions& o) {
  const std::string who = rec.source.empty() ? std::string("the record") : rec.source;
  POISE_THROW_UNLESS(std::isfinite(o.transient_s) && o.transient_s >= 0.0,
                     "transient: expected ≥ 0 s, got " + format_number(o.transient_s));
  POISE_THROW_UNLESS(std::isfinite(o.window_s) && o.window_s > 0.0,
                     "window: expected > 0 s, got " + format_number(o.window_s));
  POISE_THROW_UNLESS(rec.positions.rows() == rec.num_samples() && rec.positions.cols() == 2,
                     who + ": not a moving record (no `position` per sample, docs/formats.md)");
  POISE_THROW_UNLESS(rec.z.cols() == 1,
                     who + ": expected one z column (the POI's height) to score e_ẑ, got " +
                         std::to_string(rec.z.cols()));
  MovingValidation v;
  v.estimates = estimate_moving(model, fixed, schedule, rec, rec.positions);
  const Index N = rec.num_samples();
  v.duration_s = static_cast<double>(N) / rec.fs_hz;
  v.transient = std::min<Index>(static_cast<Index>(std::llround(o.transient_s * rec.fs_hz)), N - 1);
  v.window = std::max<Index>(1, static_cast<Index>(std::llround(o.window_s * rec.fs_hz)));
  const Vector z = rec.z.col(0);
  const auto metric = [&](const char* name, const Vector& zh) {
    const EstimateMetrics m = error_metrics((z - zh).tail(N - v.transient), v.window);
    return ScanMetrics{name, m.rms_ez, m.max_abs_ma};
  };
  v.metrics = {metric("rb", v.estimates.rb), metric("fixed", v.estimates.fixed),
               metric("scheduled", v.estimates.scheduled)};
  return v;
}

}  // namespace poise
