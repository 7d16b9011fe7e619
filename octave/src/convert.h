// Values (value.h) to and from poise's types, in the layouts of docs/formats.md: a record struct
// has the variables of a record's MAT-file, an FRF struct those of `poise frf --out frf.mat`, a
// model struct those of `poise fit --out p.mat`, an observer struct those of
// `poise design --out observer.mat`. A struct read back is checked as the MAT readers check
// the file, and the messages name the field ("record 2: field 'u': ...").
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "poise/core/standard_plant.h"
#include "poise/core/time_record.h"
#include "poise/ident/fit.h"
#include "poise/ident/frf_estimate.h"
#include "poise/ident/model_order.h"
#include "poise/io/observer_file.h"
#include "poise/observer/observer.h"
#include "value.h"

namespace poise::octave {

// Plain values. `what` names the argument or field in the messages.
Matrix to_matrix(const Value& v, const std::string& what);
double to_scalar(const Value& v, const std::string& what);
std::string to_string(const Value& v, const std::string& what);
/// A cell array of strings, or one string: the names; an empty array: none.
std::vector<std::string> to_names(const Value& v, const std::string& what);
Value from_matrix(const Matrix& m);
Value from_vector(const Vector& v);    ///< a column
Value from_complex(const CVector& v);  ///< a complex column
/// One p × m complex matrix per frequency as a p × m × K complex array.
Value from_stack(const std::vector<CMatrix>& s, Index rows, Index cols);

/// A record struct (fields of docs/formats.md: fs, period, excited, r, u, y, z, d, *_names,
/// position), checked as read_time_record_mat checks a file; @p where ("record 2") starts
/// every message.
TimeRecord record_from_value(const Value& v, const std::string& where);
Value record_to_value(const TimeRecord& r);

/// The FRF struct: freq_hz, G, bound, covariance, periods, level, radius_factor, fs, the names
/// and groups, noise_level, output_noise_std, output_noise_band_hz, warnings.
Value frf_to_value(const FrfEstimate& e);
FrfEstimate frf_from_value(const Value& v, const std::string& where);

/// The model struct: A, B, C, D, Ts, input_names, input_groups, output_names, output_groups
/// (and, from a fit, sensor_noise_m).
Value model_to_value(const StandardPlant& m);
StandardPlant model_from_value(const Value& v, const std::string& where);
/// sensor_noise_m of a model struct; empty when it has none.
Vector model_sensor_noise(const Value& v, const std::string& where);

Value fit_report_to_value(const FitReport& r);
Value modes_to_value(const std::vector<FittedMode>& modes);
Value order_to_value(const OrderSearchResult& o);

/// The observer struct: the estimator A, B, C, D, Ts ([u(k−1); y(k)] → [ẑ(k); d̂(k)]), the
/// names and groups, Phi, Gamma, Ad, Bd, M, L, Ac, Buc, Bwc, Cy, Cz, Cd, Dyu, Dzu, nx, na, r, q,
/// q_s, disturbance_model, R and discrete_poles.
Value observer_to_value(const ObserverDesign& d, const ObserverChannels& ch);
ObserverDesign observer_from_value(const Value& v, const std::string& where);

/// A JSON document as Octave's jsondecode would decode it: objects as structs (the keys made
/// valid names), arrays of numbers as columns, of equal-length number arrays as matrices, of
/// objects with the same keys as struct arrays, others as cells, null as [].
Value from_json(const nlohmann::json& j);

}  // namespace poise::octave
