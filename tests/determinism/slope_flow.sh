#!/usr/bin/env bash
# A submerged slope under a flow (slope_flow_small.toml): the flow developed around the frozen slope, then the
# gravity-increase protocol with the fluid exchanging every 50 steps. 1 and 2 threads give bitwise identical
# outputs (those of slope.sh, the step-0 fluid snapshot and the flow's development in summary.json), and a run
# killed with SIGKILL after a checkpoint and resumed ends identical too: the checkpoint carries the fluid.
source "$(dirname "$0")/common.bash"
slope_determinism "$SRC/tests/determinism/slope_flow_small.toml" "snapshots/fluid_000000000.vti" \
  "developed_time developed_steps velocity_change_rate"
