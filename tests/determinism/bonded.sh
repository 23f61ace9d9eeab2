#!/usr/bin/env bash
# Bonded rock (parallel bonds, bonded smooth joints, cracks, a lab test): 1 and 2 threads give bitwise
# identical outputs, and a run killed with SIGKILL after a checkpoint and resumed ends identical too.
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
# The packing comes first (tens of seconds): wait longer than wait_for_checkpoint does.
for _ in $(seq 1 2400); do
  [[ -f "$WORK/killed/checkpoint/checkpoint.bin" ]] && break
  kill -0 "$pid" 2>/dev/null || { echo "FAIL: the run ended before its first checkpoint"; exit 1; }
  sleep 0.1
done
[[ -f "$WORK/killed/checkpoint/checkpoint.bin" ]] || { echo "FAIL: no checkpoint after 240 s"; exit 1; }
# Killed at once: the checkpoint appears whole (atomic rename), and the run after it is only about 0.5 s
# long (a pause here let it finish first on a loaded machine).
kill -9 "$pid"; wait "$pid" 2>/dev/null || true
[[ ! -f "$WORK/killed/summary.json" ]] || { echo "FAIL: the run finished before it was killed"; exit 1; }
"$TOPPLE" resume "$WORK/killed" --threads 1 --quiet > "$WORK/resume.log"
same_bonded "$WORK/t1" "$WORK/killed"
echo "2 passed, 0 failed"
