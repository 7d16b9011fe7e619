// Python bindings of the identification layer: multisine design, experiments on the virtual
// stage, closed-loop FRF estimation (periodic and LPM) and the P1/P2 fits, plus the record/FRF/
// model files of the chain (poise/io/records.h). Options are plain classes with attributes;
// results are objects (FrfEstimate, FitResult) whose matrices are numpy arrays.
#include "bindings.h"
#include "poise/core/error.h"
#include "poise/ident/fit.h"
#include "poise/ident/frf_estimate.h"
#include "poise/ident/multisine.h"
#include "poise/io/records.h"
#include "poise/lab/experiment.h"
#include "poise/stage/stage.h"

namespace poise::python {
namespace {

std::vector<std::string> ident_kind_words(const std::vector<OutputKind>& k) {
  std::vector<std::string> w;
  for (OutputKind x : k) w.push_back(output_kind_name(x));
  return w;
}

std::vector<OutputKind> ident_parse_kinds(const std::vector<std::string>& w,
                                          const std::string& what) {
  std::vector<OutputKind> k;
  for (const std::string& s : w) k.push_back(parse_output_kind(s, what));
  return k;
}

}  // namespace

void bind_ident(py::module_& m) {
  py::enum_<LineSet>(m, "LineSet")
      .value("ALL", LineSet::kAll)
      .value("ODD", LineSet::kOdd)
      .value("RANDOM_ODD", LineSet::kRandomOdd);
  py::enum_<PhaseKind>(m, "PhaseKind")
      .value("RANDOM", PhaseKind::kRandom)
      .value("SCHROEDER", PhaseKind::kSchroeder);

  py::class_<MultisineSpec>(m, "MultisineSpec", "Design of a multisine (see design_multisine).")
      .def(py::init<>())
      .def_readwrite("fs_hz", &MultisineSpec::fs_hz)
      .def_readwrite("f0_hz", &MultisineSpec::f0_hz)
      .def_readwrite("f_min_hz", &MultisineSpec::f_min_hz)
      .def_readwrite("f_max_hz", &MultisineSpec::f_max_hz)
      .def_readwrite("lines", &MultisineSpec::lines)
      .def_readwrite("phase", &MultisineSpec::phase)
      .def_readwrite("seed", &MultisineSpec::seed)
      .def_readwrite("linear_low_frequency_emphasis", &MultisineSpec::linear_low_frequency_emphasis)
      .def_readwrite("high_frequency_ratio", &MultisineSpec::high_frequency_ratio)
      .def_readwrite("amplitude_table", &MultisineSpec::amplitude_table)
      .def_readwrite("rms", &MultisineSpec::rms)
      .def_readwrite("peak", &MultisineSpec::peak)
      .def_readwrite("crest_iterations", &MultisineSpec::crest_iterations)
      .def_property_readonly("period", &MultisineSpec::period)
      .def("validate", &MultisineSpec::validate);

  py::class_<Multisine>(m, "Multisine", "One period of a multisine and its lines.")
      .def_readonly("signal", &Multisine::signal)
      .def_readonly("line_freq_hz", &Multisine::line_freq_hz)
      .def_readonly("line_bins", &Multisine::line_bins)
      .def_readonly("amplitudes", &Multisine::amplitudes)
      .def_readonly("phases", &Multisine::phases)
      .def_readonly("fs_hz", &Multisine::fs_hz)
      .def_readonly("period", &Multisine::period)
      .def_readonly("crest_factor", &Multisine::crest_factor)
      .def("repeat", &Multisine::repeat, py::arg("periods"));

  m.def(
      "design_multisine",
      [](std::optional<MultisineSpec> spec, py::kwargs kw) {
        MultisineSpec s = spec.value_or(MultisineSpec{});
        py::object o = py::cast(&s, py::return_value_policy::reference);
        for (auto item : kw) {
          const std::string key = py::str(item.first);
          if (!py::hasattr(o, key.c_str()))
            throw InvalidArgument("design_multisine: unknown option '" + key + "'");
          o.attr(key.c_str()) = item.second;
        }
        return design_multisine(s);
      },
      py::arg("spec") = py::none(),
      "Designs a multisine from a MultisineSpec and/or keyword overrides of its fields, e.g. "
      "design_multisine(fs_hz=10000, f_max_hz=150, crest_iterations=50).");

  py::class_<TimeRecord>(m, "TimeRecord", "One experiment: signals laid out samples × channels.")
      .def(py::init<>())
      .def_readwrite("fs_hz", &TimeRecord::fs_hz)
      .def_readwrite("period", &TimeRecord::period)
      .def_readwrite("excited", &TimeRecord::excited)
      .def_readwrite("position", &TimeRecord::position,
                     "(x, y) of the identification actuator and sensor (m), or None")
      .def_readwrite("r", &TimeRecord::r)
      .def_readwrite("u", &TimeRecord::u)
      .def_readwrite("y", &TimeRecord::y)
      .def_readwrite("z", &TimeRecord::z)
      .def_readwrite("d", &TimeRecord::d)
      .def_readwrite("u_channels", &TimeRecord::u_channels)
      .def_readwrite("y_channels", &TimeRecord::y_channels)
      .def_readwrite("z_channels", &TimeRecord::z_channels)
      .def_readwrite("d_channels", &TimeRecord::d_channels)
      .def_readwrite("r_channels", &TimeRecord::r_channels,
                     "Labels of the columns of r (the references; empty: not given).")
      .def_property(
          "y_kinds", [](const TimeRecord& r) { return ident_kind_words(r.y_kinds); },
          [](TimeRecord& r, const std::vector<std::string>& w) {
            r.y_kinds = ident_parse_kinds(w, "y_kinds");
          },
          "What each y column measures: 'displacement', 'velocity' or 'acceleration' (empty: "
          "displacements).")
      .def_property(
          "z_kinds", [](const TimeRecord& r) { return ident_kind_words(r.z_kinds); },
          [](TimeRecord& r, const std::vector<std::string>& w) {
            r.z_kinds = ident_parse_kinds(w, "z_kinds");
          },
          "What each z column measures (as y_kinds).")
      .def_property(
          "input_kind",
          [](const TimeRecord& r) { return std::string(input_kind_name(r.input_kind)); },
          [](TimeRecord& r, const std::string& w) {
            r.input_kind = parse_input_kind(w, "input_kind");
          },
          "'zoh' (u, d held by the controller) or 'measured'.")
      .def_readwrite("source", &TimeRecord::source, "Where the record came from (its file).")
      .def_property_readonly("num_samples", &TimeRecord::num_samples)
      .def("validate", &TimeRecord::validate);

  py::class_<ExperimentOptions>(m, "ExperimentOptions")
      .def(py::init<>())
      .def_readwrite("transient_periods", &ExperimentOptions::transient_periods)
      .def_readwrite("periods", &ExperimentOptions::periods)
      .def_readwrite("sensor_noise_m", &ExperimentOptions::sensor_noise_m)
      .def_readwrite("z_sensor_noise_m", &ExperimentOptions::z_sensor_noise_m)
      .def_readwrite("seed", &ExperimentOptions::seed)
      .def_readwrite("input_scale", &ExperimentOptions::input_scale)
      .def_readwrite("inputs", &ExperimentOptions::inputs)
      .def_readwrite("position", &ExperimentOptions::position,
                     "PlatePoint of the identification actuator and sensor, or None");
  m.def(
      "run_identification_experiments",
      [](const Stage& stage, const Multisine& ms, std::optional<ExperimentOptions> opt) {
        const ExperimentOptions o = opt.value_or(ExperimentOptions{});
        py::gil_scoped_release release;
        return run_identification_experiments(stage, ms, o);
      },
      py::arg("stage"), py::arg("excitation"), py::arg("options") = py::none(),
      "One closed-loop SIMO experiment per input of [u; d]; returns a list of TimeRecord.");

  py::class_<FrfOptions>(m, "FrfOptions")
      .def(py::init<>())
      .def_readwrite("transient_periods", &FrfOptions::transient_periods)
      .def_readwrite("level", &FrfOptions::level)
      .def_readwrite("free_lines", &FrfOptions::free_lines,
                     "One period: the free bins per excited line that give its noise covariance.")
      .def_readwrite("line_threshold", &FrfOptions::line_threshold);
  py::class_<LpmOptions>(m, "LpmOptions")
      .def(py::init<>())
      .def_readwrite("half_width", &LpmOptions::half_width,
                     "Window half-width n (bins); 0: automatic, max(6, smallest n with q >= 6).")
      .def_readwrite("degree", &LpmOptions::degree)
      .def_readwrite("f_min_hz", &LpmOptions::f_min_hz)
      .def_readwrite("f_max_hz", &LpmOptions::f_max_hz)
      .def_readwrite("step", &LpmOptions::step)
      .def_readwrite("max_lines", &LpmOptions::max_lines, "At most this many lines (0: no limit).")
      .def_readwrite("power_threshold", &LpmOptions::power_threshold,
                     "Lines only where every reference has this relative power.")
      .def_readwrite("level", &LpmOptions::level);

  py::class_<FrfEstimate>(m, "FrfEstimate", "A non-parametric FRF with covariance and bounds.")
      .def_readonly("frf", &FrfEstimate::frf)
      .def_readonly("periods", &FrfEstimate::periods)
      .def_readonly("fs_hz", &FrfEstimate::fs_hz)
      .def_readonly("level", &FrfEstimate::level)
      .def_readonly("radius_factor", &FrfEstimate::radius_factor)
      .def_readonly("noise_level", &FrfEstimate::noise_level)
      .def_readonly("output_noise_std", &FrfEstimate::output_noise_std,
                    "Sensor noise σ per output [y; z] (per sample, output unit) from the "
                    "period-to-period scatter in [fs/4, fs/2); empty when not estimated.")
      .def_readonly("noise_band_hz", &FrfEstimate::noise_band_hz,
                    "Lowest and highest frequency (Hz) of the bins output_noise_std pools.")
      .def_readonly("warnings", &FrfEstimate::warnings)
      .def_property_readonly(
          "variance_source",
          [](const FrfEstimate& e) {
            return std::string(frf_variance_source_name(e.variance_source));
          },
          "'periods', 'free_lines', 'local_polynomial', 'given' or 'none'.")
      .def_property_readonly(
          "input_kind",
          [](const FrfEstimate& e) { return std::string(input_kind_name(e.input_kind)); },
          "'zoh' or 'measured': the fits' basis follows it.")
      .def_property_readonly(
          "output_kinds", [](const FrfEstimate& e) { return ident_kind_words(e.output_kinds); },
          "What each output measured; the response is displacement per force.")
      .def("bound", &FrfEstimate::bound, py::arg("k"), "95 % radius per element at line k.")
      .def_property_readonly(
          "bounds",
          [](const FrfEstimate& e) {
            return frequency_stack(e.frf.num_outputs(), e.frf.num_inputs(), e.frf.num_frequencies(),
                                   [&](Index k) { return e.bound(k); });
          },
          "Radii of the confidence discs, array (outputs, inputs, frequencies).");
  m.def(
      "estimate_frf",
      [](const std::vector<TimeRecord>& ex, std::optional<FrfOptions> o) {
        const FrfOptions opt = o.value_or(FrfOptions{});
        py::gil_scoped_release release;
        return estimate_frf(ex, opt);
      },
      py::arg("experiments"), py::arg("options") = py::none(),
      "Closed-loop FRF P = Y U^-1 per excited line from periodic SIMO records.");
  m.def(
      "estimate_frf_lpm",
      [](const std::vector<TimeRecord>& ex, std::optional<LpmOptions> o) {
        const LpmOptions opt = o.value_or(LpmOptions{});
        py::gil_scoped_release release;
        return estimate_frf_lpm(ex, opt);
      },
      py::arg("experiments"), py::arg("options") = py::none(),
      "Local Polynomial Method FRF from non-periodic records, one or several references (the "
      "non-zero columns of r) per record, m in all.");

  py::enum_<FitStatus>(m, "FitStatus")
      .value("CONVERGED", FitStatus::kConverged)
      .value("MAX_ITERATIONS", FitStatus::kMaxIterations)
      .value("ILL_CONDITIONED", FitStatus::kIllConditioned)
      .value("FAILED", FitStatus::kFailed);
  py::class_<FitOptions>(m, "FitOptions")
      .def(py::init<>())
      .def_readwrite("num_modes", &FitOptions::num_modes)
      .def_readwrite("rigid_rank", &FitOptions::rigid_rank)
      .def_readwrite("weight", &FitOptions::weight)
      .def_readwrite("inverse_variance_weight", &FitOptions::inverse_variance_weight)
      .def_readwrite("emphasis_exponent", &FitOptions::emphasis_exponent)
      .def_readwrite("f_min_hz", &FitOptions::f_min_hz)
      .def_readwrite("f_max_hz", &FitOptions::f_max_hz)
      .def_readwrite("sampled_zoh", &FitOptions::sampled_zoh)
      .def_readwrite("initial_freq_hz", &FitOptions::initial_freq_hz)
      .def_readwrite("max_iterations", &FitOptions::max_iterations)
      .def_readwrite("reweight_passes", &FitOptions::reweight_passes)
      .def_readwrite("reweight_tolerance", &FitOptions::reweight_tolerance)
      .def_readwrite("tolerance", &FitOptions::tolerance);
  py::class_<FittedMode>(m, "FittedMode")
      .def_readonly("freq_hz", &FittedMode::freq_hz)
      .def_readonly("damping", &FittedMode::damping)
      .def_readonly("b", &FittedMode::b)
      .def_readonly("c", &FittedMode::c);
  py::class_<FitReport>(m, "FitReport")
      .def_readonly("status", &FitReport::status)
      .def_readonly("message", &FitReport::message)
      .def_readonly("iterations", &FitReport::iterations)
      .def_readonly("reweight_passes", &FitReport::reweight_passes)
      .def_readonly("cost", &FitReport::cost)
      .def_readonly("initial_cost", &FitReport::initial_cost)
      .def_readonly("rigid_rank", &FitReport::rigid_rank)
      .def_readonly("rigid_singular_values", &FitReport::rigid_singular_values)
      .def_readonly("rigid_rank_from_data", &FitReport::rigid_rank_from_data)
      .def_readonly("rigid_whitened_singular_values", &FitReport::rigid_whitened_singular_values)
      .def_readonly("rigid_rank_threshold", &FitReport::rigid_rank_threshold)
      .def_readonly("rigid_rank_decision", &FitReport::rigid_rank_decision)
      .def_readonly("modes", &FitReport::modes)
      .def_readonly("fraction_within_bound", &FitReport::fraction_within_bound)
      .def_readonly("max_error_to_bound", &FitReport::max_error_to_bound)
      .def_readonly("rms_relative_error", &FitReport::rms_relative_error)
      .def_readonly("residual_peaks_hz", &FitReport::residual_peaks_hz);
  py::class_<FitResult>(m, "FitResult")
      .def_property_readonly(
          "model", [](const FitResult& r) { return plant_as_dict(r.model); },
          "dict: system (StateSpace, groups u, d, y, z), A, B, C, D, nu, nd, ny, nz")
      .def_readonly("report", &FitResult::report);
  auto fit_wrap = [](bool modal) {
    return [modal](const FrfEstimate& est, std::optional<FitOptions> o) {
      const FitOptions opt = o.value_or(FitOptions{});
      FitResult r;
      {
        py::gil_scoped_release release;
        r = modal ? fit_modal(est, opt) : fit_rigid_compliance(est, opt);
      }
      if (r.report.status == FitStatus::kFailed)
        throw ComputationError("fit failed: " + r.report.message);
      return r;
    };
  };
  m.def("fit_rigid_compliance", fit_wrap(false), py::arg("frf"), py::arg("options") = py::none(),
        "P1 = M_inv/s^2 + D by weighted LS, rank(M_inv) = rigid_rank.");
  m.def("fit_modal", fit_wrap(true), py::arg("frf"), py::arg("options"),
        "P2 = P1 + num_modes modes by variable projection + Levenberg-Marquardt.");

  m.def(
      "read_time_record", [](const std::string& p) { return read_time_record(p); },
      py::arg("path"));
  m.def(
      "write_time_record",
      [](const std::string& p, const TimeRecord& r) { write_time_record(p, r); }, py::arg("path"),
      py::arg("record"));
  m.def(
      "save_frf", [](const std::string& p, const FrfEstimate& e) { save_frf(p, e); },
      py::arg("path"), py::arg("frf"));
  m.def(
      "load_frf", [](const std::string& p) { return load_frf(p); }, py::arg("path"));
  m.def(
      "save_model",
      [](const std::string& p, const FitResult& r) { save_model(p, r.model, &r.report); },
      py::arg("path"), py::arg("fit"), "Writes a fitted model with its report (.json or .mat).");
  m.def(
      "load_model", [](const std::string& p) { return plant_as_dict(load_model(p)); },
      py::arg("path"),
      "Reads a model file (.json or .mat): dict with system, A, B, C, D, nu, nd, ny, nz.");
}

}  // namespace poise::python
