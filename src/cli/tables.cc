// Tables the commands print on their progress output.
#include "tables.h"

#include <cmath>
#include <iomanip>
#include <sstream>

#include "poise/core/format.h"

namespace poise::cli {

std::string stabilization_table(const OrderSearchResult& o) {
  std::ostringstream os;
  const StabilizationDiagram& sd = o.diagram;
  os << "stabilization diagram (" << sd.rule << "):\n"
     << "  " << sd.poles.size() << " poles over " << sd.orders.size() << " orders, "
     << sd.clusters.size() << " chains, " << sd.modes.size() << " modes\n";
  os << "  rigid-body " << o.rank_decision << "\n";
  os << "   #  f Hz (diagram)  ζ       chain  orders     f Hz (refined) ± σ          ζ ± σ\n";
  const std::vector<FittedMode>& fitted = o.chosen().report.modes;
  for (size_t i = 0; i < sd.modes.size(); ++i) {
    const PoleCluster& c = sd.clusters[static_cast<size_t>(sd.modes[i])];
    os << "  " << std::setw(2) << i + 1 << "  " << std::setw(14) << format_number(c.freq_hz, 6)
       << "  " << std::setw(6) << format_number(c.damping, 3) << "  " << std::setw(5) << c.size
       << "  " << std::setw(4) << c.first_order << "–" << std::setw(4) << c.last_order;
    const FittedMode* best = nullptr;
    for (const FittedMode& m : fitted)
      if (std::abs(m.freq_hz - c.freq_hz) <= 0.01 * c.freq_hz &&
          (!best || std::abs(m.freq_hz - c.freq_hz) < std::abs(best->freq_hz - c.freq_hz)))
        best = &m;
    if (best)
      os << "  " << std::setw(12) << format_number(best->freq_hz, 7) << " ± " << std::setw(8)
         << format_number(best->freq_std_hz, 2) << "  " << format_number(best->damping, 4) << " ± "
         << format_number(best->damping_std, 2);
    os << "\n";
  }
  for (const OrderCandidate& c : o.table)
    os << "  k = " << c.num_modes << ": χ² " << format_number(c.normalized_cost, 4) << ", "
       << format_number(100 * c.fraction_within_bound, 3) << " % within the 95 % bounds — "
       << c.verdict << (c.accepted ? " <- chosen" : "") << "\n";
  os << "  " << o.decision;
  return os.str();
}

}  // namespace poise::cli
