// Shared declarations of the binding files; one bind_<layer> function per layer.
#pragma once

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

namespace poise {
class StandardPlant;
}

namespace poise::python {

namespace py = pybind11;

/// A standard plant as a dict: the labelled `system` (StateSpace), its A, B, C, D and the group
/// sizes nu, nd, ny, nz (defined in bind_core.cc).
py::dict plant_as_dict(const StandardPlant& plant);

void bind_errors(py::module_& m);
void bind_core(py::module_& m);
void bind_linalg(py::module_& m);
void bind_stage(py::module_& m);
void bind_ident(py::module_& m);
void bind_observer(py::module_& m);

}  // namespace poise::python
