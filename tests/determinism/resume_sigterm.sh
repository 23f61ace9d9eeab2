#!/usr/bin/env bash
# SIGTERM writes a checkpoint and exits cleanly (exit code 130) saying how to resume; the resumed run
# ends bitwise identical to an uninterrupted one. A corrupt, truncated or foreign checkpoint is refused.
source "$(dirname "$0")/common.bash"
"$TOPPLE" run "$CASE" --out "$WORK/full" --threads 1 --quiet > /dev/null
"$TOPPLE" run "$CASE" --out "$WORK/term" --threads 2 --quiet > "$WORK/term.log" &
pid=$!
wait_for_checkpoint "$WORK/term" "$pid"
kill -TERM "$pid"
set +e; wait "$pid"; rc=$?; set -e
[[ $rc -eq 130 ]] || { echo "FAIL: exit code $rc after SIGTERM, expected 130"; cat "$WORK/term.log"; exit 1; }
grep -q "topple resume" "$WORK/term.log" || { echo "FAIL: no resume hint"; cat "$WORK/term.log"; exit 1; }
cp -r "$WORK/term" "$WORK/bad"
"$TOPPLE" resume "$WORK/term" --threads 1 --quiet > /dev/null
same_outputs "$WORK/full" "$WORK/term"

# Damaged checkpoints: each refused with exit code 2 and a reason.
ck="$WORK/bad/checkpoint/checkpoint.bin"
cp "$ck" "$WORK/good.bin"
refuse() {  # refuse REGEX: resume must fail with a message matching REGEX
  set +e; "$TOPPLE" resume "$WORK/bad" --quiet > "$WORK/out.txt" 2>&1; rc=$?; set -e
  [[ $rc -eq 2 ]] || { echo "FAIL: resume of a damaged checkpoint gave exit code $rc"; cat "$WORK/out.txt"; exit 1; }
  grep -Eq "$1" "$WORK/out.txt" || { echo "FAIL: message does not match '$1':"; cat "$WORK/out.txt"; exit 1; }
  cp "$WORK/good.bin" "$ck"
}
head -c 1000 "$WORK/good.bin" > "$ck"; refuse "truncated"
printf 'X' | dd of="$ck" bs=1 seek=5000 conv=notrunc 2>/dev/null; refuse "checksum"
printf 'NOTTOPPLE...........................' > "$ck"; refuse "not a Topple checkpoint"
printf '\x07' | dd of="$ck" bs=1 seek=8 conv=notrunc 2>/dev/null; refuse "version"
rm "$ck"; refuse "cannot read"
echo "1 passed, 0 failed"
