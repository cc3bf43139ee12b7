#!/bin/sh
# stiff.sh: problems of the Bari test set for IVP solvers (F. Mazzia, C.
# Magherini et al., "Test Set for IVP Solvers", Univ. of Bari), written as
# Spool models in this folder, against the reference solutions the test set
# publishes, and the real-time step's partition and verification on them.
# usage: stiff.sh SPOOL SRC_DIR CASE
set -u
spool=$1
src=$2
case=$3
here="$src/tests/stiff"
. "$(dirname "$0")/../lib/case.sh"

# HIRES at t = 321.8122 under CVODE (rtol 1e-10, atol 1e-12) against the test
# set's reference solution (its 'hires' problem description): every
# component within 1e-6 relative (the CSV keeps 10 digits; CVODE's global
# error at rtol 1e-10 over the horizon is some 1e-8 here).
case_hires_reference() {
    "$spool" run "$here/hires.spool" --stop 321.8122 --times 321.8122 --rtol 1e-10 --atol 1e-12 --no-progress \
        -o "$tmp/c.csv" || { bad "spool run failed"; return; }
    awk -F, 'BEGIN { split("0.7371312573325668e-3 0.1442485726316185e-3 0.5888729740967575e-4 0.1175651343283149e-2 " \
                           "0.2386356198831331e-2 0.6238968252742796e-2 0.2849998395185769e-2 0.2850001604814231e-2", r, " ") }
        $1 == 321.8122 { for (i = 1; i <= 8; i++) { e = ($(i + 1) - r[i]) / r[i]; if (e < 0) e = -e; if (e > m) { m = e; w = i } } n++ }
        END { printf "%.3g (y%d)", m, w; exit !(n == 1 && m <= 1e-6) }' "$tmp/c.csv" >"$tmp/r" \
        && ok "HIRES at 321.8122 against the reference: worst relative error $(cat "$tmp/r") (limit 1e-6)" \
        || bad "HIRES against the reference: $(cat "$tmp/r")"
}

# CVODE's solution does not depend on the output grid (issue 13 item 7):
# HIRES at rtol 1e-10 with --times T and with --times 1,T gives the same
# state at T to 1e-12 relative (each component; read from --jacobians,
# which writes %.17g). Before, the first step came from the first output
# time and y6 differed in the 8th digit (3e-8 relative).
case_hires_grid() {
    for g in a:321.8122 b:1,321.8122; do
        "$spool" run "$here/hires.spool" --stop 321.8122 --times "${g#*:}" --rtol 1e-10 --atol 1e-12 --no-progress \
            -o "$tmp/${g%%:*}.csv" --jacobians "$tmp/${g%%:*}.jac" || { bad "spool run --times ${g#*:} failed"; return; }
    done
    tail -n 1 "$tmp/a.jac" >"$tmp/a.last"
    tail -n 1 "$tmp/b.jac" >"$tmp/b.last"
    awk 'NR == FNR { for (i = 1; i <= 9; i++) a[i] = $i; next }
        { if ($1 != a[1]) { printf "times %s and %s", a[1], $1; exit 1 }
          for (i = 2; i <= 9; i++) { e = $i - a[i]; if (e < 0) e = -e; e /= (a[i] < 0 ? -a[i] : a[i]); if (e > m) { m = e; w = i - 1 } }
          if (m == 0) printf "0, every component the same double"; else printf "%.3g (y%d)", m, w
          exit !(m <= 1e-12) }' "$tmp/a.last" "$tmp/b.last" >"$tmp/r" \
        && ok "HIRES at 321.8122 with --times T and --times 1,T: largest relative difference $(cat "$tmp/r") (limit 1e-12)" \
        || bad "HIRES depends on the output grid: $(cat "$tmp/r")"
}

