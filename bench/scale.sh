#!/bin/sh
# scale.sh: how the compiler grows with the model (not a test: it prints).
#   Two generated models per size N: "chain" (bench/chain.awk: a pressure
#   source feeding N library orifices and volumes in series, N pressure
#   states, each volume coupled to its two neighbours) and "indep" (N
#   independent states, der(x_i) = -x_i/tau_i). For each: `spool check` and
#   `spool compile` wall and CPU time (user + system) and peak memory
#   (/usr/bin/time -v), the generated C's size, and the gcc -O2 -c time of
#   NAME.c (chain only, N <= GCC_MAX, default 1000; GCC=0 skips it). Then the
#   growth of each figure per size step (x12 per x10 is issue 13's bound).
#   On a shared machine the wall times follow the load (printed); the CPU
#   times less so.
# usage: bench/scale.sh [BUILD_DIR] [N ...]   (default: build, 10 100 1000 10000)
set -eu
build=${1:-build}
[ $# -gt 0 ] && shift
sizes=${*:-"10 100 1000 10000"}
spool="$(cd "$build/compiler" && pwd)/spool"
root=$(pwd)
tmp=$(mktemp -d "${TMPDIR:-/tmp}/spool-scale.XXXXXX")
trap 'rm -rf "$tmp"' EXIT INT TERM
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'); load average $(cut -d' ' -f1-3 /proc/loadavg)"

gen_chain() { # N FILE
    awk -v n="$1" -v lib="$root/models/lib/hydraulics.spool" -f "$root/bench/chain.awk" > "$2"
}
gen_indep() { # N FILE
    awk -v n="$1" 'BEGIN {
        printf "model Indep%d {\n", n
        for (i = 1; i <= n; i++) {
            printf "    state x%d: 1 = 1;\n    der(x%d) = -x%d / %d s;\n", i, i, i, i
        }
        printf "    output y: 1 = x1;\n}\n"
    }' > "$2"
}
# measure KEY LABEL CMD...: wall s, CPU s and max RSS MB from /usr/bin/time -v,
# also kept as "KEY N CPU RSS" in $tmp/figures for the growth table
measure() {
    key=$1 label=$2; shift 2
    if /usr/bin/time -v "$@" > "$tmp/out" 2> "$tmp/time"; then st=ok; else st="FAILED($?)"; fi
    wall=$(awk -F': ' '/Elapsed \(wall clock\)/ { n = split($2, a, ":"); s = 0; for (i = 1; i <= n; i++) s = s * 60 + a[i]; print s }' "$tmp/time")
    cpu=$(awk -F': ' '/User time|System time/ { s += $2 } END { printf "%.2f", s }' "$tmp/time")
    rss=$(awk -F': ' '/Maximum resident set size/ { printf "%.1f", $2 / 1024 }' "$tmp/time")
    printf "  %-28s %8s s wall %8s s CPU %8s MB  %s\n" "$label" "$wall" "$cpu" "$rss" "$st"
    echo "$key $n $cpu $rss" >> "$tmp/figures"
}
for n in $sizes; do
    for kind in chain indep; do
        f="$tmp/${kind}$n.spool"
        "gen_$kind" "$n" "$f"
        echo "$kind N=$n:"
        measure "$kind.check" "spool check" "$spool" check "$f"
        out="$tmp/${kind}$n.out"
        mkdir -p "$out"
        measure "$kind.compile" "spool compile" "$spool" compile "$f" -o "$out"
        c=$(ls "$out"/*.c 2>/dev/null | grep -v _spool.c | head -1 || true)
        [ -n "$c" ] || continue
        printf "  %-28s %8s KB (%s lines)\n" "generated $(basename "$c")" \
            "$(( $(wc -c < "$c") / 1024 ))" "$(wc -l < "$c")"
        if [ "$kind" = chain ] && [ "${GCC:-1}" != 0 ] && [ "$n" -le "${GCC_MAX:-1000}" ]; then
            measure "$kind.gcc" "gcc -O2 -c $(basename "$c")" timeout "${GCC_TIMEOUT:-600}" \
                cc -std=c99 -O2 -c -I"$out" -I"$root/runtime" "$c" -o "$out/m.o"
        fi
    done
done
# growth between consecutive sizes: CPU time and memory ratios
echo "growth (CPU time, peak memory) from one size to the next:"
sort -k1,1 -k2,2n -s "$tmp/figures" | awk '
    $1 == key { printf "  %-14s %6d -> %-6d (x%g)  CPU x%-8s memory x%.3g\n", key, n, $2, $2 / n,
                       (cpu > 0 ? sprintf("%.3g", $3 / cpu) : "-"), (rss > 0 ? $4 / rss : 0) }
    { key = $1; n = $2; cpu = $3; rss = $4 }'
