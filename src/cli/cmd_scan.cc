// poise scan: a moving point of interest on the built-in stage.
#include <filesystem>
#include <iostream>

#include "command.h"
#include "poise/io/atomic_file.h"
#include "poise/io/config.h"
#include "poise/io/report.h"
#include "poise/io/scan_output.h"

namespace poise::cli {
namespace {

void setup(CLI::App& app, GlobalOptions& global) {
  auto* cmd = app.add_subcommand(
      "scan",
      "A moving POI: experiments at a grid of positions, one modal fit with shared poles, a "
      "scheduled observer, validation on a moving scan.");
  struct Args {
    std::string out = "out/scan";
    std::string config;
    bool json = false;
    bool quick = false;
  };
  auto args = std::make_shared<Args>();
  cmd->add_option("--out", args->out, "Output directory (summary.json, data.json, report.html)")
      ->capture_default_str();
  cmd->add_option("--config", args->config,
                  "Configuration (TOML, `poise config`; its [scan] section sets the path)");
  cmd->add_flag("--json", args->json, "Print summary.json on stdout");
  cmd->add_flag("--quick", args->quick, "Fewer periods per experiment (the test suite's run)");
  cmd->footer(
      "Example:\n  poise scan --out out/scan\n"
      "Writes DIR/summary.json (the moving.* keys, docs/formats.md), DIR/data.json and "
      "DIR/report.html.");
  cmd->callback([args, &global]() {
    ScanOptions options = args->config.empty() ? ScanOptions{} : scan_config_from_file(args->config);
    if (args->quick) options.base.make_quick();
    ProgressBar bar(global, 9);
    const ScanOutput result = scan_documents(run_scan(options, [&](const std::string& s) { bar.step(s); }));
    bar.finish();
    const std::filesystem::path dir(args->out);
    write_file_atomic(dir / "data.json", result.data.dump());
    write_file_atomic(dir / "summary.json", result.summary.dump(2) + "\n");
    write_report(result.data, dir / "report.html");
    if (args->json) std::cout << result.summary.dump(2) << std::endl;
    std::cout << "summary: " << (dir / "summary.json").string() << "\n"
              << "report:  " << (dir / "report.html").string() << std::endl;
  });
}

const bool registered = register_command({"scan", 85, setup, "A moving point of interest on the built-in stage"});

}  // namespace
}  // namespace poise::cli
