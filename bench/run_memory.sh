#!/usr/bin/env bash
# Memory per particle (issue 13's measure): the peak resident set of 200 steps of cases/bench_granular.toml
# (the anchors' 25,555-ball bed, 1 thread) minus that of the same case with one ball (the bare process:
# code, libraries, the case), over the number of balls. Peaks from GNU time's "Maximum resident set size".
# It also prints summary.json's state figure (memory_bytes_per_particle: the DEM's arrays) and the process
# at the end of the loop (process_rss_bytes_per_particle).
#   bench/run_memory.sh [BIN ...]      (default build/bin/topple; several builds are measured in turn)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bins=("$@")
[[ ${#bins[@]} -gt 0 ]] || bins=("$root/build/bin/topple")
work=$(mktemp -d "${TMPDIR:-/tmp}/topple_memory.XXXXXX"); trap 'rm -rf "$work"' EXIT
[[ -x /usr/bin/time ]] || { echo "needs GNU time (apt-get install time)" >&2; exit 1; }
bed=$root/cases/data/settled_bed.csv
head -n 2 "$bed" > "$work/one_ball.csv"
balls=$(($(wc -l < "$bed") - 1))
peak_kb() { grep 'Maximum resident set size' "$1" | awk '{print $NF}'; }
echo "# $(date -u +%FT%TZ) $(nproc) cores; $balls balls, 200 steps, 1 thread"
printf '%-40s %12s %12s %14s %10s %12s\n' build peak_kB bare_kB peak-bare_B/p state_B/p end_rss_B/p
for bin in "${bins[@]}"; do
  run() { # OUT TIMEFILE [--set ...]
    local out=$1 t=$2; shift 2
    OMP_NUM_THREADS=1 /usr/bin/time -v "$bin" run "$root/cases/bench_granular.toml" --out "$out" --steps 200 \
      --threads 1 --quiet --set output.plots=false "$@" > /dev/null 2> "$t"
  }
  run "$work/full" "$work/full.time"
  run "$work/bare" "$work/bare.time" --set "particles.file=$work/one_ball.csv"
  full=$(peak_kb "$work/full.time") bare=$(peak_kb "$work/bare.time")
  read -r state end_rss < <(/usr/bin/python3 -c "import json,sys; j=json.load(open(sys.argv[1])); \
print(round(j['memory_bytes_per_particle']), round(j['process_rss_bytes_per_particle']))" "$work/full/summary.json")
  printf '%-40s %12s %12s %14s %10s %12s\n' "$bin" "$full" "$bare" $(((full - bare) * 1024 / balls)) "$state" "$end_rss"
  rm -rf "$work/full" "$work/bare"
done
