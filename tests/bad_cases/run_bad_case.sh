#!/usr/bin/env bash
# Usage: run_bad_case.sh TOPPLE_BINARY CASE
#
# A bad case is a small complete case that is wrong in one way; its first line is
#   # expect: REGEX
# (an extended regular expression). `TOPPLE_BINARY check CASE`, run in a fresh empty folder, must
#   - refuse it: exit code not 0, and below 128 (128 and above is a crash: a signal),
#   - say why: stderr matches REGEX,
#   - write nothing: no runs/ folder or other file in the working folder, nor next to the case.
set -u

if [ $# -ne 2 ]; then
    echo "usage: $0 TOPPLE_BINARY CASE" >&2
    exit 2
fi
topple=$(realpath "$1")
case_file=$(realpath "$2")
if [ ! -x "$topple" ]; then
    echo "FAIL: no topple binary at $1" >&2
    exit 1
fi
expect=$(head -n 1 "$case_file" | sed -n 's/^# expect: //p')
if [ -z "$expect" ]; then
    echo "FAIL: the first line of $case_file must be '# expect: REGEX'" >&2
    exit 1
fi

work=$(mktemp -d)        # the working folder topple runs in: must stay empty
capture=$(mktemp -d)     # its stdout and stderr, kept out of the working folder
trap 'rm -rf "$work" "$capture"' EXIT
case_dir=$(dirname "$case_file")
runs_before=$([ -e "$case_dir/runs" ] && echo yes || echo no)

(cd "$work" && timeout 60 "$topple" check "$case_file" >"$capture/stdout" 2>"$capture/stderr")
rc=$?

fail() {
    echo "FAIL: $case_file: $1" >&2
    echo "--- exit code: $rc" >&2
    echo "--- stderr:" >&2
    cat "$capture/stderr" >&2
    echo "--- stdout:" >&2
    head -c 4000 "$capture/stdout" >&2
    exit 1
}

[ "$rc" -ne 0 ] || fail "accepted (exit code 0); expected it to be refused"
[ "$rc" -ne 124 ] || fail "timed out after 60 s"
[ "$rc" -lt 128 ] || fail "crashed (exit code $rc = signal $((rc - 128)))"
grep -Eq -e "$expect" "$capture/stderr" || fail "stderr does not match /$expect/"
if [ -n "$(ls -A "$work")" ]; then
    fail "wrote into the working folder: $(ls -A "$work" | tr '\n' ' ')"
fi
if [ "$runs_before" = no ] && [ -e "$case_dir/runs" ]; then
    fail "created $case_dir/runs"
fi
echo "ok: $(basename "$case_file") refused with exit code $rc"
