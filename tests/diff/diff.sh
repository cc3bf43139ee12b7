#!/bin/sh
# diff.sh: spool diff, plot and golden: verdicts, messages, the rig, the report.
# usage: diff.sh SPOOL SRC_DIR CASE            (a case_CASE function below)
#        diff.sh SPOOL SRC_DIR bad NAME        (tests/diff/bad/NAME.{csv,tol,args} against NAME.err)
# shellcheck disable=SC2317  # the case_ functions are called by name
set -u
spool=$1
src=$2
case=$3
. "$(dirname "$0")/../lib/case.sh"

# sd ARGS...: spool diff, keeping output, error and status in $tmp
sd() {
    "$spool" diff "$@" >"$tmp/out" 2>"$tmp/err"
    echo $? >"$tmp/status"
}
status_is() { [ "$(cat "$tmp/status")" = "$1" ] && ok "exit status $1" || { bad "exit status $(cat "$tmp/status"), expected $1"; show; }; }
out_has() { grep -q -e "$1" "$tmp/out" && ok "output has '$1'" || { bad "output lacks '$1'"; show; }; }
out_lacks() { ! grep -q -e "$1" "$tmp/out" && ok "output lacks '$1'" || { bad "output has '$1'"; show; }; }
show() { echo "--- stdout:"; cat "$tmp/out"; echo "--- stderr:"; cat "$tmp/err"; }

# A reference of three signals over 0..1 s at 10 ms: a ramp r, a step s at
# 0.5 s (two rows there: before and after the event) and a sine w.
make_ref() {
    awk 'BEGIN { print "time,r,s,w"
        for (i = 0; i <= 100; i++) { t = i / 100
            if (i == 50) printf "%.10g,%.10g,%.10g,%.10g\n", t, t, 0, sin(6.283185307 * t)
            printf "%.10g,%.10g,%.10g,%.10g\n", t, t, (i >= 50), sin(6.283185307 * t) } }' >"$tmp/ref.csv"
}
# The same signals with the step at time T instead, at the instants of REF
# (so no second row: a run that stepped between two of its output instants).
make_shifted() {
    awk -v ts="$1" 'BEGIN { print "time,r,s,w"
        for (i = 0; i <= 100; i++) { t = i / 100
            printf "%.10g,%.10g,%.10g,%.10g\n", t, t, (t >= ts - 1e-12), sin(6.283185307 * t) } }' >"$tmp/$2"
}

case_identical() {
    make_ref
    sd "$tmp/ref.csv" "$tmp/ref.csv" --rel 0
    status_is 0
    out_has '^PASS  r '
    out_has '^PASS  s '
    out_has '^PASS  w '
    out_has 'spool diff: 3 signals pass'
}

# One value of w moved by 0.01 at t = 0.3 s: outside the default tube (0.1 %
# of |w| = 0.95, 1e-3) by ten times; the line names w and the time.
case_value_moved() {
    make_ref
    awk -F, 'BEGIN { OFS = "," } NR > 1 && $1 == 0.3 { $4 = $4 + 0.01 } { print }' "$tmp/ref.csv" >"$tmp/run.csv"
    sd "$tmp/ref.csv" "$tmp/run.csv"
    status_is 1
    out_has '^FAIL  w  *dev 0.01 at t=0.3 s'
    out_has 'outside the tube at 1 of '
    out_has '^PASS  r '
    out_has 'spool diff: 1 of 3 signals fails: w$'
    # and a tube 0.02 wide in value takes it
    sd "$tmp/ref.csv" "$tmp/run.csv" --abs 0.02
    status_is 0
}

