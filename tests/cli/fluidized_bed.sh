#!/usr/bin/env bash
# Minimum fluidization of a free bed (issue 12; PHYSICS.md 10c; cases/fluidized_bed.toml: 1,500 glass spheres of
# d = 2 mm poured through water without friction into a dense bed (cases/data/fluidized_bed.csv, porosity 0.421),
# friction 0.3 restored, then a flow rising from 0 to 50 mm/s over 3 s), run with the Gidaspow law (Ergun's form
# in the dense bed):
# - the pressure drop's plateau carries the bed's buoyant weight per area, sum (m - rho_f V) g / A, within 2 %
#   (the momentum balance of the whole column; measured 2026-12-20: 0.989);
# - the minimum fluidization velocity, where a fit a U + b U^2 of the fixed bed's drops (below 0.7 of the
#   plateau, U > 8 mm/s) reaches the plateau, is within 10 % of the Ergun equation's (Ergun 1952) for the bed's
#   own porosity (measured on the snapshot at t = 0.9 s), solved for
#   150 mu U (1-e)^2/(e^3 d^2) + 1.75 rho U^2 (1-e)/(e^3 d) = (1-e)(rho_p - rho_f) g (measured 1.030);
# - and within 20 % of Wen & Yu's correlation (Wen & Yu 1966, PHYSICS.md 10c: 23.2 mm/s for this bed; it
#   assumes eps_mf 0.40-0.42, which this bed has; measured 1.187).
set -euo pipefail
TOPPLE=$1
SRC=$2
WORK=$(mktemp -d "${TMPDIR:-/tmp}/topple_fluidized.XXXXXX")
trap 'rm -rf "$WORK"' EXIT
"$TOPPLE" run "$SRC/cases/fluidized_bed.toml" --out "$WORK/bed" --quiet --threads 1 --set 'fluid.drag="gidaspow"' \
  --set output.plots=false > /dev/null
/usr/bin/python3 - "$WORK/bed" <<'PY'
import csv, math, re, struct, sys
import numpy as np
run = sys.argv[1]
rows = list(csv.DictReader(open(f"{run}/series.csv")))
t = np.array([float(r["fluid_time"]) for r in rows])
dp = np.array([float(r["pressure_drop_z"]) for r in rows])
u = 0.05 * np.minimum(t / 3.0, 1.0)
balls = list(csv.DictReader(open(f"{run}/particles.csv")))
rho_f, mu, g, area = 1000.0, 1e-3, 9.81, 0.024 ** 2
weight = sum((float(b["density"]) - rho_f) * 4 / 3 * math.pi * float(b["radius"]) ** 3 * g for b in balls) / area
plateau = float(np.median(dp[u > 0.045]))
# the bed's porosity at t = 0.9 s (a fixed bed): balls' volume under the 99th percentile of z + r, over the section
def vtp(path):
    b = open(path, "rb").read()
    h = b[:b.index(b"<AppendedData")].decode()
    d = b[b.index(b"_", b.index(b"<AppendedData")) + 1:]
    out = {}
    for m in re.finditer(r"<DataArray ([^>]*)/>", h):
        at = dict(re.findall(r'(\w+)="([^"]*)"', m.group(1)))
        if at.get("format") != "appended":
            continue
        off = int(at["offset"]); n = struct.unpack("<Q", d[off:off + 8])[0]
        a = np.frombuffer(d[off + 8:off + 8 + n], dtype={"Float64": "<f8", "Int64": "<i8", "Int32": "<i4"}[at["type"]])
        nc = int(at.get("NumberOfComponents", 1))
        out[at["Name"]] = a.reshape(-1, nc) if nc > 1 else a
    return out
s = vtp(f"{run}/snapshots/particles_000060000.vtp")
z, r = s["Points"][:, 2], s["radius"]
top = float(np.percentile(z + r, 99))
eps = 1 - float((4 / 3 * np.pi * r ** 3).sum()) / (area * top)
d = 2 * float(np.mean(r))
rho_p = float(balls[0]["density"])
a_e = 150 * mu * (1 - eps) ** 2 / (eps ** 3 * d * d)
b_e = 1.75 * rho_f * (1 - eps) / (eps ** 3 * d)
rhs = (1 - eps) * (rho_p - rho_f) * g
u_ergun = (-a_e + math.sqrt(a_e * a_e + 4 * b_e * rhs)) / (2 * b_e)
ar = rho_f * (rho_p - rho_f) * g * d ** 3 / mu ** 2
u_wen_yu = (math.sqrt(33.7 ** 2 + 0.0408 * ar) - 33.7) * mu / (rho_f * d)
fit = (u > 0.008) & (dp < 0.7 * plateau)
A = np.vstack([u[fit], u[fit] ** 2]).T
(a, b), *_ = np.linalg.lstsq(A, dp[fit], rcond=None)
u_mf = (-a + math.sqrt(a * a + 4 * b * plateau)) / (2 * b)
print(f"plateau {plateau:.2f} Pa, buoyant weight per area {weight:.2f} Pa: {plateau / weight:.4f}")
print(f"bed porosity at t = 0.9 s {eps:.4f} (bed top {1e3 * top:.2f} mm); U_mf {1e3 * u_mf:.2f} mm/s from {fit.sum()} "
      f"points; Ergun at that porosity {1e3 * u_ergun:.2f} mm/s ({u_mf / u_ergun:.4f}); Wen & Yu {1e3 * u_wen_yu:.2f} mm/s "
      f"({u_mf / u_wen_yu:.4f})")
ok = abs(plateau / weight - 1) < 0.02 and abs(u_mf / u_ergun - 1) < 0.10 and fit.sum() >= 5
ok = ok and abs(u_mf / u_wen_yu - 1) < 0.20
print("3 passed, 0 failed" if ok else "FAIL")
sys.exit(0 if ok else 1)
PY
