#!/usr/bin/env bash
# A UCS run (cases/ucs.toml made small: a 30 x 30 x 60 mm prism, about 650 balls) writes E and nu from the gauge (the
# middle half of the height, as an extensometer; also as young_modulus_gauge, poisson_ratio_gauge), the platens' beside
# them (young_modulus_platens, poisson_ratio_platens), and UCS,
# the gauge's strains in stress_strain.csv, and its plots. On a packing the gauge reads a stiffer rock than the
# platens, whose strain holds the loose layers under them (docs/VALIDATION.md "The UCS gauge"); the closed form
# of a lattice is validate_lab_tests.cpp's UcsGaugeOfALatticeMatchesTheClosedForm.
set -euo pipefail
TOPPLE=$(realpath "$1"); SRC=$(realpath "$2")
W=$(mktemp -d "${TMPDIR:-/tmp}/topple_ucs.XXXXXX"); trap 'rm -rf "$W"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
"$TOPPLE" run "$SRC/cases/ucs.toml" --out "$W/u" --threads 1 --quiet --set lab.width=0.03 --set lab.height=0.06 \
  --set lab.platen_velocity=0.012 > "$W/log.txt" || fail "the run failed: $(tail -5 "$W/log.txt")"
for f in stress_strain.csv cracks.csv summary.json plots/stress_strain.png plots/specimen.png; do
  [[ -s "$W/u/$f" ]] || fail "no $f"
done
python3 - "$W/u" <<'PY' || fail "summary.json: $(head -c 2000 "$W/u/summary.json")"
import csv, json, sys
run = sys.argv[1]
s = json.load(open(run + "/summary.json"))
assert s["specimen"]["test"] == "ucs" and s["peak_passed"] is True, s["specimen"]
for k in ("young_modulus", "poisson_ratio", "ucs", "young_modulus_platens", "poisson_ratio_platens"):
    assert isinstance(s[k], float) and s[k] > 0, (k, s[k])
# E and nu are the gauge's, also under their _gauge names; the platens' beside them read a softer rock
assert s["moduli_from"] == "gauge", s["moduli_from"]
assert s["young_modulus_gauge"] == s["young_modulus"] and s["poisson_ratio_gauge"] == s["poisson_ratio"], s
assert 0 < s["poisson_ratio"] < 0.5, s["poisson_ratio"]
assert s["young_modulus"] > s["young_modulus_platens"], (s["young_modulus"], s["young_modulus_platens"])
# The cracks before the peak near the ends: a share, of a count no larger than the cracks at the end, and the
# same count as cracks.csv's rows up to the peak (the step of stress_strain.csv's highest stress).
assert 0 <= s["end_zone_crack_fraction"] <= 1, s["end_zone_crack_fraction"]
assert 0 < s["cracks_before_peak"] <= s["cracks_tension"] + s["cracks_shear"], s["cracks_before_peak"]
curve = list(csv.DictReader(open(run + "/stress_strain.csv")))
peak_step = int(max(curve, key=lambda r: float(r["stress"]))["step"])
cracks = list(csv.DictReader(open(run + "/cracks.csv")))
assert sum(1 for c in cracks if int(c["step"]) <= peak_step) == s["cracks_before_peak"], (peak_step, len(cracks))
rows = list(csv.DictReader(open(run + "/stress_strain.csv")))
assert "gauge_axial_strain" in rows[0] and "gauge_lateral_strain" in rows[0], list(rows[0])
assert max(float(r["gauge_axial_strain"]) for r in rows) > 0
print(f"small UCS prism: E {s['young_modulus']:.4g} Pa (platens {s['young_modulus_platens']:.4g}), nu "
      f"{s['poisson_ratio']:.4f} (platens {s['poisson_ratio_platens']:.4f}), UCS {s['ucs']:.4g} Pa; "
      f"{s['cracks_before_peak']} cracks before the peak, {100 * s['end_zone_crack_fraction']:.0f} % near the ends")
PY
# Where the prism cracks (docs/VALIDATION.md "The platens' friction"). Under uniaxial stress the body is loaded
# uniformly, so its cracks before the peak belong anywhere in it: the two end zones (an eighth of the height each)
# hold a quarter of the volume, and the issue's bound is 40 % of the cracks there. With frictionless platens the
# layer of balls on each platen is wedged apart by the layer above (nothing holds it sideways) and breaks first:
# the same prism then cracks from its ends.
"$TOPPLE" run "$SRC/cases/ucs.toml" --out "$W/f0" --threads 1 --quiet --set lab.width=0.03 --set lab.height=0.06 \
  --set lab.platen_velocity=0.012 --set lab.platen_friction=0 > "$W/log0.txt" || fail "the frictionless run failed"
python3 - "$W/u" "$W/f0" <<'PY' || fail "end zones"
import json, sys
rough, smooth = (json.load(open(d + "/summary.json")) for d in sys.argv[1:])
print(f"cracks before the peak near the ends: platens' friction 0.2 {100 * rough['end_zone_crack_fraction']:.0f} % "
      f"(UCS {rough['ucs']:.4g} Pa), frictionless {100 * smooth['end_zone_crack_fraction']:.0f} % (UCS {smooth['ucs']:.4g} Pa)")
assert rough["end_zone_crack_fraction"] <= 0.40, rough["end_zone_crack_fraction"]
assert smooth["end_zone_crack_fraction"] > 0.5, smooth["end_zone_crack_fraction"]
assert smooth["ucs"] < rough["ucs"], (smooth["ucs"], rough["ucs"])
PY
echo "1 passed, 0 failed"
