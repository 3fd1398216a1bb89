#!/usr/bin/env bash
# Side-by-side throughput of granflow and LAMMPS (Debian package `lammps`, serial) on the same
# settled dense packing of 3000 grains in the closed paper channel, same law, same dt.
# Usage: scripts/bench_lammps.sh [BUILD_DIR] [STEPS] [PACKING]
# PACKING is granflow bench's --packing: poured (the default: data/bench/dense_poured_3000.csv),
# lattice (a hexagonal lattice that keeps ringing while it is timed), or a CSV from `bench --pour`.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
steps=${2:-5000}
packing=()
[ -n "${3:-}" ] && packing=(--packing "$3")
command -v lmp >/dev/null || bash scripts/install-deps.sh
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

line=$("$build/apps/granflow" bench "${packing[@]}" --export-lammps "$work/dense.data")
dt=$(sed -E 's/.*dt = ([0-9.e+-]+) s.*/\1/' <<<"$line")
echo "$line"

OMP_NUM_THREADS=1 lmp -in bench/lammps_dense.in -var DATA "$work/dense.data" -var STEPS "$steps" \
  -var DT "$dt" -log "$work/log.lammps" -screen none
loop=$(grep -E "^Loop time of" "$work/log.lammps")
lmp_seconds=$(awk '{print $4}' <<<"$loop")
lmp_atoms=$(awk '{print $12}' <<<"$loop")
lmp_rate=$(awk -v s="$lmp_seconds" -v n="$lmp_atoms" -v k="$steps" 'BEGIN{printf "%.4g", n*k/s}')
echo "LAMMPS (serial): $loop"
echo "LAMMPS (serial): $lmp_rate particle-steps/s ($(awk -v r="$lmp_rate" 'BEGIN{printf "%.1f", 1e9/r}') ns each)"

out=$("$build/apps/granflow" bench "${packing[@]}" --case dense --steps "$steps")
echo "$out"
# The whole run (all rounds: the same steps from the same state as LAMMPS's run), not the best
# round: the lattice gains contacts while it is timed, so its first rounds are the cheapest.
whole=$(grep -A2 "dense packing" <<<"$out" | grep "whole run")
gf_one=$(sed -E 's/.*1 thread: +([0-9.e+-]+) particle-steps.*/\1/' <<<"$whole")
gf_all=$(sed -nE 's/.*threads: +([0-9.e+-]+) \/s.*/\1/p' <<<"$whole")
gf_all=${gf_all:-$gf_one}  # one thread available: bench times no team
awk -v g="$gf_one" -v a="$gf_all" -v l="$lmp_rate" 'BEGIN{
  printf "ratio granflow/LAMMPS, 1 core: %.2f   (granflow all cores vs LAMMPS 1 core: %.2f)\n", g/l, a/l}'
