#!/bin/sh
# index.sh: index reduction (compiler/index.c), case by case. Models with
# constraints between states (ideal gear, planetary set, locked clutches)
# are checked against closed forms: they fail to compile at all without it.
# usage: index.sh SPOOL SRC_DIR CASE
set -u
spool=$1
src=$2
case=$3
dir=$src/tests/index
. "$(dirname "$0")/../lib/case.sh"

# Largest relative error of column $2 of CSV $1 against the awk expression
# $3 of t (rows with t = 0 skipped: the closed forms are 0 or 0/0 there).
max_rel() {
    awk -F, -v col="$2" 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == col) c = i; next }
        $1 > 0 { t = $1; want = '"$3"'; e = ($c - want) / want; if (e < 0) e = -e; if (e > m) m = e; n++ }
        END { if (!c || n < 10) print "nan"; else printf "%.3g\n", m }' "$1"
}

# w1(t) = T t / (J1 + J2/r^2) with T = 20 N*m, J1 = 0.1, J2 = 0.5 kg*m^2,
# r = 3.2 (gear_pair.spool); w2 = w1 / r.
W1='20 * t / (0.1 + 0.5 / (3.2 * 3.2))'

case_gear_cvode() {
    "$spool" check "$dir/gear_pair.spool" --dump-index >"$tmp/ix" || { bad "spool check failed"; return; }
    grep -qx "states kept 1: i1.w" "$tmp/ix" && grep -qx "states dropped (algebraic) 1: i2.w" "$tmp/ix" \
        && ok "--dump-index: i1.w kept (declared first), i2.w dropped" || { bad "states chosen:"; cat "$tmp/ix"; }
    "$spool" run "$dir/gear_pair.spool" --stop 2 --sample 0.05 --rtol 1e-10 --atol 1e-12 --no-progress \
        --output "$tmp/cv.csv" || { bad "spool run failed"; return; }
    # the system is w1' = constant: CVODE at rtol 1e-10 is exact up to its
    # error control, the CSV holds 10 digits (5e-10 relative)
    e=$(max_rel "$tmp/cv.csv" w1 "$W1")
    le "$e" 1e-8 && ok "CVODE (rtol 1e-10, atol 1e-12): w1 = T t/(J1 + J2/r^2) within $e relative (limit 1e-8)" \
        || bad "CVODE: w1 relative error $e"
    e=$(max_rel "$tmp/cv.csv" w2 "($W1) / 3.2")
    le "$e" 1e-8 && ok "CVODE: the dropped state w2 = w1/r within $e relative" || bad "CVODE: w2 relative error $e"
}

case_gear_rt() {
    "$spool" run "$dir/gear_pair.spool" --solver rt --step 1ms --stop 2 --sample 1ms --no-progress \
        --output "$tmp/rt.csv" || { bad "spool run --solver rt failed"; return; }
    # a constant derivative is integrated exactly by the step's formula
    # (Heun here: the state is explicit); only rounding and the CSV's 10 digits
    e=$(max_rel "$tmp/rt.csv" w1 "$W1")
    le "$e" 1e-8 && ok "--solver rt at 1 ms: w1 within $e relative (limit 1e-8)" || bad "rt: w1 relative error $e"
    e=$(max_rel "$tmp/rt.csv" w2 "($W1) / 3.2")
    le "$e" 1e-8 && ok "--solver rt: w2 = w1/r within $e relative" || bad "rt: w2 relative error $e"
    "$spool" report "$dir/gear_pair.spool" --step 1ms >"$tmp/rep" || { bad "spool report failed"; return; }
    grep -qx "index reduction: states i1.w; dropped (algebraic) i2.w" "$tmp/rep" \
        && ok "spool report names the states index reduction chose" || { bad "report:"; cat "$tmp/rep"; }
    grep -q "^  i1.w " "$tmp/rep" && ! grep -q "^  i2.w " "$tmp/rep" \
        && ok "spool report classifies i1.w only" || bad "report's table holds i2.w or lacks i1.w"
}

