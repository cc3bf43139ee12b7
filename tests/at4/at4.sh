#!/bin/sh
# at4.sh: models/at4.spool, the thesis's 4-speed automatic powertrain, case
# by case (tests/at4/CMakeLists.txt adds one ctest per case_NAME).
# usage: at4.sh SPOOL SRC_DIR CASE
set -u
spool=$1
src=$2
case=$3
dir=$src/tests/at4
. "$(dirname "$0")/../lib/case.sh"

# Per gear, from the rows 0.5 s after the gear's two clutches (Table 3.1)
# locked, the other two released, output above 1 rad/s: the largest error of
# w_turbine/w_output against the tooth counts' ratio, the mean torque ratio
# |T_clutch|/T_in of each clutch, the time from the gear's command to its
# lock. Prints "g nrows ratio_err t_shift C1R C123 C34 C24", one line a gear.
analyse() {
    awk -F, 'BEGIN {
        ex[1] = 1 + 78/56; ex[2] = 1 + 78/56 - 78*88/(56*(42+88)); ex[3] = 1; ex[4] = 88/(42+88)
        e[1] = "1100"; e[2] = "0101"; e[3] = "0110"; e[4] = "0011" }
    NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next }
    { t = $c["time"]; g = $c["gear"] + 0
      lk = sprintf("%d%d%d%d", $c["lk_C1R"] > 0.5, $c["lk_C123"] > 0.5, $c["lk_C34"] > 0.5, $c["lk_C24"] > 0.5)
      if (g != pg) { tcmd[g] = t; pg = g; done[g] = 0; seq = seq g }
      if (lk == e[g] && !done[g]) { done[g] = 1; tdone[g] = t }
      if (lk == e[g] && done[g] && t > tdone[g] + 0.5 && $c["w_output"] > 1 && $c["T_in"] > 5) {
          r = $c["w_turbine"] / $c["w_output"]; d = (r - ex[g]) / ex[g]; if (d < 0) d = -d
          if (d > rerr[g]) rerr[g] = d
          n[g]++; tin = $c["T_in"]
          a1[g] += abs($c["T_C1R"])/tin; a2[g] += abs($c["T_C123"])/tin
          a3[g] += abs($c["T_C34"])/tin; a4[g] += abs($c["T_C24"])/tin } }
    function abs(x) { return x < 0 ? -x : x }
    END { for (g = 1; g <= 4; g++)
            if (n[g] > 0) printf "%d %d %.3g %.4f %.4f %.4f %.4f %.4f\n", g, n[g], rerr[g], done[g] ? tdone[g] - tcmd[g] : 99,
                                 a1[g]/n[g], a2[g]/n[g], a3[g]/n[g], a4[g]/n[g]
            else printf "%d 0 nan 99 0 0 0 0\n", g
          print "seq " seq }' "$1"
}

# Shift quality (issue 8), one line per shift and one per type: tests/lib/shiftq.awk.
shiftq() { awk -f "$src/tests/lib/shiftq.awk" "$1"; }

