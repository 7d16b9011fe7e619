// The options and the files of the commands that run a whole chain and write a report
// (poise demo, poise scan): --out, --config, --json, --quick; DIR/data.json, DIR/summary.json
// and DIR/report.html, each whole, then their paths on stdout.
#pragma once

#include <CLI/CLI.hpp>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "poise/io/atomic_file.h"
#include "poise/io/report.h"

namespace poise::cli {

struct RunArgs {
  std::string out;
  std::string config;
  bool json = false;
  bool quick = false;
};

inline std::shared_ptr<RunArgs> add_run_options(CLI::App* cmd, const std::string& default_out,
                                                const std::string& config_help) {
  auto args = std::make_shared<RunArgs>();
  args->out = default_out;
  cmd->add_option("--out", args->out, "Output directory (summary.json, data.json, report.html)")
      ->capture_default_str();
  cmd->add_option("--config", args->config, config_help);
  cmd->add_flag("--json", args->json, "Print summary.json on stdout");
  cmd->add_flag("--quick", args->quick, "Fewer periods and shorter runs (the test suite's run)");
  return args;
}

inline void write_run_outputs(const RunArgs& args, const nlohmann::json& summary,
                              const nlohmann::json& data) {
  const std::filesystem::path dir(args.out);
  write_file_atomic(dir / "data.json", data.dump());
  write_file_atomic(dir / "summary.json", summary.dump(2) + "\n");
  write_report(data, dir / "report.html");
  if (args.json) std::cout << summary.dump(2) << std::endl;
  std::cout << "summary: " << (dir / "summary.json").string() << "\n"
            << "report:  " << (dir / "report.html").string() << std::endl;
}

}  // namespace poise::cli
