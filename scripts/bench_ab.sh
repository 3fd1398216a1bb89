#!/usr/bin/env bash
# A/B of engine builds on the dense packing, one thread: each binary in turn, on each CPU in turn
# (shared hosts give their vCPUs unequal speeds, and a change is only seen side by side), best of
# ROUNDS. Prints the best round and the best whole run (the figure bench_lammps.sh compares).
# Usage: scripts/bench_ab.sh [-r ROUNDS] [-s STEPS] [-p PACKING] BINARY...
# PACKING (poured | lattice | a CSV from `bench --pour`) is passed as --packing to every binary;
# without it each binary times its own default (builds before 2026-12-12 had the lattice).
set -euo pipefail
rounds=3
steps=5000
packing=()
while getopts "r:s:p:" opt; do
  case $opt in
    r) rounds=$OPTARG ;;
    s) steps=$OPTARG ;;
    p) packing=(--packing "$OPTARG") ;;
    *) echo "usage: $0 [-r ROUNDS] [-s STEPS] [-p PACKING] BINARY..." >&2; exit 2 ;;
  esac
done
shift $((OPTIND - 1))
[ $# -ge 1 ] || { echo "usage: $0 [-r ROUNDS] [-s STEPS] [-p PACKING] BINARY..." >&2; exit 2; }
cpus=$(nproc)
declare -A best_round best_whole
for ((r = 0; r < rounds; ++r)); do
  for bin in "$@"; do
    for ((c = 0; c < cpus; ++c)); do
      out=$(OMP_NUM_THREADS=1 taskset -c "$c" "$bin" bench "${packing[@]}" --case dense --steps "$steps")
      round=$(grep "dense packing" <<<"$out" | sed -E 's/.*\( *([0-9.]+) ns each\).*/\1/')
      whole=$(grep "whole run" <<<"$out" | sed -E 's/.*\( *([0-9.]+) ns each\).*/\1/')
      best_round[$bin]=$(awk -v a="$round" -v b="${best_round[$bin]:-1e9}" 'BEGIN{print (a<b)?a:b}')
      best_whole[$bin]=$(awk -v a="$whole" -v b="${best_whole[$bin]:-1e9}" 'BEGIN{print (a<b)?a:b}')
    done
  done
done
for bin in "$@"; do
  echo "$bin: best round ${best_round[$bin]} ns, best whole run ${best_whole[$bin]} ns per particle-step"
done
