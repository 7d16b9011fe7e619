// poise demo: the whole chain on the built-in prototype stage.
#include <filesystem>
#include <iostream>

#include "command.h"
#include "poise/io/atomic_file.h"
#include "poise/io/demo.h"
#include "poise/io/report.h"
#include "poise/io/config.h"

namespace poise::cli {
namespace {

void setup(CLI::App& app, GlobalOptions& global) {
  auto* cmd = app.add_subcommand(
      "demo",
      "Run the whole chain on the built-in stage: closed-loop multisine experiments, FRF with "
      "95 % bounds, models P1 and P2, two observers, frequency- and time-domain validation.");
  struct Args {
    std::string out = "out/demo";
    std::string config;
    bool json = false;
    bool quick = false;
  };
  auto args = std::make_shared<Args>();
  cmd->add_option("--out", args->out, "Output directory (summary.json, data.json, report.html)")
      ->capture_default_str();
  cmd->add_option("--config", args->config, "Configuration (TOML, `poise config`; a stage-only file works too); default: built-in stage");
  cmd->add_flag("--json", args->json, "Print summary.json on stdout");
  cmd->add_flag("--quick", args->quick,
                "Fewer periods and shorter runs (the test suite's end-to-end run)");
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
    const std::filesystem::path dir(args->out);
    write_file_atomic(dir / "data.json", result.data.dump());
    write_file_atomic(dir / "summary.json", result.summary.dump(2) + "\n");
    write_report(result.data, dir / "report.html");
    if (args->json) std::cout << result.summary.dump(2) << std::endl;
    std::cout << "summary: " << (dir / "summary.json").string() << "\n"
              << "report:  " << (dir / "report.html").string() << std::endl;
  });
}

const bool registered = register_command({"demo", 80, setup, "The whole chain on the built-in stage"});

}  // namespace
}  // namespace poise::cli
