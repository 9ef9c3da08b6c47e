// Ctrl-C and SIGTERM for the tool's runs (filter, run): a thread of their own takes the signals.
//
// Threading: install_stop_handlers() once, from the main thread, before any other thread is
// made; the flag is safe from any thread.
#pragma once

#include <atomic>

namespace driftflow::cli {

// Ctrl-C and SIGTERM: the first asks a running pipeline to stop cleanly (it finishes what is in
// flight and writes it), a second one ends the program at once.
std::atomic<bool>& stop_flag();
void install_stop_handlers();
// The exit status for a run that ended by a signal: 128 + its number.
int stop_status();
}  // namespace driftflow::cli
