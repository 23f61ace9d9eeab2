#pragma once
// Ctrl-C and SIGTERM ask the run to stop: the step loop sees the request, writes a checkpoint and
// exits cleanly with a message saying how to resume.
#include <csignal>

namespace topple {

/// Installs the SIGINT/SIGTERM handlers.
void install_stop_handlers();
/// The signal that asked to stop, or 0.
int stop_requested();

}  // namespace topple
