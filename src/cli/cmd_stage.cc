// `poise stage`: the virtual prototype stage. Subcommands:
//   poise stage modes [--config FILE] [--json]   flexible natural frequencies and rigid modes
//   poise stage config                           the default configuration (TOML)
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "command.h"
#include "poise/io/config.h"
#include "poise/io/stage_config.h"
#include "poise/stage/stage.h"

namespace poise::cli::cmd_stage {
namespace {

struct StageOptions {
  std::string config_path;
  bool json = false;
};

StageConfig load_config(const std::string& path) {
  return path.empty() ? default_stage_config() : config_from_file(path).stage;
}

void run_modes(const StageOptions& opt, GlobalOptions& global) {
  const StageConfig config = load_config(opt.config_path);
  progress(global, "building the stage (" + std::to_string(config.elements_x) + "×" +
                       std::to_string(config.elements_y) + " elements)");
  const Stage stage(config);
  const Vector f = stage.modes_hz();
  if (opt.json) {
    nlohmann::json j;
    j["modes_hz"] = std::vector<double>(f.data(), f.data() + f.size());
    j["rigid_modes"] = stage.num_rigid_modes();
    j["mass_kg"] = stage.mass_kg();
    j["inertia_x_kg_m2"] = stage.inertia_x_kg_m2();
    j["inertia_y_kg_m2"] = stage.inertia_y_kg_m2();
    std::cout << j.dump(2) << std::endl;
    return;
  }
  std::cout << "rigid-body modes: " << stage.num_rigid_modes() << " (heave, roll, pitch)\n";
  std::cout << "mass: " << std::setprecision(6) << stage.mass_kg() << " kg\n";
  std::cout << "flexible modes (Hz):\n";
  for (Index i = 0; i < f.size(); ++i) {
    std::cout << std::setw(4) << i + 1 << "  " << std::fixed << std::setprecision(2) << f(i)
              << std::defaultfloat << "\n";
  }
  std::cout << std::flush;
}

void setup(CLI::App& app, GlobalOptions& global) {
  auto* stage = app.add_subcommand("stage", "The virtual prototype wafer stage (flexible plate)");
  stage->footer("Examples:\n  poise stage modes --json\n  poise stage config > stage.toml");
  stage->require_subcommand(1);
  auto opt = std::make_shared<StageOptions>();
  auto* modes = stage->add_subcommand(
      "modes", "Print the flexible natural frequencies (ascending) and the rigid-body modes");
  modes->add_option("--config", opt->config_path, "Stage configuration file (TOML)")
      ->check(CLI::ExistingFile);
  modes->add_flag("--json", opt->json, "JSON output: {modes_hz: [...], rigid_modes: 3, ...}");
  modes->footer(
      "Examples:\n"
      "  poise stage modes\n"
      "  poise stage config > stage.toml   # edit, then:\n"
      "  poise stage modes --config stage.toml --json\n"
      "  -> {\"modes_hz\": [117.7, ...], \"rigid_modes\": 3, \"mass_kg\": ..., ...}");
  modes->callback([opt, &global] { run_modes(*opt, global); });
  auto* config = stage->add_subcommand("config", "Print the default stage configuration (TOML)");
  config->footer(
      "Example:\n  poise stage config > stage.toml\n"
      "The stage sections of the full configuration (poise config prints all of it).");
  config->callback([] { std::cout << stage_config_to_toml(default_stage_config()) << std::flush; });
}

const bool registered = register_command(
    {"stage", 10, setup, "The virtual prototype stage: its modes and configuration"});

}  // namespace
}  // namespace poise::cli::cmd_stage
