#!/bin/sh
# events.sh: when-events and held relations (docs/numerics.md §6), case by case:
# crossings located and fired once at any tolerance, the fixed-step solvers
# at the first step boundary after the crossing, chained whens in one
# instant, a bouncing ball against its closed form, a mode switch that no
# longer chatters, and the message of an event iteration that does not settle.
# usage: events.sh SPOOL SRC_DIR CASE
set -u
spool=$1
src=$2
case=$3
dir=$src/tests/events
. "$(dirname "$0")/../lib/case.sh"

# The last row's columns n (times fired) and t_fire of a run.
last_fire() {
    awk -F, 'NR > 1 { n = $2; t = $3 } END { printf "%s %s", n, t }' "$1"
}

# when x > 0.5 on x' = 1 - x fires once, at ln 2 within 20*rtol. The root
# lies on CVODE's solution, so its error is the solution's: an error dx in x
# moves the crossing by dx/0.5. atol = rtol/10 keeps x (about 0.5) to its
# relative tolerance; with atol = rtol, CVODE's own error in x at rtol 1e-8 is
# 1.2e-7 (12 rtol) and the crossing 2.4e-7 s off. Measured: 0.65, 0.05, 1.2
# and 6.4 rtol at rtol 1e-4, 1e-6, 1e-8, 1e-10.
case_exp_cvode() {
    for rtol in 1e-4 1e-6 1e-8 1e-10; do
        atol=$(awk -v r="$rtol" 'BEGIN { print r / 10 }')
        "$spool" run "$dir/exp_rise.spool" --stop 1 --sample 1 --rtol "$rtol" --atol "$atol" --output "$tmp/e.csv" --no-progress \
            || { bad "rtol $rtol: spool run failed"; continue; }
        set -- $(last_fire "$tmp/e.csv")
        awk -v n="$1" -v t="$2" -v r="$rtol" 'BEGIN { d = t - log(2); if (d < 0) d = -d; exit !(n == 1 && d <= 20 * r) }' \
            && ok "rtol $rtol: fired $1 time at t = $2 (ln 2 = 0.693147181, limit 20*rtol)" \
            || bad "rtol $rtol: fired $1 times, t_fire = $2"
    done
}

# when x > 0.25 m on x' = 1 m/s: once, at 0.25 s within 1e-9 s (CVODE's
# root tolerance is ~1e-14 s here; the run prints 10 digits).
case_linear_cvode() {
    for rtol in 1e-4 1e-6 1e-8 1e-10; do
        "$spool" run "$dir/linear_ramp.spool" --stop 1 --sample 1 --rtol "$rtol" --output "$tmp/l.csv" --no-progress \
            || { bad "rtol $rtol: spool run failed"; continue; }
        set -- $(last_fire "$tmp/l.csv")
        awk -v n="$1" -v t="$2" 'BEGIN { d = t - 0.25; if (d < 0) d = -d; exit !(n == 1 && d <= 1e-9) }' \
            && ok "rtol $rtol: fired $1 time at t = $2 s (limit 1e-9 s)" || bad "rtol $rtol: fired $1 times, t_fire = $2"
    done
}

