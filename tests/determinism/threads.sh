#!/usr/bin/env bash
# 1 thread and 2 threads give bitwise identical particles.csv and series.csv (DESIGN.md "Determinism").
source "$(dirname "$0")/common.bash"
"$TOPPLE" run "$CASE" --out "$WORK/t1" --threads 1 --quiet > /dev/null
"$TOPPLE" run "$CASE" --out "$WORK/t2" --threads 2 --quiet > /dev/null
same_outputs "$WORK/t1" "$WORK/t2"
echo "1 passed, 0 failed"
