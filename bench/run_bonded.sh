#!/usr/bin/env bash
# Bonded benchmark (issue 3): Topple (cases/bench_bonded.toml) beside Yade (shared/anchors/run_yade.sh bonded)
# on the anchors' settled bed with every touching pair bonded (strengths so high that none breaks), alternating
# runs, 1 thread pinned to one vCPU (taskset -c 1, Yade included) and 2 threads. Each pair also runs Topple's
# granular benchmark (cases/bench_granular.toml) with the same threads and pinning, so that the
# bonded/granular ratio is taken pair by pair too.
# Prints each run's particle-steps/s, the medians, the medians of the pairwise ratios, the final bond and
# crack counts of both codes, and Topple's phase_seconds breakdown.
#   bench/run_bonded.sh [PAIRS] [STEPS]      (defaults 3 pairs, 6000 steps; Yade: 1000 untimed first)
#   GRANULAR=0 bench/run_bonded.sh ...       skips the granular runs
#   THREADS=2 bench/run_bonded.sh ...        only the 2-thread configuration (default THREADS="1 2")
# Needs: build/bin/topple (make build; TOPPLE=path overrides it), yade (apt-get install -y yade).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
anchors=${ANCHORS:-$root/../shared/anchors}
pairs=${1:-3}
steps=${2:-6000}
relax=1000
granular=${GRANULAR:-1}
threads=${THREADS:-1 2}
topple=${TOPPLE:-$root/build/bin/topple}
[[ -x $topple ]] || { echo "build first: make build" >&2; exit 2; }
[[ -x $anchors/run_yade.sh ]] || { echo "anchors not found at $anchors (set ANCHORS)" >&2; exit 2; }
command -v yade > /dev/null || { echo "yade not installed: apt-get install -y yade" >&2; exit 2; }
work=$(mktemp -d "${TMPDIR:-/tmp}/topple_bonded.XXXXXX")
py=/usr/bin/python3
echo "# $(date -u +%FT%TZ) $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)"
echo "# pairs=$pairs steps=$steps (Yade: $relax untimed + $steps timed; Topple: $((relax + steps)) steps, all timed)"

pin_cmd() { if [[ -n $1 ]]; then echo taskset -c "$1"; fi; }
ours() {  # ours CASE THREADS PIN -> prints particle-steps/s (run dir: $work/CASE_tTHREADS)
  local dir=$work/$1_t$2
  $(pin_cmd "$3") "$topple" run "$root/cases/$1.toml" --steps $((relax + steps)) --threads "$2" \
    --out "$dir" --force --quiet > /dev/null
  $py -c "import json; print(json.load(open('$dir/summary.json'))['particle_steps_per_second'])"
}
theirs() {  # theirs THREADS PIN -> prints particle-steps/s
  local line
  line=$($(pin_cmd "$2") "$anchors/run_yade.sh" bonded "$1" "$steps" "$relax")
  echo "$line" >> "$work/yade_lines_$1.txt"
  echo "$line" | tr ' ' '\n' | grep '^pss=' | cut -d= -f2
}
median() { sort -g | awk '{a[NR]=$1} END {print (NR%2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}'; }
load() { cut -d' ' -f1 /proc/loadavg; }

for t in $threads; do
  pin=; [[ $t == 1 ]] && pin=1
  for f in ours theirs ratio gran gratio; do : > "$work/${f}_$t"; done
  for p in $(seq 1 "$pairs"); do
    l0=$(load); a=$(ours bench_bonded "$t" "$pin"); l1=$(load); b=$(theirs "$t" "$pin"); l2=$(load)
    echo "$a" >> "$work/ours_$t"; echo "$b" >> "$work/theirs_$t"
    r=$($py -c "print($a/$b)"); echo "$r" >> "$work/ratio_$t"
    line=$(printf 'threads=%s pair=%s topple=%.4g yade=%.4g ratio=%.3f' "$t" "$p" "$a" "$b" "$r")
    if [[ $granular == 1 ]]; then
      g=$(ours bench_granular "$t" "$pin"); echo "$g" >> "$work/gran_$t"
      gr=$($py -c "print($a/$g)"); echo "$gr" >> "$work/gratio_$t"
      line+=$(printf ' granular=%.4g bonded/granular=%.3f' "$g" "$gr")
    fi
    echo "$line load1=$l0,$l1,$l2,$(load)"
  done
  line=$(printf 'threads=%s MEDIAN topple=%.4g yade=%.4g ratio=%.3f' "$t" "$(median < "$work/ours_$t")" \
    "$(median < "$work/theirs_$t")" "$(median < "$work/ratio_$t")")
  [[ $granular == 1 ]] && line+=$(printf ' granular=%.4g bonded/granular=%.3f' "$(median < "$work/gran_$t")" \
    "$(median < "$work/gratio_$t")")
  echo "$line"
done
if [[ -s $work/ours_1 && -s $work/ours_2 ]]; then
  printf 'speed-up 1 -> 2 threads (medians): topple %.2f yade %.2f\n' \
    "$($py -c "print($(median < "$work/ours_2")/$(median < "$work/ours_1"))")" \
    "$($py -c "print($(median < "$work/theirs_2")/$(median < "$work/theirs_1"))")"
fi
echo "# final state (after $((relax + steps)) steps):"
for t in $threads; do
  $py - "$work/bench_bonded_t$t/summary.json" "$t" << 'PY'
import json, sys
s = json.load(open(sys.argv[1]))
cracks = sum(s[k] for k in ("cracks_tension", "cracks_shear"))
ph = s["phase_seconds"]; tot = sum(ph.values())
print(f"topple t={sys.argv[2]}: bonds_installed={s['bonds_installed']} bonds={s['bonds']} cracks={cracks} "
      f"contacts_per_particle={s['contacts_per_particle']:.3f} energy_residual_relative="
      f"{s['energy']['residual_relative']:.2e} kinetic={s['energy']['kinetic']:.3e}")
print(f"topple t={sys.argv[2]} phase_seconds (wall {s['wall_seconds']:.1f} s): " +
      ", ".join(f"{k} {v:.2f} ({100 * v / tot:.0f} %)" for k, v in sorted(ph.items(), key=lambda kv: -kv[1])))
PY
  tail -1 "$work/yade_lines_$t.txt" | tr ' ' '\n' | grep -E '^(bonds|bonds_at_start|contacts_per_particle)=' \
    | paste -sd' ' | sed "s/^/yade   t=$t: /"
done
echo "# work dir: $work"
