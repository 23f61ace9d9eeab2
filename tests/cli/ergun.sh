#!/usr/bin/env bash
# The Ergun test of the coupling (issue 12; seed 2.6, PHYSICS.md 10a) run end to end on cases/ergun.toml (the
# 15,802-ball bed of cases/data/ergun_bed.csv, fixed, 8 x 8 x 30 cells), at three of its six velocities to keep
# CI short (0.5, 5 and 20 mm/s):
# - Gidaspow (Ergun's form in a dense bed): the drop within 5 % of the Ergun equation applied to each column of
#   cells with its void fractions (measured 2026-12-20: 0.995-1.007);
# - Di Felice (the paper's law): within 3 % of the same law applied per cell column (measured 0.997-1.010); that
#   reference is itself checked against PHYSICS.md 10a's table in tests/unit/test_scenario_ergun.cpp.
# The drop against the Ergun equation with the bed's mean porosity is lower (0.85-0.90 with Gidaspow): the bed is
# looser at its sides (the mould's wall layer and the 0.4 mm gap to the box), and the flow takes them; it is
# reported, not asserted. ergun.csv has the contract's columns, and plots/ergun.png is drawn.
set -euo pipefail
TOPPLE=$1
SRC=$2
WORK=$(mktemp -d "${TMPDIR:-/tmp}/topple_ergun.XXXXXX")
trap 'rm -rf "$WORK"' EXIT
set_velocities=(--set 'ergun.velocities=[0.0005, 0.005, 0.02]')
"$TOPPLE" run "$SRC/cases/ergun.toml" --out "$WORK/gidaspow" --quiet "${set_velocities[@]}" \
  --set 'fluid.drag="gidaspow"' > /dev/null
"$TOPPLE" run "$SRC/cases/ergun.toml" --out "$WORK/difelice" --quiet "${set_velocities[@]}" > /dev/null
head -1 "$WORK/gidaspow/ergun.csv" | grep -q '^superficial_velocity,pressure_drop,ergun_pressure_drop,ratio,bed_porosity' ||
  { echo "FAIL: ergun.csv header"; head -1 "$WORK/gidaspow/ergun.csv"; exit 1; }
check() {  # check DIR COLUMN TOLERANCE LABEL: every row's COLUMN within TOLERANCE of 1
  awk -F, -v col="$2" -v tol="$3" -v label="$4" '
    NR == 1 { for (k = 1; k <= NF; ++k) if ($k == col) c = k; next }
    { n++; d = $c - 1; if (d < 0) d = -d; printf "%s: U = %s m/s: %s %.4f (whole-bed Ergun ratio %.4f)\n", label, $1, col, $c, $4
      if (d > tol) bad++ }
    END { if (!c || n != 3 || bad) { print "FAIL: " label; exit 1 } }' "$1/ergun.csv"
}
check "$WORK/gidaspow" ratio_columns 0.05 "Gidaspow against Ergun per cell column"
check "$WORK/difelice" ratio_law 0.03 "Di Felice against Di Felice per cell column"
[[ -s "$WORK/difelice/plots/ergun.png" ]] || { echo "FAIL: no plots/ergun.png"; exit 1; }
grep -q '"ergun"' "$WORK/difelice/summary.json" || { echo "FAIL: no ergun block in summary.json"; exit 1; }
echo "4 passed, 0 failed"
