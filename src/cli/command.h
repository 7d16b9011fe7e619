// The poise command-line tool: each subcommand lives in its own cmd_*.cc file and registers
// itself here at static-initialization time (the files are compiled into the executable).
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

namespace poise::cli {

/// Exit codes, documented in docs/cli.md.
inline constexpr int kExitOk = 0;
inline constexpr int kExitComputation = 1;  ///< a computation failed (with its status)
inline constexpr int kExitUsage = 2;        ///< bad usage or bad input

/// Options every subcommand shares.
struct GlobalOptions {
  bool quiet = false;  ///< no progress on stderr
};

/// A subcommand: `setup` adds it to the app (options and callback). `order` sorts --help.
struct Command {
  std::string name;
  int order = 100;
  std::function<void(CLI::App& app, GlobalOptions& global)> setup;
  /// One line for `poise --help`; the subcommand's own description moves to the top of
  /// `poise NAME --help`.
  std::string summary;
};

/// The registry of subcommands.
std::vector<Command>& commands();

/// Registers a command at static-initialization time:
///   static const bool registered = poise::cli::register_command({"stage", 10, setup});
bool register_command(Command command);

/// Error for bad usage or input detected by a command (exit code 2).
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Progress lines on stderr unless --quiet.
void progress(const GlobalOptions& global, const std::string& message);

/// Progress of a job of known steps on stderr unless --quiet: on a terminal one bar redrawn in
/// place ("[#####.....] 3/9  12.4 s  fitting P1"), otherwise one plain line per step
/// ("poise: [3/9] fitting P1"). Call it once at the start of each step.
class ProgressBar {
 public:
  ProgressBar(const GlobalOptions& global, int total_steps);
  ~ProgressBar();
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;
  void step(const std::string& what);
  /// Ends the bar (a newline on a terminal); further steps print nothing.
  void finish();

 private:
  bool quiet_, tty_, open_ = false;
  int total_, done_ = 0;
  double start_;
};

}  // namespace poise::cli
