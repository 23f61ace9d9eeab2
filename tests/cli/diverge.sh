#!/usr/bin/env bash
# A run that goes wrong stops with the step and the ball id; the last checkpoint on disk is the last good
# state (the last periodic one, here every 1,000 steps): here a ball falls out of a domain that has no
# floor. Exit code 3; resumed from that checkpoint the run replays the same divergence.
set -euo pipefail
TOPPLE=$1
W=$(mktemp -d "${TMPDIR:-/tmp}/topple_cli.XXXXXX"); trap 'rm -rf "$W"' EXIT
cat > "$W/fall.toml" <<'CASE'
[run]
name = "fall"
steps = 40000
[domain]
min = [0.0, 0.0, 0.0]
max = [0.1, 0.1, 0.1]
[materials.rock]
density = 2500.0
[particles]
source = "generate"
method = "deposition"
material = "rock"
count = 10
radius_min = 2e-3
radius_max = 3e-3
region_min = [0.02, 0.02, 0.02]
region_max = [0.08, 0.08, 0.08]
[contact]
kn = 1e5
ks = 5e4
[dem]
timestep = 1e-5
[output]
series_every = 100
plots = false
CASE
set +e; "$TOPPLE" run "$W/fall.toml" --out "$W/run" --checkpoint-every 1000 --quiet > "$W/out.txt" 2>&1; rc=$?; set -e
[[ $rc -eq 3 ]] || { echo "FAIL: exit code $rc, expected 3"; cat "$W/out.txt"; exit 1; }
diag=$(grep -Eo "diverged at step [0-9]+ \(ball id [0-9]+\).*left the domain" "$W/out.txt") || { echo "FAIL: no diagnosis"; cat "$W/out.txt"; exit 1; }
[[ -f "$W/run/checkpoint/checkpoint.bin" ]] || { echo "FAIL: no checkpoint of the last good state"; exit 1; }
step=$(echo "$diag" | sed -E 's/diverged at step ([0-9]+).*/\1/')
good=$(grep -Eo "last good state is the last checkpoint, of step [0-9]+" "$W/run/log.txt" | grep -Eo "[0-9]+$") ||
    { echo "FAIL: the log does not name the last good state's step"; cat "$W/run/log.txt"; exit 1; }
(( good < step && step - good <= 1000 && good % 1000 == 0 )) ||
    { echo "FAIL: the last good state is of step $good, the divergence at step $step"; exit 1; }
set +e; "$TOPPLE" resume "$W/run" --quiet > "$W/resume.txt" 2>&1; rc=$?; set -e
[[ $rc -eq 3 ]] || { echo "FAIL: the resumed run exited with $rc, expected 3"; cat "$W/resume.txt"; exit 1; }
grep -qF "$diag" "$W/resume.txt" || { echo "FAIL: the resumed run did not replay the divergence ($diag)"; cat "$W/resume.txt"; exit 1; }
echo "1 passed, 0 failed"
