#include "topple/scenario/gravity_protocol.h"

#include <cmath>

namespace topple::scenario {

GravityProtocol::GravityProtocol(const GravityIncreaseSection& settings, double early_stop_displacement)
    : settings_(settings), early_stop_displacement_(early_stop_displacement) {
    state_.g = settings.g_start;
}

ProtocolEvent GravityProtocol::after_cycle(long long cracks, double crest_displacement) {
    if (!running()) return ProtocolEvent::ended;
    GravityProtocolState& s = state_;
    ++s.cycles;
    ++s.stage_cycles;
    if (s.stage_crest_moved == 0 && std::fabs(crest_displacement) >= early_stop_displacement_) s.stage_crest_moved = s.stage;
    if (cracks > s.cracks) {
        // A new crack: the stage's count starts again (seed 3.1.3 step 2b).
        s.cracks = cracks;
        s.clean_cycles = 0;
        ++s.restarts;
        if (s.stage_first_crack == 0) s.stage_first_crack = s.stage;
    } else {
        ++s.clean_cycles;
    }
    if (s.clean_cycles >= settings_.stage_cycles) {
        // A whole stage without a crack: the next level, unless the cap is reached or this level was the
        // last allowed (the state then stays that of the finished stage).
        if (s.cycles >= settings_.cycle_cap) {
            s.end = static_cast<int>(ProtocolEnd::cycle_cap);
            return ProtocolEvent::ended;
        }
        if (s.g + settings_.g_step > settings_.g_max * (1 + 1e-12)) {
            s.end = static_cast<int>(ProtocolEnd::g_max);
            return ProtocolEvent::ended;
        }
        // The level as start + k step, not a running sum, so that it is exact whatever the stage count.
        ++s.stage;
        s.g = settings_.g_start + static_cast<double>(s.stage - 1) * settings_.g_step;
        s.stage_cycles = s.clean_cycles = s.restarts = 0;
        return ProtocolEvent::stage_finished;
    }
    if (s.cycles >= settings_.cycle_cap) {
        s.end = static_cast<int>(ProtocolEnd::cycle_cap);  // step 3: the level now is the collapse load
        return ProtocolEvent::ended;
    }
    if (settings_.early_stop && s.stage_cycles >= settings_.early_stop_cycles && s.restarts > 0 &&
        std::fabs(crest_displacement) >= early_stop_displacement_) {
        s.end = static_cast<int>(ProtocolEnd::early_stop);
        return ProtocolEvent::ended;
    }
    return ProtocolEvent::none;
}

double GravityProtocol::collapse_g() const {
    const ProtocolEnd e = end();
    // At the cap the paper takes the level then (step 3). A stage that was not being held back by cracks
    // is reported the same way, as the paper does; the summary says whether it was (stage_cracking).
    if (e == ProtocolEnd::early_stop || e == ProtocolEnd::cycle_cap) return state_.g;
    return -1;
}

double GravityProtocol::displacement_collapse_g() const {
    if (state_.stage_crest_moved == 0) return -1;
    return settings_.g_start + static_cast<double>(state_.stage_crest_moved - 1) * settings_.g_step;
}

const char* GravityProtocol::end_name(ProtocolEnd e) {
    switch (e) {
        case ProtocolEnd::running: return "running";
        case ProtocolEnd::cycle_cap: return "cycle_cap";
        case ProtocolEnd::early_stop: return "early_stop";
        case ProtocolEnd::g_max: return "g_max";
    }
    return "unknown";
}

}  // namespace topple::scenario
