#!/usr/bin/env bash
# `topple sweep`: a crossed sweep with seeds runs every point as an ordinary run directory, writes sweep.csv
# and the per-group statistics; running it again continues (done points are not rerun, a lost one is);
# --point K runs one point; a bad value is refused before anything runs.
set -euo pipefail
TOPPLE=$(realpath "$1"); SRC=$(realpath "$2")
W=$(mktemp -d "${TMPDIR:-/tmp}/topple_sweep.XXXXXX"); trap 'rm -rf "$W"' EXIT
S="$SRC/tests/cli/data/sweep_small_sweep.toml"
fail() { echo "FAIL: $*"; exit 1; }
"$TOPPLE" sweep "$S" --out "$W/s" --jobs 2 > "$W/out1.txt" || fail "the sweep failed: $(cat "$W/out1.txt")"
[[ $(ls -d "$W"/s/point_* | wc -l) -eq 8 ]] || fail "expected 8 point directories"
[[ $(grep -c ",done," "$W/s/sweep.csv") -eq 8 ]] || fail "sweep.csv: not 8 done rows: $(cat "$W/s/sweep.csv")"
head -1 "$W/s/sweep.csv" | grep -q "^point,contact.friction,dem.local_damping,seed,status,collapse_g,failure_surface_angle_deg,failure_mode,wall_seconds,first_crack_g,damaged_zone_height,crack_band_angle_deg,displacement_collapse_g$" \
  || fail "sweep.csv header: $(head -1 "$W/s/sweep.csv")"
# Each point is the case with its overrides and its seed.
grep -q "local_damping = 0.3" "$W/s/point_007/case.resolved.toml" || fail "point 7 has not damping 0.3"
grep -q "friction = 0.5" "$W/s/point_007/case.resolved.toml" || fail "point 7 has not friction 0.5"
grep -q "seed = 8" "$W/s/point_007/case.resolved.toml" || fail "point 7 has not seed 7 + 1"
grep -q "seed = 7" "$W/s/point_006/case.resolved.toml" || fail "point 6 has not seed 7"
# Seeds differ: the two seeds of a group give different balls.
! cmp -s "$W/s/point_000/particles.csv" "$W/s/point_001/particles.csv" || fail "two seeds gave the same run"
python3 - "$W/s/summary.json" <<'PY' || fail "summary.json groups"
import json, sys
s = json.load(open(sys.argv[1]))
assert s["points"] == 8 and s["points_done"] == 8, s
assert len(s["groups"]) == 4, s["groups"]
assert s["groups"][3]["values"] == {"dem.local_damping": 0.3, "contact.friction": 0.5}, s["groups"][3]
assert all(g["points_done"] == 2 and g["wall_seconds"]["count"] == 2 for g in s["groups"])
PY
# Again: nothing to run. Then a point lost: only it runs, and gives the same bits as before.
"$TOPPLE" sweep "$S" --out "$W/s" > "$W/out2.txt"
grep -q "(0 to run now)" "$W/out2.txt" || fail "the second run reran points: $(cat "$W/out2.txt")"
cp "$W/s/point_005/particles.csv" "$W/p5.csv"
rm -rf "$W/s/point_005"
"$TOPPLE" sweep "$S" --out "$W/s" > "$W/out3.txt"
grep -q "(1 to run now)" "$W/out3.txt" || fail "a lost point was not rerun alone: $(cat "$W/out3.txt")"
cmp -s "$W/p5.csv" "$W/s/point_005/particles.csv" || fail "the rerun point differs"
# --point K on a fresh folder runs that point only.
"$TOPPLE" sweep "$S" --out "$W/one" --point 3 > /dev/null
[[ -f "$W/one/point_003/summary.json" && ! -e "$W/one/point_002" ]] || fail "--point 3 ran other points"
[[ $(grep -c ",pending," "$W/one/sweep.csv") -eq 7 ]] || fail "--point: the other points should be pending"
# --results R: a study growing over sessions. Points finished now leave their small files in R (no
# snapshots, no checkpoint) and the tables there; a fresh run folder with R then has nothing to run, and
# its tables count R's points as done.
"$TOPPLE" sweep "$S" --out "$W/r1" --point 2 --results "$W/R" > /dev/null
[[ -f "$W/R/point_002/summary.json" && -f "$W/R/point_002/case.resolved.toml" && ! -e "$W/R/point_002/snapshots" \
   && ! -e "$W/R/point_002/checkpoint" ]] || fail "--results: point 2's small files are not in R: $(ls -R "$W/R")"
