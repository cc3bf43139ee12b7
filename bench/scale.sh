#!/bin/sh
# scale.sh: how the compiler grows with the model (not a test: it prints).
#   Two generated models per size N: "chain" (a pressure source feeding N
#   library orifices and volumes in series, N pressure states, each volume
#   coupled to its two neighbours) and "indep" (N independent states,
#   der(x_i) = -x_i/tau_i). For each: `spool check` and `spool compile` wall
#   time and peak memory (/usr/bin/time -v), the generated C's size, and the
#   gcc -O2 -c time of NAME.c (chain only; GCC=0 skips it).
# usage: bench/scale.sh [BUILD_DIR] [N ...]   (default: build, 10 100 1000)
set -eu
build=${1:-build}
[ $# -gt 0 ] && shift
sizes=${*:-"10 100 1000"}
spool="$(cd "$build/compiler" && pwd)/spool"
root=$(pwd)
tmp=$(mktemp -d "${TMPDIR:-/tmp}/spool-scale.XXXXXX")
trap 'rm -rf "$tmp"' EXIT INT TERM
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')"

gen_chain() { # N FILE
    awk -v n="$1" -v lib="$root/models/lib/hydraulics.spool" 'BEGIN {
        printf "import \"%s\";\nmodel Chain%d {\n    PressureSource supply(p = 10 bar);\n", lib, n
        for (i = 1; i <= n; i++) {
            printf "    Orifice o%d(A = 0.4 mm2);\n    Volume v%d(V = 0.02 L);\n", i, i
        }
        printf "    connect(supply.out, o1.a);\n"
        for (i = 1; i <= n; i++) {
            printf "    connect(o%d.b, v%d.a);\n", i, i
            if (i < n) printf "    connect(v%d.a, o%d.a);\n", i, i + 1
        }
        printf "    output p_end: Pa = v%d.p;\n}\n", n
    }' > "$2"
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
# measure LABEL CMD...: wall s and max RSS MB from /usr/bin/time -v
measure() {
    label=$1; shift
    if /usr/bin/time -v "$@" > "$tmp/out" 2> "$tmp/time"; then st=ok; else st="FAILED($?)"; fi
    wall=$(awk -F': ' '/Elapsed \(wall clock\)/ { n = split($2, a, ":"); s = 0; for (i = 1; i <= n; i++) s = s * 60 + a[i]; print s }' "$tmp/time")
    rss=$(awk -F': ' '/Maximum resident set size/ { printf "%.1f", $2 / 1024 }' "$tmp/time")
    printf "  %-28s %8s s %8s MB  %s\n" "$label" "$wall" "$rss" "$st"
}
for n in $sizes; do
    for kind in chain indep; do
        f="$tmp/${kind}$n.spool"
        "gen_$kind" "$n" "$f"
        echo "$kind N=$n:"
        measure "spool check" "$spool" check "$f"
        out="$tmp/${kind}$n.out"
        mkdir -p "$out"
        measure "spool compile" "$spool" compile "$f" -o "$out"
        c=$(ls "$out"/*.c 2>/dev/null | grep -v _spool.c | head -1 || true)
        [ -n "$c" ] || continue
        printf "  %-28s %8s KB (%s lines)\n" "generated $(basename "$c")" \
            "$(( $(wc -c < "$c") / 1024 ))" "$(wc -l < "$c")"
        if [ "$kind" = chain ] && [ "${GCC:-1}" != 0 ]; then
            measure "gcc -O2 -c $(basename "$c")" timeout "${GCC_TIMEOUT:-600}" \
                cc -std=c99 -O2 -c -I"$out" -I"$root/runtime" "$c" -o "$out/m.o"
        fi
    done
done
