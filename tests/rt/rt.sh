#!/bin/sh
# rt.sh: the generated real-time step (spool run --solver rt), case by case.
# The scheme is checked against its own discrete recursion computed here in
# awk (so any deviation is a bug, not a truncation error), the partition
# against the thesis's static spool mapping, and the rig for stability.
# usage: rt.sh SPOOL SRC_DIR CASE
set -u
spool=$1
src=$2
case=$3
. "$(dirname "$0")/../lib/case.sh"

# Largest |a - b| over rows, b from an awk recursion; columns by name.
case_implicit() {
    cat >"$tmp/ms.spool" <<'M'
// Both states forced into the implicit group.
model MSImplicit {
    parameter m: kg = 1 kg;
    parameter k: N/m = 400 N/m;
    parameter c: N*s/m = 4 N*s/m;
    state x: m = 10 mm @implicit;
    state v: m/s = 0 m/s @implicit;
    der(x) = v;
    m*der(v) = -k*x - c*v;
    output position: m = x;
    output velocity: m/s = v;
}
M
    "$spool" run "$tmp/ms.spool" --solver rt --scheme euler --step 1ms --stop 0.5 --sample 1ms --output "$tmp/ms.csv" \
        --no-progress || { bad "spool run --solver rt --scheme euler failed"; return; }
    # linearly implicit Euler on x' = A x: (I - hA) d = h A x, x += d (exact for
    # a linear system); the CSV holds 10 digits, so 1e-9 of the amplitude
    err=$(awk -F, 'NR == 1 { next }
        NR == 2 { x = 0.01; v = 0; h = 0.001; k = 400; c = 4 }
        NR > 2 {
            # A = [0 1; -k -c]; M = I - hA = [1 -h; hk 1+hc]; r = h*(v, -k x - c v)
            r1 = h * v; r2 = h * (-k * x - c * v)
            det = 1 * (1 + h * c) + h * h * k
            d1 = (r1 * (1 + h * c) + h * r2) / det
            d2 = (r2 - h * k * r1) / det
            x += d1; v += d2
        }
        { e = $2 - x; if (e < 0) e = -e; if (e > m) m = e }
        END { print m }' "$tmp/ms.csv")
    awk -v e="$err" 'BEGIN { exit !(e <= 1e-11) }' && ok "--scheme euler: (I - hJ) dx = h f exactly: max error $err m (limit 1e-11 m = 1e-9 x0)" \
        || bad "--scheme euler: max error $err m"
    # ROS2 (the default), gamma = 1 + 1/sqrt(2), with its per-state switch
    # test |k1 + k2| <= 2 |k1| (else the block takes the Euler increment)
    "$spool" run "$tmp/ms.spool" --solver rt --step 1ms --stop 0.5 --sample 1ms --output "$tmp/ros.csv" --no-progress \
        || { bad "spool run --solver rt failed"; return; }
    err=$(awk -F, 'function ab(z) { return z < 0 ? -z : z }
        function solve(g, r1, r2) {          # (I - g h A) z = (r1, r2)
            det = 1 + g * h * c + g * g * h * h * k
            z1 = (r1 * (1 + g * h * c) + g * h * r2) / det
            z2 = (r2 - g * h * k * r1) / det
        }
        NR == 1 { next }
        NR == 2 { x = 0.01; v = 0; h = 0.001; k = 400; c = 4; g = 1 + sqrt(0.5) }
        NR > 2 {
            solve(g, v, -k * x - c * v); a1 = z1; a2 = z2
            x1 = x + h * a1; v1 = v + h * a2
            solve(g, v1 - 2 * a1, -k * x1 - c * v1 - 2 * a2); b1 = z1; b2 = z2
            solve(1, v, -k * x - c * v); e1 = z1; e2 = z2
            if (ab(a1 + b1) <= 2 * ab(a1) && ab(a2 + b2) <= 2 * ab(a2)) { x += h * (1.5 * a1 + 0.5 * b1); v += h * (1.5 * a2 + 0.5 * b2); two++ }
            else { x += h * e1; v += h * e2 }
        }
        { e = $2 - x; if (e < 0) e = -e; if (e > m) m = e }
        END { print m, two + 0, NR - 2 }' "$tmp/ros.csv")
    set -- $err
    awk -v e="$1" 'BEGIN { exit !(e <= 1e-11) }' && ok "ROS2 follows its recursion exactly: max error $1 m (limit 1e-11 m); $2 of $3 steps two-stage" \
        || bad "ROS2: max error $1 m"
    # and it is second order: against the exact solution at t = 0.5 s, halving h
    # divides the error by about 4 (Euler: by 2)
    for hh in 2ms 1ms 0.5ms; do
        for sch in ros2 euler; do
            "$spool" run "$tmp/ms.spool" --solver rt --scheme $sch --step $hh --stop 0.5 --times 0.5 \
                --output "$tmp/o_${sch}_$hh.csv" --no-progress || { bad "spool run --step $hh failed"; return; }
        done
    done
    for sch in ros2 euler; do
        r=$(for hh in 2ms 1ms 0.5ms; do tail -n 1 "$tmp/o_${sch}_$hh.csv"; done | awk -F, '
            # exact: x = e^{-2t} (x0 cos wt + 2 x0/w sin wt), w = sqrt(400 - 4)
            { w = sqrt(396); t = $1; xe = 0.01 * exp(-2 * t) * (cos(w * t) + 2 / w * sin(w * t)); e[NR] = $2 - xe; if (e[NR] < 0) e[NR] = -e[NR] }
            END { printf "%.3f %.3f", log(e[1] / e[2]) / log(2), log(e[2] / e[3]) / log(2) }')
        set -- $r
        if [ $sch = ros2 ]; then lo=1.8; hi=2.3; else lo=0.8; hi=1.3; fi
        awk -v a="$1" -v b="$2" -v lo=$lo -v hi=$hi 'BEGIN { exit !(a >= lo && a <= hi && b >= lo && b <= hi) }' \
            && ok "$sch: observed order $1, $2 from h = 2, 1, 0.5 ms (expected $lo-$hi)" || bad "$sch: observed order $1, $2 (expected $lo-$hi)"
    done
}

case_reduced() {
    cat >"$tmp/fs.spool" <<'M'
// A fast lag (10 us) reduced to its quasi-steady value, driving a slow one.
model FastSlow {
    state a = 0 @reduce;
    state b = 0 @explicit;
    der(a) = (1 - a) / 1e-5;
    der(b) = (2*a - b) / 0.1;
    output a_out = a;
    output b_out = b;
}
M
    "$spool" run "$tmp/fs.spool" --solver rt --step 1ms --stop 0.3 --sample 1ms --output "$tmp/fs.csv" --no-progress \
        || { bad "spool run --solver rt failed"; return; }
    # reduced: 0 = (1 - a)/1e-5 gives a = 1; Heun on b (ROS2 with J = 0 there):
    # f = (2 - b)/0.1, b += h/2 (f(b) + f(b + h f(b)))
    err=$(awk -F, 'NR == 2 { b = 0 } NR > 2 { f0 = (2 - b) / 0.1; f1 = (2 - b - 0.001 * f0) / 0.1; b += 0.0005 * (f0 + f1) }
        NR > 2 { e = $3 - b; if (e < 0) e = -e; if (e > m) m = e; ea = $2 - 1; if (ea < 0) ea = -ea; if (ea > ma) ma = ea }
        END { print (m > ma ? m : ma) }' "$tmp/fs.csv")
    awk -v e="$err" 'BEGIN { exit !(e <= 1e-9) }' && ok "reduced state a = 1 and Heun on b: max error $err (limit 1e-9: 10 printed digits)" \
        || bad "reduced/explicit: max error $err"
}

# The thesis's reduced spool (eq. 2.23) comes out of eqs. 2.11-2.12 by itself:
# the library valve on a chamber, no annotations. At a step where the spool
# is far faster than h (0.1 s here; its poles are ~240 and ~2300 rad/s) the
# analysis reduces L and v, keeps the chamber pressure (whose mode vanishes
# when the valve closes) out of the reduced group, and the quasi-steady force
# balance, solved symbolically, is L = (F_mag - K*L_preload - A*P_r)/K
# between the end stops.
case_spool_mapping() {
    cat >"$tmp/valve.spool" <<M
import "$src/models/lib/hydraulics.spool";
model ValveOnChamber {
    PressureSource supply(p = 10 bar);
    ReducingValve prv;
    Volume chamber(V = 0.1 L);
    Tank tank;
    connect(supply.out, prv.supply);
    connect(prv.work, chamber.a);
    connect(prv.tank, tank.a);
    input u: V = 3 V;
    prv.u = u;
    output p: Pa = chamber.p;
}
M
    "$spool" report "$tmp/valve.spool" --step 0.1s >"$tmp/report.txt" || { bad "spool report failed"; return; }
    grep -q '^  prv.L .* reduced   fast: ' "$tmp/report.txt" && ok "the analysis reduces prv.L at h = 0.1 s" || bad "prv.L not reduced by the analysis"
    grep -q '^  prv.v .* reduced   fast: ' "$tmp/report.txt" && ok "the analysis reduces prv.v at h = 0.1 s" || bad "prv.v not reduced by the analysis"
    grep -q '^  chamber.p .* implicit ' "$tmp/report.txt" && ok "the chamber pressure behind the valve stays implicit" \
        || bad "chamber.p not implicit"
    grep -q '^    prv.v := 0$' "$tmp/report.txt" && ok "der(L) = v = 0 gives v = 0" || bad "no 'prv.v := 0'"
    # the unconstrained piece, and the fallback: exactly eq. 2.23
    grep -q 'then (prv.F - prv.K\*prv.L0 - prv.A\*prv.work.p)/prv.K else' "$tmp/report.txt" \
        && ok "prv.L := (F - K*L0 - A*P)/K inside the stops (eq. 2.23)" || { bad "eq. 2.23 not found"; cat "$tmp/report.txt"; }
    # @reduce on the chamber pressure is refused: its equation vanishes when the valve closes
    sed 's/Volume chamber(V = 0.1 L);/Volume chamber(V = 0.1 L) @reduce(p);/' "$tmp/valve.spool" >"$tmp/valve_r.spool"
    "$spool" compile "$tmp/valve_r.spool" -o "$tmp" --step 0.1s 2>"$tmp/refused.err" || { bad "spool compile failed"; return; }
    grep -q "^spool: warning: @reduce of 'chamber.p' refused: quasi-steady equation singular" "$tmp/refused.err" \
        && ok "@reduce of the chamber pressure is refused with a warning; it is integrated implicitly" \
        || { bad "no refusal"; cat "$tmp/refused.err"; }
    "$spool" report "$tmp/valve.spool" --step 1ms >"$tmp/report1.txt" || { bad "spool report failed"; return; }
    grep -q '^  prv.L .* implicit ' "$tmp/report1.txt" && ok "at h = 1 ms the spool is not far faster than the step: implicit" \
        || bad "prv.L at 1 ms is not implicit"
}

# The full rig is stiff: explicit Euler at 1 ms blows up; the generated step
# at 1 ms stays bounded over the whole profile.
case_rig_stability() {
    if "$spool" run "$src/models/clutch_rig.spool" --solver euler --step 1ms --stop 2 --sample 1ms \
            --output "$tmp/euler.csv" --no-progress 2>"$tmp/euler.err"; then
        bad "explicit Euler at 1 ms ran to the end"
    elif grep -q -e "became .* at t = " -e "state .* is -*[nai][anf][nf] at t = " "$tmp/euler.err"; then
        ok "explicit Euler at 1 ms fails: $(head -n 1 "$tmp/euler.err")"
    else
        bad "explicit Euler at 1 ms stopped, but not by a diverging state: $(head -n 1 "$tmp/euler.err")"
    fi
    "$spool" run "$src/models/clutch_rig.spool" --solver rt --step 1ms --stop 2 --sample 1ms \
        --output "$tmp/rt.csv" --no-progress || { bad "spool run --solver rt failed"; return; }
    # bounded: chamber pressure within [-1, 12] bar (the line is at 9 bar), finite everywhere
    awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; next }
        { p = $(col["p_chamber"]); if (p != p + 0 || p < -1e5 || p > 1.2e6) bad++ ; n++ }
        END { exit !(bad == 0 && n == 2001) }' "$tmp/rt.csv" \
        && ok "the real-time step at 1 ms stays bounded (2001 rows, p_chamber in [-1, 12] bar)" \
        || bad "the real-time step at 1 ms is not bounded"
}

# Issue 3 acceptance on the rig: the 1 ms step against the full model under
# CVODE (rtol 1e-8): NRMSE = RMSE / (max - min of the reference) <= 1 % for
# chamber pressure, piston displacement and valve flow, and the PID tracks
# within 0.2 bar over fill and engagement (0.3-0.9 s), as in the thesis's
# experiment. The limits are the issue's; the CSV's 10 digits and CVODE's
# rtol 1e-8 are far below them, so what is measured is the step's own error.
# rig_metrics MODEL [OPTION...]: the 1 ms step (RIG_STEP: another) against CVODE (rtol 1e-8) over the 2 s
# profile into $tmp/metrics.txt: "name NRMSE% RMSE/mean% instants" for the
# chamber pressure, piston travel and valve flow, then "track BAR".
rig_metrics() {
    "$spool" run "$@" --solver rt --step "${RIG_STEP:-1ms}" --stop 2 --sample 1ms \
        --output "$tmp/rt.csv" --no-progress || { bad "spool run --solver rt failed"; return 1; }
    "$spool" run "$@" --rtol 1e-8 --atol 1e-10 --stop 2 --sample 1ms \
        --output "$tmp/cv.csv" --no-progress || { bad "spool run (CVODE) failed"; return 1; }
    # spool diff's NRMSE (RMSE / range of the reference, on the instants both
    # files have, after an event); its tube is opened wide: only the NRMSE counts here
    "$spool" diff "$tmp/cv.csv" "$tmp/rt.csv" --signals p_chamber,x_piston,q_valve --abs 1e30 >"$tmp/diff.txt" \
        || { bad "spool diff failed: $(cat "$tmp/diff.txt")"; return 1; }
    awk '$1 == "PASS" { for (i = 3; i < NF; i++) if ($i == "NRMSE") e = $(i + 1); else if ($i == "over") n = $(i + 1)
                        else if ($i == "RMSE/mean") m = $(i + 1); print $2, e, m, n }' \
        "$tmp/diff.txt" >"$tmp/metrics.txt"
    [ "$(wc -l <"$tmp/metrics.txt")" = 3 ] || { bad "no NRMSE of three signals in: $(cat "$tmp/diff.txt")"; return 1; }
    # every instant of the 1 ms grid compared, none missing from either file
    awk '$4 != 2001 { exit 1 }' "$tmp/metrics.txt" || { bad "not 2001 common instants: $(cat "$tmp/metrics.txt")"; return 1; }
    # largest |p_chamber - p_ref| of the step over fill and engagement
    awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; next }
        $1 >= 0.3 && $1 <= 0.9 { e = $(col["p_chamber"]) - $(col["p_ref"]); if (e < 0) e = -e; if (e > m) m = e }
        END { printf "track %.4f\n", m / 1e5 }' "$tmp/rt.csv" >>"$tmp/metrics.txt"
}

case_rig_accuracy() {
    rig_metrics "$src/models/clutch_rig.spool" || return
    while read -r name nrmse rel n; do
        case $name in
        track) awk -v e="$nrmse" 'BEGIN { exit !(e <= 0.2) }' && ok "the PID tracks within $nrmse bar over 0.3-0.9 s at 1 ms (limit 0.2 bar)" \
                   || bad "tracking error $nrmse bar over 0.3-0.9 s (limit 0.2)" ;;
        *) awk -v e="$nrmse" 'BEGIN { exit !(e <= 1) }' && ok "$name NRMSE $nrmse % over $n instants (limit 1 %; RMSE/mean $rel %)" \
                   || bad "$name NRMSE $nrmse % (limit 1 %)" ;;
        esac
    done <"$tmp/metrics.txt"
}

