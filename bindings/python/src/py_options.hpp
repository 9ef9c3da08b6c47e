// Keyword arguments of the Python package as driftflow's declared parameters: each keyword is
// a parameter's name (as in YAML, `_` where the tool's flags have `-`), each value checked
// against its declaration as the tool checks a flag.
//
// Threading: with the GIL held. Lifetime: plain values.
#pragma once

#include <pybind11/pybind11.h>
#include <span>
#include <string>

#include <driftflow/compensator.hpp>
#include <driftflow/params.hpp>

namespace driftflow::python {

// A Python value (a number, a text, None for the default) as a value of `p`; an ArgumentError
// naming `p` for one of the wrong kind or out of range. A choice takes its name or its index.
// `keyword`: the name the caller used, for the message (the declaration's when empty).
ParamValue param_value(const ParamSpec& p, pybind11::handle value, std::string_view keyword = {});

// Moves the keywords that name one of `specs` (by name or alias) out of `kwargs` into
// `values`; None leaves the default.
void take_params(pybind11::dict& kwargs, std::span<const ParamSpec* const> specs,
                 ParamValues& values);

// Every keyword left in `kwargs` as an option of CompensatorOptions (an unknown name is an
// ArgumentError with the nearest one; each value checked by param_value()), then the whole
// configuration checked (validate()), and that it reads every option given (check_read()).
CompensatorOptions compensator_options(const pybind11::dict& kwargs);

// The options as a dict of their declared names, choices by name: what Compensator.options
// shows.
pybind11::dict options_dict(const CompensatorOptions& options);

}  // namespace driftflow::python
