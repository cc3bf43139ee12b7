#!/bin/sh
# at4_ftp75.sh: the whole FTP-75 (1877 s) on models/at4_ftp75.spool (not a
# test: it prints). The suite's tests/at4 case ftp75 runs the same whole
# cycle under CVODE and at the 1 ms step and asserts issue 8's limits; this
# script times the runs: CVODE restarts at every root and at each 1 ms PID
# sample whose new valve command jumps the derivatives beyond the tolerance
# (docs/numerics.md §6), about 241 s wall for the cycle on the idle 2-core
# machine. Prints the wall time of the run itself (the simulator
# built once: `spool compile` into a directory, then the C compiler, as
# `spool run` does internally; the simulator's 1 877 000 steps with a row
# every 10 ms timed alone), of the compile part (reference run, analysis,
# verification and the C compiler) and their total; the RMS speed
# error, the highest engine speed, the shifts and the time in each gear, and
# the shift quality of every type (tests/lib/ftp75.awk and shiftq.awk, as
# tests/at4/at4.sh).
# The simulator is compiled as `spool run` builds it on this machine (-O2
# -fno-math-errno -march=native, compiler/CMakeLists.txt); SIMFLAGS=-O2 for
# the plain -O2 build of the earlier figures (the same result CSV, byte for byte).
# usage: bench/at4_ftp75.sh [BUILD_DIR]   SOLVER=cvode for CVODE (rtol 1e-6) instead of the 1 ms step;
#        OUT=FILE keeps the result CSV (for bench/at4_ftp75_compare.sh); SIMFLAGS=... the cc flags
set -eu
build=${1:-build}
spool="$build/compiler/spool"
tmp=$(mktemp -d "${TMPDIR:-/tmp}/spool-ftp.XXXXXX")
trap 'rm -rf "$tmp"' EXIT INT TERM
solver=${SOLVER:-rt}
if [ "$solver" = rt ]; then compile="--step 1ms"; args="--solver rt"; else compile=""; args="--rtol 1e-6"; fi
secs() { date +%s.%N; }
t0=$(secs)
"$spool" compile models/at4_ftp75.spool $compile -o "$tmp/gen" >/dev/null
name=$(basename "$(ls "$tmp"/gen/*_spool.c)" _spool.c)
printf '#include "spool.h"\nextern const SpoolModel %s_model;\nint main(int argc, char **argv) { return spool_main(&%s_model, argc, argv); }\n' \
    "$name" "$name" > "$tmp/gen/${name}_main.c"
simflags=${SIMFLAGS:--O2 -fno-math-errno -march=native}
cc -std=c99 $simflags -I"$tmp/gen" -Iruntime "$tmp/gen/$name.c" "$tmp/gen/${name}_spool.c" "$tmp/gen/${name}_main.c" \
    "$build/runtime/libspoolrt.a" -lsundials_cvode -lsundials_nvecserial -lsundials_sunmatrixdense \
    -lsundials_sunlinsoldense -lsundials_sunmatrixsparse -lsundials_sunlinsolklu -lm -o "$tmp/sim"
t1=$(secs)
"$tmp/sim" $args --stop 1877 --sample 0.01 --no-progress --output "$tmp/f.csv"
t2=$(secs)
[ -n "${OUT:-}" ] && cp "$tmp/f.csv" "$OUT"
awk -v s="$solver" -v a="$t0" -v b="$t1" -v c="$t2" -v rows="$(($(wc -l < "$tmp/f.csv") - 1))" 'BEGIN {
    printf "at4_ftp75 (%s): 1877 s: run %.2f s wall (%d rows); compile, analysis and cc %.2f s; total %.2f s\n",
           s, c - b, rows, b - a, c - a }'
echo "simulator built with cc -std=c99 $simflags"
set -- $(awk -f tests/lib/ftp75.awk "$tmp/f.csv")
printf 'to %s s: RMS speed error %s m/s, max engine speed %s rpm, %s shifts (%s up, %s down), time in gear 1/2/3/4: %s / %s / %s / %s s\n' \
    "${10}" "$1" "$2" "$3" "$4" "$5" "$6" "$7" "$8" "$9"
awk -f tests/lib/shiftq.awk "$tmp/f.csv" | grep -v '^shift .*: whole'