# The real-time partition at h = 10 ms: HIRES's fast mode is (1, -1) in
# (y7, y8), so y7 and y8 are in one group, and the step conserves y7 + y8 to
# rounding (1e-9 of it: both are integrated by the same linear formula, which
# keeps every linear invariant of the right-hand side).
case_hires_partition() {
    "$spool" report "$here/hires.spool" --step 10ms --horizon 321.8122 >"$tmp/rep" 2>&1 || { bad "spool report failed"; cat "$tmp/rep"; return; }
    g7=$(awk '$1 == "y7" { print $4 }' "$tmp/rep")
    g8=$(awk '$1 == "y8" { print $4 }' "$tmp/rep")
    [ -n "$g7" ] && [ "$g7" = "$g8" ] && ok "y7 and y8 in one group: $g7" || bad "y7 is $g7, y8 is $g8"
    "$spool" run "$here/hires.spool" --solver rt --step 10ms --horizon 321.8122 --stop 321.81 --sample 1 --no-progress \
        -o "$tmp/rt.csv" 2>"$tmp/err" || { bad "spool run --solver rt failed: $(cat "$tmp/err")"; return; }
    awk -F, 'NR > 1 { e = $10 - 0.0057; if (e < 0) e = -e; if (e > m) m = e; n++ } END { printf "%.3g over %d rows", m, n; exit !(n == 323 && m <= 0.0057e-9) }' \
        "$tmp/rt.csv" >"$tmp/r" && ok "y7 + y8 conserved by the step: max drift $(cat "$tmp/r") (limit 5.7e-12)" \
        || bad "y7 + y8 drifts: $(cat "$tmp/r")"
}

# The verification catches a wrong partition and names the group: HIRES with
# y7 forced explicit (the split that the mode rule now avoids) is 7 % NRMSE
# from CVODE at 10 ms; compile --verify-tol 1% refuses (exit 1, nothing
# written) and notes that the explicit group made implicit brings it below
# the limit; without --verify-tol it warns and writes the code.
case_hires_verify() {
    sed 's/state y7: 1 = 0;/state y7: 1 = 0 @explicit;/' "$here/hires.spool" >"$tmp/split.spool"
    grep -q '@explicit' "$tmp/split.spool" || { bad "could not annotate y7"; return; }
    "$spool" compile "$tmp/split.spool" -o "$tmp/out" --step 10ms --horizon 321.8122 --verify-tol 1% 2>"$tmp/err"
    rc=$?
    [ "$rc" = 1 ] && [ ! -e "$tmp/out" ] && ok "refused with --verify-tol 1%: exit 1, no output directory" \
        || bad "--verify-tol 1%: exit $rc, output $(ls "$tmp/out" 2>&1)"
    grep -q '^spool: error: verification: .*worst NRMSE [0-9.]* % (o[78]: RMSE [0-9.e+-]* / range [0-9.e+-]*), limit 1 %; no code is written$' "$tmp/err" \
        && ok "message: $(head -n 1 "$tmp/err")" || bad "message: $(cat "$tmp/err")"
    n=$(sed -n 's/^spool: note: with the explicit states implicit instead: worst NRMSE \([0-9.e-]*\) % .*/\1/p' "$tmp/err")
    awk -v n="$n" 'BEGIN { exit !(n != "" && n < 1) }' && ok "attributed to the explicit group: $n % once it is implicit" \
        || bad "attribution: $(cat "$tmp/err")"
    "$spool" compile "$tmp/split.spool" -o "$tmp/out" --step 10ms --horizon 321.8122 2>"$tmp/err"
    rc=$?
    [ "$rc" = 0 ] && [ -s "$tmp/out/Hires.c" ] && grep -q '^spool: warning: verification: ' "$tmp/err" \
        && ok "without --verify-tol: a warning, the code written" || bad "without --verify-tol: exit $rc, $(cat "$tmp/err")"
}

# The clutch rig's 1 ms step verified over the 2 s of its scenario: every
# output within the default 1 % (the states are printed, not held to it: the
# piston's velocity through stick/slip is ~9 % NRMSE).
case_rig_verify() {
    "$spool" report "$src/models/clutch_rig.spool" --step 1ms --horizon 2 >"$tmp/rep" 2>&1 || { bad "spool report failed: $(tail -3 "$tmp/rep")"; return; }
    line=$(grep '^verification: ' "$tmp/rep")
    echo "$line" | grep -q 'from 0 to 2 s, 2001 instants: worst NRMSE [0-9.]* % ([a-z_]*: RMSE [0-9.e+-]* / range [0-9.e+-]*), limit 1 %$' \
        && ok "$line" || bad "$line"
    n=$(awk '$1 == "output" { n++ } END { print n + 0 }' "$tmp/rep")
    [ "$n" = 9 ] && ok "9 outputs compared" || bad "$n outputs compared, the rig has 9"
}

