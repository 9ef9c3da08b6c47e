// The parts of the extension module driftflow._driftflow, each registered by its own file.
//
// Threading: called once, at import, with the GIL held.
#pragma once

#include <pybind11/pybind11.h>

namespace driftflow::python {

void register_errors(pybind11::module_& m);       // py_errors.cpp
void register_compensator(pybind11::module_& m);  // py_compensator.cpp
void register_functions(pybind11::module_& m);    // py_functions.cpp: filter, estimate, ...

}  // namespace driftflow::python