# The step moved from 0.5 s to 0.52 s (two output instants late): inside a
# tube 30 ms wide in time, outside one 5 ms wide (the step is 1 high, the
# value tolerance 1e-3: only the time width can take it). The files are
# compared at their instants, 10 ms apart, so a shift shows to 10 ms: the
# 20 ms shift passes a time-tol of 10 or 15 ms, as its 0.51 s row could be
# anywhere in the step's last 10 ms.
case_event_shift() {
    make_ref
    make_shifted 0.52 run.csv
    sd "$tmp/ref.csv" "$tmp/run.csv" --time-tol 30ms
    status_is 0
    out_has '^PASS  s '
    sd "$tmp/ref.csv" "$tmp/run.csv" --time-tol 10ms   # the grid's resolution: see above
    status_is 0
    sd "$tmp/ref.csv" "$tmp/run.csv" --time-tol 5ms
    status_is 1
    out_has '^FAIL  s  *dev -1 at t=0.51 s'
    # earlier by 20 ms: the same
    make_shifted 0.48 early.csv
    sd "$tmp/ref.csv" "$tmp/early.csv" --time-tol 0.03
    status_is 0
    sd "$tmp/ref.csv" "$tmp/early.csv" --time-tol 0.005
    status_is 1
    out_has '^FAIL  s  *dev 1 at t=0.48 s'
}

# A kink: a ramp that starts 20 ms late passes with time-tol 30 ms (the band
# holds both slopes around the kink) and fails with 5 ms.
case_kink_shift() {
    awk 'BEGIN { print "time,k"; for (i = 0; i <= 100; i++) { t = i / 100; printf "%.10g,%.10g\n", t, (t > 0.5 ? t - 0.5 : 0) } }' >"$tmp/ref.csv"
    awk 'BEGIN { print "time,k"; for (i = 0; i <= 100; i++) { t = i / 100; printf "%.10g,%.10g\n", t, (t > 0.52 ? t - 0.52 : 0) } }' >"$tmp/run.csv"
    sd "$tmp/ref.csv" "$tmp/run.csv" --time-tol 30ms --abs 1e-9
    status_is 0
    sd "$tmp/ref.csv" "$tmp/run.csv" --time-tol 5ms --abs 1e-9
    status_is 1
    out_has '^FAIL  k '
}

# Two rows at the event instant in REF, one in RUN (after the event): RUN's
# row is inside the tube at that instant, which holds both.
case_event_rows() {
    make_ref
    awk -F, 'NR > 1 && $1 == 0.5 { n++; if (n == 1) next } { print }' "$tmp/ref.csv" >"$tmp/run.csv"
    [ "$(grep -c '^0.5,' "$tmp/run.csv")" = 1 ] || bad "the run should have one row at 0.5"
    sd "$tmp/ref.csv" "$tmp/run.csv" --rel 0
    status_is 0
    out_has '^PASS  s '
    # the row before the event kept instead: also inside (the tube holds both sides)
    awk -F, 'NR > 1 && $1 == 0.5 { n++; if (n == 2) next } { print }' "$tmp/ref.csv" >"$tmp/before.csv"
    sd "$tmp/ref.csv" "$tmp/before.csv" --rel 0
    status_is 0
}

case_missing_signal() {
    make_ref
    cut -d, -f1,2,4 "$tmp/ref.csv" >"$tmp/run.csv"
    sd "$tmp/ref.csv" "$tmp/run.csv"
    status_is 1
    out_has '^FAIL  s  *missing in RUN'
    out_has 'spool diff: 1 of 3 signals fails: s$'
    # an extra signal in RUN is reported, not failed
    awk -F, 'BEGIN { OFS = "," } { print $0, (NR == 1 ? "extra" : 1) }' "$tmp/ref.csv" >"$tmp/more.csv"
    sd "$tmp/ref.csv" "$tmp/more.csv"
    status_is 0
    out_has '^extra in RUN, not compared: extra$'
}

case_nan() {
    make_ref
    awk -F, 'BEGIN { OFS = "," } NR > 1 && $1 == 0.7 { $2 = "nan" } { print }' "$tmp/ref.csv" >"$tmp/run.csv"
    sd "$tmp/ref.csv" "$tmp/run.csv" --abs 1e6
    status_is 1
    out_has '^FAIL  r  *not a number (NaN) in RUN at t=0.7 s'
    # -nan and inf as the C library prints them
    awk -F, 'BEGIN { OFS = "," } NR > 1 && $1 == 0.2 { $4 = "-inf" } { print }' "$tmp/ref.csv" >"$tmp/inf.csv"
    sd "$tmp/ref.csv" "$tmp/inf.csv" --abs 1e6
    status_is 1
    out_has '^FAIL  w  *not a number (-inf) in RUN at t=0.2 s'
}

