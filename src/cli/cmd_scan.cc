// poise scan: a moving point of interest on the built-in stage.
#include "command.h"
#include "poise/io/config.h"
#include "poise/io/scan_output.h"
#include "run_outputs.h"

namespace poise::cli::cmd_scan {
namespace {

void setup(CLI::App& app, GlobalOptions& global) {
  auto* cmd = app.add_subcommand(
      "scan",
      "A moving POI: experiments at a grid of positions, one modal fit with shared poles, a "
      "scheduled observer, validation on a moving scan.");
  auto args = add_run_options(
      cmd, "out/scan", "Configuration (TOML, `poise config`; its [scan] section sets the path)");
  cmd->footer(
      "Example:\n  poise scan --out out/scan\n"
      "Writes DIR/summary.json (the moving.* keys, docs/formats.md), DIR/data.json and "
      "DIR/report.html.");
  cmd->callback([args, &global]() {
    ScanOptions options =
        args->config.empty() ? ScanOptions{} : scan_config_from_file(args->config);
    if (args->quick) options.base.make_quick();
    ProgressBar bar(global, 9);
    const ScanOutput result =
        scan_documents(run_scan(options, [&](const std::string& s) { bar.step(s); }));
    bar.finish();
    write_run_outputs(*args, result.summary, result.data);
  });
}

const bool registered =
    register_command({"scan", 85, setup, "A moving point of interest on the built-in stage"});

}  // namespace
}  // namespace poise::cli::cmd_scan
