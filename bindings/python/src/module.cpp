// driftflow._driftflow: the extension module under the Python package driftflow
// (bindings/python/driftflow/__init__.py), which adds the docstrings and argument handling that
// read better in Python.
#include <pybind11/pybind11.h>

#include <driftflow/version.hpp>

#include "py_modules.hpp"

PYBIND11_MODULE(_driftflow, m) {
  m.doc() = "driftflow's C++ core; use the package driftflow.";
  m.attr("__version__") = DRIFTFLOW_VERSION_STRING;
  driftflow::python::register_errors(m);
  driftflow::python::register_compensator(m);
  driftflow::python::register_functions(m);
}