# The ratio outputs are 0/0 at rest (t = 0): --allow-nonfinite writes that row, max_rel skips it.
case_planetary() {
    "$spool" run "$dir/planetary_ring_held.spool" --stop 1 --sample 0.05 --rtol 1e-10 --atol 1e-12 --no-progress \
        --allow-nonfinite \
        --output "$tmp/pl.csv" || { bad "spool run failed"; return; }
    # ring held: (S + R) w_c = S w_s, so w_s / w_c = 1 + R/S = 134/56; the
    # ratio is computed from the constraint, so only the CSV's 10 digits
    e=$(max_rel "$tmp/pl.csv" ratio "1 + 78 / 56")
    le "$e" 1e-9 && ok "ring held: w_sun/w_carrier = 1 + R/S within $e relative (limit 1e-9)" || bad "ratio error $e"
}

# Gear ratios of the 4-speed from the tooth counts S1 = 56, R1 = 78, S2 = 42,
# R2 = 88 (thesis §2.2.6, Table 3.1 engagements; four_speed.spool), and
# reverse (NOTES.md: -2.095).
case_four_speed() {
    for g in 1 2 3 4 R; do
        case $g in
        1) exact='1 + 78 / 56'; pub=2.393 ;;
        2) exact='1 + 78 / 56 - 78 * 88 / (56 * (42 + 88))'; pub=1.450 ;;
        3) exact='1'; pub=1.000 ;;
        4) exact='88 / (42 + 88)'; pub=0.677 ;;
        R) exact='-88 / 42'; pub=-2.095 ;;
        esac
        "$spool" run "$dir/four_speed_gear$g.spool" --stop 1 --sample 0.05 --rtol 1e-10 --atol 1e-12 --no-progress \
            --allow-nonfinite \
            --output "$tmp/g$g.csv" || { bad "gear $g: spool run failed"; continue; }
        e=$(max_rel "$tmp/g$g.csv" ratio "$exact")
        le "$e" 1e-9 && ok "gear $g: w_in/w_out = $exact within $e relative (limit 1e-9)" || bad "gear $g: ratio error $e"
        # to the 4 digits the thesis and NOTES.md print: within half a unit of the last
        r=$(awk -F, 'NR == 2 { next } NR == 1 { for (i = 1; i <= NF; i++) if ($i == "ratio") c = i; next } { print $c; exit }' "$tmp/g$g.csv")
        awk -v r="$r" -v p="$pub" 'BEGIN { d = r - p; if (d < 0) d = -d; exit !(d <= 0.0005) }' \
            && ok "gear $g: ratio $r is $pub to 4 digits" || bad "gear $g: ratio $r, published $pub"
    done
}

# TorqueInput from the model input T = 10 N*m/s * t (its default; an
# equation, not a constraint, reads it, so nothing needs its derivative).
case_torque_input() {
    "$spool" run "$dir/gear_torque_input.spool" --stop 1 --sample 0.05 --rtol 1e-10 --atol 1e-12 --no-progress \
        --output "$tmp/ti.csv" || { bad "spool run failed"; return; }
    e=$(max_rel "$tmp/ti.csv" w1 '10 * t * t / (2 * (0.1 + 0.5 / (3.2 * 3.2)))')
    le "$e" 1e-8 && ok "CVODE (rtol 1e-10): w1 = k t^2/(2 (J1 + J2/r^2)) within $e relative (limit 1e-8)" \
        || bad "w1 error $e"
}

