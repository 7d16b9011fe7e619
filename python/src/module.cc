// The compiled part of the poise Python package. Each layer binds its types in its own file
// (bind_<layer>.cc); this file only creates the module and the exception types.
#include "bindings.h"

PYBIND11_MODULE(_poise, m) {
  m.doc() = "poise: point-of-interest state estimation (compiled core)";
  poise::python::bind_errors(m);
  poise::python::bind_core(m);
  poise::python::bind_linalg(m);
  poise::python::bind_stage(m);
  poise::python::bind_ident(m);
  poise::python::bind_observer(m);
  poise::python::bind_pipeline(m);
  poise::python::bind_control(m);
  poise::python::bind_scan(m);
  poise::python::bind_frf_check(m);
}