# The same limits at 0.1 ms, the step the thesis's simulations needed: a
# smaller step must not do worse (with the exact tangent of the seal
# friction's tanh in the step's matrix, the piston chattered at 0.1 ms and
# the flow was 11 % off; docs/numerics.md §9).
case_rig_fine() {
    RIG_STEP=0.1ms rig_metrics "$src/models/clutch_rig.spool" || return
    while read -r name nrmse rel n; do
        case $name in
        track) ;;
        *) awk -v e="$nrmse" 'BEGIN { exit !(e <= 1) }' && ok "0.1 ms: $name NRMSE $nrmse % (limit 1 %)" \
                   || bad "0.1 ms: $name NRMSE $nrmse % (limit 1 %)" ;;
        esac
    done <"$tmp/metrics.txt"
}

# The thesis's reduced-order system (eqs. 2.23-2.24) in the step: the rig
# with its valve annotated @reduce(L, v), against the full model under CVODE.
# Pressure and travel stay within the 1 % of rig_accuracy; the flow is
# printed: the static spool drops the spool's lag, which is why the rig
# leaves the spool to the analysis.
case_rig_annotated() {
    sed 's/^    ReducingValve prv;/    ReducingValve prv @reduce(L, v);/' "$src/models/clutch_rig.spool" >"$tmp/rig_r.spool"
    grep -q 'prv @reduce(L, v);' "$tmp/rig_r.spool" || { bad "could not annotate the rig's valve"; return; }
    "$spool" report "$tmp/rig_r.spool" -I "$src/models" --step 1ms >"$tmp/report.txt" || { bad "spool report failed"; return; }
    grep -q '^  prv.L .* reduced   annotated @reduce' "$tmp/report.txt" && ok "prv.L reduced by the annotation" || bad "prv.L not reduced"
    rig_metrics "$tmp/rig_r.spool" -I "$src/models" || return
    while read -r name nrmse rel n; do
        case $name in
        p_chamber|x_piston) awk -v e="$nrmse" 'BEGIN { exit !(e <= 1) }' && ok "static spool: $name NRMSE $nrmse % (limit 1 %)" \
                   || bad "static spool: $name NRMSE $nrmse % (limit 1 %)" ;;
        # the reason the rig leaves the spool implicit: the static mapping drops
        # its lag, and the flow shows it (measured 2.6 %, the full spool's 0.61 %)
        q_valve) awk -v e="$nrmse" 'BEGIN { exit !(e > 1) }' && ok "static spool: q_valve NRMSE $nrmse %, above the 1 % the full spool meets" \
                   || bad "static spool: q_valve NRMSE $nrmse % (the reduction no longer costs flow accuracy: revisit the rig's choice)" ;;
        esac
    done <"$tmp/metrics.txt"
}

