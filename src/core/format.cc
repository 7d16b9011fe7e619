#include "poise/core/format.h"

#include <iomanip>
#include <sstream>

namespace poise {

std::string format_number(double v, int significant) {
  std::ostringstream os;
  os << std::setprecision(significant < 1 ? 1 : significant) << v;
  return os.str();
}

}  // namespace poise
