// Python bindings of the observer layer: disturbance models, tuning, design, runtime, and the
// demo pipeline (as JSON-compatible dictionaries).
#include "bindings.h"
#include "poise/io/demo.h"
#include "poise/io/export_c.h"
#include "poise/io/observer_file.h"
#include "poise/observer/als.h"
#include "poise/observer/observer.h"

namespace poise::python {

void bind_observer(py::module_& m) {
  py::class_<DisturbanceModel>(m, "DisturbanceModel",
                               "Shaping filter d = H d* of the disturbance (eq. (9)).")
      .def_static("integrator", &DisturbanceModel::integrator, py::arg("nd") = 1)
      .def_static("double_integrator", &DisturbanceModel::double_integrator, py::arg("nd") = 1)
      .def_static("resonator", &DisturbanceModel::resonator, py::arg("nd"), py::arg("freq_hz"),
                  py::arg("damping") = 0.01)
      .def_static("low_pass", &DisturbanceModel::low_pass, py::arg("nd"), py::arg("freq_hz"))
      .def_static("custom", &DisturbanceModel::custom, py::arg("Aa"), py::arg("Ba"), py::arg("Ca"),
                  py::arg("Da"))
      .def_readonly("kind", &DisturbanceModel::kind)
      .def_readonly("Aa", &DisturbanceModel::Aa)
      .def_readonly("Ba", &DisturbanceModel::Ba)
      .def_readonly("Ca", &DisturbanceModel::Ca)
      .def_readonly("Da", &DisturbanceModel::Da);

  py::class_<ObserverTuning>(m, "ObserverTuning", "Noise intensities of the Kalman design (SI).")
      .def(py::init([](double r, double q, double q_s) {
             ObserverTuning t;
             t.r = r;
             t.q = q;
             t.q_s = q_s;
             return t;
           }),
           py::arg("r") = 1e-22, py::arg("q") = 1.0, py::arg("q_s") = 1e-8)
      .def_readwrite("r", &ObserverTuning::r)
      .def_readwrite("q", &ObserverTuning::q)
      .def_readwrite("q_s", &ObserverTuning::q_s)
      .def_readwrite("R", &ObserverTuning::R)
      .def_readwrite("Q", &ObserverTuning::Q);

  py::enum_<ObserverStatus>(m, "ObserverStatus")
      .value("success", ObserverStatus::kSuccess)
      .value("not_detectable", ObserverStatus::kNotDetectable)
      .value("not_stabilizable", ObserverStatus::kNotStabilizable)
      .value("riccati_failure", ObserverStatus::kRiccatiFailure);

  py::class_<ObserverDesign>(m, "ObserverDesign",
                             "An observer design: continuous gain L and discrete gain M.")
      .def_readonly("status", &ObserverDesign::status)
      .def_readonly("message", &ObserverDesign::message)
      .def_readonly("L", &ObserverDesign::L)
      .def_readonly("X", &ObserverDesign::X)
      .def_readonly("poles", &ObserverDesign::poles)
      .def_readonly("ts", &ObserverDesign::ts)
      .def_readonly("Ad", &ObserverDesign::Ad)
      .def_readonly("Bd", &ObserverDesign::Bud)
      .def_readonly("M", &ObserverDesign::M)
      .def_readonly("P", &ObserverDesign::P)
      .def_readonly("discrete_poles", &ObserverDesign::discrete_poles)
      .def_property_readonly("nstates", &ObserverDesign::num_states)
      .def("ok", &ObserverDesign::ok)
      .def("continuous_system", &continuous_observer_system)
      .def("discrete_system", &discrete_observer_system);

  // Registered after the generic ComputationError translator, so it is tried first.
  py::register_exception<ObserverDesignError>(m, "ObserverDesignError",
                                              m.attr("ComputationError").ptr());
  m.def(
      "design_observer",
      [](const StateSpace& plant, const DisturbanceModel& model, const ObserverTuning& tuning,
         double ts, bool check) {
        ObserverDesign d = design_observer(StandardPlant(plant), model, tuning, ts);
        if (check && !d.ok()) throw ObserverDesignError("observer design failed: " + d.message);
        return d;
      },
      py::arg("plant"), py::arg("model"), py::arg("tuning"), py::arg("ts"), py::arg("check") = true,
      "Designs the augmented disturbance observer for a standard plant (a StateSpace whose "
      "channels carry the groups u, d, y, z). Raises ObserverDesignError on a failed status "
      "unless check=False.");

  py::class_<ObserverRuntime>(m, "ObserverRuntime", "The real-time current estimator.")
      .def(py::init([](const ObserverDesign& d, const std::string& realization) {
             ObserverRealization r = ObserverRealization::kAuto;
             if (realization == "modal") {
               r = ObserverRealization::kModal;
             } else if (realization == "dense") {
               r = ObserverRealization::kDense;
             } else if (realization != "auto") {
               throw InvalidArgument("realization: expected 'auto', 'modal' or 'dense', got '" +
                                     realization + "'");
             }
             return ObserverRuntime(d, r);
           }),
           py::arg("design"), py::arg("realization") = "auto",
           "realization: 'auto' (modal when well conditioned, else dense), 'modal' or 'dense'.")
      .def_property_readonly("realization",
                             [](const ObserverRuntime& rt) {
                               return rt.realization() == ObserverRealization::kModal ? "modal"
                                                                                      : "dense";
                             })
      .def_property_readonly("modal_condition_number", &ObserverRuntime::modal_condition_number)
      .def_property_readonly("state", [](const ObserverRuntime& rt) { return Vector(rt.state()); })
      .def("reset", &ObserverRuntime::reset, py::arg("x0") = Vector())
      .def(
          "step",
          [](ObserverRuntime& rt, const Vector& u_prev, const Vector& y) {
            rt.step(u_prev, y);
            return py::make_tuple(Vector(rt.z_hat()), Vector(rt.d_hat()));
          },
          py::arg("u_prev"), py::arg("y"),
          "One sample with the held input u(k−1) and the sensors y(k); returns (z_hat, d_hat).")
      .def("run", &ObserverRuntime::run, py::arg("u"), py::arg("y"),
           "Runs over a record (samples × channels); returns [z_hat d_hat] per sample.");

  m.def(
      "save_observer",
      [](const std::string& path, const ObserverDesign& d, const StateSpace& plant) {
        save_observer(path, d, observer_channels(StandardPlant(plant)));
      },
      py::arg("path"), py::arg("design"), py::arg("plant"),
      "Writes a discrete design (.json, .mat with A, B, C, D, Ts for MATLAB, or a .h C header) "
      "with the channel names of the plant it was designed on.");
  m.def(
      "load_observer",
      [](const std::string& path) {
        const LoadedObserver o = load_observer(path);
        py::dict names;
        const auto list = [](const std::vector<Channel>& c) {
          py::list l;
          for (const auto& x : c) l.append(x.name);
          return l;
        };
        names["u"] = list(o.channels.u);
        names["y"] = list(o.channels.y);
        names["z"] = list(o.channels.z);
        names["d"] = list(o.channels.d);
        return py::make_tuple(o.design, names);
      },
      py::arg("path"), "Reads an observer file (.json or .mat); returns (design, channel names).");
  m.def("observer_c_header", &observer_c_header, py::arg("design"),
        py::arg("prefix") = "poise_observer",
        "The discrete observer as a dependency-free C header (text).");
  m.def(
      "run_demo",
      [](bool quick) {
        DemoOptions o;
        if (quick) o.make_quick();
        const DemoOutput out = demo_documents(run_demo(o));
        return py::make_tuple(json_to_python(out.summary), json_to_python(out.data));
      },
      py::arg("quick") = false,
      "Runs the demo on the built-in stage; returns (summary, data) dictionaries.");

  // Noise from the innovations (poise/observer/als.h).
  py::class_<AlsOptions>(m, "AlsOptions", "Lags of ALS and of the whiteness test, its level.")
      .def(py::init<>())
      .def_readwrite("lags", &AlsOptions::lags)
      .def_readwrite("whiteness_lags", &AlsOptions::whiteness_lags)
      .def_readwrite("level", &AlsOptions::level);
  py::class_<AlsEstimate>(m, "AlsEstimate", "What autocovariance least squares found.")
      .def_readonly("identifiable", &AlsEstimate::identifiable)
      .def_readonly("message", &AlsEstimate::message)
      .def_readonly("q", &AlsEstimate::q)
      .def_readonly("q_scale", &AlsEstimate::q_scale)
      .def_readonly("q_scale_std_error", &AlsEstimate::q_scale_std_error)
      .def_readonly("q_resolved", &AlsEstimate::q_resolved)
      .def_readonly("Q", &AlsEstimate::Q)
      .def_readonly("q_s", &AlsEstimate::q_s)
      .def_readonly("group_q", &AlsEstimate::group_q)
      .def_readonly("group_q_resolved", &AlsEstimate::group_q_resolved)
      .def_readonly("sensor_variance", &AlsEstimate::sensor_variance)
      .def_readonly("sigma_m", &AlsEstimate::sigma_m)
      .def_readonly("R", &AlsEstimate::R)
      .def_readonly("lags", &AlsEstimate::lags)
      .def_readonly("samples", &AlsEstimate::samples)
      .def_readonly("condition", &AlsEstimate::condition)
      .def_readonly("relative_residual", &AlsEstimate::relative_residual);
  py::class_<WhitenessTest>(m, "WhitenessTest", "The multivariate portmanteau test.")
      .def_readonly("statistic", &WhitenessTest::statistic)
      .def_readonly("dof", &WhitenessTest::dof)
      .def_readonly("p", &WhitenessTest::p)
      .def_readonly("lags", &WhitenessTest::lags)
      .def_readonly("samples", &WhitenessTest::samples)
      .def_readonly("white", &WhitenessTest::white)
      .def_readonly("max_autocorrelation", &WhitenessTest::max_autocorrelation)
      .def_readonly("band", &WhitenessTest::band);
  m.def(
      "observer_innovations",
      [](const ObserverDesign& d, const Matrix& u, const Matrix& y) {
        return observer_innovations(d, u, y);
      },
      py::arg("design"), py::arg("u"), py::arg("y"),
      "The innovations e(k) = y(k) − C̃y x̂⁻(k) − D̃yu u(k−1) (N×ny).");
  m.def("estimate_noise_als", &estimate_noise_als, py::arg("design"), py::arg("innovations"),
        py::arg("options") = AlsOptions{}, py::arg("groups") = std::vector<Index>{},
        "ALS on the innovations (a list of N_i×ny arrays, one per record) of design's observer; "
        "groups: a disturbance intensity per group of records.");
  m.def("als_tuning", &als_tuning, py::arg("design"), py::arg("estimate"),
        "The design's tuning with the estimated noise (for observer()).");
  m.def("whiteness_test", &whiteness_test, py::arg("innovations"),
        py::arg("options") = AlsOptions{}, "The portmanteau whiteness test of the innovations.");
  m.def("predicted_error_std", &predicted_error_std, py::arg("design"), py::arg("estimate"),
        "The predicted std of each e_ẑ under the estimated noise (m).");
}

}  // namespace poise::python