# The rig's step is straight-line code: no loop at all in NAME_step, and its
# Jacobian and LU stored only at the structural nonzeros of the implicit
# block (with the fill of the compile-time pivot order).
case_straight_line() {
    "$spool" compile "$src/models/clutch_rig.spool" -o "$tmp/gen" --step 1ms >/dev/null || { bad "spool compile failed"; return; }
    sed -n '/^int ClutchRig_step(/,/^}/p' "$tmp/gen/ClutchRig.c" >"$tmp/step.c"
    [ -s "$tmp/step.c" ] || { bad "no ClutchRig_step in the generated code"; return; }
    # code only: comments dropped (they may say "for")
    sed -e 's|/\*.*\*/||g' "$tmp/step.c" >"$tmp/code.c"
    if grep -nE '\b(for|while|do|goto)\b' "$tmp/code.c" >"$tmp/loops.txt"; then
        bad "ClutchRig_step has loops: $(head -n 2 "$tmp/loops.txt")"
    else
        ok "ClutchRig_step has no loop ($(wc -l <"$tmp/step.c") lines)"
    fi
    # implicit block of 5 states: the entries of I - gamma*h*J it stores
    # (a_<row>_<col>, named by the real-time system's states 1..5)
    stored=$(grep -oE '\ba_[0-9]+_[0-9]+\b' "$tmp/step.c" | sort -u | wc -l)
    # the block (L, v of the spool; x, v, P of the piston): J is nonzero at
    # L-v, v-L, v-v, v-P, x-v', v'-x, v'-v', v'-P, P-L, P-v', P-P; the diagonals of
    # L and x are exactly 1 (unit pivots, not stored); no fill in the compiled order
    [ "$stored" -eq 11 ] && ok "the LU stores $stored of the 25 entries of the 5x5 block" \
        || bad "the LU stores $stored of 25 entries (expected 11)"
}

