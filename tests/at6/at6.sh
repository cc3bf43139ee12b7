#!/bin/sh
# at6.sh: models/at6.spool, the 6-speed Lepelletier automatic written as a
# model file from library components, case by case (tests/at6/CMakeLists.txt
# adds one ctest per case_NAME).
# usage: at6.sh SPOOL SRC_DIR CASE
set -u
spool=$1
src=$2
case=$3
dir=$src/tests/at6
. "$(dirname "$0")/../lib/case.sh"
lib=$src/tests/lib

# The expected ratios w_turbine/w_output, from the tooth counts alone (the
# same numbers as models/at6.spool; docs/variants.md derives the forms).
# Simple set: sun 1 held, ring 1 on the input, so carrier 1 turns at
# a = R1/(S1 + R1) of the input. Ravigneaux (small sun s, large sun l,
# carrier c, ring o = output): (Sl + R) c = Sl l + R o  and  R o - Ss s = (R - Ss) c.
#   1st A+D (s = a, c = 0):   R/(a Ss)
#   2nd A+C (s = a, l = 0):   R (Ss + Sl)/(a Ss (Sl + R))
#   3rd A+B (s = l = a):      1/a
#   4th A+E (s = a, c = 1):   R/(R - Ss (1 - a))
#   5th B+E (l = a, c = 1):   R/(R + Sl (1 - a))
#   6th C+E (l = 0, c = 1):   R/(Sl + R)
# The element patterns (lk_A lk_B lk_E lk_C lk_D) of each gear, locked.
ratios_awk='
    S1 = 37; R1 = 71; Ss = 31; Sl = 38; R = 85; a = R1/(S1 + R1)
    ex[1] = R/(a*Ss); ex[2] = R*(Ss + Sl)/(a*Ss*(Sl + R)); ex[3] = 1/a
    ex[4] = R/(R - Ss*(1 - a)); ex[5] = R/(R + Sl*(1 - a)); ex[6] = R/(Sl + R)
    e[1] = "10001"; e[2] = "10010"; e[3] = "11000"; e[4] = "10100"; e[5] = "01100"; e[6] = "00110"'

# Per gear, from the rows 0.5 s after the gear's two elements locked and the
# other three released, output above 1 rad/s: the largest relative error of
# w_turbine/w_output against the tooth counts' ratio, and the time from the
# gear's command to its lock. Prints "g nrows ratio_err t_shift expected",
# one line a gear, then "seq GEARS" (the gears in the order commanded) and
# "bad N" (cells that are nan or inf).
analyse() {
    awk -F, 'BEGIN { '"$ratios_awk"' }
    NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next }
    { for (i = 1; i <= NF; i++) if ($i ~ /[nN][aA][nN]|[iI][nN][fF]/) nbad++
      t = $c["time"]; g = $c["gear"] + 0
      lk = sprintf("%d%d%d%d%d", $c["lk_A"] > 0.5, $c["lk_B"] > 0.5, $c["lk_E"] > 0.5, $c["lk_C"] > 0.5, $c["lk_D"] > 0.5)
      if (g != pg) { tcmd[g] = t; pg = g; done[g] = 0; seq = seq g }
      if (lk == e[g] && !done[g]) { done[g] = 1; tdone[g] = t }
      if (lk == e[g] && done[g] && t > tdone[g] + 0.5 && $c["w_output"] > 1) {
          r = $c["w_turbine"] / $c["w_output"]; d = (r - ex[g]) / ex[g]; if (d < 0) d = -d
          if (d > rerr[g]) rerr[g] = d; n[g]++ } }
    END { for (g = 1; g <= 6; g++)
            printf "%d %d %s %.4f %.9f\n", g, n[g] + 0, (n[g] > 0 ? sprintf("%.3g", rerr[g]) : "nan"),
                   (done[g] ? tdone[g] - tcmd[g] : 99), ex[g]
          print "seq " seq; print "bad " nbad + 0 }' "$1"
}

