#!/usr/bin/env bash
# The run directory: a non-empty one is never overwritten without --force; --steps and --set apply;
# `topple check` prints the resolved case and writes nothing; --help works on every command.
set -euo pipefail
TOPPLE=$(realpath "$1"); SRC=$(realpath "$2")
W=$(mktemp -d "${TMPDIR:-/tmp}/topple_cli.XXXXXX"); trap 'rm -rf "$W"' EXIT
CASE="$SRC/tests/determinism/granular_small.toml"
fail() { echo "FAIL: $*"; exit 1; }
cd "$W"
for c in "" run check resume; do "$TOPPLE" $c --help > /dev/null || fail "--help of '$c'"; done
"$TOPPLE" check "$CASE" > resolved.toml || fail "check"
grep -q "steps = 600" resolved.toml || fail "check does not print the resolved case"
[[ ! -e runs ]] || fail "check wrote a runs/ directory"
"$TOPPLE" run "$CASE" --steps 200 --set output.checkpoint_every=100 --set dem.local_damping=0.3 --quiet > /dev/null || fail "run"
[[ -f runs/determinism/summary.json ]] || fail "default run directory is not runs/<run.name>"
grep -q '"steps": 200' runs/determinism/summary.json || fail "--steps not applied"
grep -q "local_damping = 0.3" runs/determinism/case.resolved.toml || fail "--set not applied"
before=$(md5sum runs/determinism/particles.csv)
set +e; "$TOPPLE" run "$CASE" --steps 100 --quiet > out.txt 2>&1; rc=$?; set -e
[[ $rc -ne 0 ]] || fail "a non-empty run directory was overwritten without --force"
grep -q -- "--force" out.txt || fail "the refusal does not mention --force"
[[ "$(md5sum runs/determinism/particles.csv)" == "$before" ]] || fail "the old run was touched"
"$TOPPLE" run "$CASE" --steps 100 --force --quiet > /dev/null || fail "--force"
grep -q '"steps": 100' runs/determinism/summary.json || fail "--force did not rerun"
for f in series.csv particles.csv particles.pvd summary.json log.txt case.resolved.toml checkpoint/checkpoint.bin; do
  [[ -s runs/determinism/$f ]] || fail "missing $f"
done
ls runs/determinism/snapshots/*.vtp > /dev/null || fail "no snapshots"
echo "1 passed, 0 failed"
