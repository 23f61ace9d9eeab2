#!/usr/bin/env bash
# Bonded rock (parallel bonds, bonded smooth joints, cracks, a lab test): 1 and 2 threads give bitwise
# identical outputs, and a run killed with SIGKILL after a checkpoint and resumed ends identical too. The same
# for the direct tension test of the fixture (its grips: fixed balls driven at a velocity).
source "$(dirname "$0")/common.bash"
CASE="$SRC/tests/determinism/bonded_small.toml"
same_bonded() {
  same_outputs "$1" "$2"
  for f in stress_strain.csv cracks.csv; do
    cmp -s "$1/$f" "$2/$f" || { echo "FAIL: $f differs between $1 and $2"; exit 1; }
  done
  echo "identical: stress_strain.csv, cracks.csv ($(($(wc -l < "$1/cracks.csv") - 1)) cracks)"
}
"$TOPPLE" run "$CASE" --out "$WORK/t1" --threads 1 --quiet > /dev/null
"$TOPPLE" run "$CASE" --out "$WORK/t2" --threads 2 --quiet > /dev/null
same_bonded "$WORK/t1" "$WORK/t2"
[[ $(wc -l < "$WORK/t1/cracks.csv") -gt 10 ]] || { echo "FAIL: the fixture should crack"; exit 1; }
grep -q ",joint," "$WORK/t1/cracks.csv" || { echo "FAIL: no joint crack in the fixture"; exit 1; }
"$TOPPLE" run "$CASE" --out "$WORK/killed" --threads 2 --quiet > /dev/null &
pid=$!
kill_after_first_checkpoint "$WORK/killed" "$pid"
"$TOPPLE" resume "$WORK/killed" --threads 1 --quiet > "$WORK/resume.log"
same_bonded "$WORK/t1" "$WORK/killed"
TENSION=(--set 'lab.test="tension"' --set lab.platen_velocity=0.02)
"$TOPPLE" run "$CASE" "${TENSION[@]}" --out "$WORK/p1" --threads 1 --quiet > /dev/null
"$TOPPLE" run "$CASE" "${TENSION[@]}" --out "$WORK/p2" --threads 2 --quiet > /dev/null
same_bonded "$WORK/p1" "$WORK/p2"
"$TOPPLE" run "$CASE" "${TENSION[@]}" --out "$WORK/pk" --threads 2 --quiet > /dev/null &
pid=$!
kill_after_first_checkpoint "$WORK/pk" "$pid"
"$TOPPLE" resume "$WORK/pk" --threads 1 --quiet > "$WORK/resume_tension.log"
same_bonded "$WORK/p1" "$WORK/pk"
echo "4 passed, 0 failed"
