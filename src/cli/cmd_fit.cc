// poise fit: the structured models P1 = M_inv/s² + D and P2 = P1 + k modes from an FRF file.
#include <iomanip>
#include <iostream>
#include <optional>
#include <sstream>

#include "command.h"
#include "tables.h"
#include "poise/core/error.h"
#include "poise/ident/fit.h"
#include "poise/ident/model_order.h"
#include "poise/io/records.h"

namespace poise::cli {
namespace {

void setup(CLI::App& app, GlobalOptions& global) {
  auto* cmd = app.add_subcommand(
      "fit", "Fit P1 = M_inv/s^2 + D (--modes 0) or P2 = P1 + k resonant modes (--modes k) to an "
             "FRF by weighted least squares / variable projection, and write the minimal "
             "standard-plant realization (inputs u, d; outputs y, z).");
  struct Args {
    std::string frf = "frf.json", out = "model.json";
    FitOptions opt;
    std::string modes = "0";
    Index max_modes = 6;
    Index rank = -1;
    bool continuous = false;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--frf", a->frf, "FRF file from `poise frf` (.json or .mat)")->capture_default_str();
  cmd->add_option("--modes", a->modes,
                  "Resonant modes k (0: P1), or auto: the order chosen from the data "
                  "(stabilization rules, docs/identification.md)")
      ->capture_default_str();
  cmd->add_option("--max-modes", a->max_modes, "With --modes auto: the largest order chosen")
      ->capture_default_str();
  cmd->add_option("--rank", a->rank, "Rank of M_inv (default: chosen from the data)");
  cmd->add_option("--fmin", a->opt.f_min_hz, "Lowest line used (Hz)");
  cmd->add_option("--fmax", a->opt.f_max_hz, "Highest line used (Hz)");
  cmd->add_flag("--inverse-variance", a->opt.inverse_variance_weight,
                "Multiply the weight by 1/(element-averaged FRF variance)");
  cmd->add_flag("--continuous", a->continuous,
                "Fit the continuous model directly (default: its ZOH equivalent at the FRF's fs)");
  cmd->add_option("--max-iterations", a->opt.max_iterations, "Levenberg–Marquardt iterations")->capture_default_str();
  cmd->add_option("--reweight-passes", a->opt.reweight_passes,
                  "Passes that reweight each line by its noise variance plus the last model error "
                  "(0: the relative low-frequency weight alone)")->capture_default_str();
  cmd->add_option("-o,--out", a->out, "Output model file (.json or .mat)")->capture_default_str();
  cmd->footer(
      "Example:\n"
      "  poise fit --frf frf.json --modes 0 --fmax 60 --out p1.json\n"
      "  poise fit --frf frf.json --modes 1 --out p2.json\n"
      "  -> p2.json: A, B, C, D (8 states for rank 3 + 1 mode), channels, and the fit report\n"
      "     (status, cost, modes with freq_hz and damping, per-element fraction within bounds);\n"
      "     prints the modes and the residual peaks (an aid to choose --modes).");
  cmd->callback([a, &global]() {
    FitOptions opt = a->opt;
    if (a->rank >= 0) opt.rigid_rank = a->rank;
    opt.sampled_zoh = !a->continuous;
    const bool search = a->modes == "auto";
    if (!search) {
      std::size_t used = 0;
      try {
        opt.num_modes = std::stol(a->modes, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != a->modes.size() || opt.num_modes < 0)
        throw UsageError("--modes '" + a->modes + "': expected auto or a whole number ≥ 0");
    }
    const FrfEstimate est = load_frf(a->frf);
    std::optional<OrderSearchResult> order;
    if (search) {
      OrderSearchOptions so;
      so.fit = opt;
      so.max_modes = a->max_modes;
      order = select_model_order(est, so);
      progress(global, stabilization_table(*order));
      opt.num_modes = order->chosen_modes;
    }
    const FitResult res = order ? order->chosen()
                          : opt.num_modes == 0 ? fit_rigid_compliance(est, opt)
                                               : fit_modal(est, opt);
    const FitReport& r = res.report;
    if (r.status == FitStatus::kFailed) throw ComputationError("fit failed: " + r.message);
    save_model(a->out, res.model, &r, order ? &*order : nullptr);
    std::ostringstream os;
    os << "P" << (opt.num_modes == 0 ? 1 : 2) << ": " << res.model.nx() << " states, status "
       << r.message << ", cost " << r.cost;
    for (const auto& m : r.modes) os << "; mode " << std::setprecision(6) << m.freq_hz << " Hz, ζ " << m.damping;
    if (r.fraction_within_bound.size()) os << "; mean fraction within 95 % bound " << r.fraction_within_bound.mean();
    if (r.residual_peaks_hz.size()) os << "; residual peaks at " << r.residual_peaks_hz.transpose() << " Hz";
    progress(global, os.str());
    std::cout << a->out << std::endl;
  });
}

const bool registered = register_command({"fit", 23, setup});

}  // namespace
}  // namespace poise::cli
