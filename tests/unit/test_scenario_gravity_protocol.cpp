// The gravity-increase protocol as a state machine (scenario/gravity_protocol.h), against the rule as the
// seed paper states it (section 3.1.3) and DESIGN.md "The gravity-increase protocol": a stage of N
// crack-free cycles raises g by one step; a crack restarts the stage's count; the level when the total
// reaches the cap is the collapse load; plus our early stop and g_max.
#include <gtest/gtest.h>

#include "topple/scenario/gravity_protocol.h"

using namespace topple;
using namespace topple::scenario;

namespace {

GravityIncreaseSection settings(long long stage = 10, long long cap = 1000) {
    GravityIncreaseSection s;
    s.stage_cycles = stage;
    s.cycle_cap = cap;
    s.g_start = 1;
    s.g_step = 1;
    return s;
}

}  // namespace

TEST(GravityProtocol, StageWithoutCrackRaisesGravityAfterExactlyNCycles) {
    GravityProtocol p(settings(10), 0.0);
    for (int k = 1; k < 10; ++k) EXPECT_EQ(p.after_cycle(0, 0), ProtocolEvent::none) << k;
    EXPECT_EQ(p.after_cycle(0, 0), ProtocolEvent::stage_finished);
    EXPECT_EQ(p.g(), 2.0);
    EXPECT_EQ(p.state().stage, 2);
    EXPECT_EQ(p.state().stage_cycles, 0);
    EXPECT_EQ(p.state().cycles, 10);
    EXPECT_EQ(p.state().stage_first_crack, 0);
}

TEST(GravityProtocol, CrackRestartsTheStageCount) {
    // Seed 3.1.3 (2b): a new crack sets the stage's count back to 0; the stage ends N clean cycles after
    // the last crack.
    GravityProtocol p(settings(10), 0.0);
    for (int k = 0; k < 7; ++k) p.after_cycle(0, 0);
    EXPECT_EQ(p.after_cycle(1, 0), ProtocolEvent::none);  // cycle 8 cracks
    EXPECT_EQ(p.state().clean_cycles, 0);
    EXPECT_EQ(p.state().restarts, 1);
    EXPECT_EQ(p.state().stage_first_crack, 1);
    for (int k = 1; k < 10; ++k) EXPECT_EQ(p.after_cycle(1, 0), ProtocolEvent::none) << k;
    EXPECT_EQ(p.after_cycle(1, 0), ProtocolEvent::stage_finished);  // 10 clean cycles after the crack
    EXPECT_EQ(p.state().cycles, 18);
    EXPECT_EQ(p.g(), 2.0);
    EXPECT_EQ(p.state().restarts, 0);  // a new stage
}

TEST(GravityProtocol, GravityLevelsAreExactMultiplesOfTheStep) {
    GravityIncreaseSection s = settings(1, 100000);
    s.g_start = 1, s.g_step = 0.1;
    GravityProtocol p(s, 0.0);
    for (int k = 0; k < 1000; ++k) p.after_cycle(0, 0);
    EXPECT_EQ(p.g(), 1 + 1000 * 0.1);  // start + k step, not a running sum
}

TEST(GravityProtocol, CapGivesTheCollapseLoad) {
    // Seed 3.1.3 (3): cracking never lets the stage finish; the level at the cap is the collapse load.
    GravityProtocol p(settings(10, 100), 0.0);
    for (int k = 0; k < 30; ++k) p.after_cycle(0, 0);  // three clean stages: g = 4
    ASSERT_EQ(p.g(), 4.0);
    long long cracks = 0;
    ProtocolEvent e = ProtocolEvent::none;
    while (e == ProtocolEvent::none) e = p.after_cycle(++cracks, 0);  // a crack every cycle
    EXPECT_EQ(e, ProtocolEvent::ended);
    EXPECT_EQ(p.end(), ProtocolEnd::cycle_cap);
    EXPECT_EQ(p.state().cycles, 100);
    EXPECT_EQ(p.collapse_g(), 4.0);
    EXPECT_FALSE(p.stage_complete());
    EXPECT_EQ(p.after_cycle(cracks, 0), ProtocolEvent::ended);  // stays ended
    EXPECT_EQ(p.state().cycles, 100);
}

