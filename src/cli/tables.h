// Tables the commands print on their progress output (stderr).
#pragma once

#include <string>

#include "poise/ident/model_order.h"

namespace poise::cli {

/// The stabilization table of an order search: per order the χ² ratio, the share within the
/// 95 % bounds, the modes (stable and physical ones starred) and the decision.
std::string stabilization_table(const OrderSearchResult& order);

}  // namespace poise::cli
