#!/usr/bin/env bash
# A submerged slope under a flow (slope_flow_small.toml): the flow developed around the frozen slope, then the
# gravity-increase protocol with the fluid exchanging every 50 steps: 1 and 2 threads give bitwise identical outputs (series.csv,
# particles.csv, stages.csv, cracks.csv and the protocol's results in summary.json), and a run killed with
# SIGKILL after a checkpoint and resumed ends identical too: the checkpoint carries the protocol's state.
source "$(dirname "$0")/common.bash"
CASE="$SRC/tests/determinism/slope_flow_small.toml"
same_slope() {
  same_outputs "$1" "$2"
  for f in stages.csv cracks.csv failure_columns.csv snapshots/fluid_000000000.vti; do
    cmp -s "$1/$f" "$2/$f" || { echo "FAIL: $f differs between $1 and $2"; exit 1; }
  done
  for k in developed_time developed_steps velocity_change_rate collapse_g collapse_rule g_final stages loading_cycles first_crack_stage failure_surface_angle_deg \
           failure_mode; do
    a=$(grep "\"$k\":" "$1/summary.json"); b=$(grep "\"$k\":" "$2/summary.json")
    [[ "$a" == "$b" ]] || { echo "FAIL: summary $k: $a vs $b"; exit 1; }
  done
  echo "identical: stages.csv ($(($(wc -l < "$1/stages.csv") - 1)) stages), cracks.csv" \
       "($(($(wc -l < "$1/cracks.csv") - 1)) cracks), $(grep '"g_final"' "$1/summary.json")"
}
"$TOPPLE" run "$CASE" --out "$WORK/t1" --threads 1 --quiet > /dev/null
"$TOPPLE" run "$CASE" --out "$WORK/t2" --threads 2 --quiet > /dev/null
same_slope "$WORK/t1" "$WORK/t2"
[[ $(wc -l < "$WORK/t1/stages.csv") -gt 3 ]] || { echo "FAIL: the fixture should pass several stages"; exit 1; }
[[ $(wc -l < "$WORK/t1/cracks.csv") -gt 10 ]] || { echo "FAIL: the fixture should crack"; exit 1; }
"$TOPPLE" run "$CASE" --out "$WORK/killed" --threads 2 --quiet > /dev/null &
pid=$!
kill_after_first_checkpoint "$WORK/killed" "$pid"
"$TOPPLE" resume "$WORK/killed" --threads 1 --quiet > "$WORK/resume.log"
same_slope "$WORK/t1" "$WORK/killed"
echo "2 passed, 0 failed"
