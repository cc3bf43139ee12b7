#!/bin/sh
# tables.sh: the generated table lookups (compiler/emit.c, emit_tables; docs/generated-code.md)
# give bit for bit what the bisection over the whole axis gives: each table's index expression
# (NAME_guess, NAME_bisectN or 0) against that bisection, and its NAME_tK_lin1, _slope1 and
# _lin2 (all three results) against the interpolation before per-table searches
# (lookup_check.c), at every breakpoint, the doubles next to it, points inside each interval,
# random points, beyond both ends, the infinities and NaN. The generated C is compiled with
# -Werror and -O2 into a driver that includes it.
#   synthetic: tests/tables/lookup.spool (2 to 1878 points, even and uneven steps, 2-D); also
#              that the search each table gets is the expected one (O(1) where the steps allow
#              it, ceil(log2(n-1)) bisections otherwise) and that its loops have literal bounds
#   bundled:   every table of the models' checked-in generated C (generated/*.c: the part
#              with the tables)
# usage: tables.sh SPOOL SRC_DIR CC CASE
set -u
spool=$1
src=$2
cc=$3
tmp=$(mktemp -d "${TMPDIR:-/tmp}/spool-tables.XXXXXX") || exit 1
trap '[ -n "${KEEP:-}" ] || rm -rf "$tmp"' EXIT INT TERM
cd "$src" || exit 1
fail=0

# check FILE.c [PART]: writes and runs the driver of every table lookup in FILE.c; with PART
# the driver includes only the part of FILE.c up to the signal names (its tables, their
# lookups and the helpers they call: the rest is compiled by generated.up_to_date)
check() {
    file=$1
    m=$(basename "$file" .c)
    drv="$tmp/drv_$m.c"
    inc="$(cd "$(dirname "$file")" && pwd)/$m.c"
    if [ -n "${2:-}" ]; then
        inc="$tmp/part_$m.c"
        sed -n "/^const char \*const ${m}_state_names/q;p" "$file" > "$inc"
    fi
    {
        printf '#include "%s"\n#include "%s/tests/tables/lookup_check.c"\n\n' "$inc" "$src"
        for t in $(sed -n "s/^static double ${m}_t\([0-9]*\)_\(lin1\|lin2\)(.*/\1/p" "$file" | sort -un); do
            for ax in x y; do
                grep -q "^static const double ${m}_t${t}_$ax\[" "$file" || continue
                e=$(grep -o "${m}_\(guess\|bisect[0-9]*\)(${m}_t${t}_$ax, [^)]*)" "$file" | head -n 1)
                printf 'static int idx_%s_%s(double %s)\n{\n' "$t" "$ax" "$ax"
                if [ -n "$e" ]; then printf '    return %s;\n}\n\n' "$e"; else printf '    (void)%s;\n    return 0;\n}\n\n' "$ax"; fi
            done
        done
        printf 'int main(void)\n{\n'
        sed -n "s/^static double ${m}_t\([0-9]*\)_\(lin1\|slope1\|lin2\)(.*/\1 \2/p" "$file" | while read -r t kind; do
            a="${m}_t${t}"
            n="(int)(sizeof ${a}_x / sizeof ${a}_x[0])"
            case $kind in
            lin1)
                printf '    check_index("%s index", %s_x, %s, idx_%s_x);\n' "$a" "$a" "$n" "$t"
                printf '    check_lin1("%s_lin1", %s_x, %s_z, %s, %s_lin1);\n' "$a" "$a" "$a" "$n" "$a" ;;
            slope1)
                printf '    check_slope1("%s_slope1", %s_x, %s_z, %s, %s_slope1);\n' "$a" "$a" "$a" "$n" "$a" ;;
            lin2)
                ny="(int)(sizeof ${a}_y / sizeof ${a}_y[0])"
                printf '    check_index("%s x index", %s_x, %s, idx_%s_x);\n' "$a" "$a" "$n" "$t"
                printf '    check_index("%s y index", %s_y, %s, idx_%s_y);\n' "$a" "$a" "$ny" "$t"
                printf '    check_lin2("%s_lin2", %s_x, %s_y, %s_z, %s, %s, %s_lin2);\n' "$a" "$a" "$a" "$a" "$n" "$ny" "$a" ;;
            esac
        done
        printf '    (void)check_index; (void)check_lin1; (void)check_slope1; (void)check_lin2;  /* the unused ones */\n'
        printf '    printf("%%s %s: %%ld probes, %%ld differ from the bisection\\n", nbad ? "FAIL" : "ok  ", nprobes, nbad);\n' "$m"
        printf '    return nbad != 0;\n}\n'
    } > "$drv"
    if ! grep -q "check_lin1\|check_lin2" "$drv"; then
        echo "FAIL $file: no table lookups found"; fail=1; return
    fi
    if ! "$cc" -std=c99 -O2 -Wall -Wextra -Werror -pedantic -Wshadow -I"$(dirname "$file")" "$drv" -lm -o "$tmp/drv_$m"; then
        echo "FAIL $file: the driver does not compile with -Werror"; fail=1; return
    fi
    "$tmp/drv_$m" || fail=1
}

