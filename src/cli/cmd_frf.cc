// poise frf: non-parametric closed-loop FRF with 95 % bounds from experiment record files.
#include <algorithm>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "command.h"
#include "data_options.h"
#include "poise/core/error.h"
#include "poise/ident/frf_estimate.h"
#include "poise/io/records.h"

namespace poise::cli::cmd_frf {
namespace {

void setup(CLI::App& app, GlobalOptions& global) {
  auto* cmd = app.add_subcommand(
      "frf",
      "Estimate the closed-loop FRF P = Y U^-1 line by line from SIMO experiment files "
      "(one per input of [u; d]), with covariance and 95 % bounds; periodic records by "
      "period averaging, others by the Local Polynomial Method (--lpm), which also takes "
      "records with several references (inputs excited together, one column of r each).");
  struct Args {
    std::vector<std::string> files;
    std::string out = "frf.json";
    FrfOptions opt;
    bool lpm = false;
    LpmOptions lpm_opt;
    std::string output_kind;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("records", a->files,
                  "Experiment files (.mat or .csv), one per input of [u; d]; with --lpm the "
                  "references (non-zero columns of r) of all files number the inputs")
      ->required();
  cmd->add_option("--transient", a->opt.transient_periods,
                  "Periods dropped at the start of each record")
      ->capture_default_str();
  cmd->add_option("--level", a->opt.level, "Confidence level of the bounds")->capture_default_str();
  cmd->add_flag("--lpm", a->lpm, "Local Polynomial Method (non-periodic records)");
  cmd->add_option("--half-width", a->lpm_opt.half_width,
                  "LPM: window half-width n (bins, window 2n+1); 0: automatic, max(6, the "
                  "smallest n with q = 2n+1 - (nr+1)(R+1) >= 6) for nr references per record")
      ->capture_default_str();
  cmd->add_option("--degree", a->lpm_opt.degree, "LPM: polynomial degree R")->capture_default_str();
  cmd->add_option("--fmin", a->lpm_opt.f_min_hz, "LPM: lowest frequency (Hz)");
  cmd->add_option("--fmax", a->lpm_opt.f_max_hz, "LPM: highest frequency (Hz)");
  cmd->add_option("--step", a->lpm_opt.step, "LPM: every step-th bin")->capture_default_str();
  cmd->add_option("--output-kind", a->output_kind, kOutputKindHelp);
  cmd->add_option("-o,--out", a->out,
                  "Output FRF file (.json, .mat, or .uff: ASCII UFF dataset 58)")
      ->capture_default_str();
  cmd->footer(
      "Example:\n"
      "  poise frf exp/experiment_*.mat --out frf.json\n"
      "  -> frf.json: freq_hz, response [line][output][input], bound, covariance, periods;\n"
      "     prints the number of lines, the radius factor and the sensor noise σ per output\n"
      "     (white level of the period-to-period scatter in [fs/4, fs/2)).\n"
      "  poise frf --lpm --fmin 1 --fmax 200 --step 4 noise_*.csv --out frf_lpm.mat\n"
      "  poise frf --lpm shakers.mat --out frf.json   (one record, r N x 2: two shakers)\n"
      "  One period (after --transient) of an odd or random-odd multisine: the noise from the\n"
      "  lines it leaves free. Accelerometers: --output-kind acceleration (FRF in m/N).");
  cmd->callback([a, &global]() {
    const std::vector<TimeRecord> records =
        read_records(a->files, parse_output_kind_option(a->output_kind));
    FrfEstimate est;
    if (a->lpm) {
      a->lpm_opt.level = a->opt.level;
      est = estimate_frf_lpm(records, a->lpm_opt);
      // The window the estimate used (LpmOptions::half_width 0: automatic).
      Index refs = 1;
      for (const TimeRecord& r : records)
        refs = std::max(refs, static_cast<Index>(reference_columns(r).size()));
      const Index n = a->lpm_opt.half_width > 0 ? a->lpm_opt.half_width
                                                : lpm_half_width(refs, a->lpm_opt.degree);
      progress(global, "LPM: half-width " + std::to_string(n) + " (window " +
                           std::to_string(2 * n + 1) + " bins), up to " + std::to_string(refs) +
                           " reference(s) per record, q = " + std::to_string(est.periods - 1) +
                           " residual degrees of freedom");
    } else {
      est = estimate_frf(records, a->opt);
    }
    for (const auto& w : est.warnings) progress(global, "warning: " + w);
    save_frf(a->out, est);
    progress(global, std::to_string(est.frf.num_frequencies()) + " lines, " +
                         std::to_string(est.frf.num_outputs()) + " outputs × " +
                         std::to_string(est.frf.num_inputs()) + " inputs, radius factor " +
                         std::to_string(est.radius_factor) + ", variance from " +
                         frf_variance_source_name(est.variance_source));
    if (est.output_noise_std.size()) {
      // σ̂ per output channel, in the output's unit (header of estimate_frf, "Output noise").
      std::ostringstream os;
      os << "output noise σ (white level, " << est.noise_band_hz(0) << "–" << est.noise_band_hz(1)
         << " Hz):" << std::setprecision(3);
      for (Index i = 0; i < est.output_noise_std.size(); ++i)
        os << (i ? ", " : " ") << est.frf.outputs()[static_cast<size_t>(i)].name << " "
           << est.output_noise_std(i);
      progress(global, os.str());
    }
    std::cout << a->out << std::endl;
  });
}

const bool registered = register_command(
    {"frf", 22, setup, "Estimate the closed-loop FRF with 95 % bounds from records"});

}  // namespace
}  // namespace poise::cli::cmd_frf
