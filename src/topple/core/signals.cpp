#include "topple/core/signals.h"

#include <atomic>

namespace topple {
namespace {
volatile std::sig_atomic_t g_stop = 0;
extern "C" void on_stop_signal(int sig) { g_stop = sig; }
}  // namespace

void install_stop_handlers() {
    struct sigaction sa {};
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
}

int stop_requested() { return g_stop; }

void throw_if_stop_requested(const std::string& during) {
    if (const int sig = g_stop) throw StopRequested(sig, during);
}

}  // namespace topple
