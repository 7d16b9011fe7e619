// poise design: the augmented Kalman disturbance observer (docs/method.md §4) for a fitted model.
#include <algorithm>
#include <array>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "command.h"
#include "poise/core/error.h"
#include "poise/core/format.h"
#include "poise/io/config.h"
#include "poise/io/observer_file.h"
#include "poise/io/position_model_file.h"
#include "poise/io/records.h"
#include "poise/io/stage_config.h"
#include "poise/observer/observer.h"
#include "poise/pipeline/moving.h"
#include "poise/stage/stage.h"
#include "poise/validate/validate.h"

namespace poise::cli::cmd_design {
namespace {

struct Args {
  std::string model, position_model, out = "observer.json", disturbance = "integrator", sweep,
                                     config;
  double fs_hz = 0, r = std::numeric_limits<double>::quiet_NaN(), q = 1.0, q_s = 1e-8;
  double spacing_m = 0.01;
  std::vector<std::string> noise = {"auto"};
  bool json = false;
};

// "R_MIN:R_MAX:N" → N log-spaced values.
Vector parse_sweep(const std::string& s) {
  double lo = 0, hi = 0;
  int n = 0;
  char c1 = 0, c2 = 0;
  std::istringstream is(s);
  if (!(is >> lo >> c1 >> hi >> c2 >> n) || c1 != ':' || c2 != ':' || !is.eof() || !(lo > 0) ||
      !(hi > lo) || n < 2 || n > 1000)
    throw UsageError("--sweep '" + s +
                     "': expected R_MIN:R_MAX:N with 0 < R_MIN < R_MAX, 2 ≤ N ≤ 1000");
  Vector r(n);
  for (int i = 0; i < n; ++i) r(i) = lo * std::pow(hi / lo, double(i) / (n - 1));
  return r;
}

// σ per sensor y from --noise: "auto" (the model file's estimate, FitReport::sensor_noise_m;
// 1 nm when it has none), one value for every sensor, or one per sensor.
// @p file_sigma: the model file's estimate (empty: none), @p file its name.
Vector sensor_noise(const Args& a, Index ny, const Vector& file_sigma, const std::string& file,
                    std::string& source) {
  Vector sigma;
  if (a.noise.size() == 1 && a.noise[0] == "auto") {
    sigma = file_sigma;
    if (sigma.size() == 0) {
      source = "1e-09 m assumed: " + file + " holds no noise estimate (give --noise)";
      return Vector::Constant(ny, 1e-9);
    }
    if (sigma.size() != ny)
      throw UsageError(file + ": sensor_noise_m has " + std::to_string(sigma.size()) +
                       " entries for " + std::to_string(ny) + " sensors y; give --noise");
    source = "the model file's estimate from the FRF";
    return sigma;
  }
  sigma.resize(static_cast<Index>(a.noise.size()));
  for (size_t i = 0; i < a.noise.size(); ++i) {
    size_t used = 0;
    double v = 0;
    try {
      v = std::stod(a.noise[i], &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != a.noise[i].size() || !(v > 0) || !std::isfinite(v))
      throw UsageError("--noise '" + a.noise[i] + "': expected 'auto' or a sensor noise σ > 0 (m)");
    sigma(static_cast<Index>(i)) = v;
  }
  if (sigma.size() == 1) sigma = Vector::Constant(ny, sigma(0));
  if (sigma.size() != ny)
    throw UsageError("--noise: expected one σ or one per sensor (" + std::to_string(ny) +
                     "), got " + std::to_string(a.noise.size()));
  source = "given";
  return sigma;
}

// The tuning from --r / --noise / --q / --q-s: r = σ̄²·Ts unless given, R shaped by the σ_i.
ObserverTuning tuning_from(const Args& a, const Vector& sigma, double ts) {
  ObserverTuning tuning;
  tuning.q = a.q;
  tuning.q_s = a.q_s;
  const Vector var = sigma.cwiseAbs2();
  const double noise_m = std::sqrt(var.mean());
  if (!std::isnan(a.r)) {
    if (!(a.r > 0) || !std::isfinite(a.r))
      throw UsageError("--r: expected a sensor noise intensity r > 0 (m²·s), got " +
                       std::to_string(a.r));
    tuning.r = a.r;
  } else {
    tuning.r = noise_m * noise_m * ts;
  }
  const Vector shape = var / var.mean();
  if ((shape.array() - 1.0).abs().maxCoeff() > 1e-12)
    tuning.R = tuning.r * Matrix(shape.asDiagonal());
  return tuning;
}

// --position-model: the observer designed at every point of a grid over the model's identified
// positions, written as a scheduled observer (docs/method.md §9).
void run_scheduled(const Args& a, const GlobalOptions& global) {
  if (!a.sweep.empty())
    throw UsageError("--sweep: not with --position-model (give --r, or --noise for r = σ²/fs)");
  if (!(a.spacing_m > 0) || !std::isfinite(a.spacing_m))
    throw UsageError("--spacing: expected a grid spacing > 0 (m)");
  const PositionModel pm = load_position_model(a.position_model);
  const double ts = 1.0 / a.fs_hz;
  std::string noise_source;
  const Vector sigma =
      sensor_noise(a, pm.ny(), pm.shared_fit().sensor_noise_m, a.position_model, noise_source);
  const ObserverTuning tuning = tuning_from(a, sigma, ts);
  const DisturbanceModel dm = disturbance_model_from_spec(a.disturbance, 1);
  const Matrix& P = pm.positions();
  const Index gx = schedule_axis(P.col(0).minCoeff(), P.col(0).maxCoeff(), a.spacing_m).size(),
              gy = schedule_axis(P.col(1).minCoeff(), P.col(1).maxCoeff(), a.spacing_m).size();
  progress(global, "designing the observer at " + std::to_string(gx * gy) + " positions (" +
                       std::to_string(gx) + " × " + std::to_string(gy) + ", spacing " +
                       format_number(a.spacing_m) + " m)");
  const ScheduledObserverDesign sched = design_position_schedule(pm, a.spacing_m, dm, tuning, ts);
  const std::array<double, 2> c = schedule_centre(sched);
  save_scheduled_observer(a.out, sched, observer_channels(pm.plant_at(c[0], c[1])));
  double max_abs = 0;
  for (const ObserverDesign& d : sched.designs)
    for (Index i = 0; i < d.discrete_poles.size(); ++i)
      max_abs = std::max(max_abs, std::abs(d.discrete_poles(i)));
  nlohmann::json info = {{"out", a.out},
                         {"r", tuning.r},
                         {"states", sched.designs.front().num_states()},
                         {"schedule_grid", {sched.nx(), sched.ny_grid()}},
                         {"schedule_spacing_m", a.spacing_m},
                         {"designs", sched.designs.size()},
                         {"max_abs_discrete_pole", max_abs}};
  std::ostringstream os;
  os << "sensor noise σ (" << noise_source << "):";
  for (Index i = 0; i < sigma.size(); ++i) os << " " << format_number(sigma(i), 3);
  os << " m\n"
     << sched.designs.size() << " designs of " << sched.designs.front().num_states()
     << " states, r = " << tuning.r << " m²·s, largest |pole| over the grid "
     << std::setprecision(8) << max_abs;
  progress(global, os.str());
  if (a.json)
    std::cout << info.dump(2) << std::endl;
  else
    std::cout << a.out << std::endl;
}

void run(const Args& a, const GlobalOptions& global) {
  if (!(a.fs_hz > 0)) throw UsageError("--fs: expected the sample rate of the observer (Hz) > 0");
  if (a.model.empty() == a.position_model.empty())
    throw UsageError("--model or --position-model: give one of them");
  if (!a.position_model.empty()) return run_scheduled(a, global);
  const StandardPlant model = load_model(a.model);
  if (model.system().is_discrete())
    throw UsageError(a.model + ": expected a continuous model (ts = 0), as poise fit writes");
  const double ts = 1.0 / a.fs_hz;
  const DisturbanceModel dm = disturbance_model_from_spec(a.disturbance, model.nd());
  ObserverTuning tuning;
  tuning.q = a.q;
  tuning.q_s = a.q_s;
  std::string noise_source;
  const Vector sigma =
      sensor_noise(a, model.ny(), load_model_sensor_noise(a.model), a.model, noise_source);
  // R(r) = r·diag(σ_i²)/σ̄² (docs/method.md §7), r₀ = σ̄²·Ts; the stage sweep uses σ̄.
  const Vector var = sigma.cwiseAbs2();
  const double noise_m = std::sqrt(var.mean());
  const Vector shape = var / var.mean();
  if (!std::isnan(a.r)) {
    if (!(a.r > 0) || !std::isfinite(a.r))
      throw UsageError("--r: expected a sensor noise intensity r > 0 (m²·s), got " +
                       std::to_string(a.r));
    if (!a.sweep.empty()) throw UsageError("--r and --sweep: give one of them");
    tuning.r = a.r;
  } else {
    tuning.r = noise_m * noise_m * ts;  // white noise σ̄ sampled at fs: r = σ̄² Ts
  }
  nlohmann::json info;
  if (!a.sweep.empty()) {
    const Vector r_values = parse_sweep(a.sweep);
    const StageConfig cfg =
        a.config.empty() ? default_stage_config() : config_from_file(a.config).stage;
    if (std::abs(cfg.fs_hz - a.fs_hz) > 1e-9 * cfg.fs_hz)
      throw UsageError("--fs " + std::to_string(a.fs_hz) +
                       " differs from the stage's control.fs_hz " + std::to_string(cfg.fs_hz));
    progress(global,
             "building the stage and sweeping " + std::to_string(r_values.size()) + " values of r");
    const Stage stage(cfg);
    const LoopModel loop = stage_loop(stage);
    const Tradeoff t = sweep_r(loop, model, dm, tuning, r_values, noise_m, a.q);
    if (!(t.recommended_r > 0)) throw ComputationError("sweep: no r gave a successful design");
    std::ostringstream os;
    os << "r trade-off on the stage (sensor noise " << noise_m << " m, q " << a.q << " N²/s):\n"
       << "  " << std::setw(10) << "r (m²s)" << std::setw(14) << "noise rms" << std::setw(14)
       << "dist. rms" << std::setw(14) << "total rms"
       << "\n";
    nlohmann::json pts = nlohmann::json::array();
    for (const auto& p : t.points) {
      os << "  " << std::setw(10) << std::setprecision(3) << p.r;
      if (p.ok)
        os << std::setw(14) << p.noise_rms << std::setw(14) << p.disturbance_rms << std::setw(14)
           << p.total_rms << (p.r == t.recommended_r ? "  <- smallest total" : "") << "\n";
      else
        os << "  design failed\n";
      pts.push_back({{"r", p.r},
                     {"ok", p.ok},
                     {"noise_rms", p.noise_rms},
                     {"disturbance_rms", p.disturbance_rms},
                     {"total_rms", p.total_rms}});
    }
    os << "  rigid-body estimate: noise rms " << t.rb_noise_rms << ", disturbance rms "
       << t.rb_disturbance_rms;
    progress(global, os.str());
    info["sweep"] = pts;
    tuning.r = t.recommended_r;
  }
  if ((shape.array() - 1.0).abs().maxCoeff() > 1e-12)
    tuning.R = tuning.r * Matrix(shape.asDiagonal());
  const ObserverDesign d = design_observer(model, dm, tuning, ts);
  if (!d.ok()) throw ComputationError("design: " + d.message);
  save_observer(a.out, d, observer_channels(model));
  double max_abs = 0, slowest_hz = 1e300;
  for (Index i = 0; i < d.discrete_poles.size(); ++i) {
    max_abs = std::max(max_abs, std::abs(d.discrete_poles(i)));
    slowest_hz = std::min(slowest_hz, std::abs(std::log(d.discrete_poles(i))) / (2 * M_PI * ts));
  }
  info["out"] = a.out;
  info["r"] = tuning.r;
  info["states"] = d.num_states();
  info["max_abs_discrete_pole"] = max_abs;
  info["slowest_pole_hz"] = slowest_hz;
  std::ostringstream os;
  os << "sensor noise σ (" << noise_source << "):";
  for (Index i = 0; i < sigma.size(); ++i) os << " " << format_number(sigma(i), 3);
  os << " m\n";
  os << d.num_states() << " states (" << d.plant.nx << " plant + " << d.plant.na << " " << dm.kind
     << "), r = " << tuning.r << " m²·s, largest |pole| " << std::setprecision(8) << max_abs
     << ", slowest pole " << std::setprecision(4) << slowest_hz << " Hz";
  progress(global, os.str());
  if (a.json)
    std::cout << info.dump(2) << std::endl;
  else
    std::cout << a.out << std::endl;
}

void setup(CLI::App& app, GlobalOptions& global) {
  auto* cmd = app.add_subcommand(
      "design",
      "Design the augmented Kalman disturbance observer (d = integrated white noise by "
      "default) for a fitted model, tuned with r, and write its discrete current "
      "estimator (JSON, MAT, or a C header).");
  auto a = std::make_shared<Args>();
  cmd->add_option("-m,--model", a->model, "Model from `poise fit` (.json or .mat)");
  cmd->add_option("--position-model", a->position_model,
                  "Instead of --model: a position-dependent model from `poise fit --records` "
                  "(.json or .mat); writes a scheduled observer, one design per point of a grid "
                  "over the identified positions (docs/method.md §9)");
  cmd->add_option("--spacing", a->spacing_m,
                  "With --position-model: the scheduled observer's grid spacing (m)")
      ->capture_default_str();
  cmd->add_option("--fs", a->fs_hz, "Sample rate of the observer (Hz)")->required();
  cmd->add_option("--r", a->r, "Sensor noise intensity r (m²·s); default σ²/fs from --noise");
  cmd->add_option(
         "--noise", a->noise,
         "Sensor noise σ per sample (m): 'auto' (the model file's estimate from poise frf; "
         "1e-9 without one), one value, or one per sensor. Shapes R = r·diag(σ²)/σ̄², "
         "sets r = σ̄²/fs and the sweep's noise")
      ->capture_default_str();
  cmd->add_option("--q", a->q,
                  "Intensity of the disturbance's white noise (N²/s for the integrator)")
      ->capture_default_str();
  cmd->add_option("--q-s", a->q_s, "Actuator force noise intensity (N²·s)")->capture_default_str();
  cmd->add_option("--disturbance", a->disturbance,
                  "integrator, double-integrator, resonator:F[:ZETA] or low-pass:F")
      ->capture_default_str();
  cmd->add_option(
      "--sweep", a->sweep,
      "R_MIN:R_MAX:N: choose r by the noise/disturbance trade-off on the virtual stage");
  cmd->add_option("--config", a->config,
                  "Stage configuration for --sweep (TOML); default: built-in stage");
  cmd->add_flag("--json", a->json, "Print the design summary as JSON");
  cmd->add_option("-o,--out", a->out, "Observer file (.json, .mat or .h)")->capture_default_str();
  cmd->footer(
      "Examples:\n"
      "  poise design --model p2.json --fs 10000 --noise 1e-9 --out observer_p2.json\n"
      "  poise design --model p2.json --fs 10000 --sweep 1e-26:1e-18:9 --out observer_p2.json\n"
      "  -> observer_p2.json: Ts, the estimator's A, B, C, D, its parts (Ad, Bd, M, Phi, Gamma,\n"
      "     Cz, Cd, ...), the tuning and the channel names; prints states and pole figures.\n"
      "     Next: poise validate, poise export --c observer.h\n"
      "  poise design --position-model position_model.json --fs 10000 --out scheduled.json\n"
      "  -> scheduled.json: one design per point of a 1 cm grid over the identified positions,\n"
      "     the grid, its spacing, the shared coordinates and the hand-over rule (.json or .mat;\n"
      "     .h: the C header). Next: poise validate scan.mat --position-model ... --scheduled");
  cmd->callback([a, &global]() { run(*a, global); });
}

const bool registered =
    register_command({"design", 24, setup, "Design the disturbance observer for a fitted model"});

}  // namespace
}  // namespace poise::cli::cmd_design
