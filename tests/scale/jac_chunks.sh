#!/bin/sh
# jac_chunks.sh: the Jacobian of a model with Newton blocks is computed by
# forward sensitivities on NAME_jac's stack (emit.c, EMIT_SENS_STACK: at most
# 32768 doubles at once); a large one takes its columns in chunks instead of
# asking for nx*(nx + unknowns) doubles (a 150-volume chain of series orifice
# pairs: about 1.6 MB at once, now 256 KB). The chunked Jacobian must equal
# the right-hand side's central differences (tests/generated/jaccheck.c,
# 1e-4 of each entry), and a small model keeps the one-pass form.
# usage: jac_chunks.sh SPOOL SRC_DIR
set -u
spool=$1
src=$2
n=150
. "$(dirname "$0")/../lib/case.sh"

# supply -> (two orifices in series, a node without volume) -> volume 1 -> ... -> volume n:
# each node is a one-unknown Newton block (equal flows through its two orifices)
{
    printf 'import "%s/models/lib/hydraulics.spool";\nmodel Pairs%d {\n    PressureSource supply(p = 10 bar);\n' "$src" $n
    i=1
    while [ $i -le $n ]; do
        printf '    Orifice a%d(A = 0.4 mm2);\n    Orifice b%d(A = 0.8 mm2);\n    Volume v%d(V = 0.02 L, p0 = %d bar);\n' \
            $i $i $i $((i % 7 + 1))
        printf '    connect(a%d.b, b%d.a);\n    connect(b%d.b, v%d.a);\n' $i $i $i $i
        if [ $i -eq 1 ]; then printf '    connect(supply.out, a1.a);\n'; else printf '    connect(v%d.a, a%d.a);\n' $((i - 1)) $i; fi
        i=$((i + 1))
    done
    printf '    output p_end: Pa = v%d.p;\n}\n' $n
} >"$tmp/pairs.spool"
mkdir -p "$tmp/out"
if ! "$spool" compile "$tmp/pairs.spool" -o "$tmp/out" 2>"$tmp/err"; then
    bad "spool compile of the $n-pair chain failed: $(head -n 3 "$tmp/err")"; verdict; exit 1
fi
M=Pairs$n
if grep -q "for (c0 = 0; c0 < $n; c0 += " "$tmp/out/$M.c"; then
    ok "${M}_jac takes its $n columns in chunks: $(grep -o "c0 += [0-9]*" "$tmp/out/$M.c" | head -n 1)"
else
    bad "${M}_jac has no chunks"
fi
# every sensitivity array of NAME_jac within the bound
big=$(awk '/^int '"$M"'_jac\(/ { on = 1 } on && /^}/ { on = 0 }
           on { while (match($0, /\[[0-9]+\]/)) { v = substr($0, RSTART + 1, RLENGTH - 2) + 0; if (v > m) m = v
                                                  $0 = substr($0, RSTART + RLENGTH) } }
           END { print m + 0 }' "$tmp/out/$M.c")
if [ "$big" -gt 0 ] && [ "$big" -le 32768 ]; then ok "largest array in ${M}_jac: $big doubles (bound 32768)"
else bad "largest array in ${M}_jac: $big doubles (bound 32768)"; fi
if cc -std=c99 -O0 -I"$tmp/out" -I"$src/runtime" -DMODEL_SYM="${M}_model" "$tmp/out/$M.c" "$tmp/out/${M}_spool.c" \
        "$src/tests/generated/jaccheck.c" -lm -o "$tmp/jaccheck" 2>"$tmp/cc.log"; then
    if "$tmp/jaccheck" >"$tmp/jc.out"; then ok "$(cat "$tmp/jc.out")"
    else bad "Jacobian check: $(head -n 3 "$tmp/jc.out")"; fi
else
    bad "the $n-pair chain does not build: $(head -n 5 "$tmp/cc.log")"
fi
if cc -std=c99 -Wall -Wextra -Werror -pedantic -Wshadow -fsyntax-only -I"$tmp/out" -I"$src/runtime" "$tmp/out/$M.c" \
        2>"$tmp/w.log"; then ok "$M.c compiles with -Wall -Wextra -Werror -pedantic -Wshadow"
else bad "warnings: $(head -n 5 "$tmp/w.log")"; fi
# the small example keeps one pass over all its columns
"$spool" compile "$src/examples/series_orifices.spool" -o "$tmp/small" 2>/dev/null
if [ -f "$tmp/small/SeriesOrifices.c" ] && ! grep -q "c0 +=" "$tmp/small/SeriesOrifices.c"; then
    ok "SeriesOrifices_jac in one pass"
else
    bad "SeriesOrifices_jac is chunked or missing"
fi
verdict
