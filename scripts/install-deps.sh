#!/usr/bin/env bash
# Installs the Debian packages granflow builds and tests with. Runs as root on a fresh
# Debian 12 machine; a no-op (no apt-get call at all) when everything is already present.
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libeigen3-dev libfftw3-dev libgsl-dev libhdf5-dev hdf5-tools zlib1g-dev
  libboost-program-options-dev libgtest-dev libbenchmark-dev
  python3 python3-h5py python3-numpy
  # the figures of `granflow study`, `cg --maps` and `fit --plot` (tested in the suite)
  python3-matplotlib
  # ParaView (pvbatch) and MDAnalysis: the suite opens granflow's files with them
  paraview python3-paraview python3-mdanalysis
  # clang's libFuzzer and OpenMP runtime, for the fuzz targets (scripts/fuzz.sh)
  clang libclang-rt-14-dev libomp-dev
  # LAMMPS: the suite runs the deck of `granflow export lammps` (scripts/bench_lammps.sh too)
  lammps
  # Open MPI: `mpirun granflow sweep` (optional at build time; the suite tests it)
  libopenmpi-dev openmpi-bin
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if ((${#missing[@]} == 0)); then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
sudo_cmd=()
if [[ $(id -u) -ne 0 ]]; then sudo_cmd=(sudo); fi
"${sudo_cmd[@]}" apt-get update -qq
DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