# A real-time system that keeps a Newton block (a reduced state whose
# quasi-steady equation is cubic) has no symbolic Jacobian: its step is the
# linearly implicit Euler step through forward sensitivities, its LU still
# straight-line over the block's structure. Against CVODE (rtol 1e-10) it is
# first order: halving h halves the error.
case_newton_path() {
    cat >"$tmp/np.spool" <<'M'
// A fast nonlinear lag (1 us) reduced by Newton, driving a stiff pair.
model NewtonPath {
    state z = 0 @reduce;
    state y = 0 @implicit;
    state w = 1 @implicit;
    der(z) = (1 + 0.5*sin(time/(0.1 s)) - z - 0.2*z^3 - 0.1*w) / 1e-6;
    der(y) = (z - y) / 1e-4;
    der(w) = (y - w) / 0.05;
    output y_out = y;
    output w_out = w;
}
M
    "$spool" report "$tmp/np.spool" --step 1ms >"$tmp/report.txt" || { bad "spool report failed"; return; }
    grep -q '^step formula: linearly implicit Euler .*Newton block' "$tmp/report.txt" \
        && ok "the report names the one-stage formula (a Newton block)" || bad "wrong step formula: $(grep formula "$tmp/report.txt")"
    "$spool" run "$tmp/np.spool" --rtol 1e-10 --atol 1e-12 --stop 1 --sample 10ms --output "$tmp/cv.csv" --no-progress \
        || { bad "spool run (CVODE) failed"; return; }
    for hh in 1ms 0.5ms; do
        "$spool" run "$tmp/np.spool" --solver rt --step $hh --stop 1 --sample 10ms --output "$tmp/rt_$hh.csv" --no-progress \
            || { bad "spool run --solver rt --step $hh failed"; return; }
    done
    # largest |error| in w over the rows (same 10 ms grid, no events)
    e1=$(paste -d, "$tmp/cv.csv" "$tmp/rt_1ms.csv" | awk -F, 'NR > 1 { d = $3 - $6; if (d < 0) d = -d; if (d > m) m = d } END { print m }')
    e2=$(paste -d, "$tmp/cv.csv" "$tmp/rt_0.5ms.csv" | awk -F, 'NR > 1 { d = $3 - $6; if (d < 0) d = -d; if (d > m) m = d } END { print m }')
    # first order: about h/(2*tau) = 1 % of w's excursion (~0.5) per time constant
    awk -v a="$e1" 'BEGIN { exit !(a < 5e-3) }' && ok "w within $e1 of CVODE at 1 ms (limit 5e-3: h/(2 tau) of its ~0.5 excursion)" || bad "w error $e1 at 1 ms"
    awk -v a="$e1" -v b="$e2" 'BEGIN { r = a / b; exit !(r > 1.7 && r < 2.3) }' \
        && ok "first order: error $e1 at 1 ms, $e2 at 0.5 ms (ratio 1.7-2.3 expected)" || bad "errors $e1, $e2: not first order"
    # the rig at 20 ms with its piston velocity reduced (annotated: the fold
    # check finds its J_RR repelling at t = 0.136 s and would keep it
    # implicit) and the spool velocity reduced by the analysis, the former by
    # Newton between assignments that share subexpressions with the code
    # before the block: the C must declare each temporary once (it did not)
    sed 's/^    ClutchPiston piston;/    ClutchPiston piston @reduce(v);/' "$src/models/clutch_rig.spool" >"$tmp/rig_pv.spool"
    "$spool" compile "$tmp/rig_pv.spool" -I "$src/models" -o "$tmp/rig20" --step 20ms --no-verify >/dev/null 2>&1 || { bad "spool compile --step 20ms failed"; return; }
    grep -q 'Newton block' "$tmp/rig20/ClutchRig.c" || { bad "no Newton block in the rig at 20 ms"; return; }
    cc -std=c99 -Wall -Wextra -Werror -pedantic -Wshadow -c "$tmp/rig20/ClutchRig.c" -o "$tmp/rig20/m.o" \
        && ok "the rig's 20 ms step, with a Newton block, compiles with -Werror -Wshadow" || bad "the rig's 20 ms step does not compile"
}