[[ -f "$W/R/sweep.csv" && -f "$W/R/summary.json" ]] || fail "--results: no tables in R"
"$TOPPLE" sweep "$S" --out "$W/r2" --results "$W/R" > "$W/r2.txt"
grep -q "(7 to run now)" "$W/r2.txt" || fail "--results: R's point was rerun: $(cat "$W/r2.txt")"
[[ ! -e "$W/r2/point_002" ]] || fail "--results: point 2 ran again"
[[ $(grep -c ",done," "$W/R/sweep.csv") -eq 8 ]] || fail "--results: R's sweep.csv: $(cat "$W/R/sweep.csv")"
cmp -s "$W/R/point_005/summary.json" "$W/r2/point_005/summary.json" || fail "--results: point 5 not kept in R"
# SIGTERM: the running point checkpoints and stops, the sweep writes its tables and exits 130, and the points it
# had not started stay pending (it once waited forever for them).
cat > "$W/long_sweep.toml" <<EOF
[sweep]
case = "$SRC/tests/cli/data/sweep_small.toml"
seeds = 2
threads = 1
[sweep.vary]
"run.steps" = [200000000]
EOF
"$TOPPLE" sweep "$W/long_sweep.toml" --out "$W/long" --jobs 1 > "$W/long.txt" 2>&1 &
pid=$!
for _ in $(seq 1 300); do grep -q "walls, timestep" "$W/long/point_000/log.txt" 2> /dev/null && break; sleep 0.1; done
sleep 1
kill -TERM "$pid"
for _ in $(seq 1 300); do kill -0 "$pid" 2> /dev/null || break; sleep 0.1; done
if kill -0 "$pid" 2> /dev/null; then kill -9 "$pid"; fail "the sweep did not stop within 30 s of SIGTERM"; fi
set +e; wait "$pid"; rc=$?; set -e
[[ $rc -eq 130 ]] || fail "an interrupted sweep exited $rc: $(cat "$W/long.txt")"
grep -q "^0,200000000,7,interrupted," "$W/long/sweep.csv" || fail "point 0 not interrupted: $(cat "$W/long/sweep.csv")"
grep -q "^1,200000000,8,pending," "$W/long/sweep.csv" || fail "point 1 not pending: $(cat "$W/long/sweep.csv")"
[[ -f "$W/long/point_000/checkpoint/checkpoint.bin" && ! -e "$W/long/point_001" ]] \
  || fail "the interrupted point has no checkpoint, or the next one started"
# A bad value: refused (exit 2), naming the key, before any folder is made.
set +e; "$TOPPLE" sweep "$SRC/tests/cli/data/sweep_bad_value.toml" --out "$W/bad" > "$W/bad.txt" 2>&1; rc=$?; set -e
[[ $rc -eq 2 ]] || fail "a bad sweep exited $rc"
grep -q "local_damping" "$W/bad.txt" || fail "the refusal does not name the key: $(cat "$W/bad.txt")"
# ... at the line of its list, with the case's own reason.
grep -q "sweep_bad_value.toml:6: key 'sweep.vary.\"dem.local_damping\"': point 1 .*value 1.5 is out of range" "$W/bad.txt" ||
  fail "the refusal does not point at the list's line: $(cat "$W/bad.txt")"
[[ ! -e "$W/bad" ]] || fail "a refused sweep made its folder"
echo "sweep: 8 points, continue, rerun of a lost point (bitwise), --point, --results, SIGTERM, refusal: passed"