# Fixed steps: events at step boundaries. The when fires once, at the first
# row (every step is a row) whose x is past the threshold, and that row lies
# within three steps of the exact crossing (1 ms steps; Euler's x runs ahead
# of the exact one on x' = 1 - x and crosses 0.14 ms early).
fixed_case() {
    model=$1 thr=$2 texact=$3
    shift 3
    for solver in euler rk4 rt; do
        "$spool" run "$dir/$model" --solver "$solver" --step 1ms --stop 1 --sample 1ms --all --output "$tmp/f.csv" \
            --no-progress || { bad "$solver: spool run failed"; continue; }
        # --all columns: time, x, then the outputs' variables n, t_fire
        # the CSV has 10 digits: lo is the first row with x within 1e-9 of
        # the threshold or past it, hi the first row surely past it
        res=$(awk -F, -v thr="$thr" 'NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next }
            lo == "" && $(c["x"]) >= thr - 1e-9 { lo = $1 }
            hi == "" && $(c["x"]) > thr + 1e-9 { hi = $1 }
            { n = $(c["n"]); tf = $(c["t_fire"]) }
            END { printf "%s %s %s %s", n, tf, lo, hi }' "$tmp/f.csv")
        set -- $res
        awk -v n="$1" -v tf="$2" -v lo="$3" -v hi="$4" -v te="$texact" \
            'BEGIN { d = tf - te; if (d < 0) d = -d; exit !(n == 1 && tf >= lo && tf <= hi && d <= 0.003) }' \
            && ok "$solver: fired $1 time at t = $2 s, the first boundary with x past $thr (rows $3..$4 s; exact crossing $texact s)" \
            || bad "$solver: fired $1 times at $2 s; first boundary past the threshold in $3..$4 s"
    done
}
case_exp_fixed() { fixed_case exp_rise.spool 0.5 0.69314718056; }
case_linear_fixed() { fixed_case linear_ramp.spool 0.25 0.25; }

# The second when (declared first) reads the discrete variable the first one
# sets: it fires in the same instant (tb = ta exactly), once; ta is the
# crossing at 0.25 s (CVODE, within 1e-9 s) or the next step boundary (RK4).
case_chained() {
    for solver in cvode rk4; do
        "$spool" run "$dir/chained.spool" --solver "$solver" --stop 1 --sample 0.5 --output "$tmp/c.csv" --no-progress \
            || { bad "$solver: spool run failed"; continue; }
        set -- $(awk -F, 'NR > 1 { a = $2; b = $3; ta = $4; tb = $5 } END { printf "%s %s %s %s", a, b, ta, tb }' "$tmp/c.csv")
        awk -v a="$1" -v b="$2" -v ta="$3" -v tb="$4" -v s="$solver" \
            'BEGIN { d = ta - 0.25; exit !(a == 1 && b == 1 && ta == tb && d >= -1e-9 && d <= (s == "cvode" ? 1e-9 : 0.0010001)) }' \
            && ok "$solver: a set at $3 s, b counted once at $4 s, the same instant" \
            || bad "$solver: a = $1, b = $2, t_a = $3, t_b = $4"
    done
}

# Bounce k at t1 (1 + 2 (e + ... + e^(k-1))), t1 = sqrt(2 h0 / g): six before
# 3 s (the seventh is at 3.117 s). Each impact within 1e-6 s of that
# (rtol 1e-8: the impact times carry CVODE's error, a few 1e-8 s), and the
# count exact.
case_ball() {
    "$spool" run "$dir/ball.spool" --stop 3 --sample 0.01 --rtol 1e-8 --output "$tmp/b.csv" --no-progress \
        || { bad "spool run failed"; return; }
    res=$(awk -F, 'function ab(z) { return z < 0 ? -z : z }
        NR == 1 { t1 = sqrt(2 * 1 / 9.81); e = 0.8; next }
        NR > 2 && $3 != last {
            k++; s = 0; p = 1
            for (i = 1; i < k; i++) { p *= e; s += p }
            te = t1 * (1 + 2 * s); d = ab($1 - te); if (d > m) m = d
        }
        { last = $3 }
        END { printf "%d %.3g", k, m }' "$tmp/b.csv")
    set -- $res
    [ "$1" = 6 ] && awk -v m="$2" 'BEGIN { exit !(m <= 1e-6) }' \
        && ok "6 bounces before 3 s, each within $2 s of the closed form (limit 1e-6 s)" \
        || bad "$1 bounces, largest deviation $2 s"
}

# An event iteration without a fixed point is a run-time error that names
# the conditions, exit status 1, no result file.
case_no_fixed_point() {
    for solver in cvode rk4; do
        "$spool" run "$dir/toggle.spool" --solver "$solver" --stop 1 --output "$tmp/t.csv" --no-progress 2>"$tmp/err"
        rc=$?
        if [ "$rc" = 1 ] && [ ! -e "$tmp/t.csv" ] \
            && grep -q "the event iteration at t = 0.5.* does not settle" "$tmp/err" \
            && grep -q "'when x > 0.5 && a < 0.5' (.*toggle.spool:6), 'when x > 0.5 && a > 0.5' (.*toggle.spool:7)" "$tmp/err"; then
            ok "$solver: exit 1, no CSV, the message names both whens: $(cat "$tmp/err")"
        else
            bad "$solver: exit $rc, message: $(cat "$tmp/err")"
        fi
    done
}

# Coulomb friction at rest is a sliding mode: held sign(v) flips, the force
# drives v straight back, and the roots crowd together without end. Before
# held relations CVODE gave up (CV_TOO_MUCH_WORK at t = 0.0758 s, 8 rows);
# held, without a guard, 1.2 million events in 20 s and no end. The run
# stops with a message instead, after 1000 roots within 1e-9 of the span,
# quickly (limit 60 s).
case_sliding_mode() {
    start=$(date +%s)
    "$spool" run "$dir/coulomb.spool" --stop 2 --sample 1 --output "$tmp/s.csv" --no-progress 2>"$tmp/err"
    rc=$?
    took=$(( $(date +%s) - start ))
    if [ "$rc" = 1 ] && [ "$took" -le 60 ] && grep -q "1000 zero crossings within .* at t = 0.0757.*sliding mode" "$tmp/err"; then
        ok "exit 1 after $took s: $(cat "$tmp/err")"
    else
        bad "exit $rc after $took s: $(cat "$tmp/err")"
    fi
}

# Stick-slip written with whens (stick_slip.spool): breakaway where the
# push F0 sin(2 pi t) passes Fc, at asin(Fc/F0)/(2 pi) + k/2 s exactly (the
# root of a function of time: within 1e-9 s), six of them in 3 s, each
# followed by one stick; the number of event instants is bounded (about 3
# per half period: breakaway, push falling below Fc, stick; 17 measured,
# limit 20 in 3 s). Before, every breakaway was missed: the condition F > Fc read false
# at CVODE's root, and the mass stayed stuck for the whole run (10 rows).
case_stick_slip() {
    "$spool" run "$dir/stick_slip.spool" --stop 3 --sample 0.5 --output "$tmp/ss.csv" --no-progress 2>"$tmp/err" \
        || { bad "spool run failed: $(cat "$tmp/err")"; return; }
    [ -s "$tmp/err" ] && bad "warnings: $(cat "$tmp/err")"
    res=$(awk -F, 'function ab(z) { return z < 0 ? -z : z }
        NR == 1 { next }
        { t = $1 }
        t != last && (t * 2) != int(t * 2) { inst++ }                       # instants off the 0.5 s grid
        NR > 2 && $3 == 0 && ps == 1 {                                      # stuck -> sliding
            te = atan2(2 / 3, sqrt(1 - 4 / 9)) / (2 * 3.14159265358979) + nb * 0.5
            d = ab(t - te); if (d > m) m = d; nb++
        }
        { ps = $3; last = t; n = $4 }
        END { printf "%d %d %d %.3g", nb, n, inst, m }' "$tmp/ss.csv")
    set -- $res
    [ "$1" = 6 ] && [ "$2" = 5 ] && [ "$3" -le 20 ] && awk -v m="$4" 'BEGIN { exit !(m <= 1e-9) }' \
        && ok "6 breakaways (largest deviation $4 s from asin(Fc/F0)/(2 pi) + k/2), 5 sticks, $3 event instants in 3 s" \
        || bad "$1 breakaways, $2 sticks, $3 event instants, deviation $4 s"
}

# A function that is 0 where the integrator starts (x = 0, u = 0 at t0)
# leaves zero without crossing it, which CVODE does not report: the runtime
# looks ahead and the held relations take their new values just after t0
# (within 1e-9 of the span). Checked at the first output row, 0.5 s.
case_leave_zero() {
    "$spool" run "$dir/from_zero.spool" --stop 1 --sample 0.5 --output "$tmp/z.csv" --no-progress \
        || { bad "from_zero: spool run failed"; return; }
    awk -F, '$1 == 0.5 { exit !($2 == 1 && $3 == -1) }' "$tmp/z.csv" \
        && ok "state from 0 downwards: x < 0 and sign(x) = -1 at 0.5 s" || bad "from_zero: $(cat "$tmp/z.csv")"
    "$spool" run "$dir/from_zero_input.spool" --stop 0.5 --sample 0.25 --output "$tmp/u.csv" --no-progress \
        || { bad "from_zero_input: spool run failed"; return; }
    awk -F, '$1 == 0.25 { exit !($2 == 1 && $3 == 1) }' "$tmp/u.csv" \
        && ok "no states, input from 0 upwards: sign(u) = 1, abs(u) = 1 at 0.25 s" || bad "from_zero_input: $(cat "$tmp/u.csv")"
}

# A relation on the unknown of a Newton block, 0 = z^3 + z - (if z > 1
# then 3 else 1)*x with x = t: held, the block iterates on the branch of the
# last event, z stays on z^3 + z = x until it reaches 1 (at t = 2 s), then
# jumps to z^3 + z = 3x. Checked against those roots (Newton in awk) at 1, 2
# (both rows) and 3 s within 1e-8 (the CSV's digits), under CVODE. Before,
# the relation computed inside the iterations let the block jump to the
# other consistent root (z^3 + z = 3x with z > 1) at 0.68 s.
# A function that reaches 0 at a root and stays there (abs(w) with w = 0
# from 1 s on): the run goes on past it (CVODE stopped with "root found at
# and very near t" before), and E = integral of |w| = 0.5 from 1 s on
# (within 1e-7: rtol 1e-8 over the ramp).
case_stays_zero() {
    "$spool" run "$dir/stays_zero.spool" --stop 2 --sample 0.5 --rtol 1e-8 --output "$tmp/s.csv" --no-progress 2>"$tmp/err" \
        || { bad "stays_zero: spool run failed: $(cat "$tmp/err")"; return; }
    awk -F, '$1 == 2 { e = $2 - 0.5; if (e < 0) e = -e; ok = e <= 1e-7 } END { exit !ok }' "$tmp/s.csv" \
        && ok "past the root where abs(w) stays 0: E(2) = $(awk -F, '$1 == 2 { print $2 }' "$tmp/s.csv")" \
        || bad "stays_zero: $(cat "$tmp/s.csv")"
}

case_newton_held() {
    "$spool" run "$dir/newton_held.spool" --stop 3 --sample 1 --output "$tmp/n.csv" --no-progress \
        || { bad "spool run failed"; return; }
    res=$(awk -F, 'function root(c,   z, i) { z = 1; for (i = 0; i < 60; i++) z -= (z^3 + z - c) / (3*z^2 + 1); return z }
        function ab(v) { return v < 0 ? -v : v }
        NR == 1 { next }
        { k++; t[k] = $1; z[k] = $2 }
        END {
            if (k != 5) { print "rows " k; exit }
            e = ab(z[2] - root(1)); m = e
            e = ab(z[3] - 1); if (e > m) m = e
            e = ab(z[4] - root(6)); if (e > m) m = e
            e = ab(z[5] - root(9)); if (e > m) m = e
            printf "%.3g %s %s", m, t[3], t[4]
        }' "$tmp/n.csv")
    set -- $res
    [ "$2" = 2 ] && [ "$3" = 2 ] && awk -v m="$1" 'BEGIN { exit !(m <= 1e-8) }' \
        && ok "z on z^3 + z = x to t = 2 s, then on z^3 + z = 3x; largest deviation $1" \
        || bad "deviation/rows: $res; $(cat "$tmp/n.csv")"
}

# The rows of a fixed-step run whose 1 ms every changes discrete memory at
# every step (sampled_rows.spool): with --sample 10ms, the output grid plus
# a row at each instant where the event changed an output (lv), none where
# it changed only the counter k no output reads (before, a row at every
# step: 1001 of them). The instants come from the same run with a row at
# every step (--sample 1ms); each coarse row must be that run's row at its
# time, text for text (the same steps, so the same digits).
case_sampled_rows() {
    for solver in rt euler; do
        "$spool" run "$dir/sampled_rows.spool" --solver "$solver" --step 1ms --stop 1 --sample 1ms \
            --output "$tmp/fine.csv" --no-progress &&
        "$spool" run "$dir/sampled_rows.spool" --solver "$solver" --step 1ms --stop 1 --sample 10ms \
            --output "$tmp/coarse.csv" --no-progress || { bad "$solver: spool run failed"; continue; }
        # expected: the fine rows at t0, on the 10 ms grid (10 steps) or where lv changed
        res=$(awk -F, 'FNR == 1 { next }
            NR == FNR { n++; if (n == 1 || (n - 1) % 10 == 0 || $3 != lv) { want[$1] = $0; nwant++; ch += n > 1 && $3 != lv }
                        lv = $3; next }
            { got++; if (!($1 in want) || want[$1] != $0) { print "unexpected row " $0; exit 1 } delete want[$1] }
            END { for (t in want) { print "missing row at " t; exit 1 } print got, nwant, ch }' "$tmp/fine.csv" "$tmp/coarse.csv")
        set -- $res
        [ "$#" -eq 3 ] && [ "$1" -eq "$2" ] && [ "$3" -ge 20 ] \
            && ok "$solver: $1 rows: t0, the 10 ms grid and the $3 instants lv changed, as the 1 ms run has them" \
            || bad "$solver: $res"
    done
}

# CVODE's rows at a root (root_rows.spool, root_shown.spool; the root at t = 0.5 s, between output times): the
# instant has one row when its event changed nothing a row shows (a relation no output
# reads), two when an output jumped (r: 0 before, 1 after); no two rows anywhere are equal.
case_root_rows() {
    for m in root_rows root_shown; do
        "$spool" run "$dir/$m.spool" --stop 0.9 --sample 0.3 --output "$tmp/$m.csv" --no-progress ||
            { bad "$m: spool run failed"; continue; }
    done
    set -- $(awk -F, 'FNR > 1 && $1 > 0.49 && $1 < 0.51 { n++ } END { print n + 0 }' "$tmp/root_rows.csv") \
        $(awk -F, 'FNR > 1 && $1 > 0.49 && $1 < 0.51 { n++; r = r $3 } END { print n + 0, r }' "$tmp/root_shown.csv")
    [ "${1:-}" = 1 ] && ok "root_rows: one row at the root" || bad "root_rows: ${1:-no} rows at the root"
    [ "${2:-}" = 2 ] && [ "${3:-}" = 01 ] && ok "root_shown: two rows at the root, r 0 then 1" ||
        bad "root_shown: ${2:-no} rows at the root, r ${3:-}"
    for m in root_rows root_shown; do
        d=$(awk 'FNR > 1 && $0 == prev { n++ } { prev = $0 } END { print n + 0 }' "$tmp/$m.csv")
        [ "$d" = 0 ] && ok "$m: no two equal rows" || bad "$m: $d rows equal to the one before"
    done
}

run_case "$case"