# VDPOL at t = 2 under CVODE (rtol 1e-10) against the test set's reference
# solution: within 1e-6 relative (the jumps make the global error some 1e-8).
case_vdpol_reference() {
    "$spool" run "$here/vdpol.spool" --stop 2 --times 2 --rtol 1e-10 --atol 1e-10 --no-progress -o "$tmp/c.csv" \
        || { bad "spool run failed"; return; }
    awk -F, '$1 == 2 { a = ($2 - 1.706167732170483) / 1.706167732170483; b = ($3 + 0.8928097010247975) / 0.8928097010247975
                       if (a < 0) a = -a; if (b < 0) b = -b; m = a > b ? a : b; n++ }
        END { printf "%.3g", m; exit !(n == 1 && m <= 1e-6) }' "$tmp/c.csv" >"$tmp/r" \
        && ok "VDPOL at t = 2 against the reference: worst relative error $(cat "$tmp/r") (limit 1e-6)" \
        || bad "VDPOL against the reference: $(cat "$tmp/r")"
}

# No reduction is accepted across the fold: over a horizon that reaches the
# first jump (t = 0.807), the fold check over every CVODE step of the
# reference run sees J_RR = (1 - y1^2)/eps fall to h*|J_RR| < 5 (at h = 0.1 ms
# that is |y1^2 - 1| < 0.05) before the fold, and y2 is not reduced (implicit,
# the reason names the fold and its time); the step at 0.1 ms is then refused
# by the verification (the jump is not resolved: 41 % NRMSE), nothing written.
# Over 0.5 s, before the fold, the reduction is accepted and verified.
case_vdpol_fold() {
    "$spool" report "$here/vdpol.spool" --step 1e-4 --horizon 2 --no-verify >"$tmp/rep2" 2>&1 || { bad "spool report over 2 s failed"; return; }
    grep -q '^  y2 .* implicit  fast, but its quasi-steady equation is near a fold at t = 0\.80[0-9]* s (h\*|lambda| = [0-9.]* of its Jacobian J_RR (limit 5))$' "$tmp/rep2" \
        && grep -q '^groups: .* 0 reduced$' "$tmp/rep2" && grep -q '^reduced states checked at every CVODE step of the reference run: [0-9]* steps' "$tmp/rep2" \
        && ok "over 2 s: not reduced, $(grep '^  y2 ' "$tmp/rep2" | sed 's/.*implicit  //')" || bad "over 2 s: $(cat "$tmp/rep2")"
    "$spool" compile "$here/vdpol.spool" -o "$tmp/out" --step 1e-4 --horizon 2 --verify-tol 1% 2>"$tmp/err"
    rc=$?
    [ "$rc" = 1 ] && [ ! -e "$tmp/out" ] && grep -q '^spool: error: verification: .*limit 1 %; no code is written$' "$tmp/err" \
        && ok "over 2 s at 0.1 ms: refused, $(grep '^spool: error: verification' "$tmp/err" | sed 's/.*instants: //')" || bad "over 2 s: exit $rc, $(cat "$tmp/err")"
    "$spool" report "$here/vdpol.spool" --step 1e-4 --horizon 0.5 >"$tmp/rep" 2>&1 || { bad "spool report failed"; return; }
    grep -q '^  y2 .* reduced ' "$tmp/rep" && grep -q '^verification: .*, limit 1 %$' "$tmp/rep" \
        && ok "over 0.5 s: reduced, $(grep '^verification' "$tmp/rep" | sed 's/.*instants: //')" || bad "over 0.5 s: $(cat "$tmp/rep")"
    # that step run past its horizon reports leaving the verified region
    # (status bit 1: -J_RR = (y1^2 - 1)/eps below half its smallest value over
    # the 0.5 s, reached at y1 = 1.33, t = 0.706 s) before the fold at 0.807 s
    "$spool" run "$here/vdpol.spool" --solver rt --step 1e-4 --horizon 0.5 --stop 1 --times 1 --no-verify --no-progress \
        -o "$tmp/past.csv" 2>"$tmp/past.err" || { bad "--solver rt past the horizon failed: $(cat "$tmp/past.err")"; return; }
    sed -n "s/^spool: warning: the step of model 'Vdpol' from t = \([0-9.]*\) s to .* left the region where it is valid.*/\1/p" \
        "$tmp/past.err" >"$tmp/t"
    awk -v t="$(cat "$tmp/t")" 'BEGIN { exit !(t != "" && t > 0.5 && t < 0.807) }' \
        && ok "past the 0.5 s horizon: the step warns at t = $(cat "$tmp/t") s, before the fold (0.807 s)" \
        || bad "past the horizon: $(cat "$tmp/past.err")"
}

