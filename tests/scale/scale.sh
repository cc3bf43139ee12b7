#!/bin/sh
# scale.sh: generated code of a large model stays in functions of bounded
# size, and the parted functions compute what the model says. The chain of
# 300 orifices and volumes of bench/scale.sh (bench/chain.awk): its solve has
# about 2100 statements, its parameter defaults 3000, so emit.c prints them
# in parts (EMIT_SPLIT, EMIT_PART); gcc -O2 spends time per statement that
# grows with the function (docs/generated-code.md, "Size").
# usage: scale.sh SPOOL SRC_DIR
set -u
spool=$1
src=$2
n=300
. "$(dirname "$0")/../lib/case.sh"

awk -v n=$n -v lib="$src/models/lib/hydraulics.spool" -f "$src/bench/chain.awk" >"$tmp/chain.spool"
mkdir -p "$tmp/out"
if ! "$spool" compile "$tmp/chain.spool" -o "$tmp/out" 2>"$tmp/err"; then
    bad "spool compile of the $n-volume chain failed"; cat "$tmp/err"; exit 1
fi
M=Chain$n

# The longest function body, in lines, of each file: a 128-nonzero part of
# NAME_jac (its CSE temporaries included) is the longest, about 960 lines;
# every other function is at most 128 statements and their temporaries, or
# the calls of its parts. Unparted, NAME_params_default alone is 3000 lines.
longest() { # FILE: "LINES NAME" of its longest function body
    awk '/^[A-Za-z].*\(/ && !/;$/ { name = $0; sub(/\(.*/, "", name); sub(/.* /, "", name) }
         /^\{$/ { n = 0; body = 1; next }
         /^\}/ && body { if (n > max) { max = n; fn = name }; body = 0 }
         body { n++ }
         END { print max + 0, fn }' "$1"
}
for f in "$M.c" "${M}_spool.c"; do
    set -- $(longest "$tmp/out/$f")
    if [ "$1" -gt 0 ] && [ "$1" -le 1200 ]; then
        ok "$f: longest function $2, $1 lines (bound 1200)"
    else
        bad "$f: function $2 has $1 lines (bound 1200)"
    fi
done
for fn in params_default params_derive solve_core; do
    if grep -q "^${M}_PART void ${M}_${fn}_part0(" "$tmp/out/$M.c"; then
        ok "${M}_$fn is printed in parts"
    else
        bad "${M}_$fn has no parts"
    fi
done
grep -q "^${M}_PART void ${M}_wout_part0(" "$tmp/out/${M}_spool.c" && ok "g_outputs' copy is printed in parts" ||
    bad "g_outputs' copy has no parts"

# The parts compute what the model says: NAME_rhs (parted solve, parted
# defaults and derived parameters, parted init) against the symbolic
# Jacobian, which the parts do not touch, by central differences
# (tests/generated/jaccheck.c, its tolerance 1e-4 of each entry), and the
# sparse form against the dense one. -O0: this builds in about 2 s of CPU.
if cc -std=c99 -O0 -I"$tmp/out" -I"$src/runtime" -DMODEL_SYM="${M}_model" "$tmp/out/$M.c" "$tmp/out/${M}_spool.c" \
        "$src/tests/generated/jaccheck.c" -lm -o "$tmp/jaccheck" 2>"$tmp/cc.log"; then
    if "$tmp/jaccheck" >"$tmp/jc.out"; then
        ok "$(cat "$tmp/jc.out")"
    else
        bad "Jacobian check: $(head -n 3 "$tmp/jc.out")"
    fi
else
    bad "the $n-volume chain does not build"; head -n 20 "$tmp/cc.log"
fi
# with the strictest flags of DESIGN.md §4 (syntax only: -O2 is bench/scale.sh's)
if cc -std=c99 -Wall -Wextra -Werror -pedantic -Wshadow -fsyntax-only -I"$tmp/out" -I"$src/runtime" "$tmp/out/$M.c" \
        "$tmp/out/${M}_spool.c" 2>"$tmp/w.log"; then
    ok "$M.c and ${M}_spool.c compile with -Wall -Wextra -Werror -pedantic -Wshadow"
else
    bad "warnings in the parted code: $(head -n 5 "$tmp/w.log")"
fi
verdict
