#include "topple/core/progress.h"

#include <unistd.h>

#include <cmath>

#include <fmt/format.h>

namespace topple {

Progress::Progress(long long first_step, long long last_step, std::size_t particles, double interval_seconds)
    : start_(Clock::now()), last_print_(start_), first_(first_step), last_(last_step), particles_(particles),
      interval_(interval_seconds), tty_(isatty(STDOUT_FILENO) == 1) {}

double Progress::elapsed() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }

void Progress::update(long long step) {
    // Reading the clock costs ~20 ns: check it every 64 steps only.
    if ((step & 63) != 0) return;
    const auto now = Clock::now();
    const double since = std::chrono::duration<double>(now - last_print_).count();
    if (since < (tty_ ? 0.5 : interval_)) return;
    last_print_ = now;
    print(step, false);
}

void Progress::finish(long long step) {
    if (tty_) {
        print(step, true);
        std::fputs("\n", stdout);
        std::fflush(stdout);
    }
}

void Progress::print(long long step, bool final) {
    const double t = elapsed();
    const double done = static_cast<double>(step - first_);
    const double rate = t > 0 ? done / t : 0;
    const double eta = rate > 0 ? static_cast<double>(last_ - step) / rate : 0;
    const double pct = last_ > first_ ? 100.0 * done / static_cast<double>(last_ - first_) : 100.0;
    const std::string line =
        fmt::format("step {}/{} ({:.1f}%)  {:.0f} steps/s  {:.3g} M particle-steps/s  elapsed {}  ETA {}", step,
                    last_, pct, rate, rate * static_cast<double>(particles_) * 1e-6, format_duration(t),
                    final ? "0:00" : format_duration(eta)) +
        (note_.empty() ? "" : "  " + note_);
    if (tty_) {
        fmt::print("\r{:<100}", line);
    } else {
        fmt::print("{}\n", line);
    }
    std::fflush(stdout);
}

std::string format_duration(double seconds) {
    if (!std::isfinite(seconds) || seconds < 0) seconds = 0;
    const long long s = static_cast<long long>(seconds + 0.5);
    if (s >= 3600) return fmt::format("{}:{:02}:{:02}", s / 3600, (s / 60) % 60, s % 60);
    return fmt::format("{}:{:02}", s / 60, s % 60);
}

}  // namespace topple
