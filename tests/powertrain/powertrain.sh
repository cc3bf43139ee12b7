#!/bin/sh
# powertrain.sh: the engine, torque converter, vehicle and driver of
# models/lib/powertrain.spool, each against a closed form or a figure of the
# thesis (eqs. 2.1-2.5, 2.29-2.33, Table 2.1) that the test computes itself.
# usage: powertrain.sh SPOOL SRC_DIR CASE
set -u
spool=$1
src=$2
case=$3
. "$(dirname "$0")/../lib/case.sh"
lib="$src/models/lib/powertrain.spool"

# Coasting from 30 m/s on a level road: M v' = -(K_r M g + rho C_f A_f v^2/2)
# while v >> v_eps (tanh(v/v_eps) = 1 to double precision above 1.9 m/s), so
# v(t) = c tan(atan(v0/c) - (a/c) t) with a = K_r g, c = sqrt(a/b), b = rho C_f A_f/(2M).
case_coastdown() {
    cat >"$tmp/m.spool" <<M
import "$lib";
model Coast {
    Vehicle car(v0 = 30 m/s);
    TorqueInput drive;
    connect(drive.flange, car.axle);
    drive.T = 0 N*m;
    car.brake = 0;
    output v: m/s = car.v;
}
M
    "$spool" run "$tmp/m.spool" --stop 20 --sample 0.5 --rtol 1e-10 --atol 1e-10 --no-progress -o "$tmp/c.csv" \
        || { bad "spool run failed"; return; }
    # rtol 1e-10: the closed form within 1e-8 relative (100 rtol over 40 samples)
    err=$(awk -F, 'NR == 1 { next }
        { a = 0.015 * 9.8; b = 1.225 * 0.3 * 2.35 / (2 * 1500); c = sqrt(a / b)
          th = atan2(30 / c, 1) - (a / c) * $1; v = c * sin(th) / cos(th)
          e = ($2 - v) / v; if (e < 0) e = -e; if (e > m) m = e; n++ }
        END { print m, n }' "$tmp/c.csv")
    set -- $err
    [ "$2" = 41 ] || { bad "expected 41 rows, got $2"; return; }
    awk -v e="$1" 'BEGIN { exit !(e <= 1e-8) }' && ok "coast-down follows the closed form: max relative error $1 (limit 1e-8)" \
        || bad "coast-down: max relative error $1 (limit 1e-8)"
}

# The road load at 91.25 km/h, eq. 2.32: NOTES.md checks 498 N (rounded); the
# model's value against the formula to 1e-9, and within 0.5 N of 498 N.
case_road_load() {
    cat >"$tmp/m.spool" <<M
import "$lib";
model Load {
    Vehicle car(v0 = 91.25 km/h);
    TorqueInput drive;
    connect(drive.flange, car.axle);
    drive.T = 0 N*m;
    car.brake = 0;
    output F_R: N = car.F_R;
}
M
    "$spool" run "$tmp/m.spool" --stop 1e-3 --times 0 --no-progress -o "$tmp/c.csv" || { bad "spool run failed"; return; }
    f=$(awk -F, 'NR == 2 { print $2 }' "$tmp/c.csv")
    awk -v f="$f" 'BEGIN { v = 91.25 / 3.6; x = 0.015 * 1500 * 9.8 + 1.225 * 0.3 * 2.35 * v * v / 2
                           e = (f - x) / x; if (e < 0) e = -e; d = f - 498; if (d < 0) d = -d
                           exit !(e <= 1e-9 && d <= 0.5) }' \
        && ok "F_R at 91.25 km/h = $f N (eq. 2.32; NOTES.md: 498 N)" || bad "F_R at 91.25 km/h = $f N, expected 498 N"
}

# The engine idling against the converter's pump with the turbine held:
# T_idle = T_p + T_f at w, i.e. 3.4325e-3 w^2 + 0.1056 w + 15.10 = 40.9 (eqs. 2.1-2.3).
case_idle() {
    cat >"$tmp/m.spool" <<M
import "$lib";
model Idle {
    Engine eng(w0 = 60 rad/s);
    TorqueConverter tc;
    SpeedSource hold;
    connect(eng.flange, tc.pump);
    connect(tc.turbine, hold.flange);
    eng.throttle = 0;
    hold.w = 0 rad/s;
    output w_e: rad/s = eng.w;
}
M
    "$spool" run "$tmp/m.spool" --stop 30 --times 30 --rtol 1e-10 --atol 1e-10 --no-progress -o "$tmp/c.csv" \
        || { bad "spool run failed"; return; }
    w=$(awk -F, '$1 == 30 { w = $2 } END { print w }' "$tmp/c.csv")
    # the time constant is J/(dT/dw) = 0.1454/0.605 = 0.24 s: after 30 s the
    # start's 12 rad/s offset has decayed by e^-125; limit 1e-8 relative (rtol 1e-10)
    awk -v w="$w" 'BEGIN { a = 3.4325e-3; b = 0.1056; c = 15.10 - 40.9
                           x = (-b + sqrt(b * b - 4 * a * c)) / (2 * a); e = (w - x) / x; if (e < 0) e = -e
                           printf "%.10g %.3g\n", x, e; exit !(e <= 1e-8) }' >"$tmp/x" \
        && ok "idle at $w rad/s, the root of eqs. 2.1-2.3: $(cat "$tmp/x")" || bad "idle at $w rad/s, expected $(cat "$tmp/x")"
}

