#!/usr/bin/env bash
# A run killed with SIGKILL after a checkpoint, resumed (with another thread count), ends bitwise
# identical to an uninterrupted run.
source "$(dirname "$0")/common.bash"
"$TOPPLE" run "$CASE" --out "$WORK/full" --threads 2 --quiet > /dev/null
"$TOPPLE" run "$CASE" --out "$WORK/killed" --threads 1 --quiet > /dev/null &
pid=$!
wait_for_checkpoint "$WORK/killed" "$pid"
sleep 0.3
kill -9 "$pid"; wait "$pid" 2>/dev/null || true
[[ ! -f "$WORK/killed/summary.json" ]] || { echo "FAIL: the run finished before it was killed"; exit 1; }
"$TOPPLE" resume "$WORK/killed" --threads 2 --quiet > "$WORK/resume.log"
grep -q "topple resume" "$WORK/killed/log.txt"
same_outputs "$WORK/full" "$WORK/killed"
echo "1 passed, 0 failed"
