// poise config: the full default configuration, with a comment on every key.
#include <iostream>

#include "command.h"
#include "poise/io/config.h"

namespace poise::cli::cmd_config {
namespace {

void setup(CLI::App& app, GlobalOptions&) {
  auto* cmd = app.add_subcommand(
      "config",
      "Print the full default configuration (TOML): the stage, the identification, the "
      "observer and the time-domain settings, each key with its unit and meaning. "
      "--check FILE validates a file instead.");
  auto check = std::make_shared<std::string>();
  cmd->add_option("--check", *check, "Validate this configuration file and print it in full");
  cmd->footer(
      "Examples:\n"
      "  poise config > poise.toml        # edit, then:\n"
      "  poise config --check poise.toml  # unknown or bad keys are named; prints the full result\n"
      "  poise demo --config poise.toml --out out/mine");
  cmd->callback([check]() {
    const DemoOptions o = check->empty() ? DemoOptions{} : config_from_file(*check);
    std::cout << config_to_toml(o) << std::flush;
  });
}

const bool registered =
    register_command({"config", 5, setup, "Print or check the configuration (TOML)"});

}  // namespace
}  // namespace poise::cli::cmd_config