# A run that stops early fails even where it matches.
case_short_run() {
    make_ref
    head -n 60 "$tmp/ref.csv" >"$tmp/run.csv"
    sd "$tmp/ref.csv" "$tmp/run.csv"
    status_is 1
    out_has '^FAIL  time span: RUN covers 0 to 0.57 s, REF 0 to 1 s'
    out_has '^spool diff: RUN does not cover the time span of REF (3 signals pass where it does)'
    sd "$tmp/ref.csv" "$tmp/run.csv" --report "$tmp/rep"
    grep -q 'FAIL: the run covers 0 to 0.57 s, the reference 0 to 1 s' "$tmp/rep/index.html" \
        && ! grep -q 'PASS: all' "$tmp/rep/index.html" && ok "the report says the span fails" || bad "report of a short run"
}

# NRMSE: w shifted by 0.05 everywhere is 2.5 % of its range of 2: passes a
# 3 % bound, fails a 2 % bound (the tube is wide enough for both).
case_nrmse() {
    make_ref
    awk -F, 'BEGIN { OFS = "," } NR > 1 { $4 = sprintf("%.10g", $4 + 0.05) } { print }' "$tmp/ref.csv" >"$tmp/run.csv"
    sd "$tmp/ref.csv" "$tmp/run.csv" --abs 0.1 --nrmse 3%
    status_is 0
    out_has '^PASS  w .*NRMSE 2.5 % (limit 3 %)'
    sd "$tmp/ref.csv" "$tmp/run.csv" --abs 0.1 --nrmse 0.02
    status_is 1
    out_has '^FAIL  w .*NRMSE 2.5 % (limit 2 %)'
}

# A tolerance file: globs, a later line winning, units, ignore, comments.
case_tolerance_file() {
    make_ref
    awk -F, 'BEGIN { OFS = "," } NR > 1 { $2 = sprintf("%.10g", $2 + 0.004); $4 = sprintf("%.10g", $4 + 0.2) } { print }' "$tmp/ref.csv" >"$tmp/run.csv"
    cat >"$tmp/t.tol" <<'TOL'
# every signal: tight
*     abs=1e-6 rel=0      # a comment after the keys
?     abs=0.001           # one-letter names: r, s, w
r     abs=5 mm            # r is in metres: 0.005
w     ignore
x_*   abs=1               # matches nothing: a warning
TOL
    sd "$tmp/ref.csv" "$tmp/run.csv" --tol "$tmp/t.tol"
    status_is 0
    out_has '^PASS  r .*of tol 0.005)'
    out_has '^PASS  s .*of tol 0.001)'
    out_lacks ' w '
    grep -q "t.tol:6:1: warning: 'x_\*' matches no signal of " "$tmp/err" && ok "unmatched rule warned" || { bad "no warning"; show; }
    # the command line wins over the file
    sd "$tmp/ref.csv" "$tmp/run.csv" --tol "$tmp/t.tol" --abs 1e-3
    status_is 1
    out_has '^FAIL  r '
    # --signals with a glob
    sd "$tmp/ref.csv" "$tmp/run.csv" --signals 's*'
    status_is 0
    out_has '^PASS  s '
    out_lacks '^PASS  r '
}