# --on-invalid fail (issue 13 item 3): the same step past its horizon stops
# at the first step whose status has bit 1 (outside the verified region),
# exit 1, the error naming the step's times; the rows before it are kept in
# OUT.partial.csv (the last one within a row interval, 0.01 s, of the step's
# start), OUT.csv is not written. A value other than fail or warn is refused.
case_vdpol_on_invalid() {
    "$spool" run "$here/vdpol.spool" --solver rt --step 1e-4 --horizon 0.5 --stop 1 --sample 0.01 --no-verify --no-progress \
        --on-invalid fail -o "$tmp/past.csv" 2>"$tmp/past.err"
    rc=$?
    t=$(sed -n "s/^spool: error: the step of model 'Vdpol' from t = \([0-9.]*\) s to .* left the region where it is valid.*; the run stops (--on-invalid warn lets it go on)$/\1/p" "$tmp/past.err")
    last=$(tail -n 1 "$tmp/past.partial.csv" 2>/dev/null | cut -d, -f1)
    [ "$rc" = 1 ] && [ ! -e "$tmp/past.csv" ] && [ -n "$t" ] && [ -n "$last" ] \
        && awk -v t="$t" -v l="$last" 'BEGIN { exit !(t > 0.5 && t < 0.807 && l <= t && l > t - 0.01 - 1e-9) }' \
        && ok "--on-invalid fail: exit 1 at the step from t = $t s, rows kept up to t = $last s" \
        || bad "--on-invalid fail: exit $rc, last row ${last:-none}, $(cat "$tmp/past.err")"
    "$spool" run "$here/vdpol.spool" --solver rt --on-invalid maybe --no-progress -o "$tmp/x.csv" 2>"$tmp/bad.err"
    rc=$?
    [ "$rc" = 1 ] && grep -q "^spool: error: .*--on-invalid.*fail or warn" "$tmp/bad.err" \
        && ok "--on-invalid maybe refused: $(head -n 1 "$tmp/bad.err")" || bad "--on-invalid maybe: exit $rc, $(cat "$tmp/bad.err")"
}

# The step converges at second order on a smooth stiff problem: VDPOL with
# eps = 1e-2 (mu = 10), both states @implicit, at t = 2 against CVODE (rtol
# 1e-11): halving h from 1 ms divides the error by 2^p with p in [1.8, 2.3].
case_vdpol_order() {
    sed 's/eps: 1 = 1e-6/eps: 1 = 1e-2/; s/state y1: 1 = 2;/state y1: 1 = 2 @implicit;/; s/state y2: 1 = 0;/state y2: 1 = 0 @implicit;/' \
        "$here/vdpol.spool" >"$tmp/v.spool"
    "$spool" run "$tmp/v.spool" --stop 2 --times 2 --rtol 1e-11 --atol 1e-11 --no-progress -o "$tmp/ref.csv" || { bad "CVODE run failed"; return; }
    ref=$(awk -F, '$1 == 2 { print $2 }' "$tmp/ref.csv")
    errs=""
    for h in 1e-3 5e-4 2.5e-4; do
        "$spool" run "$tmp/v.spool" --solver rt --step $h --stop 2 --times 2 --no-verify --no-progress -o "$tmp/rt.csv" \
            || { bad "--solver rt --step $h failed"; return; }
        errs="$errs $(awk -F, -v r="$ref" '$1 == 2 { e = $2 - r; if (e < 0) e = -e; print e }' "$tmp/rt.csv")"
    done
    set -- $errs
    awk -v a="$1" -v b="$2" -v c="$3" 'BEGIN { p = log(a / b) / log(2); q = log(b / c) / log(2)
            printf "errors %.3g %.3g %.3g, orders %.2f %.2f", a, b, c, p, q; exit !(p >= 1.8 && p <= 2.3 && q >= 1.8 && q <= 2.3) }' >"$tmp/r" \
        && ok "ROS2 on VDPOL mu = 10: $(cat "$tmp/r")" || bad "ROS2 on VDPOL mu = 10: $(cat "$tmp/r")"
}

