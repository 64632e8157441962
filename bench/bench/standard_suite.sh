#!/usr/bin/env bash
# The standard suite for three controllers (lacr, lacr-kinematic, pi) on --jobs 2: its wall time,
# runs per hour per core, and the statistics' share of the wall time (a ratio within the run;
# goal < 1 %). Wall time on a shared machine shows the others' load: run it on an idle one.
#   bench/bench/standard_suite.sh build-dir [suite.yaml]
set -euo pipefail
build=${1:-build}
suite=${2:-$(dirname "$0")/../../worlds/bench/standard.yaml}
exe="$build/tracklab"
[ -x "$exe" ] || { echo "no $exe: build the tracklab target first" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
now() { date +%s.%N; }
# CPU seconds of the command and its worker processes, beside the wall time: on a loaded
# machine the wall time shows the others' load, the CPU time much less so.
TIMEFORMAT='%U %S'
t0=$(now)
{ time "$exe" bench --suite "$suite" --controllers lacr,lacr-kinematic,pi --jobs 2 --no-plots \
  --out "$tmp/b" >"$tmp/out.txt"; } 2>"$tmp/time.txt"
t1=$(now)
cpu=$(tail -1 "$tmp/time.txt" | awk '{print $1 + $2}')
runs=$(($(wc -l <"$tmp/b/runs.csv") - 1))
wall=$(echo "$t1 - $t0" | bc -l)
stats=$(sed -n 's/^statistics: \([0-9.e+-]*\) s of.*/\1/p' "$tmp/out.txt")
printf '  %d runs in %.1f s on 2 worker threads\n' "$runs" "$wall"
awk -v r="$runs" -v w="$wall" 'BEGIN { printf "  %.0f runs per hour per core (wall time / 2 cores)\n", r / (w / 3600) / 2 }'
awk -v r="$runs" -v c="$cpu" 'BEGIN { printf "  %.0f runs per CPU hour (%.1f CPU s)\n", r / (c / 3600), c }'
echo "  load average: $(cut -d' ' -f1-3 /proc/loadavg)"
awk -v s="$stats" -v w="$wall" 'BEGIN { printf "  statistics %.3g s: %.3f %% of the wall time (goal < 1 %%)\n", s, 100 * s / w }'
sed -n '/^| rank/,/^$/p' "$tmp/b/leaderboard.md"