# Asserts the issue's limits on every type in the shiftq output $1 (whole
# < 1 s, torque + inertia < 0.5 s) and that the types $2... occurred.
check_shifts() {
    f=$1; shift
    grep -q "^superseded 0$" "$f" && ok "no shift superseded by the next command" || bad "a shift was superseded"
    grep -q "not complete" "$f" && bad "a shift did not complete: $(grep 'not complete' "$f")"
    for ty in "$@"; do
        set -- $(grep "^type $ty " "$f")
        [ $# -eq 15 ] || { bad "$ty: no analysis"; continue; }
        n=$4; w=$6; ti=$8; wt=${14}; tit=${15}
        [ "$n" -ge 1 ] || { bad "no $ty shift in the run"; continue; }
        le "$w" 0.999999 && ok "$ty ($n shifts): whole shift at most $w s (limit 1 s; thesis $wt s)" \
            || bad "$ty: a shift took $w s"
        le "$ti" 0.499999 && ok "$ty: torque + inertia phase at most $ti s (limit 0.5 s; thesis $tit s)" \
            || bad "$ty: torque + inertia phase $ti s"
    done
}

# A launch and the up-shifts 1-2, 2-3, 3-4 on a speed ramp (at4_ramp.spool),
# under CVODE (rtol 1e-6).
case_ramp() {
    "$spool" run "$dir/at4_ramp.spool" --stop 40 --sample 0.01 --rtol 1e-6 --no-progress \
        --output "$tmp/r.csv" || { bad "spool run failed"; return; }
    analyse "$tmp/r.csv" >"$tmp/an" || { bad "analysis failed"; return; }
    cat "$tmp/an"
    grep -qx "seq 1234" "$tmp/an" && ok "gear sequence 1 2 3 4" || bad "gear sequence: $(grep seq "$tmp/an")"
    # Table 3.2 (NOTES.md): the torque each applied clutch carries per unit input torque
    for g in 1 2 3 4; do
        set -- $(awk -v g=$g '$1 == g' "$tmp/an")
        [ $# -eq 8 ] || { bad "gear $g: no analysis"; continue; }
        n=$2; rerr=$3; tsh=$4; t1r=$5; t123=$6; t34=$7; t24=$8
        case $g in
        1) pub=2.393; want="$t1r 1.393 C1R $t123 1 C123" ;;
        2) pub=1.450; want="$t24 0.450 C24 $t123 1 C123" ;;
        3) pub=1.000; want="$t123 0.418 C123 $t34 0.582 C34" ;;
        4) pub=0.677; want="$t24 0.323 C24 $t34 1 C34" ;;
        esac
        # locked: the ratio comes from the constraints index reduction derived
        # from the planetary sets; CVODE's rtol 1e-6 on the states, far inside 0.1 %
        [ "$n" -ge 100 ] && le "$rerr" 1e-3 \
            && ok "gear $g locked: w_turbine/w_output = tooth counts' ratio ($pub) within $rerr over $n rows (limit 0.1 %)" \
            || bad "gear $g: ratio error $rerr over $n rows"
        set -- $want
        # 2 %: the thesis's ratios hold at zero accelerations; on the ramp the
        # planetary members' assumed inertias take part (0.5 % for C1R in 1st)
        while [ $# -ge 3 ]; do
            e=$(awk -v a="$1" -v b="$2" 'BEGIN { d = (a - b) / b; if (d < 0) d = -d; printf "%.3g", d }')
            le "$e" 0.02 && ok "gear $g: $3 carries $1 of the input torque, Table 3.2 $2 (rel $e, limit 2 %)" \
                || bad "gear $g: $3 carries $1, Table 3.2 $2 (rel $e)"
            shift 3
        done
        [ $g -eq 1 ] && continue
        le "$tsh" 1 && ok "shift $((g - 1))-$g: command to both clutches of gear $g locked in $tsh s (limit 1 s)" \
            || bad "shift $((g - 1))-$g took $tsh s"
    done
    shiftq "$tmp/r.csv" >"$tmp/sq" || { bad "shift analysis failed"; return; }
    cat "$tmp/sq"
    check_shifts "$tmp/sq" 1-2 2-3 3-4
    e=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next } END { d = $c["v_vehicle"] - 25; if (d < 0) d = -d; print d }' "$tmp/r.csv")
    le "$e" 0.5 && ok "speed held at 25 m/s in 4th: error $e m/s at 40 s (limit 0.5 m/s)" || bad "speed error $e m/s at 40 s"
}

