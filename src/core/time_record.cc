#include "poise/core/time_record.h"

#include <cmath>

#include "poise/core/error.h"

namespace poise {

const char* output_kind_name(OutputKind kind) {
  switch (kind) {
    case OutputKind::kDisplacement:
      return "displacement";
    case OutputKind::kVelocity:
      return "velocity";
    case OutputKind::kAcceleration:
      return "acceleration";
  }
  return "displacement";
}

const char* input_kind_name(InputKind kind) {
  return kind == InputKind::kMeasured ? "measured" : "zoh";
}

OutputKind parse_output_kind(const std::string& word, const std::string& what) {
  if (word == "displacement" || word == "disp") return OutputKind::kDisplacement;
  if (word == "velocity" || word == "vel") return OutputKind::kVelocity;
  if (word == "acceleration" || word == "acc") return OutputKind::kAcceleration;
  throw InvalidArgument(what + ": expected displacement, velocity or acceleration, got '" + word +
                        "'");
}

InputKind parse_input_kind(const std::string& word, const std::string& what) {
  if (word == "zoh" || word == "held") return InputKind::kZeroOrderHold;
  if (word == "measured") return InputKind::kMeasured;
  throw InvalidArgument(what + ": expected zoh or measured, got '" + word + "'");
}

void TimeRecord::validate() const {
  POISE_THROW_UNLESS(std::isfinite(fs_hz) && fs_hz > 0.0,
                     "fs: expected a positive sample rate in Hz, got " + std::to_string(fs_hz));
  const Index n = num_samples();
  POISE_THROW_UNLESS(n > 0, "u: expected at least one sample");
  POISE_THROW_UNLESS(u.cols() > 0, "u: expected at least one input channel");
  POISE_THROW_UNLESS(y.cols() > 0, "y: expected at least one sensor channel");
  const auto check = [n](const char* name, const Matrix& m, bool optional) {
    if (optional && m.size() == 0) return;
    if (m.rows() != n)
      throw InvalidArgument(std::string(name) + ": expected " + std::to_string(n) +
                            " samples (as u), got " + std::to_string(m.rows()));
    require_finite(name, m);
  };
  check("u", u, false);
  check("y", y, false);
  check("r", r, true);
  check("z", z, true);
  check("d", d, true);
  const auto labels = [](const char* name, const std::vector<Channel>& c, const Matrix& m) {
    if (!c.empty() && static_cast<Index>(c.size()) != m.cols())
      throw InvalidArgument(std::string(name) + "_names: expected " + std::to_string(m.cols()) +
                            " names, got " + std::to_string(c.size()));
  };
  labels("u", u_channels, u);
  labels("y", y_channels, y);
  labels("z", z_channels, z);
  labels("d", d_channels, d);
  labels("r", r_channels, r);
  const auto kinds = [](const char* name, const std::vector<OutputKind>& k, const Matrix& m) {
    if (!k.empty() && static_cast<Index>(k.size()) != m.cols())
      throw InvalidArgument(std::string(name) + "_kind: expected " + std::to_string(m.cols()) +
                            " kinds (one per column), got " + std::to_string(k.size()));
  };
  kinds("y", y_kinds, y);
  kinds("z", z_kinds, z);
  POISE_THROW_UNLESS(period >= 0, "period: expected ≥ 0 samples, got " + std::to_string(period));
  POISE_THROW_UNLESS(!position || (std::isfinite((*position)[0]) && std::isfinite((*position)[1])),
                     "position: expected finite coordinates (m)");
  if (positions.size() > 0) {
    POISE_THROW_UNLESS(positions.rows() == n && positions.cols() == 2,
                       "position: expected " + std::to_string(n) +
                           " × 2 (x, y in m per sample) for a moving record, got " +
                           std::to_string(positions.rows()) + " × " +
                           std::to_string(positions.cols()));
    POISE_THROW_UNLESS(positions.allFinite(), "position: expected finite coordinates (m)");
    POISE_THROW_UNLESS(!position,
                       "position: a record is either at one position or moving, not both");
  }
  if (period > 0) {
    POISE_THROW_UNLESS(n % period == 0, "period: the record of " + std::to_string(n) +
                                            " samples is not a whole number of periods of " +
                                            std::to_string(period) + " samples");
  }
  if (excited) {
    const Index ninputs = u.cols() + d.cols();
    POISE_THROW_UNLESS(*excited >= 0 && *excited < ninputs,
                       "excited: expected an input index in [0, " + std::to_string(ninputs) +
                           "), got " + std::to_string(*excited));
  }
}

}  // namespace poise
