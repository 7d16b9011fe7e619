// poise validate: the observers and the rigid-body estimate on recorded experiments.
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "command.h"
#include "poise/core/error.h"
#include "poise/io/atomic_file.h"
#include "poise/io/observer_file.h"
#include "poise/io/records.h"
#include "poise/io/report.h"
#include "poise/io/validation.h"
#include "poise/validate/validate.h"

namespace poise::cli::cmd_validate {
namespace {

struct Args {
  std::vector<std::string> records, observers, models;
  std::string frf, rigid_model, out = "validation.json", report;
  RecordedValidationOptions opt;
  bool json = false;
};

// "NAME=FILE" or "FILE" (named by its stem).
std::pair<std::string, std::string> named(const std::string& s) {
  const size_t eq = s.find('=');
  if (eq != std::string::npos && eq > 0 && !std::filesystem::exists(s))
    return {s.substr(0, eq), s.substr(eq + 1)};
  return {std::filesystem::path(s).stem().string(), s};
}

void run(const Args& a, const GlobalOptions& global) {
  RecordedValidationInputs in;
  for (const auto& f : a.records)
    in.records.emplace_back(std::filesystem::path(f).stem().string(), read_time_record(f));
  for (const auto& s : a.observers) {
    auto [n, f] = named(s);
    if (n == "rb")
      throw UsageError("--observer " + s + ": the name 'rb' is the rigid-body estimate's");
    in.observers.emplace_back(n, load_observer(f));
  }
  for (const auto& s : a.models) {
    auto [n, f] = named(s);
    in.models.emplace_back(n, load_model(f));
  }
  if (!a.frf.empty()) in.frf = load_frf(a.frf);
  // ẑ_RB = T y with T from the rigid-body part of --rigid-model, else of the first --model.
  if (!a.rigid_model.empty() || !in.models.empty()) {
    const std::string file =
        !a.rigid_model.empty() ? a.rigid_model : named(a.models.front()).second;
    const StandardPlant m = !a.rigid_model.empty() ? load_model(file) : in.models.front().second;
    try {
      in.T = rigid_body_map(m);
    } catch (const InvalidArgument& e) {
      throw InvalidArgument(file + ": " + e.what());
    }
  }
  const std::filesystem::path out(a.out);
  if (std::filesystem::exists(out))
    for (const auto& f : a.records)
      if (std::filesystem::equivalent(f, out))
        throw UsageError(a.out + ": would overwrite an input record");
  const RecordedValidation v = validate_recorded(in, a.opt);
  write_file_atomic(out, v.data.dump() + "\n");
  if (!a.report.empty()) write_report(v.data, a.report);
  std::ostringstream os;
  for (const auto& [rec, r] : v.summary["records"].items()) {
    if (!r.contains("metrics")) {
      os << "\n  " << rec << ": no z in the record, no e_ẑ metrics";
      continue;
    }
    os << "\n  " << rec << ":";
    for (const auto& [est, m] : r["metrics"].items()) {
      if (!m["rms_ez"].is_number()) {
        os << "  " << est << " no ẑ (its model has no z; d̂ only)";
        continue;
      }
      os << "  " << est << " RMS e_ẑ " << std::setprecision(3) << m["rms_ez"].get<double>() << " m";
    }
  }
  progress(global, "validation" + os.str());
  if (a.json)
    std::cout << v.summary.dump(2) << std::endl;
  else
    std::cout << a.out << (a.report.empty() ? "" : "\n" + a.report) << std::endl;
}

void setup(CLI::App& app, GlobalOptions& global) {
  auto* cmd = app.add_subcommand(
      "validate",
      "Run observers (and the rigid-body estimate ẑ_RB) on recorded experiments: e_ẑ = "
      "z − ẑ and its MA/MSD where the records hold z, d̂ against d, and |d → e_ẑ| with "
      "95 % bounds from the periodic record that excites d. Writes the report data.");
  auto a = std::make_shared<Args>();
  cmd->add_option("records", a->records, "Experiment files (.mat or .csv)")->required();
  cmd->add_option("--observer", a->observers,
                  "Observer from `poise design`, as FILE or NAME=FILE (repeatable)");
  cmd->add_option("--model", a->models,
                  "Model fit to overlay on the FRF, FILE or NAME=FILE (repeatable)");
  cmd->add_option("--frf", a->frf, "The measured FRF from `poise frf`, shown with the fits");
  cmd->add_option("--rigid-model", a->rigid_model,
                  "Model whose rigid-body part gives ẑ_RB = T y (default: the first --model)");
  cmd->add_option("--transient", a->opt.transient_s, "Seconds left out of the metrics")
      ->capture_default_str();
  cmd->add_option("--window", a->opt.window_s, "MA/MSD window (s)")->capture_default_str();
  cmd->add_option("--transient-periods", a->opt.transient_periods,
                  "Periods dropped for the d → e_ẑ estimate")
      ->capture_default_str();
  cmd->add_option("-o,--out", a->out, "Report data (JSON): `poise report --data` reads it")
      ->capture_default_str();
  cmd->add_option("--report", a->report, "Also write the HTML report here");
  cmd->add_flag("--json", a->json, "Print the summary (metrics per record and estimator) as JSON");
  cmd->footer(
      "Example (after poise frf, poise fit and poise design):\n"
      "  poise validate exp/*.mat --frf frf.json --model P1=p1.json --model P2=p2.json \\\n"
      "      --observer P1=observer_p1.json --observer P2=observer_p2.json \\\n"
      "      --out validation.json --report report.html\n"
      "  -> validation.json (report data) and report.html; prints the RMS of e_ẑ per record and\n"
      "     estimator. Records are matched to the observers by channel name.");
  cmd->callback([a, &global]() { run(*a, global); });
}

const bool registered =
    register_command({"validate", 25, setup, "Run the observers on records: e_ẑ, d̂ and |d → e_ẑ|"});

}  // namespace
}  // namespace poise::cli::cmd_validate
