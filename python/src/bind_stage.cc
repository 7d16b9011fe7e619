#include "bindings.h"

namespace poise::python {

void bind_stage(py::module_& m) { (void)m; }

}  // namespace poise::python
