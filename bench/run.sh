#!/bin/sh
# run.sh: benchmark figures for the real-time step (not a test: it prints).
#   ns per NAME_step (median over batches, bench_step.c), the static operation
#   count, the same scenario under CVODE at rtol 1e-8 against the fixed-step
#   solver (in process), and the compile time.
# usage: bench/run.sh [BUILD_DIR] [MODEL.spool ...]   (default: build, the rig models, the DCT and the 4-speed)
#   SCHEME=euler: the one-stage step; RUNS=N: processes for the repeated step figure (9);
#   SKIP_CVODE=1: the step figures only (the in-process CVODE scenario of at4, with its
#   1 ms PID events at rtol 1e-8, takes about a minute)
set -eu
build=${1:-build}
[ $# -gt 0 ] && shift
spool="$build/compiler/spool"
models=${*:-"models/clutch_rig.spool models/four_rigs.spool models/dct.spool models/at4.spool"}
tmp=$(mktemp -d "${TMPDIR:-/tmp}/spool-bench.XXXXXX")
trap 'rm -rf "$tmp"' EXIT INT TERM
secs() { date +%s.%N; }
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')"
for model in $models; do
    out="$tmp/$(basename "$model" .spool)"
    mkdir -p "$out"
    t0=$(secs)
    "$spool" compile "$model" -o "$out" --step 1ms ${SCHEME:+--scheme $SCHEME} >/dev/null
    t1=$(secs)
    echo "$model: spool compile --step 1ms (reference run and analysis included): $(awk "BEGIN { print $t1 - $t0 }") s"
    "$spool" report "$model" --step 1ms ${SCHEME:+--scheme $SCHEME} | grep -E '^(groups|step operations)'
    name=$(basename "$(ls "$out"/*_spool.c)" _spool.c)
    cc -std=c99 -O2 -I"$out" -Iruntime "$out/$name.c" "$out/${name}_spool.c" bench/bench_step.c \
        -DMODEL_SYM="${name}_model" "$build/runtime/libspoolrt.a" \
        -lsundials_cvode -lsundials_nvecserial -lsundials_sunmatrixdense -lsundials_sunlinsoldense -lsundials_sunmatrixsparse -lsundials_sunlinsolklu -lm -o "$out/bench"
    if [ "${SKIP_CVODE:-0}" = 1 ]; then "$out/bench" --step-only; else "$out/bench"; fi
    # This machine's speed changes from one process to the next (two figures,
    # ~190 and ~270 ns for the rig, were seen minutes apart): the step alone
    # again in RUNS fresh processes, and the median of their medians.
    runs=${RUNS:-9}
    i=0
    while [ $i -lt "$runs" ]; do
        "$out/bench" --step-only | awk '/NAME_step/ { print $3 }'
        i=$((i + 1))
    done | sort -n | awk -v n="$name" -v r="$runs" '{ v[NR] = $1 }
        END { printf "%s: NAME_step median of %d processes: %.1f ns (min %.1f, max %.1f)\n", n, r, v[int((NR + 1) / 2)], v[1], v[NR] }'
done
