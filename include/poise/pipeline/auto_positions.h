/// @file
/// `poise auto` on records from several positions (docs/method.md §9, "From records at several
/// positions"): the measured-data chain for a moving point of interest in one call, from a
/// user's records alone.
///
///   1. The records carrying a `position` (TimeRecord::position) are grouped by it, one periodic
///      FRF per position (estimate_frf with the options' FRF settings).
///   2. run_auto on the records of the position nearest to the positions' centre: the rigid-body
///      rank, the order search, the noise and r, its validation and step 6.
///   3. The position-dependent model: the modes from every position's hood column and the
///      centre's search (choose_position_modes), one modal fit with shared poles
///      (fit_position_model).
///   4. The observers with the centre's P2 tuning: the fixed one at the centre of the
///      positions' extent and the scheduled one over a grid of at most schedule_spacing_m
///      (design_position_schedule).
///   5. Every moving record (TimeRecord::positions) through ẑ_RB(ρ), the fixed and the
///      scheduled observer (validate_moving).
#pragma once

#include <array>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "poise/ident/position_model.h"
#include "poise/observer/scheduled.h"
#include "poise/pipeline/auto.h"
#include "poise/pipeline/moving.h"

namespace poise {

/// Options of run_auto_positions.
struct AutoPositionsOptions {
  AutoOptions base;                  ///< the chain at the centre (and the FRFs' settings)
  double schedule_spacing_m = 0.01;  ///< the scheduled observer's grid spacing (m), > 0
  MovingValidationOptions moving;    ///< the transient and window on the moving records
  /// Throws InvalidArgument naming the option.
  void validate() const;
};

/// What run_auto_positions found, by the steps of the file comment.
struct AutoPositionsResult {
  std::vector<PositionFrf> frfs;                    ///< step 1, one per position
  std::vector<std::vector<std::string>> frf_names;  ///< the records of each position's FRF
  std::array<double, 2> centre_position{};          ///< step 2's position (m)
  std::vector<NamedRecord> centre_records;          ///< its records
  AutoResult centre;                                ///< step 2
  PositionOrder order;                              ///< step 3's modes
  PositionModel model;                              ///< step 3
  ObserverDesign fixed;                             ///< step 4: the fixed observer
  ScheduledObserverDesign schedule;                 ///< step 4: the scheduled observer
  /// Step 5: each moving record's name and its validation.
  std::vector<std::pair<std::string, MovingValidation>> moving;
};

/// Records that share one TimeRecord::position.
struct PositionGroup {
  std::array<double, 2> position{};         ///< x, y (m)
  std::vector<const NamedRecord*> records;  ///< in the order given
};
/// Groups @p records by TimeRecord::position, in the order the positions first appear. A record
/// without `position` is refused by name: "NAME: the record has no `position` (…)" followed by
/// @p what (why the caller needs it).
std::vector<PositionGroup> group_by_position(const std::vector<const NamedRecord*>& records,
                                             const std::string& what);

/// One periodic FRF per group (estimate_frf with @p frf) and the names of the records behind it.
struct PositionFrfs {
  std::vector<PositionFrf> frfs;                ///< one per group
  std::vector<std::vector<std::string>> names;  ///< the records behind each
};
/// Throws what estimate_frf throws.
PositionFrfs estimate_position_frfs(const std::vector<PositionGroup>& groups,
                                    const FrfOptions& frf);

/// True when the records carry `position` at two or more distinct points (the input of
/// run_auto_positions).
bool records_at_several_positions(const std::vector<NamedRecord>& records);

/// Runs the steps of the file comment. Records that carry neither `position` nor `positions`
/// are refused by name (where they were measured is what the chain needs). Throws
/// InvalidArgument for fewer than two positions and what the steps throw.
AutoPositionsResult run_auto_positions(
    const std::vector<NamedRecord>& records, const AutoPositionsOptions& options = {},
    const std::function<void(const std::string&)>& progress = {});

}  // namespace poise
