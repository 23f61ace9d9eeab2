#!/usr/bin/env bash
# The fluid coupling (issue 12): a submerged bed under an upward flow (fluid_small.toml), 1 and 2 threads give
# bitwise identical outputs (the balls, series.csv with its fluid columns, the fluid snapshot), and a run
# killed after a checkpoint and resumed ends bitwise identical to an uninterrupted one (the checkpoint keeps the
# fluid's state and the balls' frozen fluid loads).
source "$(dirname "$0")/common.bash"
CASE="$SRC/tests/determinism/fluid_small.toml"
"$TOPPLE" run "$CASE" --out "$WORK/t1" --threads 1 --quiet > /dev/null
"$TOPPLE" run "$CASE" --out "$WORK/t2" --threads 2 --quiet > /dev/null
same_outputs "$WORK/t1" "$WORK/t2"
cmp -s "$WORK/t1/snapshots/fluid_000000600.vti" "$WORK/t2/snapshots/fluid_000000600.vti" ||
  { echo "FAIL: the fluid snapshot differs between 1 and 2 threads"; exit 1; }
awk -F, 'NR == 1 { for (k = 1; k <= NF; ++k) if ($k == "fluid_steps") c = k } END { if (!c || $c <= 0) exit 1 }' \
  "$WORK/t1/series.csv" || { echo "FAIL: no fluid steps in series.csv"; exit 1; }
"$TOPPLE" run "$CASE" --out "$WORK/killed" --threads 1 --quiet > /dev/null &
pid=$!
kill_after_first_checkpoint "$WORK/killed" "$pid"
"$TOPPLE" resume "$WORK/killed" --threads 2 --quiet > "$WORK/resume.log"
same_outputs "$WORK/t1" "$WORK/killed"
cmp -s "$WORK/t1/snapshots/fluid_000000600.vti" "$WORK/killed/snapshots/fluid_000000600.vti" ||
  { echo "FAIL: the resumed fluid snapshot differs"; exit 1; }
echo "3 passed, 0 failed"