# The converter's torque ratio T_t/T_p along a sweep of the speed ratio at a
# pump speed of 200 rad/s: NOTES.md derives 1.680, 1.519, 1.401, 1.286, 1.121
# at 0, 0.2, 0.4, 0.6, 0.8 from eqs. 2.3-2.4 (3 decimals: limit 5e-4), and 1
# exactly in coupling mode (eq. 2.5, past the blend at 0.91). Through the
# blend the torques are continuous: unblended, T_p would jump by 6.3 %.
case_converter() {
    cat >"$tmp/m.spool" <<M
import "$lib";
model Sweep {
    SpeedSource drive;
    TorqueConverter tc;
    SpeedSource load;
    connect(drive.flange, tc.pump);
    connect(tc.turbine, load.flange);
    drive.w = 200 rad/s;
    load.w = (200 rad/s)*time/(1 s);
    output T_p: N*m = tc.T_p;
    output T_t: N*m = tc.T_t;
}
M
    "$spool" run "$tmp/m.spool" --stop 1 --times 0,0.2,0.4,0.6,0.8,0.92,0.96,1 --no-progress -o "$tmp/c.csv" \
        || { bad "spool run failed"; return; }
    # rows at the blend's knees (0.89, 0.91: zero crossings of its if) are skipped
    awk -F, 'BEGIN { w["0"] = 1.680; w["0.2"] = 1.519; w["0.4"] = 1.401; w["0.6"] = 1.286; w["0.8"] = 1.121
                     w["0.92"] = 1; w["0.96"] = 1; w["1"] = 1 }
        NR == 1 || !($1 in w) { next }
        { r = $3 / $2; lim = ($1 + 0 < 0.9) ? 5e-4 : 1e-12; d = r - w[$1]; if (d < 0) d = -d; n++
          printf "sr %s ratio %.6f (want %.3f)\n", $1, r, w[$1]; if (d > lim) bad = 1 }
        END { exit bad || n != 8 }' "$tmp/c.csv" >"$tmp/r" && ok "torque ratios: $(tr '\n' ';' <"$tmp/r")" \
        || bad "torque ratios: $(tr '\n' ';' <"$tmp/r")"
    "$spool" run "$tmp/m.spool" --stop 0.92 --t0 0.88 --sample 1e-4 --no-progress -o "$tmp/b.csv" \
        || { bad "spool run over the blend failed"; return; }
    # largest change of T_p between samples 1e-4 apart in speed ratio: the
    # blend's steepest slope is 1.5 x the modes' ~8 N*m gap over its 0.02
    # width, ~0.06 N*m per sample, plus the polynomials' own ~0.02; a jump
    # would be ~8 N*m in one sample: limit 0.2 N*m
    j=$(awk -F, 'NR > 2 { d = $2 - p; if (d < 0) d = -d; if (d > m) m = d } NR > 1 { p = $2; n++ } END { print m, n }' "$tmp/b.csv")
    set -- $j
    awk -v d="$1" -v n="$2" 'BEGIN { exit !(d < 0.2 && n >= 401) }' && ok "blend continuous: largest T_p step $1 N*m over $2 samples (limit 0.2)" \
        || bad "blend: largest T_p step $1 N*m over $2 samples"
}

