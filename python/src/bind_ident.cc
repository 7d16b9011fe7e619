#include "bindings.h"

namespace poise::python {

void bind_ident(py::module_& m) { (void)m; }

}  // namespace poise::python
