#!/usr/bin/env bash
# MPI with 2 ranks (one thread each; rank 0 runs points too) against 2 threads in one process,
# on the same 16 runs of 30 s: the ratio of wall times, best of 3 each, interleaved so that a
# change in the machine's load hits both. Goal: threads / MPI >= 0.9.
#   bench/sweep/mpi_vs_threads.sh build-dir
set -euo pipefail
build=${1:-build}
exe="$build/tracklab"
[ -x "$exe" ] || { echo "no $exe: build the tracklab target first" >&2; exit 1; }
mpirun=$(command -v mpirun) || { echo "no mpirun: install openmpi-bin" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
args=(sweep --config "$(dirname "$0")/../../worlds/paper-square.yaml" --controllers lacr --grid controller.k_x=0.8:0.9:16 --set duration=30
      --keep none --no-plots)
now() { date +%s.%N; }
best_threads=1e9 best_mpi=1e9
for i in 1 2 3; do
  t0=$(now); "$exe" "${args[@]}" --jobs 2 --out "$tmp/t$i" >/dev/null; t1=$(now)
  "$mpirun" --allow-run-as-root --oversubscribe -n 2 "$exe" "${args[@]}" --jobs 1 \
    --out "$tmp/m$i" >/dev/null
  t2=$(now)
  cmp -s "$tmp/t$i/runs.csv" "$tmp/m$i/runs.csv" || { echo "runs.csv differ" >&2; exit 1; }
  best_threads=$(echo "$t1 - $t0" | bc -l | awk -v b="$best_threads" '{print ($1 < b ? $1 : b)}')
  best_mpi=$(echo "$t2 - $t1" | bc -l | awk -v b="$best_mpi" '{print ($1 < b ? $1 : b)}')
done
printf '  2 threads  %.3f s\n  2 ranks    %.3f s (mpirun start-up included)\n' \
  "$best_threads" "$best_mpi"
awk -v t="$best_threads" -v m="$best_mpi" \
  'BEGIN { printf "  MPI 2 ranks / 2 threads speed  %.3f x (goal >= 0.9)\n", t / m }'
