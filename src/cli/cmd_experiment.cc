// poise experiment: closed-loop SIMO multisine experiments on the virtual stage, one record file
// per input of [u; d] (docs/formats.md).
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "command.h"
#include "poise/core/error.h"
#include "poise/io/atomic_file.h"
#include "poise/io/config.h"
#include "poise/io/excitation_file.h"
#include "poise/io/records.h"
#include "poise/io/stage_config.h"
#include "poise/lab/experiment.h"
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
  cmd->add_option("-o,--out", a->out, "Output directory")->capture_default_str();
  cmd->footer(
      "Example:\n"
      "  poise excite --out excitation.json\n"
      "  poise experiment --excitation excitation.json --periods 10 --transient 2 --out exp\n"
      "  -> exp/experiment_1_u1.mat … exp/experiment_5_d.mat (fs, period, excited, r, u, y, z, d\n"
      "     and channel names), one line per file on stdout. Next: poise frf exp/*.mat");
  cmd->callback([a, &global]() {
    const Multisine ms = load_excitation_json(a->excitation);
    const StageConfig cfg =
        a->config.empty() ? default_stage_config() : config_from_file(a->config).stage;
    progress(global, "building the stage");
    const Stage stage(cfg);
    if (!a->position.empty()) a->opt.position = PlatePoint{a->position[0], a->position[1]};
    progress(global, "simulating " + std::to_string(stage.nu() + 1) + " experiments");
    const auto records = run_identification_experiments(stage, ms, a->opt);
    for (size_t j = 0; j < records.size(); ++j) {
      const TimeRecord& r = records[j];
      const Index e = *r.excited;
      const std::string name = e < r.u.cols()
                                   ? r.u_channels[static_cast<size_t>(e)].name
                                   : r.d_channels[static_cast<size_t>(e - r.u.cols())].name;
      const auto path = std::filesystem::path(a->out) /
                        ("experiment_" + std::to_string(j + 1) + "_" + name + "." + a->format);
      write_time_record(path, r);
      std::cout << path.string() << std::endl;
    }
  });
}

const bool registered = register_command(
    {"experiment", 21, setup, "Run closed-loop multisine experiments on the virtual stage"});

}  // namespace
}  // namespace poise::cli::cmd_experiment
