#include "bindings.h"

namespace poise::python {

void bind_linalg(py::module_& m) { (void)m; }

}  // namespace poise::python