# A reduced piston velocity (a nonlinear Newton block in the step, whose
# solve loops over i, c and m) at the 1 ms step under both schemes: the C
# declares only what it uses, -Werror -Wshadow. four_rigs.spool keeps its
# @implicit(v) for its verification, not for this (models/four_rigs.spool).
case_reduced_velocity_werror() {
    sed 's/^    ClutchPiston piston;/    ClutchPiston piston @reduce(v);/' "$src/models/clutch_rig.spool" >"$tmp/rig_pv.spool"
    for s in ros2 euler; do
        "$spool" compile "$tmp/rig_pv.spool" -I "$src/models" -o "$tmp/pv_$s" --step 1ms --scheme $s --no-verify >/dev/null 2>&1 \
            || { bad "spool compile --step 1ms --scheme $s failed"; continue; }
        grep -q 'Newton block: piston.v' "$tmp/pv_$s/ClutchRig.c" || { bad "--scheme $s: no Newton block for piston.v"; continue; }
        cc -std=c99 -Wall -Wextra -Werror -pedantic -Wshadow -c "$tmp/pv_$s/ClutchRig.c" -o "$tmp/pv_$s/m.o" \
            && ok "--scheme $s: the 1 ms step with piston.v reduced by Newton compiles with -Werror -Wshadow" \
            || bad "--scheme $s: the 1 ms step does not compile with -Werror"
    done
}

