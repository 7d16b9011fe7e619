// Shared declarations of the binding files; one bind_<layer> function per layer.
#pragma once

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <nlohmann/json.hpp>

namespace poise {
class StandardPlant;
}

namespace poise::python {

namespace py = pybind11;

/// A real (p, m, nf) array whose [:, :, k] is the p×m matrix @p at(k): per-frequency data in
/// python-control's (outputs, inputs, frequencies) layout.
template <typename At>
py::array_t<double> frequency_stack(Eigen::Index p, Eigen::Index m, Eigen::Index nf, At at) {
  py::array_t<double> a({p, m, nf});
  auto r = a.mutable_unchecked<3>();
  for (Eigen::Index k = 0; k < nf; ++k) {
    const Eigen::MatrixXd v = at(k);
    for (Eigen::Index j = 0; j < m; ++j)
      for (Eigen::Index i = 0; i < p; ++i) r(i, j, k) = v(i, j);
  }
  return a;
}

/// A standard plant as a dict: the labelled `system` (StateSpace), its A, B, C, D and the group
/// sizes nu, nd, ny, nz (defined in bind_core.cc).
py::dict plant_as_dict(const StandardPlant& plant);

/// A JSON document as the dictionary json.loads makes of it (defined in bind_pipeline.cc).
py::object json_to_python(const nlohmann::json& j);

void bind_errors(py::module_& m);
void bind_core(py::module_& m);
void bind_linalg(py::module_& m);
void bind_stage(py::module_& m);
void bind_ident(py::module_& m);
void bind_observer(py::module_& m);
void bind_pipeline(py::module_& m);
void bind_control(py::module_& m);
void bind_scan(py::module_& m);
void bind_frf_check(py::module_& m);

}  // namespace poise::python
