// poise report: the self-contained HTML report from a data file (data.json of `poise demo`).
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include "command.h"
#include "poise/io/atomic_file.h"
#include "poise/io/report.h"

namespace poise::cli::cmd_report {
namespace {

struct ReportOptions {
  std::string data;
  std::string out = "report.html";
};

void run_report(const ReportOptions& opt) {
  require_readable_file(opt.data);  // a missing file, a directory: bad input, named
  const nlohmann::json data = read_report_data(opt.data);
  write_report(data, opt.out);
  std::cout << opt.out << std::endl;
}

void setup(CLI::App& app, GlobalOptions& /*global*/) {
  auto opt = std::make_shared<ReportOptions>();
  CLI::App* cmd = app.add_subcommand(
      "report",
      "Write the self-contained HTML report (interactive plots, works offline) from a data file "
      "of poise demo or poise validate.");
  cmd->footer(
      "Examples:\n"
      "  poise demo --out demo            # writes demo/data.json and demo/report.html\n"
      "  poise report --data demo/data.json --out report.html\n"
      "  poise report --data validation.json --out validation.html   # from poise validate");
  cmd->add_option(
         "--data", opt->data,
         "Report data (data.json of poise demo, or poise validate --out; schema in docs/report.md)")
      ->required();
  cmd->add_option("--out", opt->out, "HTML file to write (written whole or not at all)")
      ->capture_default_str();
  cmd->callback([opt] { run_report(*opt); });
}

const bool registered =
    register_command({"report", 90, setup, "Write the HTML report from a data file"});

}  // namespace
}  // namespace poise::cli::cmd_report
