// Tables the commands print on their progress output.
#include "tables.h"

#include <iomanip>
#include <sstream>

#include "poise/core/format.h"

namespace poise::cli {

std::string stabilization_table(const OrderSearchResult& o) {
  std::ostringstream os;
  os << "stabilization table (rigid-body rank " << o.rigid_rank << "):\n"
     << "   k  χ²/χ²(k−1)  in 95 %  modes: f Hz (ζ), * stable\n";
  for (const OrderCandidate& c : o.table) {
    os << "  " << std::setw(2) << c.num_modes << "  " << std::setw(10)
       << (c.num_modes ? format_number(c.cost_ratio, 3) : "-") << "  " << std::setw(6)
       << format_number(100 * c.fraction_within_bound, 3) << " %  ";
    for (size_t i = 0; i < c.modes.size(); ++i)
      os << format_number(c.modes[i].freq_hz, 5) << " (" << format_number(c.modes[i].damping, 2)
         << ")" << (c.stable[i] && c.physical[i] ? "*" : "") << " ";
    os << (c.num_modes == o.chosen_modes ? " <- chosen" : "") << "\n";
  }
  os << "  " << o.decision;
  return os.str();
}

}  // namespace poise::cli
