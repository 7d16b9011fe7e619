// poise excite: design a multisine excitation and write it to a file (docs/formats.md).
#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "command.h"
#include "poise/core/error.h"
#include "poise/ident/multisine.h"
#include "poise/io/atomic_file.h"
#include "poise/io/excitation_file.h"

namespace poise::cli::cmd_excite {
namespace {

std::vector<std::pair<double, double>> read_table(const std::string& path) {
  std::istringstream in(read_file(path));
  std::vector<std::pair<double, double>> t;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty() || line[0] == '#') continue;
    double f, a;
    char comma;
    std::istringstream ls(line);
    if (!(ls >> f >> comma >> a) || comma != ',') {
      if (n == 1) continue;  // a header row
      throw UsageError(path + ": line " + std::to_string(n) + ": expected 'freq_hz,amplitude'");
    }
    t.emplace_back(f, a);
  }
  return t;
}

void setup(CLI::App& app, GlobalOptions& global) {
  auto* cmd = app.add_subcommand(
      "excite",
      "Design a periodic multisine excitation (random or Schroeder phases, line set, "
      "low-frequency emphasis, crest-factor reduction) and write it as JSON (+ CSV).");
  struct Args {
    MultisineSpec spec;
    std::string lines = "all", phase = "random", table, out = "excitation.json", csv;
    bool flat = false;
    double peak = 0.0;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--fs", a->spec.fs_hz, "Sample rate (Hz)")->capture_default_str();
  cmd->add_option("--f0", a->spec.f0_hz, "Frequency resolution (Hz); period N = fs/f0")
      ->capture_default_str();
  cmd->add_option("--fmin", a->spec.f_min_hz, "Lowest excited frequency (Hz)")
      ->capture_default_str();
  cmd->add_option("--fmax", a->spec.f_max_hz, "Highest excited frequency (Hz)")
      ->capture_default_str();
  cmd->add_option("--lines", a->lines, "Line set: all, odd, random-odd")
      ->capture_default_str()
      ->check(CLI::IsMember({"all", "odd", "random-odd"}));
  cmd->add_option("--phase", a->phase, "Phases: random, schroeder")
      ->capture_default_str()
      ->check(CLI::IsMember({"random", "schroeder"}));
  cmd->add_option("--seed", a->spec.seed, "Seed of the random phases")->capture_default_str();
  cmd->add_flag("--flat", a->flat, "Flat amplitude spectrum (no linear low-frequency emphasis)");
  cmd->add_option("--ratio", a->spec.high_frequency_ratio,
                  "Linear emphasis: amplitude at fmax relative to fmin")
      ->capture_default_str();
  cmd->add_option("--table", a->table,
                  "Amplitude table CSV 'freq_hz,amplitude' (overrides the emphasis)");
  cmd->add_option("--rms", a->spec.rms, "RMS of the signal (N)")->capture_default_str();
  cmd->add_option("--peak", a->peak, "Peak of the signal (N); overrides --rms");
  cmd->add_option("--crest-iterations", a->spec.crest_iterations,
                  "Crest-factor reduction iterations (clipping/swapping)")
      ->capture_default_str();
  cmd->add_option("-o,--out", a->out, "Output JSON file")->capture_default_str();
  cmd->add_option("--csv", a->csv, "Also write one period as CSV (columns n, t_s, r)");
  cmd->footer(
      "Example:\n"
      "  poise excite --fs 10000 --f0 1 --fmin 1 --fmax 150 --rms 1 --crest-iterations 50 \\\n"
      "               --out excitation.json\n"
      "  -> excitation.json: one period of N = 10000 samples, 150 lines, linear emphasis from\n"
      "     1 at 1 Hz to 0.1 at 150 Hz; prints the crest factor. Feed it to `poise experiment`.");
  cmd->callback([a, &global]() {
    MultisineSpec spec = a->spec;
    spec.lines = a->lines == "all"   ? LineSet::kAll
                 : a->lines == "odd" ? LineSet::kOdd
                                     : LineSet::kRandomOdd;
    spec.phase = a->phase == "random" ? PhaseKind::kRandom : PhaseKind::kSchroeder;
    spec.linear_low_frequency_emphasis = !a->flat;
    if (!a->table.empty()) spec.amplitude_table = read_table(a->table);
    if (a->peak > 0.0) spec.peak = a->peak;
    const Multisine ms = design_multisine(spec);
    save_excitation_json(a->out, ms);
    if (!a->csv.empty()) {
      std::ostringstream os;
      os.precision(17);
      os << "# poise excitation, fs_hz = " << ms.fs_hz << ", period = " << ms.period
         << "\nn,t_s,r\n";
      for (Index n = 0; n < ms.period; ++n)
        os << n << "," << static_cast<double>(n) / ms.fs_hz << "," << ms.signal(n) << "\n";
      write_file_atomic(a->csv, os.str());
    }
    progress(global, std::to_string(ms.line_bins.size()) + " lines, period " +
                         std::to_string(ms.period) + " samples, crest factor " +
                         std::to_string(ms.crest_factor));
    std::cout << a->out << std::endl;
  });
}

const bool registered = register_command({"excite", 20, setup, "Design a multisine excitation"});

}  // namespace
}  // namespace poise::cli::cmd_excite
