#pragma once
// The gravity-increase protocol of a centrifuge-style slope test (seed section 3.1.3; DESIGN.md "The
// gravity-increase protocol"), as a pure state machine apart from the DEM: the slope's time loop calls
// after_cycle() once per DEM cycle with the crack count and the crest's displacement, and acts on what it
// returns (raise gravity, or end the run). Its whole state is plain numbers (GravityProtocolState), kept in
// the checkpoint, so a resumed run takes the same decisions bit for bit.
//
// The paper's rule:
//  1. the slope is at equilibrium at 1 g (done before the protocol starts);
//  2. a stage runs N cycles (stage_cycles, 5,000);
//     - no new crack in them: gravity += g_step (1 g), next stage;
//     - a new crack: the stage's count restarts at 0, until N cycles pass without a crack;
//  3. if cracking never lets a stage finish, the gravity when the total reaches the cap (2,000,000 cycles)
//     is the collapse load.
// Added here: an optional early stop once the collapse is unambiguous (a stage cracking for
// early_stop_cycles without finishing, and the crest moved at least early_stop_displacement), and g_max, a
// level no stage goes above (the run then ends with no collapse). And, beside the paper's collapse load, the
// level at which the crest first moved early_stop_displacement (displacement_collapse_g): on the paper-scale
// slope at 1 g steps the columns topple a little in many stages that still finish, and the two differ.
#include <string>

#include "topple/config/case.h"

namespace topple::scenario {

enum class ProtocolEvent {
    none,           ///< the stage goes on
    stage_finished, ///< a whole stage passed without a crack: gravity rises to g() (already advanced)
    ended,          ///< the run ends: end() says why
};

enum class ProtocolEnd : int {
    running = 0,
    cycle_cap = 1,   ///< the total reached cycle_cap: the level then is the collapse load (the paper's rule)
    early_stop = 2,  ///< a stage cracked for early_stop_cycles and the crest moved: collapse, unambiguous
    g_max = 3,       ///< a stage at g_max finished: no collapse up to g_max
};

/// Everything the protocol knows; plain numbers, written into the checkpoint as they are.
struct GravityProtocolState {
    long long stage = 1;               ///< the stage now, from 1
    double g = 1;                      ///< its gravity level [g]
    long long cycles = 0;              ///< cycles since the loading began (all stages)
    long long stage_cycles = 0;        ///< cycles of this stage, every restart included
    long long clean_cycles = 0;        ///< cycles since this stage's last new crack (the paper's count)
    long long restarts = 0;            ///< times a new crack restarted this stage's count
    long long cracks = 0;              ///< the crack count at the last cycle
    long long stage_first_crack = 0;   ///< the first stage in which a crack appeared (0: none yet)
    /// The first stage in which the crest's displacement reached the early stop's (early_stop_crest_fraction of
    /// the height; 0: not yet). Recorded whether or not the early stop is on: a slow, progressive collapse may
    /// pass it many stages before a stage cracks for early_stop_cycles (displacement_collapse_g()).
    long long stage_crest_moved = 0;
    int end = 0;                       ///< ProtocolEnd
};

class GravityProtocol {
public:
    /// early_stop_displacement: the crest displacement of the early stop [m] (the case gives a fraction of
    /// the slope height).
    GravityProtocol(const GravityIncreaseSection& settings, double early_stop_displacement);

    /// One DEM cycle was taken at level g(); cracks is the total crack count now, crest_displacement the
    /// crest's horizontal displacement since 1 g [m] (its magnitude is used). Returns what to do.
    ProtocolEvent after_cycle(long long cracks, double crest_displacement);

    double g() const { return state_.g; }
    /// The present stage has run its whole count without a crack (it ended the run: cap or g_max).
    bool stage_complete() const { return state_.clean_cycles >= settings_.stage_cycles; }
    ProtocolEnd end() const { return static_cast<ProtocolEnd>(state_.end); }
    bool running() const { return state_.end == 0; }
    /// The collapse load [g]: the level of the stage that cracking never let finish, when the run ended by
    /// the cap or the early stop with that stage cracking; negative when there was no collapse.
    double collapse_g() const;
    /// The collapse load by the crest's displacement [g]: the level of the stage in which gauge A first moved
    /// early_stop_crest_fraction of the slope's height (what an observer of a centrifuge test calls the collapse
    /// when the slope moves on without a sudden failure); negative when it never did.
    double displacement_collapse_g() const;
    const GravityProtocolState& state() const { return state_; }
    void restore(const GravityProtocolState& s) { state_ = s; }
    /// "running", "cycle_cap", "early_stop", "g_max" (summary.json `collapse_rule`).
    static const char* end_name(ProtocolEnd e);

private:
    GravityIncreaseSection settings_;
    double early_stop_displacement_;
    GravityProtocolState state_;
};

}  // namespace topple::scenario
