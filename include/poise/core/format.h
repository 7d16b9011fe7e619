/// @file
/// Numbers in messages, printed tables and the text files poise writes, formatted one way
/// across the project.
#pragma once

#include <string>

namespace poise {

/// @p v with @p significant significant digits in the shortest of fixed and scientific
/// notation (as `std::ostream` with `std::setprecision` prints it, and `printf("%.*g")`):
/// 117.7, 1e-22, inf, nan. With `std::numeric_limits<double>::max_digits10` (17) digits every
/// double reads back exactly, though often longer than it needs (0.10000000000000001).
std::string format_number(double v, int significant = 6);

/// @p v in the shortest form that reads back (std::from_chars, std::strtod, TOML) to the same
/// double, as `std::to_chars` prints it: 0.1, 2e-06, 1e+22, 10000 (no decimal point for whole
/// numbers), inf, -inf, nan. For numbers in files that are read again (the TOML configuration).
std::string format_exact(double v);

}  // namespace poise
