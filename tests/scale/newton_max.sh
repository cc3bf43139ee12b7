#!/bin/sh
# newton_max.sh: a Newton block of more unknowns than the generated code
# solves densely (NEWTON_MAX, 64, in emit.c: its n*n Jacobian on the stack of
# NAME_solve, DESIGN.md §4) is an error at one of its equations, file:line:col
# with the source line and a caret, exit 1, nothing written, for compile and
# run, and an initial system of 65 equations too; a block of 64, at the
# bound, is emitted. The model: N unknowns, each
# equation x_k^3 + x_k + 0.01*(x_1 + ... + x_N) = 1 + 0.001*s, which tearing
# cuts by one (an unknown solved from the linear sum), so N = 66 leaves 65.
# usage: newton_max.sh SPOOL
set -u
spool=$1
case $spool in /*) ;; *) spool=$PWD/$spool ;; esac
. "$(dirname "$0")/../lib/case.sh"

loop() {
    echo "model Loop$1 {"
    echo "    state s: 1 = 0;"
    k=1; while [ $k -le $1 ]; do echo "    var x$k: 1;"; k=$((k + 1)); done
    sum=x1; k=2; while [ $k -le $1 ]; do sum="$sum + x$k"; k=$((k + 1)); done
    k=1; while [ $k -le $1 ]; do echo "    0 = x$k^3 + x$k + 0.01*($sum) - 1 - 0.001*s;"; k=$((k + 1)); done
    echo "    der(s) = (x1 - s) / 1 s;"
    echo "    output y: 1 = x$1;"
    echo "}"
}
loop 66 >"$tmp/loop66.spool"
loop 65 >"$tmp/loop65.spool"
cd "$tmp" || exit 1

"$spool" compile loop66.spool -o out66 2>err66
rc=$?
at=$(sed -n 's/^loop66\.spool:\([0-9]*\):\([0-9]*\): error: an algebraic loop of 65 unknowns (.*) left by tearing, more than the 64 a Newton block of the generated code solves: its dense Jacobian of 33800 bytes would be on the stack of Loop66_solve; split the loop.*/\1/p' err66)
if [ "$rc" = 1 ] && [ -n "$at" ] && [ ! -e out66 ] && sed -n "${at}p" loop66.spool | grep -q '^    0 = x' \
    && sed -n 2p err66 | grep -q '0 = x' && sed -n 3p err66 | grep -q '^ *\^~'; then
    ok "compile: a 65-unknown block is an error at line $at (one of its equations), exit 1, nothing written"
else
    bad "compile: exit $rc, $(cut -c1-300 err66)"
fi
"$spool" run loop66.spool --stop 1 -o run66.csv 2>errrun
rc=$?
[ "$rc" = 1 ] && [ ! -e run66.csv ] && grep -q '^loop66\.spool:[0-9]*:[0-9]*: error: an algebraic loop of 65 unknowns' errrun \
    && ok "run: the same error, exit 1, no result" || bad "run: exit $rc, $(cut -c1-300 errrun)"
"$spool" check loop65.spool --dump-blt >blt65 2>&1 && grep -q '^block [0-9]*: newton' blt65 \
    && [ "$(grep '^block [0-9]*: newton' blt65 | tr -cd ',' | wc -c)" = 63 ] \
    && "$spool" compile loop65.spool -o out65 2>err65 && grep -q 'double r\[64\], J\[4096\], dz\[64\]' out65/Loop65.c \
    && ok "a 64-unknown block, at the bound, is emitted (J[4096] in Loop65_solve)" || bad "64-unknown block: $(cat err65 2>/dev/null | cut -c1-300)"

# the initial system (NAME_init_newton, dense too): 65 initial equations
{
    echo "model Init65 {"
    k=1; while [ $k -le 65 ]; do echo "    state x$k: 1 = 0;"; echo "    der(x$k) = ($k - x$k) / 1 s;"; k=$((k + 1)); done
    echo "    initial equation {"
    k=1; while [ $k -le 65 ]; do echo "        der(x$k) = 0;"; k=$((k + 1)); done
    echo "    }"
    echo "}"
} >init65.spool
"$spool" compile init65.spool -o outi65 2>erri65
rc=$?
[ "$rc" = 1 ] && [ ! -e outi65 ] \
    && grep -q '^init65\.spool:[0-9]*:[0-9]*: error: 65 initial equations, more than the 64 the generated code solves in one Newton iteration' erri65 \
    && ok "65 initial equations: an error at the first, exit 1, nothing written" || bad "65 initial equations: exit $rc, $(cat erri65)"

verdict
