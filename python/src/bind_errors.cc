#include "bindings.h"
#include "poise/core/error.h"
#include "poise/linalg/riccati.h"

namespace poise::python {

void bind_errors(py::module_& m) {
  // Caller mistakes: poise::InvalidArgument derives from std::invalid_argument, which pybind11
  // maps to ValueError. Computation failures map to RuntimeError subclasses.
  static py::exception<ComputationError> computation(m, "ComputationError", PyExc_RuntimeError);
  static py::exception<NotStabilizableError> not_stabilizable(m, "NotStabilizableError",
                                                              computation.ptr());
  static py::exception<RiccatiError> riccati(m, "RiccatiError", computation.ptr());
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const NotStabilizableError& e) {
      PyErr_SetString(not_stabilizable.ptr(), e.what());
    } catch (const RiccatiError& e) {
      PyErr_SetString(riccati.ptr(), e.what());
    } catch (const ComputationError& e) {
      PyErr_SetString(computation.ptr(), e.what());
    }
  });
}

}  // namespace poise::python
