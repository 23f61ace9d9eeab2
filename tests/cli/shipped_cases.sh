#!/usr/bin/env bash
# Every file in cases/ is one a user can run as shipped: a case or a calibration case loads (`topple check`), a
# sweep file loads with its case (`topple sweep` refuses only the out-of-range --point asked here), and a fragment
# (a file without [run], such as rock_dry.toml) is included by some case. A case that a later change of a key
# or of a fragment broke is caught here rather than by its first user.
set -euo pipefail
TOPPLE=$(realpath "$1"); SRC=$(realpath "$2")
W=$(mktemp -d "${TMPDIR:-/tmp}/topple_cases.XXXXXX"); trap 'rm -rf "$W"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
n=0
for f in "$SRC"/cases/*.toml; do
  name=$(basename "$f")
  if grep -q '^\[sweep\]' "$f"; then
    rc=0
    "$TOPPLE" sweep "$f" --out "$W/sweep" --point 1000000 > "$W/out.txt" 2>&1 || rc=$?
    [[ $rc -eq 2 ]] && grep -q -- "--point 1000000: the sweep has" "$W/out.txt" || fail "$name: $(cat "$W/out.txt")"
  elif ! grep -q '^\[run\]' "$f"; then
    grep -lq "\"$name\"" "$SRC"/cases/*.toml || fail "$name: a fragment no case includes"
  else
    "$TOPPLE" check "$f" > /dev/null 2> "$W/err.txt" || fail "$name: $(cat "$W/err.txt")"
  fi
  n=$((n + 1))
done
[[ $n -gt 50 ]] || fail "only $n files in cases/"
