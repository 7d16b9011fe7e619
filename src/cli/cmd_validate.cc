// poise validate: the observers and the rigid-body estimate on recorded experiments.
#include <array>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "command.h"
#include "poise/core/error.h"
#include "poise/core/format.h"
#include "poise/io/atomic_file.h"
#include "poise/io/moving_output.h"
#include "poise/io/observer_file.h"
#include "poise/io/position_model_file.h"
#include "poise/io/records.h"
#include "poise/io/report.h"
#include "poise/io/validation.h"
#include "poise/pipeline/moving.h"
#include "poise/validate/validate.h"

namespace poise::cli::cmd_validate {
namespace {

struct Args {
  std::vector<std::string> records, observers, models;
  std::string frf, rigid_model, out = "validation.json", report, position_model, scheduled;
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

// Moving records (docs/formats.md): the scheduled observer of --scheduled against ẑ_RB(ρ) and
// the fixed observer, the design at the schedule's centre with the same tuning, read out at ρ
// with --position-model (docs/method.md §9).
void run_moving(const Args& a, const GlobalOptions& global) {
  if (a.position_model.empty() || a.scheduled.empty())
    throw UsageError("--scheduled and --position-model: moving records need both");
  if (!a.observers.empty() || !a.models.empty() || !a.frf.empty() || !a.rigid_model.empty())
    throw UsageError(
        "--scheduled: validates moving records alone (no --observer, --model, --frf or "
        "--rigid-model; the fixed observer is designed from --position-model)");
  const PositionModel pm = load_position_model(a.position_model);
  const LoadedScheduledObserver so = load_scheduled_observer(a.scheduled);
  const ScheduledObserverDesign& sched = so.design;
  const ObserverDesign& d0 = sched.designs.front();
  if (d0.nu() != pm.nu() || d0.ny() != pm.ny() ||
      d0.num_states() != 2 * pm.num_modes() + d0.plant.na)
    throw UsageError(a.scheduled + ": its designs do not fit " + a.position_model +
                     " (another model's states or channels)");
  const std::array<double, 2> c = schedule_centre(sched);
  progress(global, "designing the fixed observer at the schedule's centre (" + format_number(c[0]) +
                       ", " + format_number(c[1]) + ") m");
  const ObserverDesign fixed = observer(pm.plant_at(c[0], c[1]), d0.disturbance, d0.tuning, d0.ts);
  MovingValidationOptions mo;
  mo.transient_s = a.opt.transient_s;
  mo.window_s = a.opt.window_s;
  std::vector<NamedMovingValidation> runs;
  for (const auto& f : a.records) {
    TimeRecord rec = read_time_record(f);
    if (rec.positions.size() == 0)
      throw UsageError(f + ": not a moving record (no `position` per sample, docs/formats.md)");
    if (std::abs(rec.fs_hz * d0.ts - 1.0) > 1e-9)
      throw UsageError(f + ": sampled at " + format_number(rec.fs_hz) + " Hz, the observer at " +
                       format_number(1.0 / d0.ts) + " Hz");
    progress(global, "running the estimators along " + f);
    MovingValidation v;
    try {
      v = validate_moving(pm, fixed, sched, rec, mo);
    } catch (const InvalidArgument& e) {
      throw InvalidArgument(f + ": " + e.what());
    }
    runs.push_back({std::filesystem::path(f).stem().string(), std::move(rec), std::move(v)});
  }
  const MovingDocuments docs = moving_documents(runs, pm, sched);
  write_file_atomic(a.out, docs.data.dump() + "\n");
  if (!a.report.empty()) write_report(docs.data, a.report);
  std::ostringstream os;
  for (const NamedMovingValidation& r : runs) {
    os << "\n  " << r.name << ":";
    for (const ScanMetrics& m : r.result.metrics)
      os << "  " << m.name << " RMS e_ẑ " << std::setprecision(3) << m.rms_ez << " m";
    os << "  (" << r.result.estimates.switches << " hand-overs)";
  }
  progress(global, "validation along the moving records" + os.str());
  if (a.json)
    std::cout << docs.summary.dump(2) << std::endl;
  else
    std::cout << a.out << (a.report.empty() ? "" : "\n" + a.report) << std::endl;
}

void run(const Args& a, const GlobalOptions& global) {
  if (!a.scheduled.empty() || !a.position_model.empty()) return run_moving(a, global);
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
  cmd->add_option("--scheduled", a->scheduled,
                  "Scheduled observer from `poise design --position-model`: runs it on moving "
                  "records (a `position` per sample) against ẑ_RB(ρ) and a fixed observer");
  cmd->add_option("--position-model", a->position_model,
                  "With --scheduled: the position-dependent model (ẑ_RB(ρ), the fixed observer "
                  "designed at the schedule's centre and read out at ρ)");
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
      "     estimator. Records are matched to the observers by channel name.\n"
      "  poise validate scan/scan.mat --position-model position_model.json \\\n"
      "      --scheduled scheduled.json --transient 0.2 --json --report moving.html\n"
      "  -> RMS e_ẑ and max |MA| of ẑ_RB(ρ), the fixed and the scheduled observer along the\n"
      "     moving record, as poise scan reports them (moving.records.<name>).");
  cmd->callback([a, &global]() { run(*a, global); });
}

const bool registered =
    register_command({"validate", 25, setup, "Run the observers on records: e_ẑ, d̂ and |d → e_ẑ|"});

}  // namespace
}  // namespace poise::cli::cmd_validate
