/// @file
/// Numbers in messages and printed tables, formatted one way across the project.
#pragma once

#include <string>

namespace poise {

/// @p v with @p significant significant digits in the shortest of fixed and scientific
/// notation (as `std::ostream` with `std::setprecision` prints it): 117.7, 1e-22, inf, nan.
std::string format_number(double v, int significant = 6);

}  // namespace poise
