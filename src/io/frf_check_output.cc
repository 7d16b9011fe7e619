// A loop check on a measured FRF as JSON (see frf_check_output.h).
#include "poise/io/frf_check_output.h"

#include <cmath>

namespace poise {

using nlohmann::json;

json direction_json(const LoopStability& s) {
  json re = json::array(), im = json::array();
  for (Index i = 0; i < s.output_direction.size(); ++i) {
    re.push_back(s.output_direction(i).real());
    im.push_back(s.output_direction(i).imag());
  }
  return {{"re", re}, {"im", im}};
}

json frf_check_json(const FrfLoopCheck& c) {
  const LoopStability& m = c.margins;
  json j = {{"stable", c.stable},
            {"resolved", c.resolved},
            {"winding", c.winding},
            {"open_loop_unstable",
             {{"controller", c.controller_unstable_poles}, {"plant", c.plant_unstable_poles}}},
            {"circle_poles", c.circle_poles},
            {"closed_loop_unstable", c.closed_loop_unstable},
            {"outside_band", c.outside_band},
            {"band_hz", {c.band_low_hz, c.band_high_hz}},
            {"modulus_margin_input", m.modulus_margin},
            {"modulus_margin_input_hz", m.modulus_margin_hz},
            {"modulus_margin_output", m.modulus_margin_output},
            {"modulus_margin_output_hz", m.modulus_margin_output_hz},
            {"largest_step_deg", c.largest_step_rad * 180.0 / M_PI},
            {"largest_step_hz", c.largest_step_hz},
            {"notes", c.notes},
            {"message", c.message}};
  if (c.direction_reported) j["output_direction"] = direction_json(m);
  if (c.has_bounds)
    j["worst_case"] = {{"input", c.worst_input},
                       {"input_hz", c.worst_input_hz},
                       {"output", c.worst_output},
                       {"output_hz", c.worst_output_hz}};
  return j;
}

}  // namespace poise
