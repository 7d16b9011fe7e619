// poise export: models, FRFs and observers to MAT or JSON, and observers to a C header.
#include <filesystem>
#include <iostream>
#include <optional>

#include "command.h"
#include "poise/control/frf_check.h"
#include "poise/control/inferential.h"
#include "poise/control/inferential_design.h"
#include "poise/core/discretize.h"
#include "poise/core/error.h"
#include "poise/core/format.h"
#include "poise/io/config.h"
#include "poise/io/controller_file.h"
#include "poise/io/export_c.h"
#include "poise/io/observer_file.h"
#include "poise/io/records.h"

namespace poise::cli::cmd_export {
namespace {

struct Args {
  std::string observer, model, frf, out, c_header, prefix, config;
  bool inferential = false, feedforward = false, design = false;
  double blend_hz = 20.0, compensate_hz = 0.0;
};

// The inferential controller of an observer on the configured stage's loop, checked on the
// stage's true plant first: a controller that destabilizes it is refused. With --frf the
// controller is checked on the measured FRF (and --model outside its band) as well, and that
// check decides: the stage's figures are then printed only, as the plant may not be the stage.
void export_inferential(const Args& a, const GlobalOptions& global, const std::string& target) {
  InferentialOptions opt;
  opt.blend_hz = a.blend_hz;
  opt.compensate_disturbance = a.compensate_hz > 0;
  opt.compensation_hz = a.compensate_hz;
  opt.validate();
  const LoadedObserver o = load_observer(a.observer);
  const StageConfig config =
      a.config.empty() ? default_stage_config() : config_from_file(a.config).stage;
  progress(global, "building the stage's loop");
  const Stage stage(config);
  const DofFeedback base = DofFeedback::from_stage(stage);
  std::optional<InferentialDesign> design;
  if (a.design) {
    // The stage's three controllers retuned for this loop on the observer's model
    // (design_inferential_loop, the default specification); a design that misses it is refused.
    progress(global, "designing the rigid-body controllers on the observer's model");
    const std::array<DofControllerShape, 3> shapes = {stage.dof_controller_shape(0),
                                                      stage.dof_controller_shape(1),
                                                      stage.dof_controller_shape(2)};
    InferentialOptions loop = opt;
    loop.compensate_disturbance = false;
    design = design_inferential_loop(base, shapes, o.design, loop);
    if (!design->ok())
      throw ComputationError(a.observer +
                             ": the designed controllers miss the specification on "
                             "the observer's model: " +
                             design->message);
    progress(global, "designed: crossover " + format_number(design->shapes[0].bandwidth_hz, 4) +
                         " Hz, on the model 10 Hz ratio " +
                         format_number(design->model.target_ratio, 3) + ", margins " +
                         format_number(design->model.stability.modulus_margin, 3) + " (input), " +
                         format_number(design->model.stability.modulus_margin_output, 3) +
                         " (output)");
    if (opt.compensate_disturbance) {
      // The d̂ compensation at the corner asked, its gain sized to keep the margins.
      InferentialDesignSpec spec;
      spec.compensation_hz = {opt.compensation_hz};
      const CompensationDesign c =
          design_compensation(design->feedback, base, o.design, loop, spec);
      if (c.status != DesignStatus::kMet)
        throw ComputationError(a.observer + ": --compensate-hz " + format_number(a.compensate_hz) +
                               ": " + c.message);
      opt = c.options;
      progress(global, "d̂ compensation sized: gain " + format_number(opt.compensation_gain, 3));
    }
  }
  const DofFeedback fb = design ? design->feedback : base;
  // Setpoint acceleration feedforward from the rigid body of the observer's model.
  if (a.feedforward) opt.acceleration_feedforward = acceleration_feedforward_gain(fb, o.design);
  const StateSpace k = inferential_controller(fb, &o.design, opt);
  const LoopStability s = loop_stability(
      c2d(stage.standard_plant().system(), fb.ts), k,
      margin_grid(fb.ts, stage.modes_hz(), stage.damping().tail(stage.num_flexible_modes())));
  if (!s.stable && a.frf.empty())
    throw InvalidArgument(a.observer + ": the inferential loop is " + s.message +
                          "; try a lower --blend-hz or no --compensate-hz");
  progress(global,
           "the loop on the stage's true plant: " +
               (s.stable ? "stable, largest |pole| " + format_number(s.max_abs_pole) : s.message) +
               ", modulus margin " + format_number(s.modulus_margin, 3) + " at " +
               format_number(s.modulus_margin_hz, 4) + " Hz (input), " +
               format_number(s.modulus_margin_output, 3) + " at " +
               format_number(s.modulus_margin_output_hz, 4) + " Hz (output)");
  ControllerInfo info;
  info.observer = a.observer;
  info.options = opt;
  info.feedforward_shift_s = a.feedforward ? feedforward_time_shift_s(fb) : 0.0;
  info.stability = s;
  info.design = design;
  const StateSpace ku = inferential_controller_u(fb, &o.design, opt);
  if (!a.frf.empty()) {
    const FrfEstimate est = load_frf(a.frf);
    std::optional<StandardPlant> model;
    if (!a.model.empty()) model = load_model(a.model);
    FrfCheckOptions co;
    co.frf_name = a.frf;
    co.controller_name = "the inferential controller of " + a.observer;
    const FrfLoopCheck c = check_loop_on_frf(est, ku, model ? &*model : nullptr, co);
    if (c.resolved && !c.stable)
      throw ComputationError(a.observer + ": the inferential loop on " + a.frf + " is " +
                             c.message + "; try a lower --blend-hz or no --compensate-hz");
    progress(global, "the loop on " + a.frf + ": " + c.message + "; modulus margin " +
                         format_number(c.margins.modulus_margin, 3) + " at " +
                         format_number(c.margins.modulus_margin_hz, 4) + " Hz (input), " +
                         format_number(c.margins.modulus_margin_output, 3) + " at " +
                         format_number(c.margins.modulus_margin_output_hz, 4) + " Hz (output)");
    info.frf = a.frf;
    info.frf_check = c;
  }
  if (!a.c_header.empty() && !a.prefix.empty())
    write_controller_c_header(ku, target, a.prefix);
  else
    save_controller(target, ku, info);
}

void run(const Args& a, const GlobalOptions& global) {
  if (a.inferential && a.observer.empty())
    throw UsageError("--inferential: give the observer (--observer FILE)");
  const int sources =
      a.inferential ? !a.observer.empty() : !a.observer.empty() + !a.model.empty() + !a.frf.empty();
  if (sources != 1) throw UsageError("export: give exactly one of --observer, --model, --frf");
  if (a.feedforward && !a.inferential) throw UsageError("--feedforward: only with --inferential");
  if (a.design && !a.inferential) throw UsageError("--design: only with --inferential");
  if (a.inferential && !a.model.empty() && a.frf.empty())
    throw UsageError("--inferential --model: the model is the plant outside the band of --frf");
  if (a.out.empty() == a.c_header.empty())
    throw UsageError("export: give exactly one of --out FILE (.mat or .json) and --c FILE.h");
  const auto same = [](const std::string& in, const std::string& out) {
    std::error_code ec;
    return std::filesystem::equivalent(in, out, ec);
  };
  const std::string target = a.out.empty() ? a.c_header : a.out;
  const std::string source = a.inferential ? a.observer : a.observer + a.model + a.frf;
  for (const std::string& in : {a.observer, a.model, a.frf})
    if (!in.empty() && same(in, target)) throw UsageError(target + ": would overwrite the input");
  const bool scheduled = !a.observer.empty() && is_scheduled_observer_file(a.observer);
  if (scheduled) {
    // A scheduled observer (poise design --position-model): JSON ⇄ MAT, or the C header.
    if (a.inferential || !a.config.empty())
      throw UsageError(a.observer + ": a scheduled observer has no inferential export");
    const LoadedScheduledObserver o = load_scheduled_observer(a.observer);
    if (!a.c_header.empty() && !a.prefix.empty())
      write_scheduled_observer_c_header(o.design, a.c_header, a.prefix);
    else
      save_scheduled_observer(target, o.design, o.channels);
  } else if (a.inferential) {
    if (a.observer.empty()) throw UsageError("--inferential: give the observer (--observer FILE)");
    export_inferential(a, global, target);
  } else if (!a.config.empty()) {
    throw UsageError("--config: only with --inferential");
  } else if (!a.c_header.empty()) {
    if (a.observer.empty())
      throw UsageError("--c: only an observer (--observer FILE) has a C form");
    const LoadedObserver o = load_observer(a.observer);
    if (a.prefix.empty())
      save_observer(a.c_header, o.design, o.channels);
    else
      write_observer_c_header(o.design, a.c_header, a.prefix);
  } else if (!a.observer.empty()) {
    const LoadedObserver o = load_observer(a.observer);
    save_observer(a.out, o.design, o.channels);
  } else if (!a.model.empty()) {
    save_model(a.out, load_model(a.model));
  } else {
    save_frf(a.out, load_frf(a.frf));
  }
  progress(global, "wrote " + target + " from " + source);
  std::cout << target << std::endl;
}

void setup(CLI::App& app, GlobalOptions& global) {
  auto* cmd = app.add_subcommand(
      "export",
      "Convert a model, an FRF or an observer between JSON and MAT (A, B, C, D, Ts and "
      "names for MATLAB), or write an observer as a dependency-free C header with a "
      "step function for a real-time target.");
  auto a = std::make_shared<Args>();
  cmd->add_option("--observer", a->observer,
                  "Observer from `poise design` (.json or .mat), fixed or scheduled "
                  "(--position-model)");
  cmd->add_option("--model", a->model,
                  "Model from `poise fit` (.json or .mat); with --inferential and --frf the "
                  "plant outside the FRF's band in the loop check");
  cmd->add_option("--frf", a->frf,
                  "FRF from `poise frf` (.json or .mat); with --inferential the measured plant "
                  "the controller is checked on (as `poise check`)");
  cmd->add_option("-o,--out", a->out, "Output file, format by extension: .mat or .json");
  cmd->add_option("--c", a->c_header, "Output C header (observers and --inferential)");
  cmd->add_flag("--inferential", a->inferential,
                "Export the inferential controller built from --observer and the stage's loop: "
                "one discrete system, inputs [y; r_z], output u (docs/method.md §8)");
  cmd->add_option("--config", a->config,
                  "Stage configuration (TOML) of --inferential; default: built-in stage");
  cmd->add_option("--blend-hz", a->blend_hz,
                  "--inferential: corner of the low-pass on ẑ − ẑ_RB (Hz; 0: none)")
      ->capture_default_str();
  cmd->add_option("--compensate-hz", a->compensate_hz,
                  "--inferential: also cancel d̂, low-passed at this corner (Hz; 0: off)")
      ->capture_default_str();
  cmd->add_flag("--feedforward", a->feedforward,
                "--inferential: add setpoint acceleration feedforward from the rigid body of the "
                "observer's model, u_ff = A (S M_inv A)⁻¹ e₀ a_ref, as a further input a_ref "
                "(the reference acceleration at t_k + (½ + delay) Ts; docs/method.md §8)");
  cmd->add_flag("--design", a->design,
                "--inferential: the stage's rigid-body controllers retuned for the loop on ẑ on "
                "the observer's model (10 Hz hood force rejected to 0.45 of the conventional "
                "loop's, modulus margins ≥ 0.45 on both sides; docs/method.md §8), checked on "
                "the stage's true plant; with --compensate-hz the d̂ compensation's gain sized "
                "to keep the margins");
  cmd->add_option(
      "--prefix", a->prefix,
      "C identifier prefix of the header's arrays and <prefix>_step (default: the file's stem)");
  cmd->footer(
      "Examples:\n"
      "  poise export --observer observer_p2.json --c observer.h\n"
      "  -> observer.h: #define OBSERVER_N ..., static const double observer_W[...],\n"
      "     void observer_step(double state[], const double u_prev[], const double y[],\n"
      "                        double z_hat[], double d_hat[]);\n"
      "  poise export --observer observer_p2.json --out observer_p2.mat   # ss(A, B, C, D, Ts)\n"
      "  poise export --observer observer_p2.json --inferential --c controller.h\n"
      "  -> controller_step(double state[], const double in[] /* y, r_z */, double out[] /* u "
      "*/);\n"
      "  poise export --observer observer_p2.json --inferential --out controller.mat\n"
      "  poise export --observer observer_p2.json --inferential --feedforward --c controller.h\n"
      "  poise export --observer observer_p2.json --inferential --design --out designed.json\n"
      "  -> in[] = y, r_z, a_ref (the setpoint's acceleration at t_k + (1/2 + delay) Ts)\n"
      "  poise export --observer scheduled.json --c scheduled.h\n"
      "  -> the scheduled observer: the gain tables of every design, scheduled_reset(&s, x, y)\n"
      "     and scheduled_step(&s, u_prev, y, x, y, z_hat, d_hat) with the nearest-design\n"
      "     look-up and the hand-over; no allocation, no libm\n"
      "  poise export --observer observer_p2.json --inferential --frf frf.json --model p2.json \\\n"
      "      --out controller.json   # also checked on the measured FRF (poise check)\n"
      "  poise export --model p2.json --out p2.mat\n"
      "  poise export --frf frf.json --out frf.mat");
  cmd->callback([a, &global]() { run(*a, global); });
}

const bool registered =
    register_command({"export", 90, setup,
                      "Convert models, FRFs and observers; C headers; the inferential controller"});

}  // namespace
}  // namespace poise::cli::cmd_export