# The issue's rig: the 1 ms step against CVODE with the shipped tolerance
# file passes; with the valve spool's damping at 2.5 N*s/m in the step the
# flow is 14 % off (NRMSE) and q_valve fails.
case_rig() {
    rig="$src/models/clutch_rig.spool"
    "$spool" run "$rig" --rtol 1e-8 --atol 1e-10 --stop 2 --sample 1ms --output "$tmp/cv.csv" --no-progress || { bad "CVODE run"; return; }
    "$spool" run "$rig" --solver rt --step 1ms --stop 2 --sample 1ms --output "$tmp/rt.csv" --no-progress || { bad "rt run"; return; }
    "$spool" run "$rig" --solver rt --step 1ms --stop 2 --sample 1ms --output "$tmp/d25.csv" --no-progress --set prv.D=2.5 || { bad "rt run D=2.5"; return; }
    sd "$tmp/cv.csv" "$tmp/rt.csv" --tol "$src/models/clutch_rig_rt.tol"
    status_is 0
    out_has '^PASS  q_valve .*over 2001 instants'
    sd "$tmp/cv.csv" "$tmp/d25.csv" --tol "$src/models/clutch_rig_rt.tol" --report "$tmp/report"
    status_is 1
    out_has '^FAIL  q_valve .*NRMSE 1[0-9.]* % (limit 1 %)'
    out_has 'signals fail: .*q_valve'
    # the report of the failing run: well-formed XHTML with an SVG per failing signal
    [ -f "$tmp/report/index.html" ] || { bad "no report"; return; }
    xmllint --noout "$tmp/report/index.html" "$tmp/report/"*.svg && ok "report and SVGs well formed" || bad "xmllint"
    [ -f "$tmp/report/q_valve.svg" ] && ok "q_valve.svg" || bad "no q_valve.svg"
    [ ! -f "$tmp/report/p_ref.svg" ] && ok "no plot of the passing p_ref" || bad "p_ref plotted without --report-all"
    n=$(grep -c '<svg xmlns' "$tmp/report/index.html")
    [ "$n" -ge 7 ] && ok "$n plots inline" || bad "$n plots inline, expected 7 failing signals at least"
    if grep -o -i -e '<script' -e 'src="[^"]*"' -e 'href="http[^"]*"' "$tmp/report/index.html"; then
        bad "the report loads something"
    else
        ok "no script, nothing loaded"
    fi
}

# --report-all on identical files: a page that says PASS, a plot per signal,
# well-formed; no script and no reference outside the page.
case_report() {
    make_ref
    sd "$tmp/ref.csv" "$tmp/ref.csv" --report "$tmp/rep" --report-all
    status_is 0
    xmllint --noout "$tmp/rep/index.html" "$tmp/rep/r.svg" "$tmp/rep/s.svg" "$tmp/rep/w.svg" \
        && ok "well formed" || bad "xmllint"
    grep -q 'PASS: all 3 signals' "$tmp/rep/index.html" && ok "verdict" || bad "no verdict"
    if grep -o -i -e '<script' -e 'src="[^"]*"' -e 'href="http[^"]*"' "$tmp/rep/index.html"; then
        bad "the page loads something"
    else
        ok "self-contained"
    fi
}

case_plot() {
    make_ref
    "$spool" plot "$tmp/ref.csv" --signals 'r,s' -o "$tmp/p.svg" 2>"$tmp/err" || { bad "spool plot"; cat "$tmp/err"; return; }
    xmllint --noout "$tmp/p.svg" && ok "well formed" || bad "xmllint"
    [ "$(grep -c '<path fill="none"' "$tmp/p.svg")" = 2 ] && ok "two curves" || bad "expected two curves"
    make_shifted 0.52 run.csv
    "$spool" plot "$tmp/run.csv" "$tmp/ref.csv" -o "$tmp/q.svg" 2>"$tmp/err" || { bad "spool plot with REF"; cat "$tmp/err"; return; }
    [ "$(grep -c '<path fill="none"' "$tmp/q.svg")" = 6 ] && ok "three panels of two curves" || bad "expected six curves"
    # 200001 rows of a fast sine: decimated per pixel column (at most four points
    # each of the 806 columns, 3224 in all), so the file stays small: under 100 kB
    awk 'BEGIN { print "time,f"; for (i = 0; i <= 200000; i++) printf "%.10g,%.10g\n", i / 1e5, sin(i / 30) }' >"$tmp/big.csv"
    "$spool" plot "$tmp/big.csv" -o "$tmp/big.svg" 2>"$tmp/err" || { bad "plot of 200001 rows"; cat "$tmp/err"; return; }
    n=$(grep -o ' L' "$tmp/big.svg" | wc -l)
    size=$(wc -c <"$tmp/big.svg")
    [ "$n" -le 3224 ] && [ "$size" -lt 100000 ] && ok "200001 rows: $n line segments, $size bytes" \
        || bad "200001 rows: $n line segments, $size bytes"
    "$spool" plot "$tmp/ref.csv" --signals nosuch -o "$tmp/n.svg" >"$tmp/out" 2>"$tmp/err"
    [ $? = 2 ] && grep -q "matches no signal" "$tmp/err" && [ ! -f "$tmp/n.svg" ] && ok "unknown signal: exit 2, no file" || bad "unknown signal"
}

