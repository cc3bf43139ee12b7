#!/bin/sh
# hil.sh: the real-time runner (spool rt, runtime/rt.c), case by case. The rig's runner is built
# with spool rt -o, the loopback client hil_client.c against the ClutchRig_rt.h it generates.
# usage: hil.sh SPOOL SRC_DIR CC CASE
set -u
spool=$1
src=$2
cc=$3
case=$4
. "$(dirname "$0")/../lib/case.sh"
rig=$src/models/clutch_rig.spool

# The rig's runner and the client, built once per case.
build() {
    "$spool" rt "$rig" --step 1ms --no-verify -o "$tmp/rig" >"$tmp/build.log" 2>&1 ||
        { cat "$tmp/build.log"; bad "spool rt -o failed"; return 1; }
    [ -x "$tmp/rig/ClutchRig_rt" ] && [ -f "$tmp/rig/ClutchRig_rt.h" ] ||
        { bad "spool rt -o wrote no ClutchRig_rt or ClutchRig_rt.h"; return 1; }
    "$cc" -std=c99 -Wall -Wextra -Werror -I "$tmp/rig" "$src/tests/hil/hil_client.c" -o "$tmp/client" -lm ||
        { bad "the client does not build against the generated ClutchRig_rt.h"; return 1; }
    return 0
}

# The closing statistics: every quantile line min <= median <= p99 <= p99.9 <= max, all > 0 for the
# task's TET (a task of a few syscalls cannot take 0 ns), the counts present.
stats_sane() {
    out=$1
    for what in tet_ns model_ns wake_late_ns; do
        line=$(grep "^  $what " "$out") || { bad "no $what line in the statistics"; return; }
        echo "$line" | awk -v w="$what" '{
            for (i = 2; i <= 6; i++) { split($i, kv, "="); v[i] = kv[2] + 0 }
            if (!(v[2] <= v[3] && v[3] <= v[4] && v[4] <= v[5] && v[5] <= v[6])) { print w ": not ordered: " $0; exit 1 }
            if (w == "tet_ns" && v[2] <= 0) { print w ": min not positive"; exit 1 }
        }' && ok "$what ordered: $(echo "$line" | cut -c1-90)" || bad "$what statistics not sane"
    done
    grep -q "^  overruns=[0-9]" "$out" && ok "overruns counted: $(grep -o 'overruns=[0-9]*' "$out")" ||
        bad "no overrun count"
}

