// The identification settings of DemoOptions as the multisine and the experiment options that
// poise demo and poise scan run on the virtual stage. Internal to the pipeline layer.
#pragma once

#include <cstdint>
#include <string>
#include <utility>

#include "poise/ident/multisine.h"
#include "poise/lab/experiment.h"
#include "poise/pipeline/auto.h"
#include "poise/pipeline/demo.h"

namespace poise::pipeline_detail {

inline MultisineSpec excitation_spec(const DemoOptions& o) {
  MultisineSpec ms;
  ms.fs_hz = o.stage.fs_hz;
  ms.f0_hz = o.f0_hz;
  ms.f_min_hz = o.f_min_hz;
  ms.f_max_hz = o.f_max_hz;
  ms.seed = o.seed;
  ms.rms = o.excitation_rms_n;
  return ms;
}

inline ExperimentOptions experiment_options(const DemoOptions& o, std::uint64_t seed) {
  ExperimentOptions eo;
  eo.transient_periods = o.transient_periods;
  eo.periods = o.periods;
  eo.sensor_noise_m = o.sensor_noise_m;
  eo.z_sensor_noise_m = o.sensor_noise_m;
  eo.seed = seed;
  return eo;
}

// An identification record named by the input it excites: "u1"…"u<nu>", then "d1"…; @p
// fallback is the excited input when the record does not say.
inline NamedRecord named_record(TimeRecord&& r, Index fallback) {
  const Index e = r.excited.value_or(fallback);
  const Index nu = r.u.cols();
  std::string name = e < nu ? "u" + std::to_string(e + 1) : "d" + std::to_string(e - nu + 1);
  return {std::move(name), std::move(r)};
}

}  // namespace poise::pipeline_detail
