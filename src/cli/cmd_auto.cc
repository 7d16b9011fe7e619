// poise auto: the whole measured-data chain on a user's records, every choice from the data.
#include <algorithm>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "command.h"
#include "data_options.h"
#include "poise/core/format.h"
#include "poise/io/atomic_file.h"
#include "poise/io/auto_output.h"
#include "poise/io/moving_output.h"
#include "poise/io/observer_file.h"
#include "poise/io/position_model_file.h"
#include "poise/io/records.h"
#include "poise/io/report.h"
#include "poise/pipeline/auto.h"
#include "poise/pipeline/auto_positions.h"
#include "tables.h"

namespace poise::cli::cmd_auto {
namespace {

struct Args {
  std::vector<std::string> files;
  std::string out;
  Index transient = 1;
  Index max_modes = 0;
  std::string modes = "auto";
  std::string rank = "auto";
  std::vector<double> noise;
  double r = 0.0;
  double r_decades = 5.0;
  Index r_points = 2;
  double q = 1.0, q_s = 1e-8;
  bool json = false, no_als = false;
  double spacing = 0.01, moving_transient = 0.2;
  Index als_lags = 50, whiteness_lags = 20;
  std::string frf, inputs, outputs, output_kind;
  bool lpm = false, continuous = false;
};

// One line of step 6 for an observer: the noise from the innovations and the verdict.
std::string als_line(const char* name, const AutoAls& al) {
  std::ostringstream os;
  os << name << ": noise from the innovations: ";
  if (!al.ran) {
    os << "not run (" << al.reason << ")";
    return os.str();
  }
  const AlsEstimate& e = al.estimate;
  os << "ALS on " << al.records.size() << " records, q " << format_number(e.q, 3) << " N²/s"
     << (e.q_resolved ? "" : " (not resolved by the records: the design's q kept)") << ", q_s "
     << format_number(e.q_s, 3) << " N²·s, σ";
  for (Index i = 0; i < e.sigma_m.size(); ++i) os << " " << format_number(e.sigma_m(i), 3);
  os << " m; the redesign's innovations " << (al.whiteness.white ? "white" : "not white") << " (p "
     << format_number(al.whiteness.p, 3) << ", largest autocorrelation "
     << format_number(al.whiteness.max_autocorrelation, 3) << " against ±"
     << format_number(al.whiteness.band, 3) << ")";
  if (al.predicted_std_ez.size())
    os << "; std e_ẑ predicted " << format_number(al.predicted_std_ez(0), 3) << " m, measured "
       << format_number(al.measured_std_ez(0), 3) << " m";
  return os.str();
}

std::optional<Index> auto_or_count(const std::string& s, const char* option, Index lo) {
  if (s == "auto") return std::nullopt;
  std::size_t used = 0;
  long v = -1;
  try {
    v = std::stol(s, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != s.size() || v < lo || v > 30)
    throw UsageError(std::string(option) + " '" + s + "': expected 'auto' or a whole number " +
                     std::to_string(lo) + " … 30");
  return static_cast<Index>(v);
}

std::string tradeoff_table(const RSelection& s, const char* name) {
  std::ostringstream os;
  const bool budget = s.criterion == "budget";
  os << name << ": J(r) = "
     << (budget ? "√(disturbance² + noise²), the error budget of " + s.budget_record + " (" +
                      format_number(s.band_lo_hz, 3) + "–" + format_number(s.band_hi_hz, 3) + " Hz)"
                : std::string("RMS e_ẑ on the records"))
     << "; RMS e_ẑ on " << s.records.size()
     << " records (r₀ = " << format_number(s.r_noise_matched, 3)
     << " m²·s matches the measured noise):\n";
  for (const RScorePoint& p : s.points) {
    os << "  r " << std::setw(9) << format_number(p.r, 3) << "  ";
    if (!p.ok) {
      os << "design failed: " << p.message << "\n";
      continue;
    }
    os << "J " << std::setw(10) << format_number(p.criterion, 4) << " m";
    if (budget)
      os << "  (disturbance " << std::setw(10) << format_number(p.disturbance_rms, 3) << ", noise "
         << std::setw(10) << format_number(p.noise_rms, 3) << ")";
    os << "  RMS e_ẑ " << format_number(p.rms_ez, 4) << " m" << (p.r == s.r ? "  <- chosen" : "")
       << "\n";
  }
  if (s.at_edge) os << "  warning: " << s.warning << "\n";
  std::string out = os.str();
  out.pop_back();
  return out;
}

// Records from several positions (poise/pipeline/auto_positions.h): the chain at the centre
// position into OUT as for one position, and the position model, the scheduled observer and the
// moving records' validation beside it.
void run_positions(const Args& a, const AutoOptions& o, const std::vector<NamedRecord>& records,
                   const GlobalOptions& global) {
  AutoPositionsOptions po;
  po.base = o;
  po.schedule_spacing_m = a.spacing;
  po.moving.transient_s = a.moving_transient;
  Index n_moving = 0;
  for (const NamedRecord& nr : records) n_moving += nr.record.positions.size() > 0 ? 1 : 0;
  ProgressBar bar(global, 12 + n_moving);
  const auto step = [&](const std::string& s) { bar.step(s); };
  const AutoPositionsResult res = run_auto_positions(records, po, step);
  bar.step("writing the files and the reports");
  AutoDocuments doc = auto_documents(res.centre, res.centre_records);
  nlohmann::json positions = nlohmann::json::array();
  for (size_t i = 0; i < res.frfs.size(); ++i)
    positions.push_back(
        {{"x_m", res.frfs[i].x_m}, {"y_m", res.frfs[i].y_m}, {"records", res.frf_names[i]}});
  const std::filesystem::path dir(a.out);
  doc.summary["positions"] = {
      {"identified", positions},
      {"centre_m", {res.centre_position[0], res.centre_position[1]}},
      {"modes_hz", std::vector<double>(res.model.freq_hz().data(),
                                       res.model.freq_hz().data() + res.model.freq_hz().size())},
      {"rigid_rank", res.model.rigid_rank()},
      {"position_model", (dir / "position_model.json").string()},
      {"scheduled_observer", (dir / "scheduled_observer.json").string()}};
  std::vector<NamedMovingValidation> runs;
  for (const auto& run : res.moving) {
    const std::string& name = run.first;
    const auto it = std::find_if(records.begin(), records.end(),
                                 [&](const NamedRecord& r) { return r.name == name; });
    runs.push_back({name, it->record, run.second});
  }
  std::optional<MovingDocuments> md;
  if (!runs.empty()) {
    md = moving_documents(runs, res.model, res.schedule);
    doc.summary["moving"] = md->summary["moving"];
  }
  write_auto_outputs(dir, res.centre, doc);
  save_position_model(dir / "position_model.json", res.model, &res.order);
  const std::array<double, 2> c = schedule_centre(res.schedule);
  save_scheduled_observer(dir / "scheduled_observer.json", res.schedule,
                          observer_channels(res.model.plant_at(c[0], c[1])));
  if (md) {
    write_file_atomic(dir / "moving_validation.json", md->data.dump() + "\n");
    write_report(md->data, dir / "moving_report.html");
  }
  bar.finish();
  std::ostringstream os;
  os << "position-dependent model from " << res.frfs.size() << " positions (the chain at ("
     << format_number(res.centre_position[0]) << ", " << format_number(res.centre_position[1])
     << ") m): rank " << res.model.rigid_rank() << ", " << res.model.num_flexible() << " modes";
  for (Index i = 0; i < res.model.freq_hz().size(); ++i)
    os << (i ? ", " : " (") << format_number(res.model.freq_hz()(i), 6) << " Hz";
  if (res.model.freq_hz().size()) os << ")";
  os << "; scheduled observer on " << res.schedule.designs.size() << " designs";
  for (const NamedMovingValidation& r : runs) {
    os << "\n  " << r.name << ":";
    for (const ScanMetrics& m : r.result.metrics)
      os << "  " << m.name << " RMS e_ẑ " << format_number(m.rms_ez, 3) << " m";
  }
  progress(global, os.str());
  for (const auto& w : res.centre.warnings) progress(global, "warning: " + w);
  if (a.json) std::cout << doc.summary.dump(2) << std::endl;
  std::cout << "summary: " << (dir / "summary.json").string() << "\n"
            << "report:  " << (dir / "report.html").string() << "\n"
            << "model:   " << (dir / "position_model.json").string() << "\n"
            << "observer: " << (dir / "scheduled_observer.json").string();
  if (md) std::cout << "\nmoving:  " << (dir / "moving_report.html").string();
  std::cout << std::endl;
}

void run(const Args& a, const GlobalOptions& global) {
  AutoOptions o;
  o.frf.transient_periods = a.transient;
  o.order.max_modes = a.max_modes;
  o.modes = auto_or_count(a.modes, "--modes", 1);
  o.rigid_rank = auto_or_count(a.rank, "--rank", 0);
  o.noise_m = Eigen::Map<const Vector>(a.noise.data(), static_cast<Index>(a.noise.size()));
  if (a.r > 0.0) o.r = a.r;
  o.r_decades = a.r_decades;
  o.r_points_per_decade = a.r_points;
  o.q = a.q;
  o.q_s = a.q_s;
  o.als = !a.no_als;
  o.als_options.lags = a.als_lags;
  o.als_options.whiteness_lags = a.whiteness_lags;
  if (a.lpm) o.frf_method = AutoFrfMethod::kLpm;
  if (a.continuous) o.order.fit.sampled_zoh = false;
  if (a.frf.empty() == a.files.empty())
    throw UsageError(a.frf.empty() ? "auto: expected record files or --frf FILE"
                                   : "auto: --frf and record files: give one (the FRF of "
                                     "--frf is fitted alone; records make their own FRF)");
  if (a.frf.empty() && !(a.inputs.empty() && a.outputs.empty()))
    throw UsageError(
        "auto: --inputs and --outputs regroup the FRF of --frf; records say their "
        "groups themselves");
  const std::vector<OutputKind> kinds = parse_output_kind_option(a.output_kind);
  std::vector<NamedRecord> records;
  std::vector<TimeRecord> recs = read_records(a.files, kinds);
  // Records are named by their file stem; where two stems repeat (the same experiment at
  // several positions, pos_1_1/experiment_1_u1.mat …) by the folder and the stem.
  std::vector<std::string> stems;
  for (const std::string& f : a.files) stems.push_back(std::filesystem::path(f).stem().string());
  for (size_t i = 0; i < recs.size(); ++i) {
    const bool repeated = std::count(stems.begin(), stems.end(), stems[i]) > 1;
    const std::filesystem::path f(a.files[i]);
    const std::string name =
        repeated ? (f.parent_path().filename() / f.stem()).generic_string() : stems[i];
    records.push_back({name, std::move(recs[i])});
  }
  if (a.frf.empty() && records_at_several_positions(records)) {
    run_positions(a, o, records, global);
    return;
  }
  ProgressBar bar(global, 8);
  const auto step = [&](const std::string& s) { bar.step(s); };
  AutoResult res;
  if (a.frf.empty()) {
    res = run_auto(records, o, step);
  } else {
    const FrfEstimate est = load_frf_to_fit(a.frf, a.inputs, a.outputs, kinds);
    try {
      res = run_auto_frf(est, o, step);
    } catch (const InvalidArgument& e) {  // e.g. no covariance and no --modes: name the file
      throw InvalidArgument(a.frf + ": " + e.what());
    }
  }
  bar.step("writing the files and the report");
  const AutoDocuments doc = auto_documents(res, records);
  write_auto_outputs(a.out, res, doc);
  bar.finish();
  progress(global, basis_line(res.frf, res.sampled_zoh, a.continuous));
  if (!res.order.table.empty()) progress(global, stabilization_table(res.order));
  if (res.identification_only) {
    progress(global, "identification only: P1 and P2 from the FRF; not run:");
    for (const auto& s : res.skipped) progress(global, "  " + s);
    for (const auto& w : res.warnings) progress(global, "warning: " + w);
    if (a.json) std::cout << doc.summary.dump(2) << std::endl;
    const std::filesystem::path dir(a.out);
    std::cout << "summary: " << (dir / "summary.json").string() << "\n"
              << "report:  " << (dir / "report.html").string() << std::endl;
    return;
  }
  std::ostringstream noise;
  noise << "sensor noise σ (" << res.noise_source << "):";
  for (Index i = 0; i < res.noise_m.size(); ++i) noise << " " << format_number(res.noise_m(i), 3);
  noise << " m";
  progress(global, noise.str());
  progress(global, tradeoff_table(res.r_p1, "P1"));
  progress(global, tradeoff_table(res.r_p2, "P2"));
  for (const auto& [name, al] : {std::pair{"P1", &res.als_p1}, std::pair{"P2", &res.als_p2}})
    progress(global, als_line(name, *al));
  for (const auto& w : res.warnings) progress(global, "warning: " + w);
  if (a.json) std::cout << doc.summary.dump(2) << std::endl;
  const std::filesystem::path dir(a.out);
  std::cout << "summary: " << (dir / "summary.json").string() << "\n"
            << "report:  " << (dir / "report.html").string() << std::endl;
}

void setup(CLI::App& app, GlobalOptions& global) {
  auto* cmd = app.add_subcommand(
      "auto",
      "From closed-loop records alone: FRF, P1 and P2 with the rigid-body rank and the "
      "number of modes chosen from the data, the sensor noise and r from the records, "
      "validation and a report. Never uses the simulator.");
  auto a = std::make_shared<Args>();
  cmd->add_option("records", a->files,
                  "Record files (.mat or .csv): one periodic record per input of [u; d] for the "
                  "FRF (or, without a period, one record per input for the LPM); further records "
                  "are scored and validated too");
  cmd->add_option("--frf", a->frf,
                  "Instead of records: an FRF file (poise's .json/.mat, a MAT-file with freq_hz "
                  "and G, or UFF 58 .uff/.unv); runs the identification alone (P1, P2, report) "
                  "and says which record-based steps it skips");
  cmd->add_option("--inputs", a->inputs, "With --frf: the groups of its inputs, e.g. u,u,d");
  cmd->add_option("--outputs", a->outputs, "With --frf: the groups of its outputs, e.g. y,y,y,z");
  cmd->add_option("--output-kind", a->output_kind, kOutputKindHelp);
  cmd->add_flag("--lpm", a->lpm,
                "Estimate the FRF by the Local Polynomial Method even when the records are "
                "periodic (default: LPM only for records without a period)");
  cmd->add_flag("--continuous", a->continuous,
                "Fit the continuous models (default: the basis from the FRF's input kind)");
  cmd->add_option("-o,--out", a->out, "Output directory")->required();
  cmd->add_option("--transient", a->transient, "Periods dropped at the start of each record")
      ->capture_default_str();
  cmd->add_option("--max-modes", a->max_modes,
                  "Largest number of modes the search may keep (0: no limit)")
      ->capture_default_str();
  cmd->add_option("--modes", a->modes, "P2's number of modes: auto or a count")
      ->capture_default_str();
  cmd->add_option("--rank", a->rank, "Rigid-body rank: auto or a count")->capture_default_str();
  cmd->add_option("--noise", a->noise,
                  "Sensor noise σ (m): one value or one per sensor; default: from the records");
  cmd->add_option("--r", a->r, "Fixed r (m²·s) for both observers; default: chosen on the records");
  cmd->add_option("--r-decades", a->r_decades, "The r grid spans r₀·10^±D")->capture_default_str();
  cmd->add_option("--r-points", a->r_points, "Grid points per decade of r")->capture_default_str();
  cmd->add_option("--q", a->q, "Disturbance random-walk intensity (N²/s)")->capture_default_str();
  cmd->add_option("--q-s", a->q_s, "Actuator force noise intensity (N²·s)")->capture_default_str();
  cmd->add_option("--als-lags", a->als_lags,
                  "Autocovariance lags of the noise estimate from the innovations (ALS)")
      ->capture_default_str();
  cmd->add_option("--whiteness-lags", a->whiteness_lags,
                  "Lags of the innovations' whiteness test (multivariate portmanteau)")
      ->capture_default_str();
  cmd->add_option("--spacing", a->spacing,
                  "Records from several positions: the scheduled observer's grid spacing (m)")
      ->capture_default_str();
  cmd->add_option("--moving-transient", a->moving_transient,
                  "Records from several positions: the start of each moving record left out of "
                  "its metrics (s)")
      ->capture_default_str();
  cmd->add_flag("--no-als", a->no_als,
                "Skip step 6 (noise from the innovations, whiteness, the calibrated error bar)");
  cmd->add_flag("--json", a->json, "Print summary.json on stdout");
  cmd->footer(
      "Example:\n"
      "  poise auto exp/*.mat --transient 1 --out out/auto\n"
      "  -> out/auto/frf.json p1.json p2.json observer_p1.json observer_p2.json\n"
      "     validation.json report.html summary.json; prints the stabilization table, the\n"
      "     measured noise and the r trade-off. docs/cli.md, docs/method.md §7.\n"
      "  poise auto --frf modal_test.uff --outputs y,y,y,z --out out/ident\n"
      "  -> frf.json p1.json p2.json report.html summary.json: the identification alone.");
  cmd->callback([a, &global]() { run(*a, global); });
}

const bool registered = register_command(
    {"auto", 21, setup, "The whole chain on measured records alone, no simulator"});

}  // namespace
}  // namespace poise::cli::cmd_auto
