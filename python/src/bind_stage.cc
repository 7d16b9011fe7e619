// Python bindings of the stage layer: StageConfig (attribute access, TOML), Stage, and the
// closed-loop simulation. Results of the standard plant, the margins and the simulation are
// dicts of numpy arrays (the core StateSpace where a system is returned).
#include "bindings.h"
#include "poise/core/error.h"
#include "poise/io/stage_config.h"
#include "poise/stage/simulate.h"
#include "poise/stage/stage.h"

namespace poise::python {
void bind_stage(py::module_& m) {
  py::class_<PlatePoint>(m, "PlatePoint", "A point on the plate (m), origin at the centre.")
      .def(py::init<>())
      .def(py::init([](double x, double y) {
             return PlatePoint{x, y};
           }),
           py::arg("x_m"), py::arg("y_m"))
      .def(py::init([](py::tuple t) {
        if (t.size() != 2) throw InvalidArgument("PlatePoint: expected (x_m, y_m)");
        return PlatePoint{t[0].cast<double>(), t[1].cast<double>()};
      }))
      .def_readwrite("x_m", &PlatePoint::x_m)
      .def_readwrite("y_m", &PlatePoint::y_m)
      .def("__eq__", [](const PlatePoint& a, const PlatePoint& b) { return a == b; })
      .def("__iter__", [](const PlatePoint& p) { return py::iter(py::make_tuple(p.x_m, p.y_m)); })
      .def("__repr__", [](const PlatePoint& p) {
        return "PlatePoint(" + std::to_string(p.x_m) + ", " + std::to_string(p.y_m) + ")";
      });
  py::implicitly_convertible<py::tuple, PlatePoint>();

  py::class_<StageConfig> sc(m, "StageConfig",
                             "The stage configuration; attributes as in the TOML keys "
                             "(see docs/stage.md). Defaults: the prototype stage.");
  sc.def(py::init<>())
      .def_readwrite("length_x_m", &StageConfig::length_x_m)
      .def_readwrite("length_y_m", &StageConfig::length_y_m)
      .def_readwrite("thickness_m", &StageConfig::thickness_m)
      .def_readwrite("youngs_modulus_pa", &StageConfig::youngs_modulus_pa)
      .def_readwrite("poisson_ratio", &StageConfig::poisson_ratio)
      .def_readwrite("density_kg_m3", &StageConfig::density_kg_m3)
      .def_readwrite("rotary_inertia", &StageConfig::rotary_inertia)
      .def_readwrite("elements_x", &StageConfig::elements_x)
      .def_readwrite("elements_y", &StageConfig::elements_y)
      .def_readwrite("num_flexible_modes", &StageConfig::num_flexible_modes)
      .def_readwrite("damping_ratio", &StageConfig::damping_ratio)
      .def_readwrite("damping_per_mode", &StageConfig::damping_per_mode)
      .def_readwrite("actuators", &StageConfig::actuators)
      .def_readwrite("sensors", &StageConfig::sensors)
      .def_readwrite("poi", &StageConfig::poi)
      .def_readwrite("disturbance", &StageConfig::disturbance)
      .def_readwrite("fs_hz", &StageConfig::fs_hz)
      .def_readwrite("bandwidth_hz", &StageConfig::bandwidth_hz)
      .def_readwrite("computational_delay", &StageConfig::computational_delay)
      .def_readwrite("integrator_ratio", &StageConfig::integrator_ratio)
      .def_readwrite("lead_ratio", &StageConfig::lead_ratio)
      .def_readwrite("lowpass_ratio", &StageConfig::lowpass_ratio)
      .def_readwrite("auto_notch", &StageConfig::auto_notch)
      .def_readwrite("notch_threshold", &StageConfig::notch_threshold)
      .def("validate", &StageConfig::validate,
           "Raises ValueError naming the key when the configuration is invalid.")
      .def("to_toml", [](const StageConfig& c) { return stage_config_to_toml(c); })
      .def_static("from_toml", &stage_config_from_toml, py::arg("text"),
                  py::arg("source_name") = "stage.toml")
      .def_static("from_file", &stage_config_from_file, py::arg("path"))
      .def("__eq__", [](const StageConfig& a, const StageConfig& b) { return a == b; })
      .def("__copy__", [](const StageConfig& c) { return c; })
      .def("__deepcopy__", [](const StageConfig& c, py::dict) { return c; });
  m.def("default_stage_config", &default_stage_config, "The default prototype stage.");

  py::class_<Stage>(m, "Stage",
                    "The virtual prototype stage: FE plate model, modes, standard plant, "
                    "rigid-body controller.")
      .def(py::init<const StageConfig&>(), py::arg("config") = default_stage_config())
      .def_property_readonly("config", &Stage::config)
      .def_property_readonly("nu", &Stage::nu)
      .def_property_readonly("ny", &Stage::ny)
      .def("modes_hz", &Stage::modes_hz, "Flexible natural frequencies (Hz), ascending.")
      .def_property_readonly("num_rigid_modes", &Stage::num_rigid_modes)
      .def_property_readonly("num_flexible_modes", &Stage::num_flexible_modes)
      .def_property_readonly("mass_kg", &Stage::mass_kg)
      .def_property_readonly("inertia_x_kg_m2", &Stage::inertia_x_kg_m2)
      .def_property_readonly("inertia_y_kg_m2", &Stage::inertia_y_kg_m2)
      .def_property_readonly("omega_rad_s", &Stage::omega_rad_s)
      .def_property_readonly("damping", &Stage::damping)
      .def_property_readonly("notch_hz", &Stage::notch_hz)
      .def("mode_shape_at", &Stage::mode_shape_at, py::arg("mode"), py::arg("point"))
      .def("mode_shapes_at", py::overload_cast<PlatePoint>(&Stage::mode_shapes_at, py::const_),
           py::arg("point"))
      .def(
          "standard_plant",
          [](const Stage& s, std::optional<Index> nf) {
            return plant_as_dict(s.standard_plant(nf));
          },
          py::arg("num_flexible") = py::none(),
          "dict: system (StateSpace with groups u, d, y, z), A, B, C, D, nu, nd, ny, nz.")
      .def(
          "standard_plant_at",
          [](const Stage& s, PlatePoint d, PlatePoint z, std::optional<Index> nf) {
            return plant_as_dict(s.standard_plant_at(d, z, nf));
          },
          py::arg("disturbance"), py::arg("poi"), py::arg("num_flexible") = py::none())
      .def("rigid_body_T", &Stage::rigid_body_T)
      .def("sensor_to_dof", &Stage::sensor_to_dof)
      .def("dof_to_actuator", &Stage::dof_to_actuator)
      .def("rigid_mass_matrix", &Stage::rigid_mass_matrix)
      .def("controller", &Stage::controller, "Discrete controller e = r − y → u (StateSpace).")
      .def("dof_controller", &Stage::dof_controller, py::arg("dof"))
      .def("margins", [](const Stage& s) {
        const LoopMargins mg = s.margins();
        py::dict d;
        d["gain_margin_db"] = mg.gain_margin_db;
        d["phase_margin_deg"] = mg.phase_margin_deg;
        d["crossover_hz"] = mg.crossover_hz;
        d["closed_loop_stable"] = mg.closed_loop_stable;
        d["spectral_radius"] = mg.spectral_radius;
        return d;
      });

  m.def(
      "simulate_closed_loop",
      [](const Stage& stage, Index num_samples, std::uint64_t seed, double sensor_noise_m,
         double actuator_noise_n, double z_sensor_noise_m, double constant_n,
         const std::vector<std::tuple<double, double, double>>& sines, double random_walk_intensity,
         std::optional<Vector> excitation, Index excited_input, Index period) {
        SimulationScenario sc;
        sc.num_samples = num_samples;
        sc.seed = seed;
        sc.sensor_noise_m = sensor_noise_m;
        sc.actuator_noise_n = actuator_noise_n;
        sc.z_sensor_noise_m = z_sensor_noise_m;
        sc.disturbance.constant_n = constant_n;
        for (const auto& [a, f, p] : sines) sc.disturbance.sines.push_back({a, f, p});
        sc.disturbance.random_walk_intensity = random_walk_intensity;
        if (excitation) sc.excitation = Matrix(*excitation);
        sc.excited_input = excited_input;
        sc.period = period;
        TimeRecord rec;
        {
          py::gil_scoped_release release;
          rec = simulate_closed_loop(stage, sc);
        }
        py::dict d;
        const Index N = rec.num_samples();
        // The record's matrices are moved into the arrays (no copies).
        d["t"] =
            py::cast(Vector(Vector::LinSpaced(N, 0.0, static_cast<double>(N - 1)) / rec.fs_hz));
        d["r"] = py::cast(std::move(rec.r));
        d["u"] = py::cast(std::move(rec.u));
        d["y"] = py::cast(std::move(rec.y));
        d["z"] = py::cast(std::move(rec.z));
        d["d"] = py::cast(std::move(rec.d));
        d["fs_hz"] = rec.fs_hz;
        d["period"] = rec.period;
        d["excited"] = rec.excited ? py::object(py::int_(*rec.excited)) : py::object(py::none());
        return d;
      },
      py::arg("stage"), py::arg("num_samples"), py::arg("seed") = 1,
      py::arg("sensor_noise_m") = 1e-9, py::arg("actuator_noise_n") = 0.0,
      py::arg("z_sensor_noise_m") = 0.0, py::arg("constant_n") = 0.0,
      py::arg("sines") = std::vector<std::tuple<double, double, double>>{},
      py::arg("random_walk_intensity") = 0.0, py::arg("excitation") = py::none(),
      py::arg("excited_input") = -1, py::arg("period") = 0,
      "Closed-loop simulation; sines are (amplitude_n, freq_hz, phase_rad). Returns a dict of "
      "numpy arrays t (N), r (N×1), u (N×nu), y (N×ny), z (N×1), d (N×1), and fs_hz, period, "
      "excited.");
}

}  // namespace poise::python
