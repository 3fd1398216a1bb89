#!/usr/bin/env bash
# Clock of each CPU, measured by timing 2e9 dependent integer adds (one per cycle) pinned to
# it, one CPU at a time and then all at once. On a shared machine the vCPUs need not run at one
# speed (the development host's second vCPU ran at 2.0-2.6 GHz for hours while the first ran
# at 3.6), and no split of the work can then give a 2-thread speed-up above 1 + slow/fast:
# check before reading `granflow bench`'s speed-up.
# x86-64 only (the loop is one inline add). Usage: bash scripts/core_clock.sh
set -euo pipefail
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cat > "$work/clock.c" <<'C'
#include <stdio.h>
#include <time.h>
int main(void) {
  struct timespec a, b;
  unsigned long x = 0;
  clock_gettime(CLOCK_MONOTONIC, &a);
  for (unsigned long i = 0; i < 2000000000UL; ++i) __asm__ volatile("add $1, %0" : "+r"(x));
  clock_gettime(CLOCK_MONOTONIC, &b);
  printf("%.2f GHz\n", 2.0 / ((b.tv_sec - a.tv_sec) + 1e-9 * (b.tv_nsec - a.tv_nsec)));
  return 0;
}
C
cc -O2 "$work/clock.c" -o "$work/clock"
cpus=$(nproc)
for ((c = 0; c < cpus; ++c)); do echo "cpu $c alone:    $(taskset -c "$c" "$work/clock")"; done
for ((c = 0; c < cpus; ++c)); do taskset -c "$c" "$work/clock" > "$work/all.$c" & done
wait
for ((c = 0; c < cpus; ++c)); do echo "cpu $c, all busy: $(cat "$work/all.$c")"; done
