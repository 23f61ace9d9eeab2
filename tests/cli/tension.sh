#!/usr/bin/env bash
# The direct tension test (cases/tension.toml, made small: a 30 x 30 x 60 mm prism, about 650 balls, grips of
# 6 mm): it runs past its peak, summary.json has tensile_strength, young_modulus and poisson_ratio in tension
# and specimen.test "tension", the stress-strain curve rises in tension, the cracks are mostly tensile
# (Potyondy & Cundall 2004, 3.3), the energy ledger closes with the grips' work booked (residual under 1 % of
# the input), and the plots are there. The values themselves are reported: the closed form of a lattice is
# validate_lab_tests.cpp's TensionOfALatticeMatchesTheClosedForm.
set -euo pipefail
TOPPLE=$(realpath "$1"); SRC=$(realpath "$2")
W=$(mktemp -d "${TMPDIR:-/tmp}/topple_tension.XXXXXX"); trap 'rm -rf "$W"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
"$TOPPLE" run "$SRC/cases/tension.toml" --out "$W/t" --threads 1 --quiet --set lab.width=0.03 --set lab.height=0.06 \
  --set lab.grip_length=0.006 --set lab.platen_velocity=0.003 > "$W/log.txt" || fail "the run failed: $(tail -5 "$W/log.txt")"
for f in stress_strain.csv cracks.csv summary.json plots/stress_strain.png plots/specimen.png; do
  [[ -s "$W/t/$f" ]] || fail "no $f"
done
python3 - "$W/t" <<'PY' || fail "summary.json: $(head -c 2000 "$W/t/summary.json")"
import csv, json, sys
run = sys.argv[1]
s = json.load(open(run + "/summary.json"))
assert s["specimen"]["test"] == "tension", s["specimen"]
assert s["peak_passed"] is True
assert s["tensile_strength"] > 0 and s["young_modulus"] > 0, (s["tensile_strength"], s["young_modulus"])
assert 0 < s["poisson_ratio"] < 0.5, s["poisson_ratio"]
assert s["cracks_tension"] > s["cracks_shear"], (s["cracks_tension"], s["cracks_shear"])
assert abs(s["energy"]["residual_relative"]) < 1e-2, s["energy"]
assert s["energy"]["wall_work"] > 0, s["energy"]  # the grips' work on the specimen
rows = list(csv.DictReader(open(run + "/stress_strain.csv")))
peak = max(float(r["stress"]) for r in rows)
assert abs(peak - s["tensile_strength"]) <= 1e-6 * peak, (peak, s["tensile_strength"])
print(f"small tension prism: sigma_t {s['tensile_strength']:.4g} Pa, E {s['young_modulus']:.4g} Pa, "
      f"nu {s['poisson_ratio']:.4f}, {s['cracks_tension']} tension / {s['cracks_shear']} shear cracks, "
      f"energy residual {s['energy']['residual_relative']:.2e}")
PY
echo "1 passed, 0 failed"
