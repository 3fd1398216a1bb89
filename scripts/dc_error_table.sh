#!/usr/bin/env bash
# The error of d_c against its cost (issue 13): one `granflow critical` search per setting
# (contact softening f, run length T, arrival speed v0), each in OUT/f{F}_T{T}_v{V}, then the
# table and the log-log figure (scripts/dc_error_table.py).
#
# usage: scripts/dc_error_table.sh GRANFLOW OUT F:T:V:LO,HI[:SEEDS] [...]
#   e.g. scripts/dc_error_table.sh build/apps/granflow dc_error 30:2:0:0.016,0.024 30:2:4:0.013,0.021
# SEEDS (default 1): runs per point with run.seed = 1, 2, ...; d_c is then the mean of the
# per-seed searches and its error includes their spread. More seeds in a directory reuse the
# runs of the fewer. Undecided runs are run longer, continued from their end, up to
# EXTEND_UNDECIDED_S seconds (environment; default 8, as data/studies/huang2006.ini), and
# each run keeps its observables (KEEP, default observables), so that --reanalyse can
# classify it again after a change of the rule.
#
# The settings run one after another, one thread each: start one such command per free core.
# Every search reuses the finished runs in its directory, so the same command continues a
# stopped one. The bracket is narrower than the study's 12-30 mm (it costs two to three runs
# fewer); it must still hold a dense and a dilute end, which the search checks.
set -euo pipefail
if [ $# -lt 3 ]; then
  sed -n '2,15p' "$0" | sed 's/^# \{0,1\}//'
  exit 2
fi
granflow=$1
out=$2
shift 2
extend=${EXTEND_UNDECIDED_S:-8}
keep=${KEEP:-observables}
here=$(cd "$(dirname "$0")/.." && pwd)
mkdir -p "$out"
for setting in "$@"; do
  IFS=: read -r f t v bracket seeds <<<"$setting"
  if [ -z "$bracket" ]; then
    echo "dc_error_table.sh: '$setting': expected F:T:V:LO,HI[:SEEDS]" >&2
    exit 2
  fi
  seeds=${seeds:-1}
  dir="$out/f${f}_T${t}_v${v}"
  echo "== f = $f, T = $t s, v0 = $v m/s, bracket $bracket m, $seeds seed(s): $dir"
  "$granflow" critical "$here/data/scenes/huang2006.ini" --speed "$v" --bracket "$bracket" \
    --tolerance 0.0005 --seeds "$seeds" --set contact.stiffness_scale="$f" --set inflow.fixed_n=0 \
    --set run.duration_s="$t" --set observers.energy_interval_s=0 \
    --set observers.contacts_interval_s=0 --extend-undecided "$extend" --keep "$keep" --jobs 1 -o "$dir"
done
