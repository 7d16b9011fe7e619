// poise demo: the whole chain on the built-in prototype stage.
#include "command.h"
#include "poise/io/config.h"
#include "poise/io/demo.h"
#include "run_outputs.h"

namespace poise::cli::cmd_demo {
namespace {

void setup(CLI::App& app, GlobalOptions& global) {
  auto* cmd = app.add_subcommand(
      "demo",
      "Run the whole chain on the built-in stage: closed-loop multisine experiments, FRF with "
      "95 % bounds, models P1 and P2, two observers, frequency- and time-domain validation.");
  auto args = add_run_options(
      cmd, "out/demo",
      "Configuration (TOML, `poise config`; a stage-only file works too); default: built-in stage");
  cmd->footer(
      "Example:\n  poise demo --out out/demo\n  poise demo --config my_stage.toml --out out/mine\n"
      "Writes DIR/summary.json (documented keys, docs/formats.md) and DIR/data.json.");
  cmd->callback([args, &global]() {
    DemoOptions options = args->config.empty() ? DemoOptions{} : config_from_file(args->config);
    if (args->quick) options.make_quick();
    // Stage, experiments, FRF, fits, r sweep, frequency domain, three time-domain runs, the
    // inferential loops.
    ProgressBar bar(global, 9);
    const DemoOutput result =
        demo_documents(run_demo(options, [&](const std::string& s) { bar.step(s); }));
    bar.finish();
    write_run_outputs(*args, result.summary, result.data);
  });
}

const bool registered =
    register_command({"demo", 80, setup, "The whole chain on the built-in stage"});

}  // namespace
}  // namespace poise::cli::cmd_demo
