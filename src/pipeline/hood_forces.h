// The hood forces of the time-domain validation and of the inferential-control study: a
// constant force and sines at 10 Hz and 140 Hz, all of one amplitude (docs/method.md §6, §8).
// Internal to the pipeline layer.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "poise/stage/simulate.h"

namespace poise::pipeline_detail {

inline std::vector<std::pair<std::string, DisturbanceSignal>> hood_forces(double amplitude_n) {
  std::vector<std::pair<std::string, DisturbanceSignal>> cases(3);
  cases[0].first = "constant";
  cases[0].second.constant_n = amplitude_n;
  cases[1].first = "sine_10hz";
  cases[1].second.sines.push_back({amplitude_n, 10.0, 0.0});
  cases[2].first = "sine_140hz";
  cases[2].second.sines.push_back({amplitude_n, 140.0, 0.0});
  return cases;
}

}  // namespace poise::pipeline_detail
