// The compensator's flags, shared by `driftflow filter` and `driftflow motion`: each from its
// parameter declaration, and the options they give, checked with the flags' names in the
// messages.
//
// Threading: the main thread, while the command line is parsed and run.
#pragma once

#include <driftflow/compensator.hpp>

#include "cli_params.hpp"

namespace driftflow::cli {

void add_compensator_flags(ParamFlags& f, CLI::App& app);
CompensatorOptions compensator_options(const ParamFlags& f);

}  // namespace driftflow::cli
