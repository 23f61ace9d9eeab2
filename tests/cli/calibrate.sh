#!/usr/bin/env bash
# `topple calibrate` runs a rock's specimens through the batch runner (scenario/batch.h: child processes, --jobs at
# a time) with their packings in a packing cache (RUN_DIR/packings, io/packing_file.h): a tiny calibration (30 x
# 30 x 60 mm prisms of cases/ucs.toml and cases/tension.toml, 2 specimens each, 2 rounds) writes its tables and
# packs each box once (the UCS and tension prisms of a seed share it). A specimen is an ordinary lab run: `topple
# run` of the lab case with the round's seed and micro values gives the same bits without the cache; with it
# too; a damaged cache file is refused with the reason.
set -euo pipefail
TOPPLE=$(realpath "$1"); SRC=$(realpath "$2")
W=$(mktemp -d "${TMPDIR:-/tmp}/topple_calibrate.XXXXXX"); trap 'rm -rf "$W"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
for t in ucs tension; do
  cat > "$W/${t}_small.toml" <<TOML
include = ["$SRC/cases/$t.toml"]
[lab]
width = 0.03
height = 0.06
platen_velocity = 0.012
[output]
plots = false
TOML
done
cat > "$W/cal.toml" <<TOML
[run]
name = "cal_small"
[calibration]
ucs_case = "ucs_small.toml"
tension_case = "tension_small.toml"
young_modulus = 2.4e9
poisson_ratio = 0.16
ucs = 5.6e6
tensile_strength = 1.4e6
tolerance = 0.001
max_iterations = 2
ucs_specimens = 2
tension_specimens = 2
TOML
rc=0
"$TOPPLE" calibrate "$W/cal.toml" --out "$W/c" --threads 1 --jobs 2 > "$W/out.txt" || rc=$?
[[ $rc -eq 4 ]] || fail "expected exit 4 (not calibrated to 0.1 % in 2 rounds), got $rc: $(tail -5 "$W/c/log.txt")"
for f in calibration.csv rounds.csv calibrated.toml round_01/specimens.csv round_02/specimens.csv; do
  [[ -s "$W/c/$f" ]] || fail "no $f"
done
[[ $(ls "$W/c/packings"/*.packing | wc -l) -eq 2 ]] || fail "expected 2 packings (2 seeds): $(ls "$W/c/packings")"
[[ $(wc -l < "$W/c/round_02/specimens.csv") -eq 5 ]] || fail "round 2: $(cat "$W/c/round_02/specimens.csv")"
grep -q "^tension,4,,,," "$W/c/round_02/specimens.csv" || fail "no tension specimen of seed 4"
# Round 2's micro values and its UCS specimen of seed 4, by hand: the same UCS to the bit, without the cache and with it.
sets=$(python3 - "$W/c/rounds.csv" <<'PY'
import csv, sys
r = list(csv.DictReader(open(sys.argv[1])))[1]
keys = {"contact.emod": "contact_emod", "contact.kratio": "contact_kratio", "bonds.emod": "bond_emod",
        "bonds.kratio": "bond_kratio", "bonds.tensile_strength": "bond_tensile_strength", "bonds.cohesion": "bond_cohesion"}
print(" ".join(f"--set {k}={r[v]}" for k, v in keys.items()))
PY
)
# shellcheck disable=SC2086
"$TOPPLE" run "$W/ucs_small.toml" --out "$W/u" --threads 1 --quiet --set run.seed=4 $sets > /dev/null || fail "the UCS run failed"
# shellcheck disable=SC2086
"$TOPPLE" run "$W/ucs_small.toml" --out "$W/uc" --threads 2 --quiet --set run.seed=4 $sets --packing-cache "$W/c/packings" \
  > /dev/null || fail "the UCS run with the cache failed"
python3 - "$W/c/round_02/specimens.csv" "$W/u/summary.json" "$W/uc/summary.json" <<'PY' || fail "the specimen differs"
import csv, json, sys
row = [r for r in csv.DictReader(open(sys.argv[1])) if r["test"] == "ucs" and r["seed"] == "4"][0]
for path in sys.argv[2:]:
    s = json.load(open(path))
    assert float(row["ucs"]) == s["ucs"] and float(row["young_modulus"]) == s["young_modulus"], (row, path, s["ucs"])
PY
cmp -s "$W/u/particles.csv" "$W/uc/particles.csv" || fail "the run with the cache ended with other balls"
python3 - "$W/u/summary.json" "$W/uc/summary.json" <<'PY' || fail "the packing report differs with the cache"
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:])
for k in ("packing_porosity", "packing_coordination"):
    assert a[k] == b[k] and a[k] > 0, (k, a[k], b[k])
PY
# A damaged packing file: refused, naming the file and the reason.
f=$(ls "$W/c/packings"/*.packing | head -1)
printf 'X' | dd of="$f" bs=1 seek=100 conv=notrunc status=none
for s in 3 4; do
  rc=0
  "$TOPPLE" run "$W/ucs_small.toml" --out "$W/bad$s" --quiet --set run.seed=$s --packing-cache "$W/c/packings" \
    > "$W/bad$s.txt" 2>&1 || rc=$?
  if [[ $rc -ne 0 ]]; then
    grep -q "corrupt: checksum mismatch" "$W/bad$s.txt" "$W/bad$s/log.txt" 2>/dev/null || fail "no reason: $(cat "$W/bad$s.txt")"
    exit 0
  fi
done
fail "the damaged packing file was used"
