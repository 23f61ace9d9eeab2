#!/usr/bin/env bash
# The servo wall (dem/walls.h): 1 and 2 threads give bitwise identical outputs, and a run killed after a
# checkpoint and resumed ends bitwise identical to an uninterrupted one (the wall's velocity, which the servo
# sets from each step's forces, is in the checkpoint).
source "$(dirname "$0")/common.bash"
CASE="$SRC/tests/determinism/servo_small.toml"
"$TOPPLE" run "$CASE" --out "$WORK/t1" --threads 1 --quiet > /dev/null
"$TOPPLE" run "$CASE" --out "$WORK/t2" --threads 2 --quiet > /dev/null
same_outputs "$WORK/t1" "$WORK/t2"
grep -q '"wall_work"' "$WORK/t1/summary.json" || { echo "FAIL: no summary"; exit 1; }
"$TOPPLE" run "$CASE" --out "$WORK/killed" --threads 1 --quiet > /dev/null &
pid=$!
wait_for_checkpoint "$WORK/killed" "$pid"
kill -9 "$pid"; wait "$pid" 2>/dev/null || true
[[ ! -f "$WORK/killed/summary.json" ]] || { echo "FAIL: the run finished before it was killed"; exit 1; }
"$TOPPLE" resume "$WORK/killed" --threads 2 --quiet > "$WORK/resume.log"
same_outputs "$WORK/t1" "$WORK/killed"
echo "2 passed, 0 failed"
