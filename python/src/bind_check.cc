// Python bindings of the loop check on a measured FRF (poise/control/frf_check.h, `poise check`).
#include <optional>

#include "bindings.h"
#include "poise/control/frf_check.h"

namespace poise::python {

void bind_frf_check(py::module_& m) {
  py::class_<FrfCheckOptions>(m, "FrfCheckOptions", "Settings of check_loop_on_frf.")
      .def(py::init<>())
      .def_readwrite("indentation", &FrfCheckOptions::indentation)
      .def_readwrite("circle_tolerance", &FrfCheckOptions::circle_tolerance)
      .def_readwrite("segment_points", &FrfCheckOptions::segment_points)
      .def_readwrite("direction_below", &FrfCheckOptions::direction_below)
      .def_readwrite("frf_name", &FrfCheckOptions::frf_name)
      .def_readwrite("controller_name", &FrfCheckOptions::controller_name);
  py::class_<FrfLoopCheck>(m, "FrfLoopCheck",
                           "The verdict and the margins of a loop on a measured FRF.")
      .def_readonly("stable", &FrfLoopCheck::stable)
      .def_readonly("resolved", &FrfLoopCheck::resolved)
      .def_readonly("winding", &FrfLoopCheck::winding)
      .def_readonly("controller_unstable_poles", &FrfLoopCheck::controller_unstable_poles)
      .def_readonly("plant_unstable_poles", &FrfLoopCheck::plant_unstable_poles)
      .def_readonly("circle_poles", &FrfLoopCheck::circle_poles)
      .def_readonly("closed_loop_unstable", &FrfLoopCheck::closed_loop_unstable)
      .def_readonly("largest_step_rad", &FrfLoopCheck::largest_step_rad)
      .def_readonly("largest_step_hz", &FrfLoopCheck::largest_step_hz)
      .def_readonly("outside_band", &FrfLoopCheck::outside_band)
      .def_readonly("band_low_hz", &FrfLoopCheck::band_low_hz)
      .def_readonly("band_high_hz", &FrfLoopCheck::band_high_hz)
      .def_readonly("margins", &FrfLoopCheck::margins)
      .def_readonly("has_bounds", &FrfLoopCheck::has_bounds)
      .def_readonly("worst_input", &FrfLoopCheck::worst_input)
      .def_readonly("worst_input_hz", &FrfLoopCheck::worst_input_hz)
      .def_readonly("worst_output", &FrfLoopCheck::worst_output)
      .def_readonly("worst_output_hz", &FrfLoopCheck::worst_output_hz)
      .def_readonly("direction_reported", &FrfLoopCheck::direction_reported)
      .def_readonly("notes", &FrfLoopCheck::notes)
      .def_readonly("message", &FrfLoopCheck::message);
  m.def(
      "check_loop_on_frf",
      [](const FrfEstimate& frf, const StateSpace& controller, std::optional<StateSpace> model,
         const FrfCheckOptions& options) {
        std::optional<StandardPlant> plant;
        if (model) plant.emplace(*model);
        return check_loop_on_frf(frf, controller, plant ? &*plant : nullptr, options);
      },
      py::arg("frf"), py::arg("controller"), py::arg("model") = py::none(),
      py::arg("options") = FrfCheckOptions{},
      "The loop of a discrete controller (inputs y, outputs u) closed on a measured FRF (model: "
      "the fitted continuous system with groups u, d, y, z, for outside the band): the "
      "Nyquist verdict on the FRF's lines with the open-loop poles from the controller and the "
      "model, the modulus margins at the plant input and output, and their worst case over the "
      "FRF's 95 % bounds (poise check).");
}

}  // namespace poise::python