# expect FILE.c TABLE TEXT: the search table TABLE's lookups use, as the comment above them names it
expect() {
    if ! grep -q "^/\* table $2's lookups: $3 \*/" "$1"; then
        echo "FAIL $1: table $2 should be \"$3\", is: $(grep "^/\* table $2's lookups" "$1")"; fail=1
    fi
}

case_synthetic() {
    mkdir -p "$tmp/syn"
    cp tests/tables/lookup.spool "$tmp/syn/" && cp models/data/ftp75_mps.csv "$tmp/syn/ftp75.csv" || exit 1
    awk -v d="$tmp/syn" 'BEGIN {
        for (k = 0; k < 1878; k++) printf "%.17g,%.17g\n", k + 0.2 * sin(k), sin(0.01 * k * k) > (d "/wavy.csv")
        for (k = 0; k < 1878; k++) printf "%d,%.17g\n", k * k, cos(0.3 * k) > (d "/square.csv")
        printf "x\\y,0,1,2\n" > (d "/map.csv")
        for (k = 0; k < 1878; k++) printf "%.17g,%.17g,%.17g,%d\n", k + 0.2 * sin(k), sin(k), cos(k), k % 7 > (d "/map.csv")
    }'
    "$spool" compile "$tmp/syn/lookup.spool" -o "$tmp/syn/gen" || { echo "FAIL: spool compile"; exit 1; }
    c="$tmp/syn/gen/Lookup.c"
    # (tables are numbered as the flattener meets them: the outputs' in order, then der()'s)
    # 2 points: nothing to search; 3: one halving (a load and a compare, less than the guess); 4 to 9 and 1878
    # on even steps (binary, decimal, offset 1e6) and within the margin: O(1); else
    # ceil(log2(n-1)) halvings: 2 for 4 and 5 points, 3 for 9, 4 for 17, 11 for 1878
    expect "$c" 0 "2 points, one interval"
    expect "$c" 2 "3 points, 1 bisection"
    expect "$c" 4 "4 points, the O(1) index"
    expect "$c" 5 "4 points, 2 bisections"
    expect "$c" 6 "4 points, the O(1) index"
    expect "$c" 8 "5 points, 2 bisections"
    expect "$c" 10 "8 points, the O(1) index"
    expect "$c" 12 "9 points, the O(1) index"
    expect "$c" 13 "9 points, the O(1) index"
    expect "$c" 14 "1878 points, the O(1) index"
    expect "$c" 15 "1878 points, the O(1) index"
    expect "$c" 16 "1878 points, 11 bisections"
    expect "$c" 17 "x 9 points, the O(1) index; y 5 points, 2 bisections"
    expect "$c" 18 "x 2 points, one interval; y 3 points, 1 bisection"
    expect "$c" 19 "x 1878 points, the O(1) index; y 3 points, 1 bisection"
    expect "$c" 20 "9 points, 3 bisections"
    expect "$c" 21 "17 points, 4 bisections"
    for t in 22 23; do grep -q "^static double Lookup_t${t}_slope1(" "$c" || { echo "FAIL: no slope lookup Lookup_t${t}_slope1"; fail=1; }; done
    sh tests/generated/fixed_loops.sh "$c" || fail=1
    check "$c"
    [ $fail = 0 ] && echo "PASS: synthetic tables bit-identical to the bisection" || exit 1
}

case_bundled() {
    n=0
    for f in generated/*.c; do
        case $f in *_spool.c) continue ;; esac
        grep -q "lookups: " "$f" || continue
        check "$f" part
        n=$((n + 1))
    done
    # the FTP-75 trace (x = 0, 1, ..., 1877 s) is looked up in O(1)
    expect generated/AT4FTP75.c 0 "1878 points, the O(1) index"
    [ $n -gt 0 ] || { echo "FAIL: no generated C with tables"; exit 1; }
    [ $fail = 0 ] && echo "PASS: the tables of $n generated models bit-identical to the bisection" || exit 1
}

"case_$4"