# The run-time validity indicator of a reduced set of 4 to RR_MAX (8)
# states: det J_RR by a straight-line LU (emit_rr_det_lu). N first-order lags
# in a chain behind a slow clock w = t, rate r = (1.2 - w)/eps, all reduced:
# J_RR is lower triangular with -r on its diagonal, det J_RR = r^4 for N = 4,
# smallest at the end of the 0.5 s reference run, so the bound B the report
# prints is half of that (about 0.5 * (0.7e6)^4 = 1.2e23), and the step run
# past the horizon leaves the region where r^4 < B, at t* = 1.2 - B^(1/4)/1e6
# (0.611 s): the indicator, evaluated at t + h, flags the step ending at the
# first 1 ms grid point after t*. The same with z2 following 3*z1: the LU
# exchanges rows twice (|J_21| = 3r > r, then r > r/3), det J_RR is still
# r^4; a lost sign would flag every step from the first. Nine lags: no
# indicator, said by a note and a report line.
case_rr_lu_indicator() {
    lags() {
        echo "model LagChain$1 {"; echo "    parameter eps: 1 = 1e-6;"; echo "    state w: 1 = 0;"; echo "    der(w) = 1 / 1 s;"
        k=1; while [ $k -le $1 ]; do echo "    state z$k: 1 = 0 @reduce;"; k=$((k + 1)); done
        echo "    der(z1) = (1.2 - w)*(sin(w) - z1)/eps / 1 s;"
        k=2; while [ $k -le $1 ]; do echo "    der(z$k) = (1.2 - w)*(z$((k - 1)) - z$k)/eps / 1 s;"; k=$((k + 1)); done
        echo "    output y: 1 = z$1;"; echo "}"
    }
    lags 4 >"$tmp/l4.spool"
    lags 9 >"$tmp/l9.spool"
    "$spool" compile "$tmp/l4.spool" -o "$tmp/l4" --step 1ms --no-verify >/dev/null 2>&1 || { bad "compile of 4 lags failed"; return; }
    grep -q 'rr_lu = rr_sgn \* rr_a\[0\] \* rr_a\[5\] \* rr_a\[10\] \* rr_a\[15\]' "$tmp/l4/LagChain4.c" \
        && cc -std=c99 -Wall -Wextra -Werror -pedantic -Wshadow -c "$tmp/l4/LagChain4.c" -o "$tmp/l4/m.o" \
        && ok "4 reduced lags: det J_RR by a straight-line LU, -Werror -Wshadow" || bad "4 reduced lags: no LU indicator or no -Werror build"
    sed 's/(z1 - z2)/(3*z1 - z2)/' "$tmp/l4.spool" >"$tmp/l4p.spool"
    for v in l4 l4p; do
        "$spool" report "$tmp/$v.spool" --step 1ms --no-verify >"$tmp/$v.rep" 2>&1 || { bad "$v: report failed"; continue; }
        B=$(sed -n 's/^run-time validity indicator: (-1)^4 det J_RR of the 4 reduced states >= \([0-9.e+]*\) .*/\1/p' "$tmp/$v.rep")
        "$spool" run "$tmp/$v.spool" --solver rt --step 1ms --stop 1 --times 1 --no-verify --no-progress -o "$tmp/$v.csv" 2>"$tmp/$v.err" \
            || { bad "$v: --solver rt failed: $(cat "$tmp/$v.err")"; continue; }
        t=$(sed -n "s/^spool: warning: the step of model 'LagChain4' from t = [0-9.]* s to \([0-9.]*\) s left the region.*/\1/p" "$tmp/$v.err")
        awk -v t="$t" -v B="$B" 'BEGIN { if (t == "" || B == "") exit 1; ts = 1.2 - B^0.25 * 1e-6
                printf "bound %s, t* = %.5f s, first invalid step ends at %s s", B, ts, t; exit !(t > ts && t <= ts + 0.001 + 1e-9) }' >"$tmp/r" \
            && ok "$v past the horizon: $(cat "$tmp/r")" || bad "$v: $(cat "$tmp/r") $(cat "$tmp/$v.err")"
    done
    "$spool" report "$tmp/l9.spool" --step 1ms --no-verify >"$tmp/l9.txt" 2>"$tmp/l9.err" || { bad "report of 9 lags failed"; return; }
    grep -q '^spool: note: the 9 reduced states are more than 8: the step has no run-time validity indicator' "$tmp/l9.err" \
        && grep -q '^run-time validity indicator: none (9 reduced states, more than 8)$' "$tmp/l9.txt" \
        && ok "9 reduced lags: no indicator, a note and the report say so" || bad "9 lags: $(cat "$tmp/l9.err" "$tmp/l9.txt")"
}

