#!/usr/bin/env bash
# `topple report`: a run directory and a sweep folder each get report.html (self-contained: its plots embedded
# as data URIs, no link off the page) and report.md; a folder with neither is refused with exit code 2.
set -euo pipefail
TOPPLE=$(realpath "$1"); SRC=$(realpath "$2")
W=$(mktemp -d "${TMPDIR:-/tmp}/topple_report.XXXXXX"); trap 'rm -rf "$W"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
"$TOPPLE" run "$SRC/tests/cli/data/sweep_small.toml" --out "$W/run" --set output.plots=true --quiet > /dev/null
"$TOPPLE" sweep "$SRC/tests/cli/data/sweep_small_sweep.toml" --out "$W/sweep" --jobs 2 > /dev/null
"$TOPPLE" report "$W/run" "$W/sweep" > "$W/out.txt" || fail "report failed: $(cat "$W/out.txt")"
for d in run sweep; do
  [[ -s "$W/$d/report.html" && -s "$W/$d/report.md" ]] || fail "no report in $d"
  ! grep -Eq "(src|href)=\"(https?:|//)" "$W/$d/report.html" || fail "$d/report.html links off the page"
done
grep -q "data:image/png;base64," "$W/run/report.html" || fail "the run's plots are not embedded"
grep -q "](plots/energies.png)" "$W/run/report.md" || fail "the Markdown does not link the plots"
grep -q "contact.friction = 0.5, dem.local_damping = 0.3" "$W/sweep/report.md" || fail "the sweep's groups are missing"
[[ $(grep -c "| done |" "$W/sweep/report.md") -ge 1 || $(grep -c ",done," "$W/sweep/sweep.csv") -eq 8 ]] || fail "points"
# --study: one page over several slope runs beside the seed (hand-made summaries of a dry, a still-water and a
# flow run: the page is tested, not physics).
cp -r "$SRC/tests/cli/data/study" "$W/runs"
"$TOPPLE" report "$W/runs/dry" "$W/runs/still" "$W/runs/flow" "$W/sweep" "$W/runs/still_seeds" "$W/runs/flow_seeds" \
  --study "$W/study" > "$W/study.txt" \
  || fail "report --study failed: $(cat "$W/study.txt")"
[[ -s "$W/study/report.html" && -s "$W/study/report.md" ]] || fail "no study page"
grep -q "^| run | condition | balls | collapse g | seed's PFC3D |" "$W/study/report.md" || fail "the study's table: $(cat "$W/study/report.md")"
grep -q "| study_dry | dry | 1,000 | 90 | 92 g | -2.2 % |" "$W/study/report.md" || fail "the dry row: $(cat "$W/study/report.md")"
grep -q "| study_still | still | 1,000 | 70 | 72 g (softened rock, Table 5) | -2.8 % |" "$W/study/report.md" \
  || fail "the still-water row: $(cat "$W/study/report.md")"
grep -q "| study_flow | flow (1 m/s) |" "$W/study/report.md" || fail "the flow row: $(cat "$W/study/report.md")"
grep -q "| study_still | 0.7778 | 0.783 (72 / 92) |" "$W/study/report.md" || fail "the ratio to dry: $(cat "$W/study/report.md")"
grep -q "^## Sweep sweep: contact.friction, dem.local_damping" "$W/study/report.md" || fail "the sweep's section: $(cat "$W/study/report.md")"
# The seed's Figures 11 (with Figure 7's A and B) and 10 (energies against g: the dry and still runs have the
# energy columns, the flow run has not and is left out of that figure).
# Two seeds sweeps of still water and a flow (70 +- 5 and 60 +- 5 g over 5 packings each): their difference, 10 g,
# is sqrt(5^2/5 + 5^2/5) = 3.162 standard errors, beyond the seed noise.
grep -q "| still_seeds (still) − flow_seeds (flow (1 m/s)) | 5 | 10 | 3.162 | 3.162 | yes |" "$W/study/report.md" \
  || fail "the conditions' comparison: $(grep -A6 'conditions over' "$W/study/report.md")"
grep -q "](plots/study.png)" "$W/study/report.md" || fail "the study figure is not on the page"
grep -q "](plots/study_energy.png)" "$W/study/report.md" || fail "the energy figure is not on the page"
[[ -s "$W/study/plots/study_energy.png" ]] || fail "no plots/study_energy.png"
! grep -Eq "(src|href)=\"(https?:|//)" "$W/study/report.html" || fail "study/report.html links off the page"
mkdir "$W/empty"
set +e; "$TOPPLE" report "$W/empty" > /dev/null 2>&1; rc=$?; set -e
[[ $rc -eq 2 ]] || fail "an empty folder gave exit code $rc"
echo "report: run and sweep pages, the study page, self-contained; empty folder refused: passed"
