#!/usr/bin/env bash
# Rolling resistance (issue 15): with mu_r > 0 on the balls and the walls, 1 and 2 threads give bitwise
# identical outputs, and a run killed after a checkpoint and resumed ends bitwise identical to an
# uninterrupted one (the rolling moments are history: the checkpoint keeps them).
source "$(dirname "$0")/common.bash"
set_rolling=(--set contact.rolling_friction=0.1)
"$TOPPLE" run "$CASE" --out "$WORK/t1" --threads 1 --quiet "${set_rolling[@]}" > /dev/null
"$TOPPLE" run "$CASE" --out "$WORK/t2" --threads 2 --quiet "${set_rolling[@]}" > /dev/null
same_outputs "$WORK/t1" "$WORK/t2"
awk -F, 'NR == 1 { for (k = 1; k <= NF; ++k) if ($k == "e_rolling") c = k } END { if (!c || $c <= 0) exit 1 }' \
  "$WORK/t1/series.csv" || { echo "FAIL: no rolling dissipation in series.csv"; exit 1; }
"$TOPPLE" run "$CASE" --out "$WORK/killed" --threads 1 --quiet "${set_rolling[@]}" > /dev/null &
pid=$!
wait_for_checkpoint "$WORK/killed" "$pid"
kill -9 "$pid"; wait "$pid" 2>/dev/null || true
[[ ! -f "$WORK/killed/summary.json" ]] || { echo "FAIL: the run finished before it was killed"; exit 1; }
"$TOPPLE" resume "$WORK/killed" --threads 2 --quiet > "$WORK/resume.log"
same_outputs "$WORK/t1" "$WORK/killed"
echo "2 passed, 0 failed"
