# Shared by the determinism tests: run the fixture, compare outputs byte for byte.
set -euo pipefail
TOPPLE=$1
SRC=$2
CASE="$SRC/tests/determinism/granular_small.toml"
WORK=$(mktemp -d "${TMPDIR:-/tmp}/topple_det.XXXXXX")
trap 'rm -rf "$WORK"' EXIT

# same_outputs DIR_A DIR_B: particles.csv and series.csv identical, byte for byte
same_outputs() {
  for f in particles.csv series.csv; do
    if ! cmp -s "$1/$f" "$2/$f"; then
      echo "FAIL: $f differs between $1 and $2"; cmp "$1/$f" "$2/$f" | head -3 || true; exit 1
    fi
  done
  echo "identical: particles.csv ($(wc -l < "$1/particles.csv") lines), series.csv ($(wc -l < "$1/series.csv") lines)"
}

# wait_for_checkpoint DIR PID: until the run in DIR has written a checkpoint (and is still running)
wait_for_checkpoint() {
  for _ in $(seq 1 600); do
    [[ -f "$1/checkpoint/checkpoint.bin" ]] && return 0
    kill -0 "$2" 2>/dev/null || { echo "FAIL: the run ended before its first checkpoint"; exit 1; }
    sleep 0.05
  done
  echo "FAIL: no checkpoint after 30 s"; exit 1
}

# kill_after_first_checkpoint DIR PID: waits (up to 240 s: a packing comes first) until the run in DIR has
# written its first checkpoint, then SIGKILLs it at once. The checkpoint appears whole (atomic rename),
# and the run after it is short: a pause here would let it finish first on a loaded machine.
kill_after_first_checkpoint() {
  for _ in $(seq 1 2400); do
    [[ -f "$1/checkpoint/checkpoint.bin" ]] && break
    kill -0 "$2" 2>/dev/null || { echo "FAIL: the run ended before its first checkpoint"; exit 1; }
    sleep 0.1
  done
  [[ -f "$1/checkpoint/checkpoint.bin" ]] || { echo "FAIL: no checkpoint after 240 s"; exit 1; }
  kill -9 "$2"; wait "$2" 2>/dev/null || true
  [[ ! -f "$1/summary.json" ]] || { echo "FAIL: the run finished before it was killed"; exit 1; }
}

# slope_determinism CASE "EXTRA FILES" "EXTRA SUMMARY KEYS": a slope case run on 1 and 2 threads, and killed
# with SIGKILL after a checkpoint and resumed, gives bitwise identical outputs: particles.csv, series.csv,
# stages.csv, cracks.csv, failure_columns.csv and the protocol's results in summary.json (and the extras).
slope_determinism() {
  local case_file=$1 extra_files=$2 extra_keys=$3
  same_slope() {
    same_outputs "$1" "$2"
    for f in stages.csv cracks.csv failure_columns.csv $extra_files; do
      cmp -s "$1/$f" "$2/$f" || { echo "FAIL: $f differs between $1 and $2"; exit 1; }
    done
    for k in $extra_keys collapse_g collapse_rule g_final stages loading_cycles first_crack_stage \
             failure_surface_angle_deg failure_mode; do
      a=$(grep "\"$k\":" "$1/summary.json"); b=$(grep "\"$k\":" "$2/summary.json")
      [[ "$a" == "$b" ]] || { echo "FAIL: summary $k: $a vs $b"; exit 1; }
    done
    echo "identical: stages.csv ($(($(wc -l < "$1/stages.csv") - 1)) stages), cracks.csv" \
         "($(($(wc -l < "$1/cracks.csv") - 1)) cracks), $(grep '"g_final"' "$1/summary.json")"
  }
  "$TOPPLE" run "$case_file" --out "$WORK/t1" --threads 1 --quiet > /dev/null
  "$TOPPLE" run "$case_file" --out "$WORK/t2" --threads 2 --quiet > /dev/null
  same_slope "$WORK/t1" "$WORK/t2"
  [[ $(wc -l < "$WORK/t1/stages.csv") -gt 3 ]] || { echo "FAIL: the fixture should pass several stages"; exit 1; }
  [[ $(wc -l < "$WORK/t1/cracks.csv") -gt 10 ]] || { echo "FAIL: the fixture should crack"; exit 1; }
  "$TOPPLE" run "$case_file" --out "$WORK/killed" --threads 2 --quiet > /dev/null &
  local pid=$!
  kill_after_first_checkpoint "$WORK/killed" "$pid"
  "$TOPPLE" resume "$WORK/killed" --threads 1 --quiet > "$WORK/resume.log"
  same_slope "$WORK/t1" "$WORK/killed"
  echo "2 passed, 0 failed"
}
