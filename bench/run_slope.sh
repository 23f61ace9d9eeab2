#!/usr/bin/env bash
# The real workload (issue 13): the paper-scale slope of cases/bench_slope.toml at 1 g, timed over its loading
# cycles only. The slope is built once (about 6 minutes at 1 thread, not timed) by BIN_B and stopped by SIGTERM
# as its loading begins, which writes its checkpoint; each timed run is `topple resume` of a fresh copy of that
# directory, so every run does the same cycles from the same state. Runs A and B alternate (A B A B ...), pinned
# to one vCPU at 1 thread (taskset -c CPU) or unpinned at 2 threads; it prints each run's particle-steps/s
# (summary.json, this session's steps over its wall time), the ratio A/B pair by pair, the medians, and the
# share of each phase (phase_seconds) in A's last run.
#   bench/run_slope.sh BIN_A BIN_B [PAIRS] [THREADS] [CPU]      (defaults 5 pairs, 1 thread, vCPU 1)
#   bench/run_slope.sh build/bin/topple build/bin/topple 3 2    one build alone, 2 threads, 3 runs each
#   BASE=DIR bench/run_slope.sh ...   reuse a slope built before (DIR/checkpoint; DIR is then kept, not rebuilt)
# Both builds must read the same checkpoint version.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
a=$1 b=$2 pairs=${3:-5} threads=${4:-1} cpu=${5:-1}
work=$(mktemp -d "${TMPDIR:-/tmp}/topple_slope.XXXXXX")
py=/usr/bin/python3
pin=()
[[ $threads == 1 ]] && pin=(taskset -c "$cpu")
echo "# $(date -u +%FT%TZ) $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)"
echo "# A=$a B=$b pairs=$pairs threads=$threads ${pin[*]:-unpinned}; building the slope in $work/base"

# 1. Build, then stop as the loading begins: the log's line "N balls, M walls, timestep ..." comes just before
#    the loop, which handles SIGTERM by checkpointing where it is (the 3 s let it start: the first snapshot).
#    With BASE set and its checkpoint there, that slope is used instead (built once by an earlier call).
if [[ -n ${BASE:-} && -f $BASE/checkpoint/checkpoint.bin ]]; then
  echo "# the slope of $BASE"
  cp -r "$BASE" "$work/base"
else
  "$b" run "$root/cases/bench_slope.toml" --out "$work/base" --threads 2 --quiet > "$work/build.log" 2>&1 &
  pid=$!
  until grep -q ' walls, timestep ' "$work/base/log.txt" 2> /dev/null; do
    kill -0 "$pid" 2> /dev/null || { cat "$work/build.log"; echo "the build ended before its loading" >&2; exit 1; }
    sleep 1
  done
  sleep 3
  kill -TERM "$pid"
  wait "$pid" || true  # 130: stopped, with its checkpoint
  [[ -f $work/base/checkpoint/checkpoint.bin ]] || { echo "no checkpoint in $work/base" >&2; exit 1; }
  if [[ -n ${BASE:-} ]]; then mkdir -p "$BASE" && cp -r "$work/base/." "$BASE/"; fi
fi

speed() {  # speed BIN NAME -> particle-steps/s of one resumed copy
  rm -rf "$work/$2" && cp -r "$work/base" "$work/$2"
  ${pin[@]+"${pin[@]}"} "$1" resume "$work/$2" --threads "$threads" --quiet > /dev/null
  $py -c "import json; print(json.load(open('$work/$2/summary.json'))['particle_steps_per_second'])"
}
median() { sort -g | awk '{v[NR]=$1} END {print (NR%2) ? v[(NR+1)/2] : (v[NR/2]+v[NR/2+1])/2}'; }
: > "$work/a"; : > "$work/b"; : > "$work/ratio"
for p in $(seq 1 "$pairs"); do
  sa=$(speed "$a" run_a); sb=$(speed "$b" run_b)
  echo "$sa" >> "$work/a"; echo "$sb" >> "$work/b"
  r=$($py -c "print($sa/$sb)"); echo "$r" >> "$work/ratio"
  printf 'pair=%s A=%.4g B=%.4g A/B=%.4f\n' "$p" "$sa" "$sb" "$r"
done
printf 'MEDIAN A=%.4g B=%.4g A/B(median of pairs)=%.4f\n' "$(median < "$work/a")" "$(median < "$work/b")" \
  "$(median < "$work/ratio")"
$py - "$work/run_a/summary.json" << 'EOF'
import json, sys
d = json.load(open(sys.argv[1]))
ph = d["phase_seconds"]
total = sum(ph.values())
print("A's phases: " + ", ".join(f"{k} {v / total:.1%}" for k, v in ph.items()))
print(f"A's last run: {d['steps_this_session']} cycles, {d['bonds']} bonds, {d['contacts']} contacts, "
      f"{d['verlet_pairs']} Verlet pairs, {d['wall_contacts']} wall contacts")
EOF