# VDPOL (eps = 1e-6) with both states implicit through its jumps (issue 13
# item 4, numerics.md §9). At h = 1 us the jump's growing mode, lambda up to
# (1 - y1^2)/eps = 1e6 /s at y1 = 0, has gamma*h*lambda = 1.7 > 1, so the
# L-stable step damps it instead of growing it (it followed the repelling
# middle branch y2 = y1/(1 - y1^2), |y1| < 1, at 10 us); the step reports it,
# status bit 1, and --solver rt warns once with the time, inside the first
# jump (t = 0.807 s). At h = 50 ns (gamma*h*lambda <= 0.09) the landing
# after each jump is right to (h/eps)^2 and the step follows CVODE over one
# period (to 1.65 s, both jumps): the verification accepts it at
# --verify-tol 10 % (a jump that is late by d over a span S costs an NRMSE of
# about sqrt(d/S) of the jump's size, so 10 % is the NRMSE of the 1 %-of-the-
# period limit on the jump times; at 1 % no practical step passes: 5.4 % at
# 50 ns), and the times where y1 crosses 0 are within 1 % of the period of
# CVODE's (rtol 1e-10; rows every 0.1 ms).
case_vdpol_jumps() {
    sed 's/state y1: 1 = 2;/state y1: 1 = 2 @implicit;/; s/state y2: 1 = 0;/state y2: 1 = 0 @implicit;/' \
        "$here/vdpol.spool" >"$tmp/v.spool"
    "$spool" run "$tmp/v.spool" --solver rt --step 1e-6 --horizon 1.65 --stop 1.65 --times 1.65 --no-verify --no-progress \
        -o "$tmp/coarse.csv" 2>"$tmp/coarse.err" || { bad "--solver rt --step 1e-6 failed: $(cat "$tmp/coarse.err")"; return; }
    grep -q "^spool: warning: the step of model 'Vdpol' from t = 0\.807[0-9]* s to .* left the region where it is valid" \
        "$tmp/coarse.err" && ok "at 1 us: $(head -n 1 "$tmp/coarse.err" | cut -c1-110)..." || bad "at 1 us, no warning: $(cat "$tmp/coarse.err")"
    "$spool" run "$tmp/v.spool" --stop 1.65 --sample 1e-4 --rtol 1e-10 --atol 1e-10 --no-progress -o "$tmp/ref.csv" \
        || { bad "CVODE run failed"; return; }
    "$spool" run "$tmp/v.spool" --solver rt --step 5e-8 --horizon 1.65 --verify-tol 10% --stop 1.65 --sample 1e-4 \
        --no-progress -o "$tmp/rt.csv" 2>"$tmp/rt.err" || { bad "at 50 ns: refused or failed: $(cat "$tmp/rt.err")"; return; }
    [ ! -s "$tmp/rt.err" ] && ok "at 50 ns: accepted by the verification at 10 %, no warning" || bad "at 50 ns: $(cat "$tmp/rt.err")"
    cross() { awk -F, 'NR > 2 && (p > 0) != ($2 > 0) { printf "%s ", $1 } NR > 1 { p = $2 }' "$1"; }
    awk -v a="$(cross "$tmp/ref.csv")" -v b="$(cross "$tmp/rt.csv")" 'BEGIN {
            na = split(a, r, " "); nb = split(b, s, " "); T = 2 * (r[2] - r[1]); w = 0
            for (i = 1; i <= 2; i++) { e = s[i] - r[i]; if (e < 0) e = -e; if (e > w) w = e }
            printf "jumps at %s, %s s (CVODE %s, %s s), worst %.3g %% of the period %.4g s (limit 1 %%)", s[1], s[2], r[1], r[2], 100 * w / T, T
            exit !(na == 2 && nb == 2 && w <= 0.01 * T) }' >"$tmp/r" \
        && ok "$(cat "$tmp/r")" || bad "$(cat "$tmp/r")"
}

type "case_$case" >/dev/null 2>&1 || { echo "stiff.sh: unknown case '$case'" >&2; exit 2; }
echo "stiff.$case:"
"case_$case"
echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ] && [ "$pass" -gt 0 ]