# spool golden: create, compare, change, update (atomic rename, what changed).
case_golden() {
    cat >"$tmp/decay.spool" <<'M'
// first-order decay
model Decay {
    parameter k: 1/s = 2;
    state x: 1 = 1;
    der(x) = -k * x;
    output y = x;
}
M
    g="$tmp/decay.csv"
    "$spool" golden "$tmp/decay.spool" "$g" --stop 1 --sample 10ms >"$tmp/out" 2>"$tmp/err"
    [ $? = 2 ] && grep -q 'does not exist; run with --update' "$tmp/err" && ok "no golden: exit 2" || { bad "no golden"; show; }
    "$spool" golden "$tmp/decay.spool" "$g" --stop 1 --sample 10ms --update >"$tmp/out" 2>"$tmp/err"
    [ $? = 0 ] && grep -q "created: 101 rows, 1 signals" "$tmp/out" && ok "created" || { bad "create"; show; }
    "$spool" golden "$tmp/decay.spool" "$g" --stop 1 --sample 10ms >"$tmp/out" 2>"$tmp/err"
    [ $? = 0 ] && grep -q '^PASS  y ' "$tmp/out" && ok "same model passes" || { bad "same"; show; }
    cp "$g" "$tmp/old.csv"
    "$spool" golden "$tmp/decay.spool" "$g" --stop 1 --sample 10ms --set k=2.2 >"$tmp/out" 2>"$tmp/err"
    [ $? = 1 ] && grep -q '^FAIL  y ' "$tmp/out" && ok "k = 2.2 fails" || { bad "changed"; show; }
    cmp -s "$g" "$tmp/old.csv" && ok "golden untouched by a failing comparison" || bad "golden changed"
    "$spool" golden "$tmp/decay.spool" "$g" --stop 1 --sample 10ms --set k=2.2 --update >"$tmp/out" 2>"$tmp/err"
    [ $? = 0 ] && grep -q '^FAIL  y ' "$tmp/out" && grep -q 'rewritten; the lines above are what changed' "$tmp/out" \
        && ok "update prints the change" || { bad "update"; show; }
    ! cmp -s "$g" "$tmp/old.csv" && ok "golden rewritten" || bad "golden not rewritten"
    [ -z "$(ls "$tmp" | grep '\.new')" ] && ok "no temporary left" || bad "temporary left: $(ls "$tmp")"
    "$spool" golden "$tmp/decay.spool" "$g" --stop 1 --sample 10ms --set k=2.2 >"$tmp/out" 2>"$tmp/err"
    [ $? = 0 ] && ok "the updated golden passes" || { bad "after update"; show; }
    # a model that does not compile leaves the golden alone
    echo 'model Broken { state x: 1 = 1; }' >"$tmp/broken.spool"
    cp "$g" "$tmp/before.csv"
    "$spool" golden "$tmp/broken.spool" "$g" --update >"$tmp/out" 2>"$tmp/err"
    rc=$?
    [ $rc = 2 ] && cmp -s "$g" "$tmp/before.csv" && grep -q 'is unchanged' "$tmp/err" \
        && ok "broken model: exit 2, golden unchanged" || { bad "broken model: exit $rc"; show; }
}

