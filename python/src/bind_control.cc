// Inferential control (docs/method.md §8): the controller built from an observer and the
// stage's loop, its stability on the true plant, the scenario runs and the demo's study, with
// the study's summary as the same dictionary as summary.json's inferential_control.
#include "bindings.h"
#include "poise/control/inferential.h"
#include "poise/control/inferential_design.h"
#include "poise/io/controller_file.h"
#include "poise/io/inferential_output.h"
#include "poise/pipeline/inferential_study.h"

namespace poise::python {

void bind_control(py::module_& m) {
  py::class_<DofFeedback>(
      m, "DofFeedback",
      "The decoupled rigid-body feedback the inferential controller is built from.")
      .def(py::init<>())
      .def_static("from_stage", &DofFeedback::from_stage, py::arg("stage"))
      .def_readwrite("S", &DofFeedback::S)
      .def_readwrite("A", &DofFeedback::A)
      .def_readwrite("controllers", &DofFeedback::controllers)
      .def_readwrite("poi_row", &DofFeedback::poi_row)
      .def_readwrite("disturbance_row", &DofFeedback::disturbance_row)
      .def_readwrite("computational_delay", &DofFeedback::computational_delay)
      .def_readwrite("ts", &DofFeedback::ts)
      .def("validate", &DofFeedback::validate);

  py::class_<InferentialOptions>(m, "InferentialOptions", "Variants of the inferential loop.")
      .def(py::init([](double blend_hz, bool compensate, double compensation_hz,
                       const Vector& acceleration_feedforward, double compensation_gain) {
             InferentialOptions o;
             o.blend_hz = blend_hz;
             o.compensate_disturbance = compensate;
             o.compensation_hz = compensation_hz;
             o.acceleration_feedforward = acceleration_feedforward;
             o.compensation_gain = compensation_gain;
             o.validate();
             return o;
           }),
           py::arg("blend_hz") = 0.0, py::arg("compensate_disturbance") = false,
           py::arg("compensation_hz") = 0.0, py::arg("acceleration_feedforward") = Vector(),
           py::arg("compensation_gain") = 1.0)
      .def_readwrite("compensation_gain", &InferentialOptions::compensation_gain)
      .def_readwrite("blend_hz", &InferentialOptions::blend_hz)
      .def_readwrite("compensate_disturbance", &InferentialOptions::compensate_disturbance)
      .def_readwrite("compensation_hz", &InferentialOptions::compensation_hz)
      .def_readwrite("acceleration_feedforward", &InferentialOptions::acceleration_feedforward);

  py::class_<LoopStability>(m, "LoopStability",
                            "Poles and modulus margin of a loop on the true plant.")
      .def_readonly("stable", &LoopStability::stable)
      .def_readonly("max_abs_pole", &LoopStability::max_abs_pole)
      .def_readonly("max_abs_pole_hz", &LoopStability::max_abs_pole_hz)
      .def_readonly("modulus_margin", &LoopStability::modulus_margin)
      .def_readonly("modulus_margin_hz", &LoopStability::modulus_margin_hz)
      .def_readonly("modulus_margin_output", &LoopStability::modulus_margin_output)
      .def_readonly("modulus_margin_output_hz", &LoopStability::modulus_margin_output_hz)
      .def_readonly("output_direction", &LoopStability::output_direction)
      .def_readonly("unstable_poles", &LoopStability::unstable_poles)
      .def_readonly("freq_hz", &LoopStability::freq_hz)
      .def_readonly("sensitivity_max", &LoopStability::sensitivity_max)
      .def_readonly("sensitivity_output_max", &LoopStability::sensitivity_output_max)
      .def_readonly("message", &LoopStability::message);

  py::class_<InferentialRun>(m, "InferentialRun", "The true POI error of one loop in one scenario.")
      .def_readonly("z_error", &InferentialRun::z_error)
      .def_readonly("z_hat_error", &InferentialRun::z_hat_error)
      .def_readonly("setpoint", &InferentialRun::setpoint)
      .def_readonly("rms_z", &InferentialRun::rms_z)
      .def_readonly("max_abs_ma", &InferentialRun::max_abs_ma)
      .def_readonly("rms_z_hat", &InferentialRun::rms_z_hat);

  m.def("rigid_body_mass_inverse", &rigid_body_mass_inverse, py::arg("model"),
        "M_inv = lim s² P(s) of a continuous model: its rigid-body part.");
  m.def("controlled_mass_matrix", &controlled_mass_matrix, py::arg("feedback"), py::arg("m_inv"),
        "M = (S M_inv A)⁻¹, the mass matrix of the controlled coordinates (3×3).");
  m.def("acceleration_feedforward_gain",
        py::overload_cast<const DofFeedback&, const Matrix&>(&acceleration_feedforward_gain),
        py::arg("feedback"), py::arg("m_inv"),
        "k_a = A M e₀: the actuator forces per m/s² of the POI setpoint.");
  m.def(
      "acceleration_feedforward_gain",
      py::overload_cast<const DofFeedback&, const ObserverDesign&>(&acceleration_feedforward_gain),
      py::arg("feedback"), py::arg("design"),
      "k_a from the rigid body of the model an observer was designed on.");
  m.def("feedforward_time_shift_s", &feedforward_time_shift_s, py::arg("feedback"),
        "(½ + delay) Ts: how far ahead the a_ref input is read.");
  m.def("third_order_move_acceleration", &third_order_move_acceleration, py::arg("height_m"),
        py::arg("start_s"), py::arg("duration_s"), py::arg("t_s"));

  m.def("inferential_controller", &inferential_controller, py::arg("feedback"),
        py::arg("observer") = nullptr, py::arg("options") = InferentialOptions{},
        "The controller as one discrete system: inputs [y; r_z], outputs [u; z_hat]; no observer: "
        "the conventional loop.");
  m.def("inferential_controller_u", &inferential_controller_u, py::arg("feedback"),
        py::arg("observer") = nullptr, py::arg("options") = InferentialOptions{},
        "The same without the z_hat output: the system to run on hardware.");
  m.def("close_inferential_loop", &close_inferential_loop, py::arg("plant_d"),
        py::arg("controller"),
        "The closed loop: inputs [d; r_z; a_ref (with feedforward); n], outputs [z; z_hat; u; y].");
  m.def("margin_grid", &margin_grid, py::arg("ts"), py::arg("modes_hz"), py::arg("damping"),
        py::arg("points") = 1500);
  m.def("loop_stability", &loop_stability, py::arg("plant_d"), py::arg("controller"),
        py::arg("freq_hz"));
  m.def("third_order_move", &third_order_move, py::arg("height_m"), py::arg("start_s"),
        py::arg("duration_s"), py::arg("t_s"));
  m.def(
      "run_inferential",
      [](const StateSpace& loop, const std::string& name, double constant_n,
         const std::vector<std::tuple<double, double, double>>& sines, double move_height_m,
         double move_start_s, double move_duration_s, Index num_samples, double sensor_noise_m,
         std::uint64_t seed, Index transient, Index window, double feedforward_shift_s) {
        InferentialScenario s;
        s.name = name;
        s.disturbance.constant_n = constant_n;
        for (const auto& [a, f, p] : sines) s.disturbance.sines.push_back({a, f, p});
        s.move_height_m = move_height_m;
        s.move_start_s = move_start_s;
        s.move_duration_s = move_duration_s;
        return run_inferential(loop, s, num_samples, sensor_noise_m, seed, transient, window,
                               feedforward_shift_s);
      },
      py::arg("loop"), py::arg("name") = "run", py::arg("constant_n") = 0.0,
      py::arg("sines") = std::vector<std::tuple<double, double, double>>{},
      py::arg("move_height_m") = 0.0, py::arg("move_start_s") = 0.0,
      py::arg("move_duration_s") = 0.0, py::arg("num_samples") = 10000,
      py::arg("sensor_noise_m") = 1e-9, py::arg("seed") = 1, py::arg("transient") = 0,
      py::arg("window") = 100, py::arg("feedforward_shift_s") = 0.0,
      "Simulates a closed loop from close_inferential_loop: a hood force (constant_n and sines "
      "of (amplitude N, frequency Hz, phase rad)) and a third-order setpoint move.");

  py::class_<DofControllerShape>(m, "DofControllerShape",
                                 "One rigid-body loop's controller: PI, lead, low-pass, notch.")
      .def(py::init<>())
      .def_readwrite("bandwidth_hz", &DofControllerShape::bandwidth_hz)
      .def_readwrite("integrator_ratio", &DofControllerShape::integrator_ratio)
      .def_readwrite("lead_ratio", &DofControllerShape::lead_ratio)
      .def_readwrite("lowpass_ratio", &DofControllerShape::lowpass_ratio)
      .def_readwrite("notch_hz", &DofControllerShape::notch_hz);
  m.def("discrete_dof_controller", &discrete_dof_controller, py::arg("shape"),
        py::arg("modal_mass"), py::arg("fs_hz"),
        "The discrete SISO controller of a shape for a rigid body of that mass.");

  py::class_<InferentialDesignSpec>(m, "InferentialDesignSpec",
                                    "What the designed loop must meet on the observer's model.")
      .def(py::init<>())
      .def_readwrite("target_hz", &InferentialDesignSpec::target_hz)
      .def_readwrite("target_ratio", &InferentialDesignSpec::target_ratio)
      .def_readwrite("above_hz", &InferentialDesignSpec::above_hz)
      .def_readwrite("low_hz", &InferentialDesignSpec::low_hz)
      .def_readwrite("modulus_margin", &InferentialDesignSpec::modulus_margin)
      .def_readwrite("margin_points", &InferentialDesignSpec::margin_points)
      .def_readwrite("max_evaluations", &InferentialDesignSpec::max_evaluations)
      .def_readwrite("compensation_hz", &InferentialDesignSpec::compensation_hz)
      .def_readwrite("compensation_margin", &InferentialDesignSpec::compensation_margin)
      .def_property(
          "force",
          [](const InferentialDesignSpec& s) {
            return s.force == DesignForce::kRigidBody ? "rigid_body" : "model_disturbance";
          },
          [](InferentialDesignSpec& s, const std::string& v) {
            if (v == "rigid_body")
              s.force = DesignForce::kRigidBody;
            else if (v == "model_disturbance")
              s.force = DesignForce::kModelDisturbance;
            else
              throw InvalidArgument(
                  "design.force: expected \"rigid_body\" or "
                  "\"model_disturbance\", got \"" +
                  v + "\"");
          },
          "The hood force of ρ: \"rigid_body\" (A g_dᵀ at the actuators) or "
          "\"model_disturbance\" (the model's d input).")
      .def("validate", &InferentialDesignSpec::validate);

  py::class_<DesignFigures>(m, "DesignFigures", "A loop's figures on the observer's model.")
      .def_readonly("target_ratio", &DesignFigures::target_ratio)
      .def_readonly("above_ratio", &DesignFigures::above_ratio)
      .def_readonly("low_ratio", &DesignFigures::low_ratio)
      .def_readonly("stability", &DesignFigures::stability);

  py::class_<InferentialDesign>(m, "InferentialDesign", "The designed rigid-body controllers.")
      .def_property_readonly(
          "status", [](const InferentialDesign& d) { return design_status_name(d.status); })
      .def_readonly("message", &InferentialDesign::message)
      .def_readonly("shapes", &InferentialDesign::shapes)
      .def_readonly("feedback", &InferentialDesign::feedback)
      .def_readonly("model", &InferentialDesign::model)
      .def_readonly("baseline", &InferentialDesign::baseline)
      .def_readonly("evaluations", &InferentialDesign::evaluations)
      .def("ok", &InferentialDesign::ok);

  m.def(
      "design_inferential_loop",
      [](const Stage& stage, const ObserverDesign& observer, const InferentialOptions& loop,
         const InferentialDesignSpec& spec) {
        const std::array<DofControllerShape, 3> base = {stage.dof_controller_shape(0),
                                                        stage.dof_controller_shape(1),
                                                        stage.dof_controller_shape(2)};
        py::gil_scoped_release release;
        return design_inferential_loop(DofFeedback::from_stage(stage), base, observer, loop, spec);
      },
      py::arg("stage"), py::arg("observer"), py::arg("loop") = InferentialOptions{},
      py::arg("spec") = InferentialDesignSpec{},
      "Designs the stage's three rigid-body controllers for the loop on the observer's ẑ, on its "
      "model, to spec (docs/method.md §8).");

  py::class_<InferentialStudyOptions>(m, "InferentialStudyOptions", "Settings of the study.")
      .def(py::init<>())
      .def_readwrite("disturbance_n", &InferentialStudyOptions::disturbance_n)
      .def_readwrite("run_s", &InferentialStudyOptions::run_s)
      .def_readwrite("transient_s", &InferentialStudyOptions::transient_s)
      .def_readwrite("window_s", &InferentialStudyOptions::window_s)
      .def_readwrite("sensor_noise_m", &InferentialStudyOptions::sensor_noise_m)
      .def_readwrite("seed", &InferentialStudyOptions::seed)
      .def_readwrite("move_height_m", &InferentialStudyOptions::move_height_m)
      .def_readwrite("move_duration_s", &InferentialStudyOptions::move_duration_s)
      .def_readwrite("margin_points", &InferentialStudyOptions::margin_points)
      .def_readwrite("loop", &InferentialStudyOptions::loop)
      .def_readwrite("with_compensation", &InferentialStudyOptions::with_compensation)
      .def_readwrite("with_feedforward", &InferentialStudyOptions::with_feedforward)
      .def_readwrite("compensated", &InferentialStudyOptions::compensated)
      .def_readwrite("with_design", &InferentialStudyOptions::with_design)
      .def_readwrite("design", &InferentialStudyOptions::design);

  py::class_<InferentialLoopResult>(m, "InferentialLoopResult")
      .def_readonly("name", &InferentialLoopResult::name)
      .def_readonly("controller", &InferentialLoopResult::controller)
      .def_readonly("stability", &InferentialLoopResult::stability)
      .def_readonly("runs", &InferentialLoopResult::runs);

  py::class_<InferentialStudy>(m, "InferentialStudy",
                               "The conventional and the inferential loops, checked and compared.")
      .def_readonly("scenarios", &InferentialStudy::scenarios)
      .def_readonly("loops", &InferentialStudy::loops)
      .def("loop", &InferentialStudy::loop, py::arg("name"),
           py::return_value_policy::reference_internal)
      .def(
          "summary",
          [](const InferentialStudy& s) {
            return json_to_python(inferential_documents(s).summary);
          },
          "The dictionary of summary.json's inferential_control.");

  m.def(
      "study_inferential_control",
      [](const Stage& stage, const std::vector<std::pair<std::string, const ObserverDesign*>>& obs,
         const InferentialStudyOptions& o) {
        std::vector<const ObserverDesign*> designs;
        std::vector<std::string> names;
        for (const auto& [n, d] : obs) names.push_back(n), designs.push_back(d);
        return study_inferential_control(stage, designs, names, o);
      },
      py::arg("stage"), py::arg("observers"), py::arg("options") = InferentialStudyOptions{},
      "The study of the demo: observers as [(name, design), ...].");

  m.def(
      "save_controller",
      [](const std::string& path, const StateSpace& k) {
        save_controller(path, k, ControllerInfo{});
      },
      py::arg("path"), py::arg("controller"), "Writes a discrete controller (.json, .mat or .h).");
  m.def(
      "load_controller", [](const std::string& path) { return load_controller(path); },
      py::arg("path"));
}

}  // namespace poise::python
