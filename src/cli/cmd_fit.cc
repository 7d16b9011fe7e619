// poise fit: the structured models P1 = M_inv/s² + D and P2 = P1 + k modes from an FRF file.
#include <algorithm>
#include <array>
#include <iomanip>
#include <iostream>
#include <optional>
#include <sstream>

#include "command.h"
#include "data_options.h"
#include "poise/core/error.h"
#include "poise/ident/fit.h"
#include "poise/ident/frf_estimate.h"
#include "poise/ident/model_order.h"
#include "poise/ident/position_model.h"
#include "poise/io/position_model_file.h"
#include "poise/io/records.h"
#include "poise/pipeline/auto_positions.h"
#include "tables.h"

namespace poise::cli::cmd_fit {
namespace {

// Records grouped by their `position`, one FRF per position.
std::vector<PositionFrf> position_frfs(const std::vector<std::string>& files, Index transient,
                                       const GlobalOptions& global) {
  std::vector<NamedRecord> records;
  for (const std::string& f : files) records.push_back({f, read_time_record(f)});
  std::vector<const NamedRecord*> ptrs;
  for (const NamedRecord& nr : records) ptrs.push_back(&nr);
  const std::vector<PositionGroup> groups = group_by_position(ptrs, ", which --records needs");
  if (groups.size() < 2)
    throw InvalidArgument(
        "--records: all records are at one position; a position-dependent model needs "
        "two or more (for one position, poise frf and --frf)");
  progress(global, "estimating the FRF at " + std::to_string(groups.size()) + " positions");
  FrfOptions fo;
  fo.transient_periods = transient;
  return estimate_position_frfs(groups, fo).frfs;
}

void setup(CLI::App& app, GlobalOptions& global) {
  auto* cmd = app.add_subcommand(
      "fit",
      "Fit P1 = M_inv/s^2 + D (--modes 0) or P2 = P1 + k resonant modes (--modes k) to an "
      "FRF by weighted least squares / variable projection, and write the minimal "
      "standard-plant realization (inputs u, d; outputs y, z).");
  struct Args {
    std::string frf = "frf.json", out = "model.json";
    FitOptions opt;
    std::string modes = "0";
    Index max_modes = 0;
    Index rank = -1;
    bool continuous = false;
    std::vector<std::string> records;
    Index transient = 1;  // as poise auto: poise's experiments start with one transient period
    std::string inputs, outputs, output_kind;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--frf", a->frf,
                  "FRF file: from `poise frf` (.json or .mat), a MAT-file with freq_hz and G "
                  "measured elsewhere, or UFF dataset 58/58b (.uff, .unv)")
      ->capture_default_str();
  cmd->add_option("--inputs", a->inputs,
                  "Groups of the FRF's inputs in order, e.g. u,u,d (default: as the file says; "
                  "all u for a file without groups)");
  cmd->add_option("--outputs", a->outputs,
                  "Groups of the FRF's outputs in order, e.g. y,y,y,z (default: as the file says; "
                  "all y for a file without groups)");
  cmd->add_option("--output-kind", a->output_kind, kOutputKindHelp);
  cmd->add_option("--modes", a->modes,
                  "Resonant modes k (0: P1), or auto: the order chosen from the data "
                  "(stabilization rules, docs/identification.md)")
      ->capture_default_str();
  cmd->add_option("--max-modes", a->max_modes,
                  "With --modes auto: the most modes kept (0: no limit)")
      ->capture_default_str();
  cmd->add_option("--rank", a->rank, "Rank of M_inv (default: chosen from the data)");
  cmd->add_option("--fmin", a->opt.f_min_hz, "Lowest line used (Hz)");
  cmd->add_option("--fmax", a->opt.f_max_hz, "Highest line used (Hz)");
  cmd->add_flag("--inverse-variance", a->opt.inverse_variance_weight,
                "Multiply the weight by 1/(element-averaged FRF variance)");
  cmd->add_option("--emphasis", a->opt.emphasis_exponent,
                  "Exponent a of the default weight's low-frequency emphasis (f_1/f)^a; 0: none "
                  "(default: 2 for inputs held by a controller, 0 for measured forces)");
  cmd->add_flag("--continuous", a->continuous,
                "Fit the continuous model directly (default: from the FRF's input kind, the ZOH "
                "equivalent at its fs for inputs held by the controller, continuous for measured "
                "ones)");
  cmd->add_option("--max-iterations", a->opt.max_iterations, "Levenberg–Marquardt iterations")
      ->capture_default_str();
  cmd->add_option("--reweight-passes", a->opt.reweight_passes,
                  "Passes that reweight each line by its noise variance plus the last model error "
                  "(0: the relative low-frequency weight alone)")
      ->capture_default_str();
  cmd->add_option("--records", a->records,
                  "Instead of --frf: experiment records from several positions, each carrying its "
                  "`position` (docs/formats.md); one FRF per position, one modal fit with shared "
                  "poles, the d- and z-entries interpolated over the position (docs/method.md §9)")
      ->expected(1, -1);
  cmd->add_option("--transient", a->transient,
                  "With --records: periods dropped at the start of every record (as poise auto; "
                  "more are dropped while a record is still settling)")
      ->capture_default_str();
  cmd->add_option("-o,--out", a->out, "Output model file (.json or .mat)")->capture_default_str();
  cmd->footer(
      "Example:\n"
      "  poise fit --frf frf.json --modes 0 --fmax 60 --out p1.json\n"
      "  poise fit --frf frf.json --modes 1 --out p2.json\n"
      "  -> p2.json: A, B, C, D (8 states for rank 3 + 1 mode), channels, and the fit report\n"
      "     (status, cost, modes with freq_hz and damping, per-element fraction within bounds);\n"
      "     prints the modes and the residual peaks (an aid to choose --modes).\n"
      "  poise fit --frf modal_test.uff --outputs y,y,y,z --modes auto --out p2.json\n"
      "  -> an FRF measured elsewhere (UFF 58, or a MAT-file with freq_hz and G): inputs u1…,\n"
      "     outputs regrouped by --inputs/--outputs; a measured force: the continuous basis.\n"
      "  poise fit --records pos*/experiment_*.mat --modes auto --out position_model.json\n"
      "  -> a position-dependent model (format poise.position_model) from records at several\n"
      "     positions (`poise experiment --position x,y`, or a user's records with `position`);\n"
      "     .json or .mat. Next: poise design --position-model position_model.json");
  cmd->callback([a, &global]() {
    if (!a->records.empty()) {
      if (a->modes != "auto" && a->modes != "0" &&
          a->modes.find_first_not_of("0123456789") != std::string::npos)
        throw UsageError("--modes '" + a->modes + "': expected auto or a whole number ≥ 0");
      PositionFitOptions po;
      po.fit = a->opt;
      if (a->rank >= 0) po.fit.rigid_rank = a->rank;
      po.fit.sampled_zoh = !a->continuous;
      std::vector<PositionFrf> frfs = position_frfs(a->records, a->transient, global);
      std::optional<PositionOrder> order;
      if (a->modes == "auto") {
        OrderSearchOptions so;
        so.fit = po.fit;
        so.max_modes = a->max_modes;
        progress(global, "choosing the modes at " + std::to_string(frfs.size()) + " positions");
        order = choose_position_modes(frfs, so);
        po.fit.num_modes = order->freq_hz.size();
        po.fit.initial_freq_hz = order->freq_hz;
        if (!po.fit.rigid_rank) po.fit.rigid_rank = order->rigid_rank;
      } else {
        po.fit.num_modes = std::stol(a->modes);
      }
      const PositionModel m = fit_position_model(frfs, po);
      if (m.shared_fit().status == FitStatus::kFailed)
        throw ComputationError("fit failed: " + m.shared_fit().message);
      save_position_model(a->out, m, order ? &*order : nullptr);
      std::ostringstream os;
      os << "position-dependent model from " << frfs.size() << " positions: rank " << m.rigid_rank()
         << ", " << m.num_flexible() << " modes";
      for (Index i = 0; i < m.freq_hz().size(); ++i)
        os << (i ? ", " : " (") << std::setprecision(6) << m.freq_hz()(i) << " Hz";
      if (m.freq_hz().size()) os << ")";
      os << ", interpolation degree (" << m.degree_x() << ", " << m.degree_y() << ")";
      progress(global, os.str());
      std::cout << a->out << std::endl;
      return;
    }
    FitOptions opt = a->opt;
    if (a->rank >= 0) opt.rigid_rank = a->rank;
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
    const FrfEstimate est =
        load_frf_to_fit(a->frf, a->inputs, a->outputs, parse_output_kind_option(a->output_kind));
    // The basis from the FRF's input kind; --continuous overrides (ZOH needs fs).
    opt.sampled_zoh =
        !a->continuous && est.input_kind == InputKind::kZeroOrderHold && est.fs_hz > 0.0;
    progress(global, basis_line(est, opt.sampled_zoh, a->continuous));
    for (const auto& w : est.warnings) progress(global, "warning: " + w);
    std::optional<OrderSearchResult> order;
    if (search || opt.num_modes > 0) {
      // The order from the diagram, or the order given with start values from the diagram.
      OrderSearchOptions so;
      so.fit = opt;
      so.max_modes = a->max_modes;
      if (!search) so.num_modes = opt.num_modes;
      order = select_model_order(est, so);
      progress(global, stabilization_table(*order));
      opt.num_modes = order->chosen_modes;
      if (opt.num_modes == 0) progress(global, "the data show no resonant mode: the model is P1");
    }
    const FitResult res = order                ? order->chosen()
                          : opt.num_modes == 0 ? fit_rigid_compliance(est, opt)
                                               : fit_modal(est, opt);
    const FitReport& r = res.report;
    if (r.status == FitStatus::kFailed) throw ComputationError("fit failed: " + r.message);
    save_model(a->out, res.model, &r, order ? &*order : nullptr);
    std::ostringstream os;
    os << "P" << (opt.num_modes == 0 ? 1 : 2) << ": " << res.model.nx() << " states, status "
       << r.message << ", cost " << r.cost;
    for (const auto& m : r.modes)
      os << "; mode " << std::setprecision(6) << m.freq_hz << " Hz, ζ " << m.damping;
    if (r.fraction_within_bound.size())
      os << "; mean fraction within 95 % bound " << r.fraction_within_bound.mean();
    if (r.residual_peaks_hz.size())
      os << "; residual peaks at " << r.residual_peaks_hz.transpose() << " Hz";
    progress(global, os.str());
    for (const std::string& w : r.warnings) progress(global, "warning: " + w);
    std::cout << a->out << std::endl;
  });
}

const bool registered = register_command(
    {"fit", 23, setup, "Fit P1 or P2 to an FRF, or a position-dependent model to records"});

}  // namespace
}  // namespace poise::cli::cmd_fit
