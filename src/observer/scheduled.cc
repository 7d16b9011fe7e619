// The position-scheduled observer (see scheduled.h).
#include "poise/observer/scheduled.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "poise/core/error.h"
#include "poise/core/format.h"

namespace poise {
namespace {

double spacing(const Vector& g, const std::string& name) {
  POISE_THROW_UNLESS(g.size() >= 1 && g.allFinite(), name + ": expected ≥ 1 finite grid points");
  if (g.size() == 1) return 0.0;
  const double h = (g(g.size() - 1) - g(0)) / static_cast<double>(g.size() - 1);
  POISE_THROW_UNLESS(h > 0.0, name + ": expected strictly increasing points");
  for (Index i = 1; i < g.size(); ++i)
    POISE_THROW_UNLESS(std::abs(g(i) - g(i - 1) - h) <= 1e-9 * std::max(1.0, std::abs(h)) + 1e-12,
                       name + ": expected evenly spaced points");
  return h;
}

}  // namespace

ScheduledObserverDesign design_scheduled_observer(
    const std::function<StandardPlant(double, double)>& plant_at, const Vector& grid_x,
    const Vector& grid_y, const DisturbanceModel& model, const ObserverTuning& tuning, double ts) {
  spacing(grid_x, "grid_x");
  spacing(grid_y, "grid_y");
  POISE_THROW_UNLESS(grid_x.size() * grid_y.size() <= 100000,
                     "scheduled observer: at most 100000 grid points");
  ScheduledObserverDesign out;
  out.grid_x = grid_x;
  out.grid_y = grid_y;
  out.designs.reserve(static_cast<size_t>(grid_x.size() * grid_y.size()));
  for (Index j = 0; j < grid_y.size(); ++j) {
    for (Index i = 0; i < grid_x.size(); ++i) {
      const StandardPlant p = plant_at(grid_x(i), grid_y(j));
      if (!out.designs.empty()) {
        const ObserverDesign& d0 = out.designs.front();
        POISE_THROW_UNLESS(p.nx() + model.num_states() == d0.num_states() && p.nu() == d0.nu() &&
                               p.ny() == d0.ny() && p.nz() == d0.nz(),
                           "scheduled observer: the plant at (" + format_number(grid_x(i)) + ", " +
                               format_number(grid_y(j)) + ") differs in size from the first");
      }
      ObserverDesign d = design_observer(p, model, tuning, ts);
      if (!d.ok()) {
        throw ObserverDesignError("scheduled observer: the design at (" + format_number(grid_x(i)) +
                                  ", " + format_number(grid_y(j)) + ") m failed: " + d.message);
      }
      out.designs.push_back(std::move(d));
    }
  }
  return out;
}

ScheduledObserverRuntime::ScheduledObserverRuntime(const ScheduledObserverDesign& design,
                                                   ObserverRealization realization) {
  POISE_THROW_UNLESS(!design.designs.empty() && static_cast<Index>(design.designs.size()) ==
                                                    design.nx() * design.ny_grid(),
                     "ScheduledObserverRuntime: expected one design per grid point");
  nx_ = design.nx();
  ny_grid_ = design.ny_grid();
  hx_ = spacing(design.grid_x, "grid_x");
  hy_ = spacing(design.grid_y, "grid_y");
  x0_ = design.grid_x(0);
  y0_ = design.grid_y(0);
  runtimes_.reserve(design.designs.size());
  for (const ObserverDesign& d : design.designs) runtimes_.emplace_back(d, realization);
  handover_ = Vector::Zero(design.designs.front().num_states());
}

std::size_t ScheduledObserverRuntime::nearest(double x_m, double y_m) const {
  const auto index = [](double v, double v0, double h, Index n) -> Index {
    if (n == 1 || !(h > 0.0)) return 0;
    const double t = std::round((v - v0) / h);
    return static_cast<Index>(std::clamp(t, 0.0, static_cast<double>(n - 1)));
  };
  return static_cast<std::size_t>(index(x_m, x0_, hx_, nx_) + nx_ * index(y_m, y0_, hy_, ny_grid_));
}

void ScheduledObserverRuntime::reset(double x_m, double y_m, std::span<const double> x0) {
  if (!(std::isfinite(x_m) && std::isfinite(y_m)))
    throw InvalidArgument("ScheduledObserverRuntime::reset: the position (x, y) must be finite");
  for (ObserverRuntime& r : runtimes_) r.reset();
  current_ = nearest(x_m, y_m);
  if (!x0.empty()) runtimes_[current_].set_state(x0);
  switches_ = 0;
}

void ScheduledObserverRuntime::step(std::span<const double> u_prev, std::span<const double> y,
                                    double x_m, double y_m) {
  if (!(std::isfinite(x_m) && std::isfinite(y_m)))
    throw InvalidArgument("ScheduledObserverRuntime::step: the position (x, y) must be finite");
  const std::size_t next = nearest(x_m, y_m);
  if (next != current_) {
    const Vector& x = runtimes_[current_].state();
    handover_ = x;
    runtimes_[next].set_state(std::span<const double>(handover_.data(), handover_.size()));
    current_ = next;
    ++switches_;
  }
  runtimes_[current_].step(u_prev, y);
}

Matrix ScheduledObserverRuntime::run(const Matrix& u, const Matrix& y, const Matrix& positions) {
  const ObserverRuntime& r0 = runtimes_.front();
  const Index nu = u.cols(), N = u.rows();
  require_shape("y", y, N, -1);
  require_shape("positions", positions, N, 2);
  POISE_THROW_UNLESS(N >= 1, "run: expected at least one sample");
  reset(positions(0, 0), positions(0, 1));
  const Index nz = r0.z_hat().size(), nd = r0.d_hat().size();
  Matrix out(N, nz + nd);
  Vector u_prev = Vector::Zero(nu), yk(y.cols());
  for (Index k = 0; k < N; ++k) {
    yk = y.row(k).transpose();
    step(std::span<const double>(u_prev.data(), static_cast<size_t>(nu)),
         std::span<const double>(yk.data(), static_cast<size_t>(yk.size())), positions(k, 0),
         positions(k, 1));
    out.block(k, 0, 1, nz) = z_hat().transpose();
    out.block(k, nz, 1, nd) = d_hat().transpose();
    u_prev = u.row(k).transpose();
  }
  return out;
}

}  // namespace poise
