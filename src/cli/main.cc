// poise: the command-line front end. Every error ends as one line on stderr and an exit code:
// 0 success, 1 a computation that failed, 2 bad usage or input.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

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
    : quiet_(global.quiet),
      tty_(isatty(STDERR_FILENO) == 1),
      total_(std::max(1, total_steps)),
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

namespace {

// Optimal-string-alignment distance (Damerau–Levenshtein with adjacent transpositions, no
// substring edited twice): the number of insertions, deletions, substitutions and swaps of two
// neighbouring characters that turn a into b. Bytes, not code points: names are ASCII.
std::size_t edit_distance(const std::string& a, const std::string& b) {
  const std::size_t n = a.size(), m = b.size();
  std::vector<std::vector<std::size_t>> d(n + 1, std::vector<std::size_t>(m + 1));
  for (std::size_t i = 0; i <= n; ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= m; ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= n; ++i) {
    for (std::size_t j = 1; j <= m; ++j) {
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  }
  return d[n][m];
}

std::string strip_dashes(const std::string& s) {
  return s.substr(std::min(s.find_first_not_of('-'), s.size()));
}

// The candidate nearest to @p typed, compared without leading dashes, when it is close: at most
// two edits and at most one per three characters typed (one edit for words of up to five), so
// that "fitt" finds "fit" but "fox" does not. The first of equally near candidates wins.
std::optional<std::string> nearest(const std::string& typed,
                                   const std::vector<std::string>& candidates) {
  const std::string word = strip_dashes(typed);
  if (word.size() < 2) return std::nullopt;
  const std::size_t limit = std::min<std::size_t>(2, std::max<std::size_t>(1, word.size() / 3));
  std::optional<std::string> best;
  std::size_t best_distance = limit + 1;
  for (const auto& c : candidates) {
    const std::size_t dist = edit_distance(word, strip_dashes(c));
    if (dist < best_distance) {
      best_distance = dist;
      best = c;
    }
  }
  return best;
}

// The visible subcommands of @p app, in --help order.
std::vector<std::string> subcommand_names(const CLI::App& app) {
  std::vector<std::string> names;
  for (const CLI::App* sub : app.get_subcommands(
           [](const CLI::App* s) { return !s->get_name().empty() && !s->get_group().empty(); }))
    names.push_back(sub->get_name());
  return names;
}

// The option names (--long, -s) of @p app and its option groups.
void add_option_names(const CLI::App& app, std::vector<std::string>& names) {
  for (const CLI::Option* opt : app.get_options()) {
    for (const auto& l : opt->get_lnames()) names.push_back("--" + l);
    for (const auto& s : opt->get_snames()) names.push_back("-" + s);
  }
  for (const CLI::App* group :
       app.get_subcommands([](const CLI::App* s) { return s->get_name().empty(); }))
    add_option_names(*group, names);
}

std::string command_path(const CLI::App* app) {
  std::string path;
  for (; app != nullptr; app = app->get_parent()) {
    if (app->get_name().empty()) continue;
    path = path.empty() ? app->get_name() : app->get_name() + " " + path;
  }
  return path;
}

std::string join(const std::vector<std::string>& words) {
  std::string out;
  for (const auto& w : words) out += (out.empty() ? "" : ", ") + w;
  return out;
}

// After a failed parse: the first word CLI11 could not place (an unknown command, an unknown
// option, a stray argument), refused by name with the nearest valid word when one is close.
// Returns nothing when every word was placed (a missing value, a failed check, ...): CLI11's own
// message says more then. The words left over all sit in the apps' `remaining()` lists (with
// fallthrough, an unknown option of a subcommand reaches the root's); which subcommand they
// belong to follows from where they stand in argv after the parsed subcommands' names.
std::optional<std::string> unknown_word_message(const CLI::App& app,
                                                const std::vector<std::string>& args) {
  std::vector<std::string> unknown;
  for (auto& w : app.remaining(true))
    if (w != "--") unknown.push_back(w);
  if (unknown.empty()) return std::nullopt;
  std::vector<const CLI::App*> chain{&app};
  for (;;) {
    const auto parsed = chain.back()->get_subcommands();
    const auto named = std::find_if(parsed.begin(), parsed.end(),
                                    [](const CLI::App* s) { return !s->get_name().empty(); });
    if (named == parsed.end()) break;
    chain.push_back(*named);
  }
  const CLI::App* leaf = chain.back();
  const auto is_option = [](const std::string& w) { return w.size() > 1 && w[0] == '-'; };

  // A word where a command is expected: the subcommand typed wrong.
  const auto first_word = std::find_if_not(unknown.begin(), unknown.end(), is_option);
  const std::vector<std::string> commands = subcommand_names(*leaf);
  if (!commands.empty() && first_word != unknown.end()) {
    const std::string prefix = command_path(leaf) + ": unknown command '" + *first_word + "'";
    if (const auto near = nearest(*first_word, commands))
      return prefix + "; did you mean '" + *near + "'?";
    return prefix + "; the commands are " + join(commands) + " (see '" + command_path(leaf) +
           " --help')";
  }

  const auto first_option = std::find_if(unknown.begin(), unknown.end(), is_option);
  if (first_option == unknown.end()) {
    return command_path(leaf) + ": unexpected argument '" + unknown.front() + "' (see '" +
           command_path(leaf) + " --help')";
  }
  // The subcommand the option was given to: the last one named in argv before it.
  const std::string typed = first_option->substr(0, first_option->find('='));
  std::size_t depth = 0;
  for (const auto& a : args) {
    if (a == *first_option) break;
    if (depth + 1 < chain.size() && chain[depth + 1]->check_name(a)) ++depth;
  }
  // It may also have meant an option of an enclosing command (they fall through).
  std::vector<std::string> options;
  for (std::size_t i = depth + 1; i-- > 0;) add_option_names(*chain[i], options);
  const std::string where = command_path(chain[depth]);
  const std::string prefix = where + ": unknown option '" + typed + "'";
  if (const auto near = nearest(typed, options)) return prefix + "; did you mean '" + *near + "'?";
  return prefix + " (see '" + where + " --help')";
}

}  // namespace

int main(int argc, char** argv) {
  using namespace poise::cli;
  CLI::App app{
      "poise: point-of-interest state estimation for flexible motion systems.\n"
      "Identify a low-order model of a flexible stage, design a disturbance observer "
      "for an unmeasured point of interest, and validate it.",
      "poise"};
  app.set_version_flag("--version", std::string("poise ") + POISE_VERSION);
  app.footer("See 'poise CMD --help' for a command's options and an example, and docs/cli.md.");
  app.require_subcommand(1);
  GlobalOptions global;
  app.add_flag("-q,--quiet", global.quiet, "Print no progress on stderr");
  // Subcommands hand options they do not know to the app, so `poise demo --quiet` works too.
  app.fallthrough();

  auto& registry = commands();
  std::sort(registry.begin(), registry.end(),
            [](const Command& a, const Command& b) { return a.order < b.order; });
  for (auto& command : registry) {
    command.setup(app, global);
    // Like git: one line per command in `poise --help`, the details under `poise CMD --help`.
    CLI::App* sub = app.get_subcommand(command.name);
    if (!command.summary.empty() && sub->get_description() != command.summary) {
      const std::string details = sub->get_description(), footer = sub->get_footer();
      sub->description(command.summary);
      sub->footer(details + (footer.empty() ? "" : "\n\n" + footer));
    }
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // An unknown or mistyped word is named (with the nearest valid one); other parse errors
    // (a missing value, a failed check) keep CLI11's message.
    const std::vector<std::string> args(argv + 1, argv + argc);
    if (const auto message = unknown_word_message(app, args))
      std::cerr << *message << std::endl;
    else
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
