// What the tool says of a run while and after it goes: the progress line on a terminal, and
// the rows read that did not reach the output.
//
// Threading: the printer is called from the run's monitor thread; unwritten_rows() is pure.
#pragma once

#include <functional>
#include <string>

#include <driftflow/pipeline.hpp>

namespace driftflow::cli {

// For a run that stopped or failed before it wrote every row it read: " (N of the M rows read
// are not in the output: ...)"; "" when every row read was written.
std::string unwritten_rows(const RunSummary& r);

// For a run a signal stopped: "stopped by a signal; " and what became of its outputs.
std::string stopped_message(const RunSummary& r);

// Renders a run's progress on stderr when it is a terminal.
std::function<void(const RunProgress&)> progress_printer(const std::string& label);

}  // namespace driftflow::cli