# The driver's PI brings the car from rest to 10 m/s through an axle torque of
# throttle * 2000 N*m and holds it: after 60 s within 0.05 m/s, and the brake
# engages when the reference drops to 5 m/s at 60 s (v below 5.05 m/s at 120 s).
case_driver() {
    cat >"$tmp/m.spool" <<M
import "$lib";
model Follow {
    Vehicle car;
    TorqueInput drive;
    Driver driver;
    connect(drive.flange, car.axle);
    driver.v_ref = if time < 60 s then 10 m/s else 5 m/s;
    driver.v = car.v;
    drive.T = driver.throttle*2000 N*m;
    car.brake = driver.brake;
    output v: m/s = car.v;
    output brake: 1 = driver.brake;
}
M
    "$spool" run "$tmp/m.spool" --stop 120 --times 59.9,120 --no-progress -o "$tmp/c.csv" \
        || { bad "spool run failed"; return; }
    # the sampled driver writes a row before and after each 10 ms event: the last row at each time counts
    awk -F, '$1 == 59.9 { a = $2 - 10 } $1 == 120 { b = $2 - 5 }
        END { if (a < 0) a = -a; if (b < 0) b = -b; printf "|v - 10| = %.3g at 59.9 s, |v - 5| = %.3g at 120 s", a, b; exit !(a < 0.05 && b < 0.05) }' "$tmp/c.csv" >"$tmp/r" \
        && ok "driver: $(cat "$tmp/r") (limit 0.05 m/s)" || bad "driver: $(cat "$tmp/r")"
}

# The shift schedule (models/lib/shift.spool) at 50 % throttle on a speed ramp
# of 1.7 km/h per second up to 60 s and down again: each shift at the first
# 10 ms sample past its speed (20, 40, 60 km/h up; 45, 30, 12 km/h down),
# computed here; no other change of gear.
case_shift_schedule() {
    cat >"$tmp/m.spool" <<M
import "$src/models/lib/shift.spool";
model Ramp {
    ShiftSchedule tcu;
    tcu.v = if time < 60 s then (1.7 km/h)*time/(1 s) else (1.7 km/h)*(120 s - time)/(1 s);
    tcu.throttle = 0.5;
    output gear: 1 = tcu.gear;
}
M
    "$spool" run "$tmp/m.spool" --stop 120 --sample 0.01 --no-progress -o "$tmp/c.csv" || { bad "spool run failed"; return; }
    awk -F, 'NR > 2 && $2 != g { printf "%s:%d ", $1, $2 } { g = $2 }' "$tmp/c.csv" >"$tmp/got"
    awk 'BEGIN { # the first sample k/100 s past each crossing of v = 1.7 t (up) or 1.7 (120 - t) (down)
        split("20 40 60", up, " "); split("45 30 12", dn, " ")
        for (i = 1; i <= 3; i++) { t = up[i] / 1.7; k = int(t * 100) + 1; printf "%.2f:%d ", k / 100, i + 1 }
        for (i = 1; i <= 3; i++) { t = 120 - dn[i] / 1.7; k = int(t * 100) + 1; printf "%.2f:%d ", k / 100, 4 - i } }' |
        sed 's/\.\([0-9]\)0:/.\1:/g; s/\.00:/:/g' >"$tmp/want"
    [ "$(cat "$tmp/got")" = "$(cat "$tmp/want")" ] && ok "shifts at $(cat "$tmp/got")" \
        || bad "shifts at $(cat "$tmp/got"), expected $(cat "$tmp/want")"
}

# The hysteresis and the hold: a speed that wanders 19-21 km/h around the
# 1-2 up-shift speed (20 km/h) shifts up once and never back (2-1 is at
# 12 km/h); a step from 0 to 50 km/h shifts 1-2 at once and 2-3 only t_hold
# = 1.5 s later (within one 10 ms sample).
case_shift_hysteresis() {
    cat >"$tmp/m.spool" <<M
import "$src/models/lib/shift.spool";
model Wander {
    ShiftSchedule a;
    ShiftSchedule b;
    a.v = 20 km/h + (1 km/h)*sin(2*time/(1 s));
    a.throttle = 0.5;
    b.v = if time < 1 s then 0 km/h else 50 km/h;
    b.throttle = 0.5;
    output ga: 1 = a.gear;
    output gb: 1 = b.gear;
}
M
    "$spool" run "$tmp/m.spool" --stop 30 --sample 0.01 --no-progress -o "$tmp/c.csv" || { bad "spool run failed"; return; }
    n=$(awk -F, 'NR > 2 && $2 != g { n++ } { g = $2 } END { print n + 0 }' "$tmp/c.csv")
    [ "$n" = 1 ] && ok "around the 1-2 speed: $n change of gear" || bad "around the 1-2 speed: $n changes of gear, expected 1"
    awk -F, 'NR > 2 && $3 != g { t[$3] = $1 } { g = $3 }
        END { d = t[3] - t[2]; printf "1-2 at %s s, 2-3 at %s s, %.3f s apart", t[2], t[3], d; exit !(d >= 1.5 - 1e-9 && d <= 1.51 + 1e-9 && t[2] <= 1.01 + 1e-9) }' \
        "$tmp/c.csv" >"$tmp/r" && ok "hold: $(cat "$tmp/r") (limit 1.5 to 1.51 s)" || bad "hold: $(cat "$tmp/r")"
}

run_case "$case"