# The rig for 3 s against the loopback client: every packet, the held and stale inputs, then the
# outputs it received against spool run --solver rt on the inputs the runner applied (in.csv).
# Tolerance: relative 1e-9 per value. The packets carry the doubles exactly, and both sides run the
# same generated code on the same inputs in the same order (event, outputs, step), so the only
# difference is spool run's CSV, printed with 10 significant digits: at most 5e-10 relative.
case_loopback() {
    build || return
    "$tmp/client" "$tmp/rig/ClutchRig_rt" "$tmp" 3 || { cat "$tmp/runner.err"; bad "the client's checks (above)"; return; }
    ok "3001 packets in order, seq monotone, p_ref = the sent reference to the bit, the gap held, the late packet held over"
    cat "$tmp/runner.out"
    stats_sane "$tmp/runner.out"
    grep -q "^spool rt: ClutchRig, 3001 periods of 0.001 s" "$tmp/runner.out" && ok "3001 periods" || bad "not 3001 periods"
    # the client sent one stale and one malformed packet and skipped 50 periods
    line=$(grep "^  inputs applied=" "$tmp/runner.out")
    echo "$line" | grep -q "stale=1 malformed=1" && ok "one stale, one malformed packet counted" ||
        bad "stale/malformed not counted once each: $line"
    held=$(echo "$line" | sed 's/.*held=\([0-9]*\).*/\1/')
    [ "$held" -ge 50 ] && ok "$held periods held the last input (50 skipped on purpose)" || bad "held=$held < 50"
    "$spool" run "$rig" --solver rt --step 1ms --no-verify --stop 3 --sample 1ms --input "$tmp/in.csv" \
        --no-progress -o "$tmp/run.csv" || { bad "spool run --solver rt failed"; return; }
    res=$(awk -F, 'NR == FNR { if (FNR > 1) { n1++; for (i = 1; i <= NF; i++) r[n1, i] = $i }; next }
        { n2++; for (i = 1; i <= NF; i++) { a = $i; b = r[n2, i]; d = a - b; if (d < 0) d = -d
              m = b < 0 ? -b : b; e = m > 0 ? d / m : d; if (e > worst) { worst = e; wr = n2; wc = i } } }
        END { printf "%d %d %.3g %d %d\n", n1, n2, worst, wr, wc }' "$tmp/run.csv" "$tmp/rt.csv")
    set -- $res
    [ "$1" = 3001 ] && [ "$2" = 3001 ] || { bad "rows: spool run $1, runner $2"; return; }
    awk -v e="$3" 'BEGIN { exit !(e <= 1e-9) }' &&
        ok "outputs of the runner = spool run --solver rt: worst relative difference $3 (row $4, column $5) <= 1e-9" ||
        bad "outputs differ from spool run --solver rt: relative $3 at row $4, column $5"
}

# NaN references for 10 periods: each period that applies one reports its failure (time, state) and
# carries a nonzero status; the run ends with exit status 1.
case_nan_status() {
    build || return
    "$tmp/client" "$tmp/rig/ClutchRig_rt" "$tmp" 0.5 nan || { cat "$tmp/runner.err"; bad "the client's checks (above)"; return; }
    ok "nonzero status in the packets of the NaN periods, exit status 1"
    grep -q "^spool rt: error: period [0-9]*, t = [0-9.e-]* s: a state, discrete variable or output not finite (status 1)" \
        "$tmp/runner.err" && grep -q "^  state: pipe.p = " "$tmp/runner.err" && grep -q "^  inputs: ref = nan" "$tmp/runner.err" &&
        ok "the failure reported with period, time, state and inputs" || { cat "$tmp/runner.err"; bad "no failure report"; }
    grep -q "^  failed_steps=[1-9]" "$tmp/runner.out" && ok "failed steps counted: $(grep -o 'failed_steps=[0-9]*' "$tmp/runner.out")" ||
        bad "failed steps not counted"
}

# Without --stop the runner runs until a signal: SIGINT or SIGTERM after 1 s end it cleanly, with the
# statistics printed and exit status 128 + the signal. No peer and no input: the model's defaults.
case_signals() {
    build || return
    for sig in INT:2 TERM:15; do
        num=${sig#*:}
        sig=${sig%:*}
        "$tmp/rig/ClutchRig_rt" --no-realtime >"$tmp/sig.out" 2>"$tmp/sig.err" &
        pid=$!
        sleep 1
        kill -$sig $pid
        wait $pid
        rc=$?
        want=$((128 + num))
        [ $rc = $want ] && ok "SIG$sig: exit status $rc" || bad "SIG$sig: exit status $rc, not $want"
        grep -q "^spool rt: ClutchRig, [1-9][0-9]* periods .*(--no-realtime), stopped by SIG$sig" "$tmp/sig.out" &&
            ok "SIG$sig: $(head -1 "$tmp/sig.out")" || { cat "$tmp/sig.out" "$tmp/sig.err"; bad "SIG$sig: no closing line"; }
        stats_sane "$tmp/sig.out"
    done
}

# spool rt FILE: build in a temporary directory and run; --stop 0.1 is 101 periods; a --stop that is
# no whole number of steps is refused by the runner.
case_command() {
    "$spool" rt "$rig" --step 1ms --no-verify --stop 0.1 >"$tmp/cmd.out" 2>"$tmp/cmd.err" ||
        { cat "$tmp/cmd.err"; bad "spool rt failed"; return; }
    grep -q "^spool rt: ClutchRig, 101 periods of 0.001 s (t = 0 .. 0.1 s)" "$tmp/cmd.out" && ok "101 periods" ||
        { cat "$tmp/cmd.out"; bad "not 101 periods"; }
    grep -q "^spool rt: listening on udp port [1-9]" "$tmp/cmd.err" && ok "the port printed" || bad "no port printed"
    stats_sane "$tmp/cmd.out"
    "$spool" rt "$rig" --step 1ms --no-verify --stop 0.0105 >"$tmp/cmd.out" 2>"$tmp/cmd.err"
    [ $? = 1 ] && grep -q "not a whole number of steps" "$tmp/cmd.err" && ok "--stop 0.0105 refused" ||
        { cat "$tmp/cmd.err"; bad "--stop 0.0105 not refused"; }
    "$spool" rt "$rig" --step 1ms --no-verify --frobnicate >"$tmp/cmd.out" 2>"$tmp/cmd.err"
    [ $? = 1 ] && grep -q "unknown option '--frobnicate'" "$tmp/cmd.err" && ok "an unknown option refused" ||
        bad "an unknown option not refused"
}

# A step outside the region where it is valid (status 2; tests/hil/lag_fold.spool's steps from
# period 612 on): by default a warning and a count, the run succeeds; --on-invalid fail makes each a
# failed step (the same count, exit 1), and with --stop-on-fail the run ends at the first one.
case_invalid() {
    lag=$src/tests/hil/lag_fold.spool
    "$spool" rt "$lag" --step 1ms --no-verify --no-realtime --stop 0.7 >"$tmp/w.out" 2>"$tmp/w.err"
    rc=$?
    nw=$(sed -n 's/^  invalid_steps=\([0-9]*\) .*/\1/p' "$tmp/w.out")
    [ $rc = 0 ] && [ "${nw:-0}" -gt 0 ] && grep -q '^  failed_steps=0$' "$tmp/w.out" &&
        grep -q '^spool rt: warning: period 612, t = 0.612 s: the step that led here left the region' "$tmp/w.err" &&
        ok "default: exit 0, warned at period 612, invalid_steps=$nw" || { cat "$tmp/w.out" "$tmp/w.err"; bad "default run"; }
    "$spool" rt "$lag" --step 1ms --no-verify --no-realtime --stop 0.7 --on-invalid fail >"$tmp/f.out" 2>"$tmp/f.err"
    rc=$?
    [ $rc = 1 ] && grep -q "^  failed_steps=$nw\$" "$tmp/f.out" && grep -q '^  invalid_steps=0 ' "$tmp/f.out" &&
        grep -q '^spool rt: error: period 612, t = 0.612 s: the step that led here left the region .*(status 2)$' "$tmp/f.err" &&
        ok "--on-invalid fail: exit 1, failed_steps=$nw" || { cat "$tmp/f.out" "$tmp/f.err"; bad "--on-invalid fail"; }
    "$spool" rt "$lag" --step 1ms --no-verify --no-realtime --stop 0.7 --on-invalid fail --stop-on-fail \
        >"$tmp/s.out" 2>"$tmp/s.err"
    rc=$?
    [ $rc = 1 ] && grep -q '^spool rt: LagFold, 612 periods of 0.001 s (t = 0 .. 0.611 s)' "$tmp/s.out" &&
        grep -q '^  failed_steps=1$' "$tmp/s.out" && ok "--on-invalid fail --stop-on-fail: ends at period 612" ||
        { cat "$tmp/s.out" "$tmp/s.err"; bad "--on-invalid fail --stop-on-fail"; }
    "$spool" rt "$lag" --step 1ms --no-verify --no-realtime --stop 0.7 --on-invalid maybe >"$tmp/m.out" 2>"$tmp/m.err"
    [ $? = 1 ] && grep -q "on-invalid: 'maybe' is not fail or warn" "$tmp/m.err" && ok "--on-invalid maybe refused" ||
        { cat "$tmp/m.err"; bad "--on-invalid maybe not refused"; }
}

run_case "$case"
