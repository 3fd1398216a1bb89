#!/usr/bin/env bash
# The three ways to run (README, "One machine, a cluster, one big run"), measured side by side on
# this machine, one thread per run:
#   1. granflow run and the same scene exported to LAMMPS (granflow export lammps), on
#      tests/data/lammps_export/small_dense.ini: ns per particle-step of each (LAMMPS's from its
#      loop time and the atom count of its thermo rows);
#   2. one sweep of 6 short points: serial (--jobs 1), side by side (--jobs 2) and over two MPI
#      ranks (mpirun -np 2): wall time of each.
# Usage: scripts/bench_paths.sh [BUILD_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
g="$build/apps/granflow"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export OMP_NUM_THREADS=1 OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
scene=tests/data/lammps_export/small_dense.ini

line=$("$g" run "$scene" -o "$work/gf.h5" --set run.threads=1 -q | grep "^simulated")
echo "granflow run: $line"
awk '{for (i = 1; i <= NF; ++i) if ($i ~ /particle-steps/) printf "granflow: %.1f ns per particle-step\n", 1e9 / $(i - 1)}' <<<"$line"
"$g" export lammps "$scene" -o "$work/deck" 2>/dev/null
(cd "$work/deck" && lmp -in in.granflow -log log.lammps -screen none)
/usr/bin/python3 - "$work/deck/log.lammps" <<'PY'
import sys
rows, on = [], False
for line in open(sys.argv[1]):
    p = line.split()
    if line.startswith("Step Time Atoms"):
        on = True
    elif on and line.startswith("Loop time"):
        loop = float(p[3])
        break
    elif on and len(p) == 4 and p[0].isdigit():
        rows.append((int(p[0]), int(p[2])))
steps = sum((b[0] - a[0]) * 0.5 * (a[1] + b[1]) for a, b in zip(rows, rows[1:]))
print(f"LAMMPS (serial): loop {loop:.1f} s, {steps:.3g} particle-steps: "
      f"{1e9 * loop / steps:.1f} ns per particle-step")
PY

vary=(--set contact.stiffness_scale=100 --set channel.height_m=0.1 --set inflow.fixed_n=0
      --set inflow.speed_m_s=2 --set run.duration_s=0.6 --set output.frame_interval_s=0.02
      --vary channel.exit_width_m=0.04,0.03,0.02,0.015,0.01,0.008 --keep observables -q)
timed() {
  local start end
  start=$(date +%s.%N)
  "$@" >/dev/null 2>&1
  end=$(date +%s.%N)
  awk -v a="$start" -v b="$end" 'BEGIN{printf "%.1f", b - a}'
}
serial=$(timed "$g" sweep data/scenes/huang2006.ini "${vary[@]}" --jobs 1 -o "$work/s1")
local2=$(timed "$g" sweep data/scenes/huang2006.ini "${vary[@]}" --jobs 2 -o "$work/s2")
mpi2=$(timed mpirun --oversubscribe -np 2 "$g" sweep data/scenes/huang2006.ini "${vary[@]}" -o "$work/s3")
echo "sweep of 6 points: serial ${serial} s, --jobs 2 ${local2} s, mpirun -np 2 ${mpi2} s"
awk -v s="$serial" -v l="$local2" -v m="$mpi2" \
  'BEGIN{printf "speed-up over serial: --jobs 2 %.2fx, mpirun -np 2 %.2fx (MPI / local %.2f)\n", s/l, s/m, l/m}'
