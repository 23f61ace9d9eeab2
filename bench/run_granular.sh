#!/usr/bin/env bash
# Granular benchmark: Topple (cases/bench_granular.toml) beside LIGGGHTS (shared/anchors/run_liggghts.sh)
# on the same workload, alternating runs, 1 thread/process pinned to one vCPU and 2 threads/processes.
# Prints each run's particle-steps/s, the medians, the median of the pairwise ratios, and the final
# state's contacts per particle of both codes (shared/anchors/count_contacts.py counts both the same way).
#   bench/run_granular.sh [PAIRS] [STEPS]      (defaults 3 pairs, 6000 steps; LIGGGHTS: 1000 untimed first)
# Needs: build/bin/topple (make build), liggghts, python3-scipy (scripts/install_deps.sh --bench).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
anchors=${ANCHORS:-$root/../shared/anchors}
pairs=${1:-3}
steps=${2:-6000}
relax=1000
topple=$root/build/bin/topple
[[ -x $topple ]] || { echo "build first: make build" >&2; exit 2; }
[[ -x $anchors/run_liggghts.sh ]] || { echo "anchors not found at $anchors (set ANCHORS)" >&2; exit 2; }
command -v liggghts > /dev/null || { echo "liggghts not installed: bash scripts/install_deps.sh --bench" >&2; exit 2; }
work=$(mktemp -d "${TMPDIR:-/tmp}/topple_bench.XXXXXX")
echo "# $(date -u +%FT%TZ) $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)"
echo "# pairs=$pairs steps=$steps (LIGGGHTS: $relax untimed + $steps timed; Topple: $((relax + steps)) steps, all timed)"

ours() {  # ours THREADS PIN -> prints particle-steps/s
  local t=$1 pin=$2 dir=$work/topple_t$1
  local cmd=("$topple" run "$root/cases/bench_granular.toml" --steps $((relax + steps)) --threads "$t" --out "$dir" --force --quiet)
  if [[ -n $pin ]]; then taskset -c "$pin" "${cmd[@]}" > /dev/null; else "${cmd[@]}" > /dev/null; fi
  /usr/bin/python3 -c "import json; print(json.load(open('$dir/summary.json'))['particle_steps_per_second'])"
}
theirs() {  # theirs PROCS PIN -> prints particle-steps/s
  local line
  if [[ -n $2 ]]; then line=$(PIN=$2 "$anchors/run_liggghts.sh" "$1" "$steps" "$relax"); else line=$("$anchors/run_liggghts.sh" "$1" "$steps" "$relax"); fi
  echo "$line" | tr ' ' '\n' | grep '^particle_steps_per_second=' | cut -d= -f2
  echo "$line" >> "$work/liggghts_lines.txt"
}
median() { sort -g | awk '{a[NR]=$1} END {print (NR%2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}'; }

for cfg in "1 1" "2 "; do
  read -r t pin <<< "$cfg"
  : > "$work/ours_$t"; : > "$work/theirs_$t"; : > "$work/ratio_$t"
  for p in $(seq 1 "$pairs"); do
    a=$(ours "$t" "$pin"); b=$(theirs "$t" "$pin")
    echo "$a" >> "$work/ours_$t"; echo "$b" >> "$work/theirs_$t"
    r=$(/usr/bin/python3 -c "print($a/$b)"); echo "$r" >> "$work/ratio_$t"
    printf 'threads=%s pair=%s topple=%.4g liggghts=%.4g ratio=%.3f\n' "$t" "$p" "$a" "$b" "$r"
  done
  printf 'threads=%s MEDIAN topple=%.4g liggghts=%.4g ratio=%.3f\n' "$t" "$(median < "$work/ours_$t")" \
    "$(median < "$work/theirs_$t")" "$(median < "$work/ratio_$t")"
done
printf 'speed-up 1 -> 2 threads (medians): topple %.2f\n' \
  "$(/usr/bin/python3 -c "print($(median < "$work/ours_2")/$(median < "$work/ours_1"))")"
echo "# final state (after $((relax + steps)) steps):"
/usr/bin/python3 "$anchors/count_contacts.py" "$work/topple_t2/particles.csv" | sed 's/^/topple   /'
tail -1 "$work/liggghts_lines.txt" | tr ' ' '\n' | grep -E 'contacts_per_particle' | sed 's/^/liggghts /'
/usr/bin/python3 -c "import json; s=json.load(open('$work/topple_t2/summary.json')); print('topple summary: contacts_per_particle', s['contacts_per_particle'], 'verlet_pairs', s['verlet_pairs'])"
echo "# work dir: $work"