# Each gear held (--set pt.gear_fixed=G) from a standing start on the ramp
# of at6_ramp.spool for 3.5 s (1.5 s of it accelerating), CVODE rtol 1e-8: the two elements of the gear
# lock, and w_turbine/w_output equals the tooth counts' closed form to 1e-6.
# Locked, the ratio is the constraint index reduction derived from the
# planetary sets (exact in the equations); what is left is the slip the lock
# root left, pulled to zero by T_lock = 1 ms, and the integrator's error on
# the states, rtol 1e-8: far below 1e-6.
case_ratios() {
    for g in 1 2 3 4 5 6; do
        "$spool" run "$dir/at6_ramp.spool" --set pt.gear_fixed=$g --stop 3.5 --sample 0.01 --rtol 1e-8 --no-progress \
            --output "$tmp/g$g.csv" || { bad "gear $g: spool run failed"; continue; }
        analyse "$tmp/g$g.csv" >"$tmp/an$g" || { bad "gear $g: analysis failed"; continue; }
        set -- $(awk -v g=$g '$1 == g' "$tmp/an$g")
        [ $# -eq 5 ] || { bad "gear $g: no analysis"; continue; }
        [ "$2" -ge 100 ] && le "$3" 1e-6 \
            && ok "gear $g held: w_turbine/w_output = $5 (tooth counts) within $3 over $2 rows (limit 1e-6)" \
            || bad "gear $g held: ratio error $3 over $2 rows (expected $5)"
    done
}

# A launch and the up-shifts 1-2-3-4-5-6 on the ramp (at6_ramp.spool, to
# 30 m/s), CVODE rtol 1e-6: every gear in order, no nan or inf, each shift
# from its command to both elements of the new gear locked within 1 s
# (the thesis's whole-shift limit, issue 8), and in every gear, 0.5 s after
# the lock, w_turbine/w_output at the tooth counts' ratio within 1e-5 (the
# 1e-6 of case_ratios at rtol 1e-8, with room for rtol 1e-6 here).
case_upshift() {
    "$spool" run "$dir/at6_ramp.spool" --stop 40 --sample 0.01 --rtol 1e-6 --no-progress \
        --output "$tmp/r.csv" || { bad "spool run failed"; return; }
    check_upshift "$tmp/r.csv" 1e-5 CVODE
}

# usage: check_upshift CSV RATIO_LIMIT NAME
check_upshift() {
    lim=$2
    name=$3
    analyse "$1" >"$tmp/an" || { bad "analysis failed"; return; }
    cat "$tmp/an"
    grep -qx "seq 123456" "$tmp/an" && ok "$name: gear sequence 1 2 3 4 5 6" || bad "$name: gear sequence: $(grep seq "$tmp/an")"
    grep -qx "bad 0" "$tmp/an" && ok "$name: no nan or inf in the result" || bad "$name: $(grep bad "$tmp/an") cells nan or inf"
    for g in 1 2 3 4 5 6; do
        set -- $(awk -v g=$g '$1 == g' "$tmp/an")
        [ $# -eq 5 ] || { bad "gear $g: no analysis"; continue; }
        n=$2; rerr=$3; tsh=$4; want=$5
        [ "$n" -ge 100 ] && le "$rerr" "$lim" \
            && ok "$name: gear $g locked: w_turbine/w_output = $want within $rerr over $n rows (limit $lim)" \
            || bad "$name: gear $g: ratio error $rerr over $n rows (limit $lim)"
        [ $g -eq 1 ] && continue
        le "$tsh" 1 && ok "$name: shift $((g - 1))-$g: command to both elements of gear $g locked in $tsh s (limit 1 s)" \
            || bad "$name: shift $((g - 1))-$g took $tsh s"
    done
}

# The same ramp with the 1 ms real-time step (--solver rt --step 1ms) against
# CVODE at rtol 1e-8: the checks of case_upshift, and NRMSE (RMS difference
# over the CVODE range, on the sample times both CSVs hold) at most 1 % on
# v_vehicle, w_engine and w_turbine and 2 % on each element's pressure:
# issue 8's limits for the 4-speed, which shares every component but the
# sets and the schedule. Both runs sample the schedule and the driver on the
# same 10 ms grid, so the shifts start at the same instants; what differs is
# the step's resolution of the locks and releases (an event at the end of the
# 1 ms step holding it) inside shifts of 0.07-0.13 s, and the second-order
# step on the 50 ms pressure lags.
case_upshift_rt() {
    "$spool" run "$dir/at6_ramp.spool" --stop 40 --sample 0.01 --rtol 1e-8 --no-progress \
        --output "$tmp/cv.csv" || { bad "CVODE run failed"; return; }
    "$spool" run "$dir/at6_ramp.spool" --solver rt --step 1ms --stop 40 --sample 0.01 --no-progress \
        --output "$tmp/rt.csv" || { bad "spool run --solver rt failed"; return; }
    check_upshift "$tmp/rt.csv" 1e-5 "1 ms step"
    for k in v_vehicle:1 w_engine:1 w_turbine:1 p_A:2 p_B:2 p_E:2 p_C:2 p_D:2; do
        col=${k%:*}; lim=${k#*:}
        e=$(awk -v k="$col" -v min=3000 -f "$lib/nrmse.awk" "$tmp/cv.csv" "$tmp/rt.csv")
        le "$e" "$lim" && ok "1 ms step: $col NRMSE $e % against CVODE (limit $lim %)" || bad "1 ms step: $col NRMSE $e %"
    done
    a=$(awk -f "$lib/gears.awk" "$tmp/cv.csv"); b=$(awk -f "$lib/gears.awk" "$tmp/rt.csv")
    [ -n "$a" ] && [ "$a" = "$b" ] && ok "the same gear sequence ($a)" || bad "gear sequences differ: CVODE $a, 1 ms $b"
}

# The energy balance over a launch and the 1-2 shift (at6_energy.spool, 10 s,
# the 1-2 shift at about 6.5 s), CVODE rtol 1e-12: at every output row
#   |W_engine - W_converter - W_clutches - W_road - (E_kinetic - E_kinetic(0))|
# at most 1e-6 of the engine work at the end. The balance holds exactly for
# the equations, so the residual is the integrator's error on an invariant
# that is quadratic in the states (BDF keeps linear invariants only): it
# scales with rtol (1.5e-5 of the work at rtol 1e-8, 4e-8 at 1e-12, measured).
# Every term must be there: the converter, the clutches' slip (the shift) and
# the road load each above 1 % of the engine work, and the shift completed.
case_energy() {
    "$spool" run "$dir/at6_energy.spool" --stop 10 --sample 0.01 --rtol 1e-12 --no-progress \
        --output "$tmp/e.csv" || { bad "spool run failed"; return; }
    set -- $(awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next }
        NR == 2 { k0 = $c["E_kin"] }
        { r = $c["W_eng"] - $c["W_conv"] - $c["W_cl"] - $c["W_rd"] - ($c["E_kin"] - k0); if (r < 0) r = -r
          if (r > m) m = r; w = $c["W_eng"]; cv = $c["W_conv"]; cl = $c["W_cl"]; rd = $c["W_rd"]; ke = $c["E_kin"] - k0; g = $c["gear"] }
        END { printf "%.6g %.3g %.6g %.6g %.6g %.6g %d\n", w, m/w, cv, cl, rd, ke, g }' "$tmp/e.csv")
    [ $# -eq 7 ] || { bad "analysis failed"; return; }
    echo "  over 10 s: engine work $1 J = converter $3 J + clutches $4 J + road $5 J + kinetic energy change $6 J"
    le "$2" 1e-6 && ok "energy balance closed to $2 of the engine work at every row (limit 1e-6)" \
        || bad "energy balance residual $2 of the engine work"
    for k in "$3:converter loss" "$4:clutch slip loss" "$5:road load"; do
        x=${k%%:*}
        le "$(awk -v a="$1" 'BEGIN { print a/100 }')" "$x" && ok "${k#*:} $x J is above 1 % of the engine work" \
            || bad "${k#*:} $x J: below 1 % of the engine work"
    done
    [ "$7" = 2 ] && ok "the run ends in 2nd after the 1-2 shift" || bad "the run ends in gear $7"
}

run_case "$case"
