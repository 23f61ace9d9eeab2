#!/usr/bin/env bash
# A stop signal during the set-up (before step 0): the run ends with exit 130 and a log line naming the phase and
# saying there is nothing to resume, not by the signal's default action (exit 143, no word in the log). The
# paper-scale slope's packing (25,690 balls) takes far longer than the second this test waits.
set -euo pipefail
TOPPLE=$(realpath "$1"); SRC=$(realpath "$2")
W=$(mktemp -d "${TMPDIR:-/tmp}/topple_cli.XXXXXX"); trap 'rm -rf "$W"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
cd "$W"
"$TOPPLE" run "$SRC/cases/slope_dry.toml" --out run --threads 1 --quiet > out.txt 2>&1 &
pid=$!
# The handlers are installed right after the log's first line.
for _ in $(seq 600); do grep -q "topple run" run/log.txt 2> /dev/null && break; sleep 0.1; done
grep -q "topple run" run/log.txt 2> /dev/null || { kill -9 "$pid"; fail "the run wrote no log line in 60 s"; }
sleep 1
kill -TERM "$pid"
set +e; wait "$pid"; rc=$?; set -e
[[ $rc -eq 130 ]] || fail "exit $rc after SIGTERM in the set-up (expected 130)"
grep -q "stopped by signal 15 during the packing" run/log.txt || fail "the log does not name the set-up phase: $(tail -2 run/log.txt)"
grep -q "nothing to resume; run the case again" run/log.txt || fail "the log does not say that the run is to be started again"
[[ ! -e run/checkpoint ]] || fail "a checkpoint was written before step 0"
set +e; "$TOPPLE" resume run > resume.txt 2>&1; rc=$?; set -e
[[ $rc -ne 0 ]] || fail "resume of a run stopped in its set-up succeeded"
grep -q "has no checkpoint.*run its case again" resume.txt || fail "resume does not say how to start again: $(cat resume.txt)"
echo "1 passed, 0 failed"