TEST(GravityProtocol, EarlyStopNeedsBothALongCrackingStageAndTheCrestMoved) {
    GravityIncreaseSection s = settings(10, 100000);
    s.early_stop = true;
    s.early_stop_cycles = 50;
    GravityProtocol p(s, 0.01);
    long long cracks = 0;
    // Cracking, but the crest has not moved: no early stop, whatever the length.
    for (int k = 0; k < 200; ++k) ASSERT_EQ(p.after_cycle(++cracks, 0.005), ProtocolEvent::none);
    // The crest has moved (either way: the magnitude counts) and the stage has cracked for > 50 cycles.
    EXPECT_EQ(p.after_cycle(++cracks, -0.02), ProtocolEvent::ended);
    EXPECT_EQ(p.end(), ProtocolEnd::early_stop);
    EXPECT_EQ(p.collapse_g(), 1.0);

    // The crest moved but the stage is young: no stop before early_stop_cycles.
    GravityProtocol q(s, 0.01);
    cracks = 0;
    for (int k = 1; k < 50; ++k) ASSERT_EQ(q.after_cycle(++cracks, 0.05), ProtocolEvent::none) << k;
    EXPECT_EQ(q.after_cycle(++cracks, 0.05), ProtocolEvent::ended);
}

TEST(GravityProtocol, EarlyStopIsOffByDefault) {
    GravityProtocol p(settings(10, 500), 0.0);
    long long cracks = 0;
    ProtocolEvent e = ProtocolEvent::none;
    while (e == ProtocolEvent::none) e = p.after_cycle(++cracks, 1.0);
    EXPECT_EQ(p.end(), ProtocolEnd::cycle_cap);
    EXPECT_EQ(p.state().cycles, 500);
}

TEST(GravityProtocol, GMaxEndsWithoutCollapse) {
    GravityIncreaseSection s = settings(5, 100000);
    s.g_max = 3;
    GravityProtocol p(s, 0.0);
    int finished = 0;
    ProtocolEvent e = ProtocolEvent::none;
    while (e != ProtocolEvent::ended) {
        e = p.after_cycle(0, 0);
        finished += e == ProtocolEvent::stage_finished;
    }
    EXPECT_EQ(finished, 2);  // 1 -> 2 -> 3, then the stage at 3 g finishes
    EXPECT_EQ(p.end(), ProtocolEnd::g_max);
    EXPECT_EQ(p.g(), 3.0);
    EXPECT_TRUE(p.stage_complete());
    EXPECT_LT(p.collapse_g(), 0);
    EXPECT_EQ(p.state().cycles, 15);
}

TEST(GravityProtocol, RestoredStateContinuesIdentically) {
    // The checkpoint keeps the state as plain numbers: a protocol restored mid-stage takes the same
    // decisions as the uninterrupted one.
    GravityIncreaseSection s = settings(7, 400);
    s.early_stop = true;
    s.early_stop_cycles = 30;
    GravityProtocol a(s, 0.01), b(s, 0.01);
    auto cracks_at = [](int k) { return static_cast<long long>(k / 9 + (k > 150 ? k - 150 : 0)); };
    auto crest_at = [](int k) { return 1e-4 * k; };
    int k = 0;
    for (; k < 123; ++k) a.after_cycle(cracks_at(k), crest_at(k));
    b.restore(a.state());
    for (; k < 500; ++k) {
        const ProtocolEvent ea = a.after_cycle(cracks_at(k), crest_at(k));
        const ProtocolEvent eb = b.after_cycle(cracks_at(k), crest_at(k));
        ASSERT_EQ(ea, eb) << k;
        ASSERT_EQ(a.g(), b.g());
    }
    EXPECT_EQ(a.end(), b.end());
    EXPECT_EQ(a.state().cycles, b.state().cycles);
}

TEST(GravityProtocol, DisplacementCollapseIsTheStageInWhichTheCrestFirstMovedTheEarlyStopsDistance) {
    // A slow, progressive collapse: the crest passes the distance (here 0.01 m) in stage 3 while every stage
    // still finishes, so the protocol goes on; the displacement collapse load is stage 3's level, and it stays
    // so when the crest moves back or the slope moves on.
    GravityProtocol p(settings(10, 100000), 0.01);
    EXPECT_LT(p.displacement_collapse_g(), 0);
    for (int k = 0; k < 20; ++k) p.after_cycle(0, 0.004);  // stages 1 and 2
    EXPECT_EQ(p.state().stage, 3);
    EXPECT_LT(p.displacement_collapse_g(), 0);
    for (int k = 0; k < 5; ++k) p.after_cycle(0, 0.004);
    EXPECT_EQ(p.after_cycle(0, -0.0105), ProtocolEvent::none);  // its magnitude counts
    EXPECT_EQ(p.displacement_collapse_g(), 3.0);
    for (int k = 0; k < 30; ++k) p.after_cycle(0, k % 2 ? 0.002 : 0.05);
    EXPECT_EQ(p.state().stage, 6);
    EXPECT_TRUE(p.running());
    EXPECT_EQ(p.displacement_collapse_g(), 3.0);
    EXPECT_LT(p.collapse_g(), 0);  // the protocol's own collapse load: none yet
}
