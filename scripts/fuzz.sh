#!/usr/bin/env bash
# Builds the libFuzzer targets of the input readers with clang (AddressSanitizer and
# UndefinedBehaviorSanitizer on) and runs each for a fixed number of inputs from a fixed seed, so
# a run is repeatable: scripts/fuzz.sh [RUNS]. A crash stops with the input that caused it
# (build-fuzz/crash-*); copy it into tests/fuzz/corpus/<target>/, fix the reader, and the
# corpus replay of the ordinary suite keeps it fixed.
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-10000}
CC=clang CXX=clang++ cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DGRANFLOW_FUZZ=ON \
  >/dev/null
targets=(scene table lammps_dump h5md)
cmake --build build-fuzz -j"$(nproc)" --target "${targets[@]/#/fuzz_}"
for t in "${targets[@]}"; do
  # New inputs go to a scratch copy of the corpus, never into the source tree.
  work=build-fuzz/corpus_$t
  rm -rf "$work" && mkdir -p "$work" && cp tests/fuzz/corpus/$t/* "$work"/
  echo "fuzz: $t, $runs inputs"
  log=build-fuzz/fuzz_$t.log
  rc=0
  # libhdf5 1.10.8 (Debian 12) itself leaks about 100 bytes on some damaged files (found by
  # this target, inside the library's own allocations with every granflow handle closed): leak
  # checks are off for the H5MD target only; memory errors are still caught there.
  leaks=1
  if [[ $t == h5md ]]; then leaks=0; fi
  ASAN_OPTIONS=detect_leaks=$leaks UBSAN_OPTIONS=print_stacktrace=1 \
    ./build-fuzz/tests/fuzz/fuzz_$t -seed=1 -runs="$runs" -max_total_time=300 -rss_limit_mb=4096 \
    -artifact_prefix=build-fuzz/ -print_final_stats=1 "$work" >"$log" 2>&1 || rc=$?
  grep -E "^(stat::number_of_executed_units|stat::peak_rss_mb)" "$log" || true
  if ((rc != 0)); then
    tail -40 "$log"
    echo "fuzz: $t found a crash (build-fuzz/crash-*; the log is $log)"
    exit 1
  fi
done
echo "fuzz: all ${#targets[@]} targets ran $runs inputs each without a crash"
echo "fuzz: ${#targets[@]} passed, 0 failed"
