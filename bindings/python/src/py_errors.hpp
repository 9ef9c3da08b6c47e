// The Python package's error classes and the translation of driftflow's C++ errors into them.
//
//   driftflow.Error                     every error driftflow raises; .sample: the lane's sample
//   driftflow.DataError(Error, ValueError)      data the method cannot use (driftflow::Error)
//   driftflow.ArgumentError(Error, ValueError)  an option or a pipeline (driftflow::ArgumentError)
//   driftflow.IOError(Error, OSError)           a file or device (IoError, OutputError)
//
// The message is the one line the command-line tool prints after "driftflow: error: ".
//
// Threading: register_errors() runs once, at import, with the GIL held; raise_error() and
// the translator run with the GIL held. Lifetime: the classes live as long as the module.
#pragma once

#include <exception>
#include <optional>
#include <pybind11/pybind11.h>
#include <string>

#include <driftflow/error.hpp>

namespace driftflow::python {

// Raises the class of `kind` with `message` (and `sample`, when known) from C++: throws
// pybind11::error_already_set. `report`, when not None, becomes the exception's .report.
[[noreturn]] void raise_error(ErrorKind kind, const std::string& message,
                              std::optional<std::uint64_t> sample = std::nullopt,
                              pybind11::object report = pybind11::none());

// An ArgumentError for a bad argument of a Python call (a shape, a type).
[[noreturn]] void raise_argument(const std::string& message);

}  // namespace driftflow::python