# The FTP-75 (at4_ftp75.spool), the whole 1877 s cycle, as issue 8 accepts
# it: under CVODE (rtol 1e-6; about 245 s of one core on the project's
# 2-core machine, the suite's longest test, started first by its COST) the
# thesis's RMS speed error below 1 m/s, the engine at most 2800 rpm, the
# shift count and the time in each gear printed, every shift type within the
# issue's limits; at the 1 ms step (--solver rt, about 15 s with its compile
# and verification) against that
# run: the run completes with every value finite, NRMSE (RMS difference over
# the CVODE range, on the sample times both CSVs hold: the first row of each)
# at most 1 % on v_vehicle, w_engine and w_turbine, 2 % on each clutch
# pressure (issue 8's limits; CVODE's own error at rtol 1e-6 is far below
# them), the same sequence of gears, each change at most 0.1 s from CVODE's
# (ten samples of the 10 ms shift schedule: a change decided one sample
# apart is 0.01 s; 0.030 s is the largest seen), and the shift quality of
# every type.
case_ftp75() {
    "$spool" run "$src/models/at4_ftp75.spool" --stop 1877 --sample 0.01 --rtol 1e-6 --no-progress \
        --output "$tmp/cv.csv" || { bad "spool run failed"; return; }
    awk -f "$src/tests/lib/ftp75.awk" "$tmp/cv.csv" >"$tmp/fa"
    set -- $(cat "$tmp/fa")
    [ $# -eq 10 ] || { bad "analysis failed"; return; }
    echo "  CVODE, ${10} s: $3 shifts ($4 up, $5 down); time in gear 1: $6 s, 2: $7 s, 3: $8 s, 4: $9 s"
    le 1876.9 "${10}" && ok "the run reaches 1877 s, the whole cycle" || bad "run ended at ${10} s"
    le "$1" 1 && ok "RMS speed error $1 m/s (limit 1 m/s, the thesis's figure)" || bad "RMS speed error $1 m/s"
    le "$2" 2800 && ok "max engine speed $2 rpm (limit 2800 rpm)" || bad "max engine speed $2 rpm"
    shiftq "$tmp/cv.csv" >"$tmp/sq" || { bad "shift analysis failed"; return; }
    grep -v '^shift .*: whole' "$tmp/sq"
    check_shifts "$tmp/sq" 1-2 2-3 3-4 4-3 3-2 2-1
    "$spool" run "$src/models/at4_ftp75.spool" --solver rt --step 1ms --stop 1877 --sample 0.01 --no-progress \
        --output "$tmp/rt.csv" || { bad "spool run --solver rt failed"; return; }
    set -- $(awk -f "$src/tests/lib/ftp75.awk" "$tmp/rt.csv")
    [ $# -eq 10 ] || { bad "analysis of the 1 ms step failed"; return; }
    echo "  1 ms step, ${10} s: RMS speed error $1 m/s, max engine speed $2 rpm, $3 shifts ($4 up, $5 down);" \
        "time in gear 1: $6 s, 2: $7 s, 3: $8 s, 4: $9 s"
    le 1876.9 "${10}" && ok "the 1 ms step reaches 1877 s" || bad "the 1 ms step ended at ${10} s"
    n=$(awk -F, 'NR > 1 { for (i = 1; i <= NF; i++) if ($i ~ /[nN][aA][nN]|[iI][nN][fF]/) { bad++; break } }
        END { print bad + 0 }' "$tmp/rt.csv")
    [ "$n" -eq 0 ] && ok "the 1 ms step: every value of every row finite" || bad "the 1 ms step: $n rows with a non-finite value"
    for k in v_vehicle:1 w_engine:1 w_turbine:1 p_C1R:2 p_C123:2 p_C34:2 p_C24:2; do
        col=${k%:*}; lim=${k#*:}
        e=$(awk -v k="$col" -v min=150000 -f "$src/tests/lib/nrmse.awk" "$tmp/cv.csv" "$tmp/rt.csv")
        le "$e" "$lim" && ok "1 ms step: $col NRMSE $e % against CVODE (limit $lim %)" || bad "1 ms step: $col NRMSE $e %"
    done
    a=$(awk -f "$src/tests/lib/gears.awk" "$tmp/cv.csv"); b=$(awk -f "$src/tests/lib/gears.awk" "$tmp/rt.csv")
    [ -n "$a" ] && [ "$a" = "$b" ] && ok "the same gear sequence, ${#a} gears engaged in turn" \
        || bad "gear sequences differ: CVODE $a, 1 ms $b"
    d=$(awk -f "$src/tests/lib/gear_times.awk" "$tmp/cv.csv" "$tmp/rt.csv")
    le "$d" 0.1 && ok "each gear change of the 1 ms step at most $d s from CVODE's (limit 0.1 s)" \
        || bad "a gear change of the 1 ms step ${d:-?} s from CVODE's"
    echo "  the 1 ms step:"
    shiftq "$tmp/rt.csv" >"$tmp/sqr" || { bad "shift analysis failed"; return; }
    grep -v '^shift .*: whole' "$tmp/sqr"
    check_shifts "$tmp/sqr" 1-2 2-3 3-4 4-3 3-2 2-1
}

# Energy (issue 8): over a launch and the 1-2 up-shift (the ramp's first
# 10 s, CVODE rtol 1e-10), the engine's work at the crankshaft equals the
# clutches' slip losses, the converter's loss, the road load's work and the
# change of kinetic energy (the gear sets are lossless, the hydraulics do no
# work on the driveline). Each term is an integrated state of at4.spool, so
# the balance holds to the integration error: at most 1e-6 of the engine's
# work (the issue's limit) at every sample.
case_energy() {
    "$spool" run "$dir/at4_ramp.spool" --stop 10 --sample 0.05 --rtol 1e-10 --no-progress \
        --output "$tmp/e.csv" || { bad "spool run failed"; return; }
    set -- $(awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next }
        NR == 2 { k0 = $c["E_kin"] }
        { t = $1; if (t == pt) next; pt = t
          we = $c["W_engine"]; res = we - ($c["W_clutch"] + $c["W_converter"] + $c["W_road"] + $c["E_kin"] - k0)
          if (res < 0) res = -res; if (res > rmax) rmax = res
          wc = $c["W_clutch"]; wt = $c["W_converter"]; wr = $c["W_road"]; ek = $c["E_kin"] - k0; ph = $c["gear_engaged"] }
        END { printf "%.6g %.6g %.6g %.6g %.6g %.6g %.3g %d\n", pt, we, wc, wt, wr, ek, rmax/we, ph }' "$tmp/e.csv")
    [ $# -eq 8 ] || { bad "analysis failed"; return; }
    echo "  to $1 s: W_engine $2 J = W_clutch $3 + W_converter $4 + W_road $5 + dE_kin $6 J; worst residual $7 of W_engine"
    [ "$8" -eq 2 ] && ok "the run ends in 2nd: the launch and the 1-2 shift are inside it" || bad "gear at 10 s is $8"
    le 100 "$3" && ok "the clutches slip: $3 J lost in them (a launch and a shift)" || bad "clutch losses only $3 J"
    le "$7" 1e-6 && ok "energy balance closed to $7 of the engine's work (limit 1e-6)" || bad "energy residual $7"
}

run_case "$case"
