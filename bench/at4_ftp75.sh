#!/bin/sh
# at4_ftp75.sh: the whole FTP-75 (1877 s) on models/at4_ftp75.spool (not a
# test: it prints). The suite's tests/at4 case ftp75 runs the first 60 s
# under CVODE only: CVODE restarts at every root and at each 1 ms PID sample
# whose new valve command jumps the derivatives beyond the tolerance
# (docs/numerics.md §6); the whole cycle took 774 s wall under CVODE on the
# idle 2-core machine. Prints the wall time, the RMS speed
# error, the highest engine speed, the shifts and the time in each gear, and
# the shift quality of every type (tests/lib/ftp75.awk and shiftq.awk, as
# tests/at4/at4.sh).
# usage: bench/at4_ftp75.sh [BUILD_DIR]   SOLVER=cvode for CVODE (rtol 1e-6) instead of the 1 ms step;
#        OUT=FILE keeps the result CSV (for bench/at4_ftp75_compare.sh)
set -eu
build=${1:-build}
spool="$build/compiler/spool"
tmp=$(mktemp -d "${TMPDIR:-/tmp}/spool-ftp.XXXXXX")
trap 'rm -rf "$tmp"' EXIT INT TERM
solver=${SOLVER:-rt}
if [ "$solver" = rt ]; then args="--solver rt --step 1ms"; else args="--rtol 1e-6"; fi
t0=$(date +%s.%N)
"$spool" run models/at4_ftp75.spool $args --stop 1877 --sample 0.01 --no-progress --output "$tmp/f.csv"
t1=$(date +%s.%N)
[ -n "${OUT:-}" ] && cp "$tmp/f.csv" "$OUT"
echo "at4_ftp75 ($solver): 1877 s in $(awk "BEGIN { print $t1 - $t0 }") s wall (compile, analysis and run)"
set -- $(awk -f tests/lib/ftp75.awk "$tmp/f.csv")
printf 'to %s s: RMS speed error %s m/s, max engine speed %s rpm, %s shifts (%s up, %s down), time in gear 1/2/3/4: %s / %s / %s / %s s\n' \
    "${10}" "$1" "$2" "$3" "$4" "$5" "$6" "$7" "$8" "$9"
awk -f tests/lib/shiftq.awk "$tmp/f.csv" | grep -v '^shift .*: whole'
