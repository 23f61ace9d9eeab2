#pragma once
// Ctrl-C and SIGTERM ask the run to stop: the step loop sees the request, writes a checkpoint and
// exits cleanly with a message saying how to resume. During the set-up before step 0 (packing, bonding,
// the equilibrium, the flow's development) there is nothing worth a checkpoint: the set-up's loops call
// throw_if_stop_requested, and the run ends with the same exit code, saying that it must be run again.
#include <csignal>
#include <stdexcept>
#include <string>

namespace topple {

/// Installs the SIGINT/SIGTERM handlers.
void install_stop_handlers();
/// The signal that asked to stop, or 0.
int stop_requested();

/// A stop signal came during a run's set-up, before step 0.
class StopRequested : public std::runtime_error {
public:
    StopRequested(int signal, const std::string& during)
        : std::runtime_error("stopped by signal " + std::to_string(signal) + " during " + during),
          signal_(signal) {}
    int signal() const { return signal_; }

private:
    int signal_;
};

/// Throws StopRequested if a stop signal has come; `during` names the set-up phase for the message.
void throw_if_stop_requested(const std::string& during);

}  // namespace topple
