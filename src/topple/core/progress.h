#pragma once
// Progress of a long run: on a terminal, one line rewritten in place (step, rate, ETA); otherwise a
// plain line every `interval` seconds, so that a log file stays readable.
#include <chrono>
#include <cstdio>
#include <string>

namespace topple {

class Progress {
public:
    Progress(long long first_step, long long last_step, std::size_t particles, double interval_seconds);
    /// Call once per step; prints when due.
    void update(long long step);
    /// Ends the line on a terminal.
    void finish(long long step);
    /// Seconds since construction.
    double elapsed() const;
    /// A scenario's own words appended to the line ("g 37, stage 37, 120 cracks").
    void set_note(std::string note) { note_ = std::move(note); }

private:
    void print(long long step, bool final);
    using Clock = std::chrono::steady_clock;
    Clock::time_point start_, last_print_;
    long long first_, last_;
    std::size_t particles_;
    double interval_;
    bool tty_;
    std::string note_;
};

/// "1:02:03" or "2:03".
std::string format_duration(double seconds);

}  // namespace topple