# examples/golden_project from outside, as a user's project (find_package(Spool)
# with Spool_DIR, the spool under test as SPOOL_EXECUTABLE): its two golden
# tests pass; with the model changed (discharge coefficient 0.6 -> 0.66, 10 %
# more outflow) they fail naming the signals; spool-update-goldens accepts the
# change, and they pass again.
case_cmake_example() {
    cp -r "$src/examples/golden_project" "$tmp/proj"
    cmake -S "$tmp/proj" -B "$tmp/proj/build" -DSpool_DIR="$src/cmake" -DSPOOL_EXECUTABLE="$spool" >"$tmp/out" 2>&1 \
        || { bad "cmake configure"; cat "$tmp/out"; return; }
    ctest --test-dir "$tmp/proj/build" >"$tmp/out" 2>&1 && grep -q '100% tests passed, 0 tests failed out of 2' "$tmp/out" \
        && ok "both golden tests pass" || { bad "golden tests"; cat "$tmp/out"; return; }
    sed -i 's/parameter Cd: 1 = 0.6;/parameter Cd: 1 = 0.66;/' "$tmp/proj/tank.spool"
    grep -q 'Cd: 1 = 0.66' "$tmp/proj/tank.spool" || { bad "could not change the model"; return; }
    ctest --test-dir "$tmp/proj/build" --output-on-failure >"$tmp/out" 2>&1
    grep -q '0% tests passed, 2 tests failed out of 2' "$tmp/out" && ok "both fail after the change" || { bad "not both failed"; cat "$tmp/out"; }
    grep -q '^FAIL  outflow ' "$tmp/out" && grep -q '^FAIL  level ' "$tmp/out" && ok "failures name level and outflow" \
        || { bad "signals not named"; cat "$tmp/out"; }
    [ -f "$tmp/proj/build/tank_nominal-report/index.html" ] && xmllint --noout "$tmp/proj/build/tank_nominal-report/index.html" \
        && ok "report written" || bad "no report"
    cmake --build "$tmp/proj/build" --target spool-update-goldens >"$tmp/out" 2>&1 && grep -q 'rewritten' "$tmp/out" \
        && ok "spool-update-goldens" || { bad "update"; cat "$tmp/out"; }
    ctest --test-dir "$tmp/proj/build" >"$tmp/out" 2>&1 && ok "pass after the update" || { bad "after update"; cat "$tmp/out"; }
}

# Command-line mistakes of diff, plot and golden are bad input too: exit 2,
# not the 1 that means a signal failed.
case_usage() {
    make_ref
    for args in "diff $tmp/ref.csv" "diff $tmp/ref.csv $tmp/ref.csv $tmp/ref.csv" "diff $tmp/ref.csv $tmp/ref.csv --rel -1" \
                "diff $tmp/ref.csv $tmp/ref.csv --nrmse x" "diff $tmp/ref.csv $tmp/ref.csv -I dir" "plot $tmp/ref.csv" \
                "golden $tmp/model.spool"; do
        # shellcheck disable=SC2086  # the words of args are the arguments
        "$spool" $args >"$tmp/out" 2>"$tmp/err"
        rc=$?
        [ $rc = 2 ] && grep -q '^spool: error: ' "$tmp/err" && ok "spool $args: exit 2" || { bad "spool $args: exit $rc"; show; }
    done
}

# tests/diff/bad: exit 2, nothing on stdout, stderr as NAME.err.
bad_case() {
    name=$1
    cp -r "$src/tests/diff/bad" "$tmp/bad"
    cd "$tmp/bad" || exit 1
    if [ -f "$name.csv" ]; then
        "$spool" diff "$name.csv" good.csv >"$tmp/out" 2>"$tmp/err"
    elif [ -f "$name.tol" ]; then
        "$spool" diff good.csv good.csv --tol "$name.tol" >"$tmp/out" 2>"$tmp/err"
    else
        # shellcheck disable=SC2046  # the words of NAME.args are the arguments
        "$spool" diff $(cat "$name.args") >"$tmp/out" 2>"$tmp/err"
    fi
    echo $? >"$tmp/status"
    status_is 2
    [ ! -s "$tmp/out" ] && ok "nothing on stdout" || { bad "output on stdout"; show; }
    diff -u "$name.err" "$tmp/err" && ok "stderr is $name.err" || bad "stderr differs from $name.err"
}

if [ "$case" = bad ]; then
    bad_case "$4"
    verdict
else
    run_case "$case"
fi
