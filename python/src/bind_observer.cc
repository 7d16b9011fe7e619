#include "bindings.h"

namespace poise::python {

void bind_observer(py::module_& m) { (void)m; }

}  // namespace poise::python
