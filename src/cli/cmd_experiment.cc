// poise experiment: closed-loop SIMO multisine experiments on the virtual stage, one record file
// per input of [u; d] (docs/formats.md).
#include <cstdint>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <utility>
#include <vector>

#include "command.h"
#include "poise/core/error.h"
#include "poise/core/format.h"
#include "poise/io/atomic_file.h"
#include "poise/io/config.h"
#include "poise/io/excitation_file.h"
#include "poise/io/records.h"
#include "poise/io/stage_config.h"
#include "poise/lab/experiment.h"
#include "poise/stage/scan.h"
#include "poise/stage/stage.h"

namespace poise::cli::cmd_experiment {
namespace {

void setup(CLI::App& app, GlobalOptions& global) {
  auto* cmd = app.add_subcommand(
      "experiment",
      "Run closed-loop SIMO multisine experiments on the virtual stage: one per "
      "input of [u; d] (each actuator and the identification actuator at the hood).");
  struct Args {
    std::string excitation = "excitation.json", config, out = "experiments", format = "mat";
    ExperimentOptions opt;
    std::vector<double> position;
    bool scan = false, scan_grid = false, operating = false;
    OperatingExperimentOptions op;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("-e,--excitation", a->excitation, "Excitation from `poise excite`")
      ->capture_default_str();
  cmd->add_option("--config", a->config, "Stage configuration (TOML); default: built-in stage");
  cmd->add_option("--periods", a->opt.periods, "Periods kept per experiment")
      ->capture_default_str();
  cmd->add_option("--transient", a->opt.transient_periods, "Periods simulated first and dropped")
      ->capture_default_str();
  cmd->add_option("--noise", a->opt.sensor_noise_m, "Sensor noise σ on y (m)")
      ->capture_default_str();
  cmd->add_option("--z-noise", a->opt.z_sensor_noise_m, "Noise σ of the POI sensor z (m)")
      ->capture_default_str();
  cmd->add_option("--seed", a->opt.seed, "Noise seed (experiment j uses seed + j)")
      ->capture_default_str();
  cmd->add_option("--format", a->format, "Record files: mat (v5) or csv")
      ->capture_default_str()
      ->check(CLI::IsMember({"mat", "csv"}));
  cmd->add_option("--position", a->position,
                  "x,y (m): the identification actuator d and sensor z at this point instead of "
                  "the configured hood and POI; the records carry it (`position`)")
      ->delimiter(',')
      ->expected(2);
  cmd->add_flag("--scan", a->scan,
                "Instead of multisine experiments: one moving record along the configured scan "
                "path ([scan] of --config), the POI and the hood force (scan.hood_force_n) moving "
                "together, no excitation; written as OUT/scan.<format> with a `position` per "
                "sample (docs/formats.md)");
  cmd->add_flag("--scan-grid", a->scan_grid,
                "The multisine experiments at every point of the [scan] grid (scan.grid_x × "
                "scan.grid_y over the path's extent), each in OUT/pos_<i>_<j>/ with its "
                "`position`; the records of poise fit --records");
  cmd->add_flag("--operating", a->operating,
                "Instead of multisine experiments: one record in operation, the loop at rest "
                "under a random-walk hood force (--random-walk, --duration), no excitation; "
                "written as OUT/operating.<format>: the record of noise from the innovations "
                "(poise auto's ALS step)");
  cmd->add_option("--random-walk", a->op.random_walk_intensity,
                  "With --operating: the hood force's random-walk intensity q (N²/s)")
      ->capture_default_str();
  cmd->add_option("--duration", a->op.duration_s, "With --operating: the record's length (s)")
      ->capture_default_str();
  cmd->add_option("-o,--out", a->out, "Output directory")->capture_default_str();
  cmd->footer(
      "Example:\n"
      "  poise excite --out excitation.json\n"
      "  poise experiment --excitation excitation.json --periods 10 --transient 2 --out exp\n"
      "  -> exp/experiment_1_u1.mat … exp/experiment_5_d.mat (fs, period, excited, r, u, y, z, d\n"
      "     and channel names), one line per file on stdout. Next: poise frf exp/*.mat");
  cmd->callback([a, &global]() {
    if (int(a->scan) + int(a->scan_grid) + int(!a->position.empty()) + int(a->operating) > 1)
      throw UsageError("--scan, --scan-grid, --position and --operating: give at most one of them");
    const ScanOptions so = a->config.empty() ? ScanOptions{} : scan_config_from_file(a->config);
    const StageConfig cfg =
        a->config.empty() ? default_stage_config() : config_from_file(a->config).stage;
    progress(global, "building the stage");
    const Stage stage(cfg);
    if (a->scan) {
      ScanExperimentOptions eo;
      eo.hood_force_n = so.hood_force_n;
      eo.sensor_noise_m = a->opt.sensor_noise_m;
      eo.seed = a->opt.seed;
      const ScanPath path(so.path);
      progress(global, "simulating the scan: " + format_number(path.duration_s()) + " s at " +
                           format_number(so.path.speed_m_s) + " m/s");
      const TimeRecord r = run_scan_experiment(stage, so.path, eo);
      const auto file = std::filesystem::path(a->out) / ("scan." + a->format);
      write_time_record(file, r);
      std::cout << file.string() << std::endl;
      return;
    }
    if (a->operating) {
      OperatingExperimentOptions eo = a->op;
      eo.sensor_noise_m = a->opt.sensor_noise_m;
      eo.z_sensor_noise_m = a->opt.z_sensor_noise_m;
      eo.seed = a->opt.seed;
      progress(global, "simulating " + format_number(eo.duration_s) +
                           " s in operation, random-walk q = " +
                           format_number(eo.random_walk_intensity) + " N²/s");
      const TimeRecord r = run_operating_experiment(stage, eo);
      const auto file = std::filesystem::path(a->out) / ("operating." + a->format);
      write_time_record(file, r);
      std::cout << file.string() << std::endl;
      return;
    }
    const Multisine ms = load_excitation_json(a->excitation);
    // The positions: the configured hood and POI, --position, or the [scan] grid.
    std::vector<std::pair<std::optional<PlatePoint>, std::filesystem::path>> where;
    if (a->scan_grid) {
      const ScanPath path(so.path);
      path.check_on_plate(cfg);
      const auto ext = path.extent();
      const auto axis = [](double lo, double hi, Index n) {
        Vector v(n);
        for (Index i = 0; i < n; ++i)
          v(i) = n == 1 ? 0.5 * (lo + hi)
                        : lo + (hi - lo) * static_cast<double>(i) / static_cast<double>(n - 1);
        return v;
      };
      const Vector gx = axis(ext[0], ext[1], so.grid_x), gy = axis(ext[2], ext[3], so.grid_y);
      for (Index j = 0; j < gy.size(); ++j)
        for (Index i = 0; i < gx.size(); ++i)
          where.push_back({PlatePoint{gx(i), gy(j)},
                           std::filesystem::path(a->out) /
                               ("pos_" + std::to_string(i + 1) + "_" + std::to_string(j + 1))});
    } else {
      std::optional<PlatePoint> p;
      if (!a->position.empty()) p = PlatePoint{a->position[0], a->position[1]};
      where.push_back({p, std::filesystem::path(a->out)});
    }
    for (size_t w = 0; w < where.size(); ++w) {
      ExperimentOptions opt = a->opt;
      opt.position = where[w].first;
      opt.seed = a->opt.seed + 100 * static_cast<std::uint64_t>(w);
      progress(global, "simulating " + std::to_string(stage.nu() + 1) + " experiments" +
                           (opt.position ? " at (" + format_number(opt.position->x_m) + ", " +
                                               format_number(opt.position->y_m) + ") m"
                                         : std::string()));
      const auto records = run_identification_experiments(stage, ms, opt);
      for (size_t j = 0; j < records.size(); ++j) {
        const TimeRecord& r = records[j];
        const Index e = *r.excited;
        const std::string name = e < r.u.cols()
                                     ? r.u_channels[static_cast<size_t>(e)].name
                                     : r.d_channels[static_cast<size_t>(e - r.u.cols())].name;
        const auto path = where[w].second /
                          ("experiment_" + std::to_string(j + 1) + "_" + name + "." + a->format);
        write_time_record(path, r);
        std::cout << path.string() << std::endl;
      }
    }
  });
}

const bool registered = register_command(
    {"experiment", 21, setup, "Run closed-loop multisine experiments on the virtual stage"});

}  // namespace
}  // namespace poise::cli::cmd_experiment
