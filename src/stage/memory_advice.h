// Memory advice for the simulator's long output buffers (internal to the stage layer).
#pragma once

#include "poise/core/types.h"

namespace poise::stage_internal {

/// Faults in the page-aligned interior of @p count doubles at @p data in one call, after asking
/// for transparent huge pages on its 2 MiB-aligned part. A fresh buffer is otherwise faulted in
/// page by page as a loop first writes it, and on virtual machines each 4 KiB fault can cost
/// more than simulating the samples it holds. Advice only (Linux: MADV_HUGEPAGE,
/// MADV_POPULATE_WRITE of 5.14): where unsupported, nothing changes.
void prefault(double* data, Index count);

}  // namespace poise::stage_internal
