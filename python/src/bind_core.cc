#include "bindings.h"

namespace poise::python {

void bind_core(py::module_& m) { m.attr("__version__") = "0.1.0"; }

}  // namespace poise::python
