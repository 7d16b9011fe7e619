// poise check: a controller file against a measured FRF (the Nyquist criterion on the FRF's
// lines, the modulus margins at the plant input and output, their worst case over the bounds).
#include <cmath>
#include <iostream>
#include <optional>
#include <sstream>

#include "command.h"
#include "data_options.h"
#include "poise/control/frf_check.h"
#include "poise/core/error.h"
#include "poise/core/format.h"
#include "poise/io/controller_file.h"
#include "poise/io/frf_check_output.h"
#include "poise/io/records.h"

namespace poise::cli::cmd_check {
namespace {

struct Args {
  std::string controller, frf, model, inputs, outputs, output_kind;
  bool json = false;
};

// The check in words, a line per figure.
std::string check_text(const FrfLoopCheck& c) {
  const LoopStability& m = c.margins;
  std::ostringstream os;
  os << c.message << "\n";
  const auto worst = [&](double w, double hz) {
    return c.has_bounds ? " (worst case over the 95 % bounds " + format_number(w, 3) + " at " +
                              format_number(hz, 4) + " Hz)"
                        : std::string(" (no bounds: the FRF has no covariance)");
  };
  os << "modulus margin at the plant input  σ_min(I + KP) " << format_number(m.modulus_margin, 3)
     << " at " << format_number(m.modulus_margin_hz, 4) << " Hz"
     << worst(c.worst_input, c.worst_input_hz) << "\n";
  os << "modulus margin at the plant output σ_min(I + PK) "
     << format_number(m.modulus_margin_output, 3) << " at "
     << format_number(m.modulus_margin_output_hz, 4) << " Hz"
     << worst(c.worst_output, c.worst_output_hz) << "\n";
  if (c.direction_reported) {
    os << "  the sensor direction amplified most there (|entry|, phase °):";
    for (Index i = 0; i < m.output_direction.size(); ++i)
      os << " " << format_number(std::abs(m.output_direction(i)), 3) << "∠"
         << format_number(std::arg(m.output_direction(i)) * 180 / M_PI, 3);
    os << "\n";
  }
  os << "lines " << format_number(c.band_low_hz, 4) << " … " << format_number(c.band_high_hz, 4)
     << " Hz; largest phase step of det(I + L) between lines "
     << format_number(c.largest_step_rad * 180 / M_PI, 3) << "° near "
     << format_number(c.largest_step_hz, 4) << " Hz\n";
  for (const std::string& n : c.notes) os << n << "\n";
  return os.str();
}

void run(const Args& a) {
  const StateSpace k = load_controller(a.controller);
  const FrfEstimate est =
      load_frf_to_fit(a.frf, a.inputs, a.outputs, parse_output_kind_option(a.output_kind));
  std::optional<StandardPlant> model;
  if (!a.model.empty()) model = load_model(a.model);
  FrfCheckOptions o;
  o.frf_name = a.frf;
  o.controller_name = a.controller;
  const FrfLoopCheck c = check_loop_on_frf(est, k, model ? &*model : nullptr, o);
  if (a.json) {
    nlohmann::json j = frf_check_json(c);
    j["controller"] = a.controller;
    j["frf"] = a.frf;
    if (!a.model.empty()) j["model"] = a.model;
    std::cout << j.dump(2) << std::endl;
  } else {
    std::cout << check_text(c) << std::flush;
  }
  if (!c.stable)
    throw ComputationError("check: " + a.controller + " on " + a.frf + ": " + c.message);
}

void setup(CLI::App& app, GlobalOptions& /*global*/) {
  auto* cmd = app.add_subcommand(
      "check",
      "Check a discrete controller against a measured FRF of the plant: the multivariable "
      "Nyquist criterion on the FRF's lines (the open-loop poles outside the unit circle "
      "counted from the controller and the model; poles at z = 1 indented), the modulus "
      "margins at the plant input σ_min(I + KP) and output σ_min(I + PK), and their worst case "
      "over the FRF's 95 % bounds. Exit 0 when stable, 1 when unstable or unresolved.");
  auto a = std::make_shared<Args>();
  cmd->add_option("--controller", a->controller,
                  "Controller file (.json or .mat): `poise export --inferential`, or any in "
                  "poise's controller format (inputs group y, outputs group u)")
      ->required();
  cmd->add_option("--frf", a->frf,
                  "FRF of the plant: from `poise frf` (.json or .mat), a MAT-file with freq_hz "
                  "and G, or UFF 58/58b (.uff)")
      ->required();
  cmd->add_option("--model", a->model,
                  "Fitted model (`poise fit`): the plant outside the FRF's band and its "
                  "open-loop poles; without it the mass line of the edge lines");
  cmd->add_option("--inputs", a->inputs,
                  "The FRF's input groups, e.g. u,u,u,d (files that do not say)");
  cmd->add_option("--outputs", a->outputs, "The FRF's output groups, e.g. y,y,y,y,z");
  cmd->add_option("--output-kind", a->output_kind, kOutputKindHelp);
  cmd->add_flag("--json", a->json, "JSON output (docs/formats.md, \"poise check\")");
  cmd->footer(
      "Example:\n"
      "  poise export --observer observer_p2.json --inferential --out controller.json\n"
      "  poise check --controller controller.json --frf frf.json --model p2.json\n"
      "  -> stable: det(I + L) winds 0 times about 0, as many as the open-loop poles outside ...\n"
      "     modulus margin at the plant input  σ_min(I + KP) 0.596 at 41.2 Hz (worst case ...)\n"
      "     modulus margin at the plant output σ_min(I + PK) 0.594 at 41.2 Hz (worst case ...)");
  cmd->callback([a]() { run(*a); });
}

const bool registered = register_command(
    {"check", 95, setup, "Check a controller against a measured FRF: Nyquist, margins both sides"});

}  // namespace
}  // namespace poise::cli::cmd_check
