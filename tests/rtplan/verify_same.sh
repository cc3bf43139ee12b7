#!/bin/sh
# verify_same.sh: what `compile --step` writes does not depend on whether
# the verification ran. The verification builds schedules of its own (with
# a group made implicit when the step is above the tolerance), which adds
# expression nodes before the emitter runs; every emitted temporary is named
# by what it computes (t_<hex>), not by node number, so the files are the
# same byte for byte with and without --no-verify. Two models: the rig
# (within the tolerance: only the main verification run) and a three-state
# model whose step is above it (1.6 % on y_out), so the verification also
# builds and runs both alternative schedules. (Before, with temporaries
# named t<node id> outside NAME_step, the second model's NAME_jac had t78
# without the verification and t79 with it; AT4's step also printed one
# product's operands in the other order, from expr_binary's order by id.)
# usage: verify_same.sh SPOOL SRC_DIR
set -u
spool=$1
src=$2
. "$(dirname "$0")/../lib/case.sh"
cd "$src" || exit 1
cat >"$tmp/vn.spool" <<'M'
// A reduced Newton state, an explicit lag at h/tau = 0.33 driven at 250 rad/s
// (explicit Euler's phase error puts the step above 1 %), an implicit state;
// parameter products that are hoisted into q after the verification ran.
model VerifyNames {
    parameter k1 = 2;
    parameter k2 = 0.5;
    parameter a = 0.2;
    state z = 0 @reduce;
    state y = 0;
    state w = 1 @implicit;
    der(z) = (1 + 0.5*sin(time/(0.004 s)) - z - a*k1*k2*z^3 - 0.1*w*k2*k1) / 1e-6;
    der(y) = k1*k2*(z - y) / 3e-3;
    der(w) = (k2*k1*y*z - w) / 0.05;
    output y_out = y;
    output w_out = w;
}
M
for m in models/clutch_rig.spool "$tmp/vn.spool"; do
    o="$tmp/$(basename "$m" .spool)"
    mkdir -p "$o/v" "$o/nv"
    "$spool" compile "$m" -o "$o/v" --step 1ms >"$o.out" 2>&1 || { bad "spool compile $m"; cat "$o.out"; exit 1; }
    "$spool" compile "$m" -o "$o/nv" --step 1ms --no-verify 2>"$o.err" || { bad "spool compile $m --no-verify"; cat "$o.err"; exit 1; }
    if [ "$m" != models/clutch_rig.spool ]; then
        if grep -q 'with the explicit states implicit instead' "$o.out"; then
            ok "$(basename "$m"): the verification ran the alternative schedules"
        else
            bad "$m: the verification did not run the alternative schedules"; cat "$o.out"
        fi
    fi
    n=$(ls "$o/v" | wc -l)
    if [ "$n" -lt 3 ]; then
        bad "$m: $n files written"
    elif diff -r "$o/v" "$o/nv" >"$o.diff"; then
        ok "$(basename "$m"): the $n files of compile --step 1ms are identical with and without --no-verify"
    else
        bad "$m: compile --step 1ms writes other files when the verification runs"; head -20 "$o.diff"
    fi
done
verdict