# The fixed pivot order is checked at the sampled points: the rig's pivots
# stay near or above 1 (I - gamma*h*J of a damped system); a saddle whose
# k = 1/(gamma*h) makes I - gamma*h*J singular draws a warning.
case_pivots() {
    "$spool" report "$src/models/clutch_rig.spool" --step 1ms >"$tmp/report.txt" || { bad "spool report failed"; return; }
    lo=$(sed -n 's/^block 0 .*|pivot| from \([^ ]*\) to .*/\1/p' "$tmp/report.txt")
    [ -n "$lo" ] || { bad "no pivot line for block 0"; return; }
    awk -v v="$lo" 'BEGIN { exit !(v >= 0.5) }' && ok "the rig's smallest pivot is $lo (limit 0.5: I - gamma*h*J of a damped block)" \
        || bad "the rig's smallest pivot is $lo"
    cat >"$tmp/saddle.spool" <<'M'
model Saddle {
    parameter k = 585.786437626905;   // 1/((1 + 1/sqrt(2))*1 ms): I - gamma*h*J is singular
    state x = 1 @implicit;
    state y = 0 @implicit;
    der(x) = k*y;
    der(y) = k*x;
    output xo = x;
}
M
    "$spool" compile "$tmp/saddle.spool" -o "$tmp/sad" --step 1ms --horizon 10ms 2>"$tmp/sad.err" || { bad "spool compile failed"; return; }
    grep -q "^spool: warning: block 0 of the step's LU has a pivot of" "$tmp/sad.err" \
        && ok "a singular I - gamma*h*J draws a warning at compile time" || { bad "no warning"; cat "$tmp/sad.err"; }
}

run_case "$case"
