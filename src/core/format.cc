#include "poise/core/format.h"

#include <charconv>
#include <iomanip>
#include <sstream>

namespace poise {

std::string format_number(double v, int significant) {
  std::ostringstream os;
  os << std::setprecision(significant < 1 ? 1 : significant) << v;
  return os.str();
}

std::string format_exact(double v) {
  char buf[64];  // the longest shortest form, "-2.2250738585072014e-308", has 24 characters
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

}  // namespace poise
