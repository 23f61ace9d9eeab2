#!/usr/bin/env bash
# A slope under the gravity-increase protocol: 1 and 2 threads give bitwise identical outputs (series.csv,
# particles.csv, stages.csv, cracks.csv and the protocol's results in summary.json), and a run killed with
# SIGKILL after a checkpoint and resumed ends identical too: the checkpoint carries the protocol's state.
source "$(dirname "$0")/common.bash"
slope_determinism "$SRC/tests/determinism/slope_small.toml" "" ""
