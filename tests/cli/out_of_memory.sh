#!/usr/bin/env bash
# A run that runs out of memory in its set-up says so in log.txt (and on the console) and exits 1, instead of
# main's bare "error: std::bad_alloc" with nothing in the run's log. The process is limited to 400 MB of
# address space (ulimit -v), and cases/ergun.toml on 100^3 fluid cells asks for about 700 MB (700 bytes a cell),
# which the case check lets through on any machine of more than 0.7 GB.
set -euo pipefail
TOPPLE=$(realpath "$1"); SRC=$(realpath "$2")
W=$(mktemp -d "${TMPDIR:-/tmp}/topple_cli.XXXXXX"); trap 'rm -rf "$W"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
cd "$W"
# AddressSanitizer reserves terabytes of address space: under it no ulimit -v can stand for the machine's memory.
if ldd "$TOPPLE" 2> /dev/null | grep -q libasan; then echo "skipped: an AddressSanitizer build"; exit 0; fi
set +e
(ulimit -v 400000; exec "$TOPPLE" run "$SRC/cases/ergun.toml" --set "fluid.cells=[100, 100, 100]" --out run --threads 1 --quiet) > out.txt 2>&1
rc=$?
set -e
[[ $rc -eq 1 ]] || fail "exit $rc (expected 1): $(tail -3 out.txt)"
grep -q "error: out of memory (std::bad_alloc) at step 0" run/log.txt || fail "log.txt does not say it ran out of memory: $(tail -2 run/log.txt)"
grep -q "error: out of memory" out.txt || fail "the console does not say it ran out of memory"
echo "1 passed, 0 failed"
