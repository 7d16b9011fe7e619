// poise: the command-line front end. Every error ends as one line on stderr and an exit code:
// 0 success, 1 a computation that failed, 2 bad usage or input.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>

#include "command.h"
#include "poise/core/error.h"

namespace poise::cli {

std::vector<Command>& commands() {
  static std::vector<Command> registry;
  return registry;
}

bool register_command(Command command) {
  commands().push_back(std::move(command));
  return true;
}

void progress(const GlobalOptions& global, const std::string& message) {
  if (!global.quiet) std::cerr << "poise: " << message << std::endl;
}

namespace {
double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
}  // namespace

ProgressBar::ProgressBar(const GlobalOptions& global, int total_steps)
    : quiet_(global.quiet), tty_(isatty(STDERR_FILENO) == 1), total_(std::max(1, total_steps)),
      start_(now_s()) {}

ProgressBar::~ProgressBar() {
  // Left without finish(): a failure is being reported; end the bar's line for its message.
  if (open_ && !quiet_) std::cerr << std::endl;
}

void ProgressBar::step(const std::string& what) {
  if (quiet_) return;
  ++done_;
  total_ = std::max(total_, done_);
  if (!tty_) {
    std::cerr << "poise: [" << done_ << "/" << total_ << "] " << what << std::endl;
    return;
  }
  constexpr int kWidth = 24;
  const int filled = kWidth * (done_ - 1) / total_;
  char elapsed[32];
  std::snprintf(elapsed, sizeof elapsed, "%6.1f s", now_s() - start_);
  std::cerr << "\r\033[K[" << std::string(static_cast<size_t>(filled), '#')
            << std::string(static_cast<size_t>(kWidth - filled), '.') << "] " << done_ << "/"
            << total_ << " " << elapsed << "  " << what << std::flush;
  open_ = true;
}

void ProgressBar::finish() {
  if (open_ && !quiet_) {
    char elapsed[32];
    std::snprintf(elapsed, sizeof elapsed, "%.1f s", now_s() - start_);
    std::cerr << "\r\033[K[" << std::string(24, '#') << "] done in " << elapsed << std::endl;
  }
  open_ = false;
  quiet_ = true;
}

}  // namespace poise::cli

int main(int argc, char** argv) {
  using namespace poise::cli;
  CLI::App app{"poise: point-of-interest state estimation for flexible motion systems.\n"
               "Identify a low-order model of a flexible stage, design a disturbance observer "
               "for an unmeasured point of interest, and validate it.",
               "poise"};
  app.set_version_flag("--version", std::string("poise ") + POISE_VERSION);
  app.require_subcommand(1);
  GlobalOptions global;
  app.add_flag("-q,--quiet", global.quiet, "Print no progress on stderr");
  // Subcommands hand options they do not know to the app, so `poise demo --quiet` works too.
  app.fallthrough();

  auto& registry = commands();
  std::sort(registry.begin(), registry.end(),
            [](const Command& a, const Command& b) { return a.order < b.order; });
  for (auto& command : registry) command.setup(app, global);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "poise: " << e.what() << " (see poise --help)" << std::endl;
    return kExitUsage;
  } catch (const UsageError& e) {
    std::cerr << "poise: " << e.what() << std::endl;
    return kExitUsage;
  } catch (const std::invalid_argument& e) {
    std::cerr << "poise: " << e.what() << std::endl;
    return kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << "poise: " << e.what() << std::endl;
    return kExitComputation;
  }
  return kExitOk;
}
