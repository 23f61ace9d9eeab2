#!/usr/bin/env bash
# The quick submerged slope under a flow (cases/slope_flow_quick.toml, seed section 4.1; issue 14) runs to
# collapse: the flow develops around the frozen slope at 1 g first (summary.json "flow"), then the
# gravity-increase protocol ends by its early stop with a collapse load. Checked against physics, not against
# a stored output:
#   - buoyancy (Archimedes; DESIGN.md "Physics conventions"): the fluid's buoyancy on the slope is
#     rho_f g times the balls' volume, at every stage, scaling with g as the centrifuge scales the water;
#   - the flow runs from the back of the slope to its face (seed 4.1), so its drag pushes the slope toward +x;
#   - the run's files and plots are there (stages.csv's fluid columns, plots/flow.png).
# The collapse load's value is reported, not tested: it is a result (docs/VALIDATION.md "The submerged slope").
set -euo pipefail
TOPPLE=$(realpath "$1"); SRC=$(realpath "$2")
W=$(mktemp -d "${TMPDIR:-/tmp}/topple_flow.XXXXXX"); trap 'rm -rf "$W"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
"$TOPPLE" run "$SRC/cases/slope_flow_quick.toml" --out "$W/q" --threads 1 --quiet > "$W/log.txt" || fail "the run failed: $(tail -5 "$W/log.txt")"
for f in stages.csv failure_columns.csv summary.json plots/slope.png plots/flow.png plots/fluid.png; do
  [[ -s "$W/q/$f" ]] || fail "no $f"
done
python3 - "$W/q" <<'PY' || fail "summary.json: $(head -c 3000 "$W/q/summary.json")"
import csv, json, sys
run = sys.argv[1]
s = json.load(open(run + "/summary.json"))
assert s["collapse_rule"] == "early_stop" and s["stage_cracking"] is True, (s["collapse_rule"], s["stage_cracking"])
assert isinstance(s["collapse_g"], float) and s["collapse_g"] > 1, s["collapse_g"]
flow = s["flow"]
assert flow["inflow"] is True and flow["inlet_velocity"] == 1.0, flow
assert flow["developed_time"] > 0 and flow["developed_steps"] >= 10, flow
sl = s["slope"]
H = sl["z_top"] - sl["z_base"]
area = sl["x_front"] * sl["z_base"] + sl["x_crest"] * H + 0.5 * (sl["x_toe"] - sl["x_crest"]) * H
solid_volume = s["solid_fraction"] * area * sl["thickness"]
rows = list(csv.DictReader(open(run + "/stages.csv")))
assert len(rows) == s["stages"], (len(rows), s["stages"])
for r in rows:
    g = float(r["g"]) * 9.81
    b = float(r["buoyancy_z"])
    assert abs(b - 1000.0 * g * solid_volume) < 1e-9 * b, (r["g"], b, 1000.0 * g * solid_volume)
first = rows[0]
assert float(first["g"]) == 1.0
assert float(first["drag_x"]) > 0, first["drag_x"]
print(f"collapse {s['collapse_g']:.0f} g, first crack {s['first_crack_g']} g, failure surface "
      f"{s['failure_surface_angle_deg']} deg, mode {s['failure_mode']}; flow developed {flow['developed_time']:.3g} s "
      f"({'steady' if flow['steady'] else 'not steady'}); drag on the slope at 1 g {float(first['drag_x']):.4g} N "
      f"(+x), buoyancy {float(first['buoyancy_z']):.4g} N")
PY
