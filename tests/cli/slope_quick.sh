#!/usr/bin/env bash
# The quick dry slope (cases/slope_dry_quick.toml) runs to collapse: the gravity-increase protocol ends by
# its early stop with a collapse load, the crest has moved out of the slope (+x) by more than the early
# stop's 5 % of the height, the failure surface is fitted through the toppled columns' basal breaks and
# starts near the toe (the centrifuge tests: "the failure surface emanates from the slope toe", seed 3.1.4),
# and the run's files and plots are there. The collapse load's value is reported, not tested: it is a
# result (docs/VALIDATION.md "The dry slope").
set -euo pipefail
TOPPLE=$(realpath "$1"); SRC=$(realpath "$2")
W=$(mktemp -d "${TMPDIR:-/tmp}/topple_slope.XXXXXX"); trap 'rm -rf "$W"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
"$TOPPLE" run "$SRC/cases/slope_dry_quick.toml" --out "$W/q" --threads 1 --quiet > "$W/log.txt" || fail "the run failed: $(tail -5 "$W/log.txt")"
for f in stages.csv stage_last.csv failure_columns.csv cracks.csv summary.json plots/slope.png plots/slope_gauges.png \
         plots/slope_stages.png; do
  [[ -s "$W/q/$f" ]] || fail "no $f"
done
python3 - "$W/q" <<'PY' || fail "summary.json: $(head -c 3000 "$W/q/summary.json")"
import csv, json, sys
run = sys.argv[1]
s = json.load(open(run + "/summary.json"))
assert s["collapse_rule"] == "early_stop" and s["stage_cracking"] is True, (s["collapse_rule"], s["stage_cracking"])
assert isinstance(s["collapse_g"], float) and s["collapse_g"] > 1, s["collapse_g"]
h = s["slope"]["height"]
assert s["displacement_A"] > 0.05 * h, s["displacement_A"]
assert abs(s["bulk_unit_weight"] - 23.84) < 0.01, s["bulk_unit_weight"]  # 2430 kg/m3 at 9.81
f = s["failure_surface"]
assert f["ok"] and isinstance(s["failure_surface_angle_deg"], float), f
assert f["columns_used"] >= 5, f
# from the toe: the fitted line passes within 0.1 H of the toe's level there
assert abs(f["z_at_toe"] - s["slope"]["z_base"]) < 0.1 * h, (f["z_at_toe"], s["slope"]["z_base"])
assert s["failure_mode"] in ("flexural", "block", "block-flexure"), s["failure_mode"]
rows = list(csv.DictReader(open(run + "/stages.csv")))
assert len(rows) == s["stages"], (len(rows), s["stages"])
assert [r["status"] for r in rows[:-1]] == ["finished"] * (len(rows) - 1) and rows[-1]["status"] == "early_stop"
g = [float(r["g"]) for r in rows]
assert all(abs(b - a - 5.0) < 1e-9 for a, b in zip(g, g[1:])), g
assert float(rows[-1]["g"]) == s["collapse_g"]
print(f"collapse {s['collapse_g']:.0f} g, failure surface {s['failure_surface_angle_deg']:.2f} deg "
      f"({f['columns_used']} columns), mode {s['failure_mode']}, A {1e3 * s['displacement_A']:.1f} mm")
PY
