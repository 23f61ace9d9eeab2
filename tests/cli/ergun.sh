#!/usr/bin/env bash
# The Ergun test of the coupling (issue 12; seed 2.6, PHYSICS.md 10a) run end to end on cases/ergun.toml (the
# 16,582-ball bed of cases/data/ergun_bed.csv, cut from a larger packing so that it fills the fluid box's section
# at a uniform porosity, 0.4514 between the planes; fixed; 8 x 8 x 30 cells), at three of its six velocities to
# keep CI short (0.5, 5 and 20 mm/s):
# - Gidaspow (Ergun's form in a dense bed): the drop within 5 % of the Ergun equation (Ergun 1952) with the bed's
#   mean porosity and Sauter diameter (PHYSICS.md 10a's acceptance; measured 2026-12-20: 0.988-0.994), and within
#   5 % of the Ergun equation applied to each column of cells with its void fractions (measured 0.980-0.987);
# - Di Felice (the paper's law): its ratio to the Ergun equation within 3 % of the one PHYSICS.md 10a computes for
#   a uniform bed at eps 0.45, d = 1 mm (its Di Felice and Ergun columns: 5.10/5.87, 52.81/62.38 and 255.9/298.9 at
#   these velocities; measured 0.991, 0.992, 0.986 of them), and within 3 % of the same law applied per cell column
#   (measured 0.978-0.984); that reference is itself checked against 10a's table in
#   tests/unit/test_scenario_ergun.cpp.
# ergun.csv has the contract's columns, and plots/ergun.png is drawn.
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
check() {  # check DIR COLUMN TOLERANCE LABEL [REFERENCES]: every row's COLUMN within TOLERANCE of its reference
  # (1 without REFERENCES; else the row's entry of the space-separated list), relative
  awk -F, -v col="$2" -v tol="$3" -v label="$4" -v refs="${5:-}" '
    BEGIN { nr = split(refs, ref, " ") }
    NR == 1 { for (k = 1; k <= NF; ++k) if ($k == col) c = k; next }
    { n++; r = nr ? ref[n] : 1; d = $c / r - 1; if (d < 0) d = -d
      printf "%s: U = %s m/s: %s %.4f, reference %.4f: %.4f\n", label, $1, col, $c, r, $c / r
      if (d > tol) bad++ }
    END { if (!c || n != 3 || (nr && nr != n) || bad) { print "FAIL: " label; exit 1 } }' "$1/ergun.csv"
}
check "$WORK/gidaspow" ratio 0.05 "Gidaspow against Ergun with the bed's porosity"
check "$WORK/gidaspow" ratio_columns 0.05 "Gidaspow against Ergun per cell column"
# PHYSICS.md 10a: Di Felice / Ergun at 0.5, 5, 20 mm/s on a uniform bed at eps 0.45
check "$WORK/difelice" ratio 0.03 "Di Felice against Ergun, beside PHYSICS.md 10a's ratio" \
  "$(awk 'BEGIN { printf "%.6f %.6f %.6f", 5.10 / 5.87, 52.81 / 62.38, 255.9 / 298.9 }')"
check "$WORK/difelice" ratio_law 0.03 "Di Felice against Di Felice per cell column"
[[ -s "$WORK/difelice/plots/ergun.png" ]] || { echo "FAIL: no plots/ergun.png"; exit 1; }
grep -q '"ergun"' "$WORK/difelice/summary.json" || { echo "FAIL: no ergun block in summary.json"; exit 1; }
echo "6 passed, 0 failed"