# A lock between two inertias: w = T t / (J1 + J2), T = 6 N*m, J1 = 0.2,
# J2 = 0.4 kg*m^2; the torque through the clutch J2 dw/dt = 4 N*m. i2 has a
# start value from its modifier, i1 only the component's default: i2 is kept.
case_locked_pair() {
    "$spool" check "$dir/locked_pair.spool" --dump-index >"$tmp/ix" || { bad "spool check failed"; return; }
    grep -qx "states kept 1: i2.w" "$tmp/ix" && grep -qx "states dropped (algebraic) 1: i1.w" "$tmp/ix" \
        && ok "the state with a user-given start value (i2.w) is kept, though declared last" \
        || { bad "states chosen:"; cat "$tmp/ix"; }
    "$spool" run "$dir/locked_pair.spool" --stop 1 --sample 0.05 --rtol 1e-10 --atol 1e-12 --no-progress \
        --output "$tmp/lk.csv" || { bad "spool run failed"; return; }
    for col in w1 w2; do
        e=$(max_rel "$tmp/lk.csv" $col '6 * t / (0.2 + 0.4)')
        le "$e" 1e-8 && ok "CVODE (rtol 1e-10): $col = T t/(J1 + J2) within $e relative (limit 1e-8)" || bad "$col error $e"
    done
    e=$(max_rel "$tmp/lk.csv" tau_i2 '4')
    le "$e" 1e-9 && ok "torque through the lock J2 T/(J1 + J2) = 4 N*m within $e relative" || bad "tau_i2 error $e"
}

# An angle-level gear between shafts with angle and speed states: index 3,
# differentiated twice; T = 1 N*m, J1 = 1, J2 = 3 kg*m^2, r = 2.
case_position_gear() {
    "$spool" check "$dir/position_gear.spool" --dump-index >"$tmp/ix" || { bad "spool check failed"; return; }
    grep -q "(order 2)$" "$tmp/ix" && grep -qx "states kept 2: s1.phi s1.w" "$tmp/ix" \
        && grep -qx "states dropped (algebraic) 2: s2.phi s2.w" "$tmp/ix" \
        && ok "the constraint is differentiated twice; s1.phi and s1.w are kept" || { bad "--dump-index:"; cat "$tmp/ix"; }
    "$spool" run "$dir/position_gear.spool" --stop 1 --sample 0.05 --rtol 1e-10 --atol 1e-12 --no-progress \
        --output "$tmp/pg.csv" || { bad "spool run failed"; return; }
    e=$(max_rel "$tmp/pg.csv" w1 't / (1 + 3 / 4)')
    le "$e" 1e-8 && ok "CVODE (rtol 1e-10): w1 = T t/(J1 + J2/r^2) within $e relative (limit 1e-8)" || bad "w1 error $e"
    e=$(max_rel "$tmp/pg.csv" phi2 't * t / (2 * 2 * (1 + 3 / 4))')
    le "$e" 1e-8 && ok "the dropped angle phi2 = T t^2/(2 r J) within $e relative" || bad "phi2 error $e"
    "$spool" run "$dir/position_gear.spool" --solver rt --step 1ms --stop 1 --sample 1ms --no-progress \
        --output "$tmp/pgrt.csv" || { bad "spool run --solver rt failed"; return; }
    # w1' is constant: Heun is exact for w1. For phi1 the first step's stage
    # derivatives are 0 and h*a, so the step's switch test takes the Euler
    # increment there (numerics.md §9) and phi stays behind by h^2 a/2 for
    # good: for phi2 = phi1/r that is (1 ms)^2/(1.75*2*2) = 1.43e-7 rad;
    # the limit 1.5e-7 rad leaves room for the CSV's 10 digits only
    e=$(max_rel "$tmp/pgrt.csv" w1 't / (1 + 3 / 4)')
    le "$e" 1e-8 && ok "--solver rt at 1 ms: w1 within $e relative (limit 1e-8)" || bad "rt w1 error $e"
    e=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "phi2") c = i; next }
        { t = $1; d = $c - t * t / (2 * 2 * (1 + 3 / 4)); if (d < 0) d = -d; if (d > m) m = d; n++ }
        END { if (!c || n < 1000) print "nan"; else printf "%.3g\n", m }' "$tmp/pgrt.csv")
    le "$e" 1.5e-7 && ok "--solver rt at 1 ms: phi2 within $e rad (limit 1.5e-7 rad: the first step's Euler increment)" \
        || bad "rt phi2 error $e rad"
}

run_case "$case"
