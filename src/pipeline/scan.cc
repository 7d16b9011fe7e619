// The moving-POI chain (see scan.h).
#include "poise/pipeline/scan.h"

#include <Eigen/QR>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "identification.h"
#include "poise/core/error.h"
#include "poise/core/format.h"
#include "poise/lab/experiment.h"
#include "poise/stage/simulate.h"
#include "poise/validate/validate.h"

namespace poise {

void ScanOptions::validate() const {
  base.validate();
  path.validate();
  POISE_THROW_UNLESS(grid_x >= 1 && grid_x <= 9 && grid_y >= 1 && grid_y <= 9,
                     "scan.grid_x, scan.grid_y: expected 1 … 9 positions per axis, got " +
                         std::to_string(grid_x) + " and " + std::to_string(grid_y));
  POISE_THROW_UNLESS(
      std::isfinite(schedule_spacing_m) && schedule_spacing_m >= 1e-3 && schedule_spacing_m <= 1.0,
      "scan.schedule_spacing_m: expected in [0.001, 1] m, got " +
          format_number(schedule_spacing_m));
  POISE_THROW_UNLESS(std::isfinite(hood_force_n), "scan.hood_force_n: expected a finite force");
  POISE_THROW_UNLESS(std::isfinite(max_speed_m_s) && max_speed_m_s > 0.0,
                     "scan.max_speed_m_s: expected > 0, got " + format_number(max_speed_m_s));
  POISE_THROW_UNLESS(std::isfinite(transient_s) && transient_s >= 0.0,
                     "scan.transient_s: expected ≥ 0, got " + format_number(transient_s));
}

namespace {

Vector linspace(double lo, double hi, Index n) {
  Vector v(n);
  if (n == 1) {
    v(0) = 0.5 * (lo + hi);
    return v;
  }
  for (Index i = 0; i < n; ++i)
    v(i) = lo + (hi - lo) * static_cast<double>(i) / static_cast<double>(n - 1);
  return v;
}

// The cell centres of a grid axis (the axis itself when it has one point).
Vector midpoints(const Vector& g) {
  if (g.size() == 1) return g;
  return 0.5 * (g.head(g.size() - 1) + g.tail(g.size() - 1));
}

struct Measured {
  PositionFrf frf;
  std::vector<NamedRecord> records;
};

Measured measure_at(const Stage& stage, const DemoOptions& o, const Multisine& excitation, double x,
                    double y, std::uint64_t seed) {
  ExperimentOptions eo = pipeline_detail::experiment_options(o, seed);
  eo.position = PlatePoint{x, y};
  Measured m;
  std::vector<TimeRecord> recs = run_identification_experiments(stage, excitation, eo);
  m.frf.x_m = x;
  m.frf.y_m = y;
  m.frf.frf = estimate_frf(recs, FrfOptions{});
  for (TimeRecord& r : recs)
    m.records.push_back(
        pipeline_detail::named_record(std::move(r), static_cast<Index>(m.records.size())));
  return m;
}

ScanMetrics metrics(const std::string& name, const Vector& z, const Vector& zh, Index transient,
                    Index window) {
  const EstimateMetrics e = error_metrics((z - zh).tail(z.size() - transient), window);
  return ScanMetrics{name, e.rms_ez, e.max_abs_ma};
}

}  // namespace

ScanResult run_scan(const ScanOptions& o, const std::function<void(const std::string&)>& progress) {
  o.validate();
  const auto say = [&](const std::string& s) {
    if (progress) progress(s);
  };
  const auto t0 = std::chrono::steady_clock::now();
  ScanResult res;
  res.options = o;
  say("building the stage (finite elements, modes)");
  res.stage = std::make_shared<const Stage>(o.base.stage);
  const Stage& stage = *res.stage;
  const ScanPath path(o.path);
  path.check_on_plate(o.base.stage);
  const auto ext = path.extent();
  const double fs = o.base.stage.fs_hz, ts = 1.0 / fs;

  // 1. Experiments at the grid and at the held-out positions.
  const Multisine excitation = design_multisine(pipeline_detail::excitation_spec(o.base));
  const Vector gx = linspace(ext[0], ext[1], o.grid_x), gy = linspace(ext[2], ext[3], o.grid_y);
  const double cx = 0.5 * (ext[0] + ext[1]), cy = 0.5 * (ext[2] + ext[3]);
  say("experiments at " + std::to_string(o.grid_x * o.grid_y) + " positions over the scan area");
  std::uint64_t seed = o.base.seed;
  std::vector<NamedRecord> centre_records;
  double best = INFINITY;
  for (Index j = 0; j < gy.size(); ++j) {
    for (Index i = 0; i < gx.size(); ++i) {
      Measured m = measure_at(stage, o.base, excitation, gx(i), gy(j), seed);
      seed += 100;
      const double dist = std::hypot(gx(i) - cx, gy(j) - cy);
      if (dist < best) {
        best = dist;
        centre_records = std::move(m.records);
      }
      res.identified.push_back(std::move(m.frf));
    }
  }
  const Vector hx = midpoints(gx), hy = midpoints(gy);
  say("experiments at " + std::to_string(hx.size() * hy.size()) + " held-out positions");
  for (Index j = 0; j < hy.size(); ++j)
    for (Index i = 0; i < hx.size(); ++i) {
      res.holdout.push_back(measure_at(stage, o.base, excitation, hx(i), hy(j), seed).frf);
      seed += 100;
    }

  // 2. The measured-data chain at the centre: the order and r.
  say("the measured-data chain at the centre position (modes, noise, r)");
  AutoOptions ao;
  ao.frf.transient_periods = 0;
  ao.q = o.base.q;
  ao.q_s = o.base.q_s;
  res.centre = run_auto(centre_records, ao);
  const AutoResult& ar = res.centre;

  // 3. The position-dependent model.
  say("fitting one modal model over all positions (shared poles) and interpolating it");
  PositionFitOptions pf;
  pf.fit = ao.order.fit;
  pf.fit.rigid_rank = ar.order.rigid_rank;
  say("choosing the modes at every identified position (stabilization rules)");
  OrderSearchOptions so = ao.order;
  so.fit.rigid_rank = ar.order.rigid_rank;
  res.order = choose_position_modes(res.identified, so, &ar.order);
  pf.fit.num_modes = res.order.freq_hz.size();
  pf.fit.initial_freq_hz = res.order.freq_hz;
  pf.fit.f_min_hz = ar.order.band_hz[0];
  pf.fit.f_max_hz = ar.order.band_hz[1];
  res.model = fit_position_model(res.identified, pf);
  // The held-out error over 1–50 Hz, dominated by the rigid body, and over the band above it
  // up to the highest excited line, where the mode shapes move (docs/method.md §9).
  const Vector& lines_hz = res.identified.front().frf.frf.freq_hz();
  const double f_top = lines_hz.size() ? lines_hz.maxCoeff() : 50.0;
  res.holdout_high_band_hz = {50.0, f_top};
  const auto holdout = [&](double lo, double hi, Vector& per_position) {
    std::vector<double> all;
    per_position.resize(static_cast<Index>(res.holdout.size()));
    for (size_t i = 0; i < res.holdout.size(); ++i) {
      std::vector<double> e;
      per_position(static_cast<Index>(i)) =
          position_model_error(res.model, res.holdout[i], lo, hi, &e);
      all.insert(all.end(), e.begin(), e.end());
    }
    if (all.empty()) return std::numeric_limits<double>::quiet_NaN();
    std::nth_element(all.begin(), all.begin() + static_cast<long>(all.size() / 2), all.end());
    return all[all.size() / 2];
  };
  res.holdout_median = holdout(1.0, 50.0, res.holdout_error);
  if (f_top > 50.0)
    res.holdout_median_high = holdout(std::nextafter(50.0, f_top), f_top, res.holdout_error_high);

  // 4. The observers.
  say("designing the fixed and the scheduled observers");
  const DisturbanceModel dm = DisturbanceModel::integrator(1);
  const ObserverTuning tuning = ar.observer_p2.tuning;
  res.r = tuning.r;
  res.fixed =
      std::make_shared<const ObserverDesign>(observer(res.model.plant_at(cx, cy), dm, tuning, ts));
  const ObserverDesign& fixed = *res.fixed;
  res.observer_states = fixed.num_states();
  res.schedule_x = schedule_axis(ext[0], ext[1], o.schedule_spacing_m);
  res.schedule_y = schedule_axis(ext[2], ext[3], o.schedule_spacing_m);
  res.schedule = std::make_shared<const ScheduledObserverDesign>(
      design_scheduled_observer([&](double x, double y) { return res.model.plant_at(x, y); },
                                res.schedule_x, res.schedule_y, dm, tuning, ts));
  const ScheduledObserverDesign& sched = *res.schedule;

  // 5. The scan.
  say("the scan: the hood and the POI moving along the path");
  res.positions = path.sample(fs);
  res.duration_s = path.duration_s();
  SimulationScenario sc;
  sc.num_samples = res.positions.rows();
  sc.seed = o.base.seed + 300;
  sc.sensor_noise_m = o.base.sensor_noise_m;
  sc.disturbance.constant_n = o.hood_force_n;
  sc.moving_point = res.positions;
  const TimeRecord rec = simulate_closed_loop(stage, sc);
  res.z = rec.z.col(0);
  res.d = rec.d.col(0);
  const MovingEstimates est = estimate_moving(res.model, fixed, sched, rec, res.positions);
  res.switches = est.switches;
  res.transient =
      std::min<Index>(static_cast<Index>(std::llround(o.transient_s * fs)), res.z.size() - 1);
  res.window = std::max<Index>(1, static_cast<Index>(std::llround(o.base.window_s * fs)));
  res.z_hat = {est.rb, est.fixed, est.scheduled};
  const char* names[] = {"rb", "fixed", "scheduled"};
  for (size_t i = 0; i < 3; ++i)
    res.metrics.push_back(metrics(names[i], res.z, res.z_hat[i], res.transient, res.window));

  // 6. The LPV check at the maximum speed.
  say("stability of the scheduled observer along the scan at " + format_number(o.max_speed_m_s) +
      " m/s");
  ScanSpec fast = o.path;
  fast.speed_m_s = o.max_speed_m_s;
  const ScanPath fast_path(fast);
  const Matrix fpos = fast_path.sample(fs);
  sc.num_samples = fpos.rows();
  sc.moving_point = fpos;
  const TimeRecord frec = simulate_closed_loop(stage, sc);
  ScheduledObserverRuntime a(sched), b(sched);
  const Index n = fixed.num_states();
  const Vector x0 = Vector::Constant(n, 1e-6);
  a.reset(fpos(0, 0), fpos(0, 1));
  b.reset(fpos(0, 0), fpos(0, 1), std::span<const double>(x0.data(), static_cast<size_t>(n)));
  const Index N = fpos.rows(), first = std::min<Index>(N, static_cast<Index>(0.01 * fs));
  Vector u_prev = Vector::Zero(frec.u.cols()), yk(frec.y.cols());
  double d_first = 0.0, d_last = 0.0;
  std::vector<double> diff(static_cast<size_t>(N));
  for (Index k = 0; k < N; ++k) {
    yk = frec.y.row(k).transpose();
    const std::span<const double> us(u_prev.data(), static_cast<size_t>(u_prev.size()));
    const std::span<const double> ys(yk.data(), static_cast<size_t>(yk.size()));
    a.step(us, ys, fpos(k, 0), fpos(k, 1));
    b.step(us, ys, fpos(k, 0), fpos(k, 1));
    const double dz = std::abs(a.z_hat()(0) - b.z_hat()(0));
    diff[static_cast<size_t>(k)] = dz;
    if (k < first) d_first = std::max(d_first, dz);
    if (k >= N - N / 10) d_last = std::max(d_last, dz);
    u_prev = frec.u.row(k).transpose();
  }
  res.check_speed_m_s = o.max_speed_m_s;
  res.check_initial_difference = d_first;
  res.check_final_difference = d_last;
  res.check_stable = std::isfinite(d_last) && d_last <= 1e-6 * d_first;
  // The last samples above the threshold and above zero: the difference settles, then the two
  // runs coincide bit for bit (the same inputs from the same x̂ give the same ẑ thereafter).
  Index above_threshold = N, nonzero = N;
  for (Index k = N - 1; k >= 0 && (above_threshold == N || nonzero == N); --k) {
    const double dz = diff[static_cast<size_t>(k)];
    if (above_threshold == N && !(dz <= 1e-6 * d_first)) above_threshold = k;
    if (nonzero == N && dz != 0.0) nonzero = k;
  }
  if (above_threshold < N - 1) res.check_settle_time_s = double(above_threshold + 1) / fs;
  if (nonzero < N - 1) res.check_equal_time_s = double(nonzero + 1) / fs;
  res.check_switches = a.switches();
  res.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace poise
