#!/usr/bin/env bash
# A/B speed of two Topple builds on one case: runs A and B in turn (A B A B ...), each 1 thread pinned
# to one vCPU, and prints each run's particle-steps/s (from its summary.json), the ratio A/B pair by
# pair and the medians. Pairing keeps the ratio meaningful while the machine's speed drifts.
#   bench/run_ab.sh BIN_A BIN_B CASE [PAIRS] [STEPS] [CPU] [-- --set key=value ...]
# SET_A / SET_B (environment, words split like a shell's) add --set overrides to A's or B's runs only:
# the same build with and without a feature, e.g. SET_A="--set contact.rolling_friction=0.1" with A = B.
# e.g. the granular bench before and after a change:
#   git worktree add /tmp/base <commit> && cmake -S /tmp/base -B /tmp/base/build -DCMAKE_BUILD_TYPE=Release ...
#   bench/run_ab.sh build/bin/topple /tmp/base/build/bin/topple cases/bench_granular.toml 7 3000
set -euo pipefail
a=$1 b=$2 case=$3 pairs=${4:-5} steps=${5:-3000} cpu=${6:-1}
shift $(( $# < 6 ? $# : 6 ))
[[ ${1:-} == -- ]] && shift
extra=("$@")  # --set overrides for both builds
work=$(mktemp -d "${TMPDIR:-/tmp}/topple_ab.XXXXXX")
echo "# $(date -u +%FT%TZ) $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs); pinned to vCPU $cpu"
echo "# A=$a ${SET_A:-} B=$b ${SET_B:-} case=$case pairs=$pairs steps=$steps ${extra[*]:-}"
read -r -a set_a <<< "${SET_A:-}"
read -r -a set_b <<< "${SET_B:-}"
speed() {  # speed BIN DIR [--set ...] -> particle-steps/s of one run
  local bin=$1 dir=$2
  shift 2
  taskset -c "$cpu" "$bin" run "$case" --steps "$steps" --threads 1 --out "$dir" --force --quiet \
    ${extra[@]+"${extra[@]}"} "$@" > /dev/null
  /usr/bin/python3 -c "import json; print(json.load(open('$dir/summary.json'))['particle_steps_per_second'])"
}
median() { sort -g | awk '{v[NR]=$1} END {print (NR%2) ? v[(NR+1)/2] : (v[NR/2]+v[NR/2+1])/2}'; }
: > "$work/a"; : > "$work/b"; : > "$work/ratio"
for p in $(seq 1 "$pairs"); do
  sa=$(speed "$a" "$work/run_a" ${set_a[@]+"${set_a[@]}"}); sb=$(speed "$b" "$work/run_b" ${set_b[@]+"${set_b[@]}"})
  echo "$sa" >> "$work/a"; echo "$sb" >> "$work/b"
  r=$(/usr/bin/python3 -c "print($sa/$sb)"); echo "$r" >> "$work/ratio"
  printf 'pair=%s A=%.4g B=%.4g A/B=%.4f\n' "$p" "$sa" "$sb" "$r"
done
printf 'MEDIAN A=%.4g B=%.4g A/B(median of pairs)=%.4f\n' "$(median < "$work/a")" "$(median < "$work/b")" \
  "$(median < "$work/ratio")"
