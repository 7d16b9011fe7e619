// Python bindings of the core layer: StateSpace, FrfData, frequency_response, c2d,
// interconnections and structural tests, named as in python-control.
#include <cmath>

#include "bindings.h"
#include "poise/core/analysis.h"
#include "poise/core/discretize.h"
#include "poise/core/error.h"
#include "poise/core/frf.h"
#include "poise/core/interconnect.h"
#include "poise/core/simulate.h"
#include "poise/core/standard_plant.h"

namespace poise::python {
namespace {

std::vector<Channel> channels_from(const std::vector<std::string>& names, Index n,
                                   const std::string& prefix,
                                   const std::vector<std::string>& groups) {
  if (names.empty() && groups.empty()) return make_channels(prefix, n);
  std::vector<Channel> c = names.empty() ? make_channels(prefix, n) : std::vector<Channel>{};
  if (!names.empty())
    for (const auto& s : names) c.push_back({s, ""});
  if (!groups.empty()) {
    if (groups.size() != c.size())
      throw InvalidArgument(prefix + "groups: expected " + std::to_string(c.size()) +
                            " groups, got " + std::to_string(groups.size()));
    for (size_t i = 0; i < c.size(); ++i) c[i].group = groups[i];
  }
  return c;
}

py::array_t<Complex> response_array(const FrfData& frf) {
  const Index p = frf.num_outputs(), m = frf.num_inputs(), nf = frf.num_frequencies();
  py::array_t<Complex> a({p, m, nf});
  auto r = a.mutable_unchecked<3>();
  for (Index k = 0; k < nf; ++k)
    for (Index j = 0; j < m; ++j)
      for (Index i = 0; i < p; ++i) r(i, j, k) = frf.at(k)(i, j);
  return a;
}

DiscretizationMethod method_from(const std::string& s) {
  if (s == "zoh") return DiscretizationMethod::kZeroOrderHold;
  if (s == "tustin" || s == "bilinear") return DiscretizationMethod::kTustin;
  throw InvalidArgument("method: expected 'zoh' or 'tustin', got '" + s + "'");
}

}  // namespace

py::dict plant_as_dict(const StandardPlant& P) {
  py::dict d;
  d["system"] = P.system();
  d["A"] = Matrix(P.A());
  d["B"] = Matrix(P.system().B());
  d["C"] = Matrix(P.system().C());
  d["D"] = Matrix(P.system().D());
  d["nu"] = P.nu();
  d["nd"] = P.nd();
  d["ny"] = P.ny();
  d["nz"] = P.nz();
  return d;
}

void bind_core(py::module_& m) {
  m.attr("__version__") = "0.1.0";

  py::class_<Channel>(m, "Channel", "An input or output channel: a name and a group.")
      .def(py::init<std::string, std::string>(), py::arg("name"), py::arg("group") = "")
      .def_readwrite("name", &Channel::name)
      .def_readwrite("group", &Channel::group)
      .def("__repr__",
           [](const Channel& c) { return "Channel('" + c.name + "', '" + c.group + "')"; });

  py::class_<StateSpace>(m, "StateSpace",
                         "Linear time-invariant system x' = Ax + Bu, y = Cx + Du (dt = 0) or "
                         "x[k+1] = Ax[k] + Bu[k] (dt > 0), with named and grouped channels.")
      .def(py::init([](const Matrix& A, const Matrix& B, const Matrix& C, const Matrix& D,
                       double dt, std::vector<std::string> inputs, std::vector<std::string> outputs,
                       std::vector<std::string> input_groups,
                       std::vector<std::string> output_groups) {
             const Index mm = B.cols(), pp = C.rows();
             return StateSpace(A, B, C, D, dt, channels_from(inputs, mm, "u", input_groups),
                               channels_from(outputs, pp, "y", output_groups));
           }),
           py::arg("A"), py::arg("B"), py::arg("C"), py::arg("D"), py::arg("dt") = 0.0,
           py::arg("inputs") = std::vector<std::string>{},
           py::arg("outputs") = std::vector<std::string>{},
           py::arg("input_groups") = std::vector<std::string>{},
           py::arg("output_groups") = std::vector<std::string>{})
      .def_property_readonly("A", &StateSpace::A)
      .def_property_readonly("B", &StateSpace::B)
      .def_property_readonly("C", &StateSpace::C)
      .def_property_readonly("D", &StateSpace::D)
      .def_property_readonly("dt", &StateSpace::ts)
      .def_property_readonly("nstates", &StateSpace::num_states)
      .def_property_readonly("ninputs", &StateSpace::num_inputs)
      .def_property_readonly("noutputs", &StateSpace::num_outputs)
      .def_property_readonly("input_labels",
                             [](const StateSpace& s) {
                               std::vector<std::string> n;
                               for (auto& c : s.inputs()) n.push_back(c.name);
                               return n;
                             })
      .def_property_readonly("output_labels",
                             [](const StateSpace& s) {
                               std::vector<std::string> n;
                               for (auto& c : s.outputs()) n.push_back(c.name);
                               return n;
                             })
      .def_property_readonly("inputs", &StateSpace::inputs)
      .def_property_readonly("outputs", &StateSpace::outputs)
      .def("isdtime", &StateSpace::is_discrete)
      .def("select", &StateSpace::select, py::arg("input_group"), py::arg("output_group"),
           "The subsystem from the inputs of one group to the outputs of another.")
      .def("subsystem", &StateSpace::subsystem, py::arg("inputs"), py::arg("outputs"))
      .def("poles", [](const StateSpace& s) { return poles(s); })
      .def("__repr__", [](const StateSpace& s) {
        return "StateSpace(nstates=" + std::to_string(s.num_states()) +
               ", ninputs=" + std::to_string(s.num_inputs()) +
               ", noutputs=" + std::to_string(s.num_outputs()) + ", dt=" + std::to_string(s.ts()) +
               ")";
      });

  m.def(
      "ss",
      [](const Matrix& A, const Matrix& B, const Matrix& C, const Matrix& D, double dt) {
        return StateSpace(A, B, C, D, dt);
      },
      py::arg("A"), py::arg("B"), py::arg("C"), py::arg("D"), py::arg("dt") = 0.0,
      "Creates a StateSpace (python-control's argument order).");

  py::class_<FrfData>(m, "FrfData",
                      "Frequency-response data laid out (outputs, inputs, frequencies).")
      .def_property_readonly("freq_hz", &FrfData::freq_hz)
      .def_property_readonly("omega",
                             [](const FrfData& f) -> Vector { return 2.0 * M_PI * f.freq_hz(); })
      .def_property_readonly("response", &response_array,
                             "Complex array (outputs, inputs, frequencies).")
      .def_property_readonly("magnitude",
                             [](const FrfData& f) {
                               py::array_t<Complex> r = response_array(f);
                               return py::module_::import("numpy").attr("abs")(r);
                             })
      .def_property_readonly("phase",
                             [](const FrfData& f) {
                               py::array_t<Complex> r = response_array(f);
                               return py::module_::import("numpy").attr("angle")(r);
                             })
      .def_property_readonly("ninputs", &FrfData::num_inputs)
      .def_property_readonly("noutputs", &FrfData::num_outputs)
      .def("has_covariance", &FrfData::has_covariance)
      .def(
          "variance",
          [](const FrfData& f) {
            return frequency_stack(f.num_outputs(), f.num_inputs(), f.num_frequencies(),
                                   [&](Index k) { return f.variance(k); });
          },
          "Variance of each element, real array (outputs, inputs, frequencies).");

  m.def(
      "frequency_response",
      [](const StateSpace& sys, std::optional<Vector> omega, std::optional<Vector> freq_hz) {
        if (omega.has_value() == freq_hz.has_value())
          throw InvalidArgument("frequency_response: give exactly one of omega (rad/s) or freq_hz");
        const Vector f = freq_hz ? *freq_hz : Vector(*omega / (2.0 * M_PI));
        return frequency_response(sys, f);
      },
      py::arg("sys"), py::arg("omega") = py::none(), py::kw_only(), py::arg("freq_hz") = py::none(),
      "Frequency response at omega (rad/s, as python-control) or freq_hz (Hz), by one "
      "Hessenberg reduction and O(n²) solves per frequency.");

  m.def(
      "c2d",
      [](const StateSpace& sys, double dt, const std::string& method) {
        return c2d(sys, dt, method_from(method));
      },
      py::arg("sys"), py::arg("dt"), py::arg("method") = "zoh",
      "Discretizes with zero-order hold ('zoh', exact matrix exponential) or 'tustin'.");
  m.def("series", &series, py::arg("sys1"), py::arg("sys2"),
        "y = sys2 · sys1 u (as python-control's series).");
  m.def("parallel", &parallel, py::arg("sys1"), py::arg("sys2"));
  m.def("append", &append, py::arg("sys1"), py::arg("sys2"));
  m.def("feedback", &feedback, py::arg("sys1"), py::arg("sys2"), py::arg("sign") = -1.0,
        "Closed loop y = sys1 u, u = r + sign · sys2 y.");
  m.def("poles", &poles, py::arg("sys"));
  m.def("is_stable", &is_stable, py::arg("sys"), py::arg("tol") = 0.0);
  m.def("is_controllable", &is_controllable, py::arg("A"), py::arg("B"),
        py::arg("tol") = kStructureTol);
  m.def("is_observable", &is_observable, py::arg("A"), py::arg("C"),
        py::arg("tol") = kStructureTol);
  m.def("is_stabilizable", &is_stabilizable, py::arg("A"), py::arg("B"),
        py::arg("discrete") = false, py::arg("tol") = kStructureTol);
  m.def("is_detectable", &is_detectable, py::arg("A"), py::arg("C"), py::arg("discrete") = false,
        py::arg("tol") = kStructureTol);
  m.def("minimal_realization", &minimal_realization, py::arg("sys"), py::arg("tol") = 1e-10);
  m.def("modal_form", &modal_form, py::arg("sys"));
  m.def("lsim", &lsim, py::arg("sys"), py::arg("u"), py::arg("x0") = Vector(),
        "Simulates a discrete system; u is (samples, inputs); returns (samples, outputs).");
  m.def("confidence_radius_factor", &confidence_radius_factor, py::arg("periods"),
        py::arg("level") = 0.95);
}

}  // namespace poise::python
