#!/bin/sh
# safety.sh: spool run as a hostile user tries it (issue 12): non-finite values, outputs that
# would overwrite inputs, signals, row bounds, parameter bounds, FIFOs. Each case failed before
# the fix it tests. usage: safety.sh SPOOL [CASE...]
# shellcheck disable=SC2317  # the case_ functions are called by name
set -u

spool=$1
shift
tmp=$(mktemp -d "${TMPDIR:-/tmp}/spool-safety-XXXXXX") || exit 1
trap 'rm -rf "$tmp"' EXIT
failed=0

run() {
    "$spool" "$@" >"$tmp/out" 2>"$tmp/err"
    echo $? >"$tmp/status"
}
fail() {
    echo "FAIL ($case): $*"
    echo "--- stdout:"; head -n 20 "$tmp/out"
    echo "--- stderr:"; head -n 20 "$tmp/err"
    failed=1
}
status_is() { [ "$(cat "$tmp/status")" = "$1" ] || fail "exit status $(cat "$tmp/status"), expected $1"; }
err_has() { grep -q -e "$1" "$tmp/err" || fail "standard error lacks '$1'"; }
absent() { [ ! -e "$1" ] || fail "'$1' exists"; }
no_temp() { ls "$tmp" | grep -q 'tmp......$' && fail "a temporary output file was left: $(ls "$tmp")"; true; }
# The partial-output policy: a failed run leaves OUT as it was and keeps the N rows before the
# failure in OUT.partial.csv (header + N lines), and says so; partial_kept N OUT (without .csv)
partial_kept() {
    err_has "the $1 rows* up to t = .* s before the failure [ai][rs]e* kept in '.*$2.partial.csv'; '.*$2.csv' is left as it was"
    [ -f "$tmp/$2.partial.csv" ] || { fail "no $2.partial.csv"; return; }
    [ "$(wc -l <"$tmp/$2.partial.csv")" -eq $(($1 + 1)) ] || fail "$2.partial.csv has $(wc -l <"$tmp/$2.partial.csv") lines, not $(($1 + 1))"
    rm -f "$tmp/$2.partial.csv"
}

# An output sqrt(x), 1/x with x = 1 - t: inf at t = 1, NaN after.
nan_out_model() {
    cat >"$tmp/nanout.spool" <<'MODEL'
model NanOut {
    state x = 1;
    der(x) = -1;
    output y = sqrt(x);
    output r = 1/x;
}
MODEL
}
# der(z) = sqrt(x) with x crossing 0 at t = 1.
nan_der_model() {
    cat >"$tmp/nander.spool" <<'MODEL'
model NanDer {
    state x = 1;
    state z = 0;
    der(x) = -1;
    der(z) = sqrt(x);
    output zo = z;
}
MODEL
}

case_nonfinite_output() {
    nan_out_model
    for solver in cvode euler rk4 rt; do
        run run "$tmp/nanout.spool" --solver $solver --stop 2 --sample 0.5 --no-progress -o "$tmp/o.csv"
        status_is 1
        err_has "output '[ry]' of model 'NanOut' is -*[nai][anf][nf] at t = 1 s"
        absent "$tmp/o.csv"; no_temp
        partial_kept 2 o
    done
    # the opt-out writes them
    run run "$tmp/nanout.spool" --stop 2 --sample 0.5 --no-progress --allow-nonfinite -o "$tmp/o.csv"
    status_is 0
    grep -q '^2,-*nan,-1$' "$tmp/o.csv" || fail "--allow-nonfinite did not write the NaN row"
}

case_nonfinite_derivative() {
    nan_der_model
    for solver in euler rk4; do
        run run "$tmp/nander.spool" --solver $solver --stop 2 --sample 0.5 --no-progress -o "$tmp/o.csv"
        status_is 1
        err_has "derivative of state 'z' of model 'NanDer' is -*nan at t = 1.0"
        absent "$tmp/o.csv"; no_temp
        partial_kept 3 o                          # t = 0, 0.5, 1: the NaN is in the step after 1
    done
    run run "$tmp/nander.spool" --stop 2 --sample 0.5 --no-progress -o "$tmp/o.csv"
    status_is 1
    err_has "model 'NanDer' is -*nan at t = 1 s"
    absent "$tmp/o.csv"; no_temp
    partial_kept 2 o
    # with one output time CVODE's first step is another, and its retries at steps of 1e-17
    # after the NaN at t = 1 went on to accept steps past it: exit 0, z frozen (cv_rhs: a
    # non-finite derivative within rounding of the last finite one is final)
    run run "$tmp/nander.spool" --times 2 --no-progress -o "$tmp/o.csv"
    status_is 1
    err_has "derivative of state 'z' of model 'NanDer' is -*nan at t = 1 s"
    absent "$tmp/o.csv"; no_temp
}

# der(z) = 1/x with x crossing 0 at t = 1 s.
inv_model() {
    cat >"$tmp/inv.spool" <<'MODEL'
model Inv {
    state x = 1;
    state z = 0;
    der(x) = -1;
    der(z) = 1/x;
    output zo = z;
}
MODEL
}
# CVODE's corrector fails; the message names the state and time. The rows
# kept are those of t = 0 and 0.5 s: z has its pole at the output time 1 s,
# and CVODE fails just before it (with its first step from the first output
# time it had reached 1 s and written a finite z there, 3 rows).
case_cvode_failure_named() {
    inv_model
    run run "$tmp/inv.spool" --stop 2 --sample 0.5 --no-progress -o "$tmp/o.csv"
    status_is 1
    err_has "CVODE CV_CONV_FAILURE at t = 1 s, step .*: state 'z' of model 'Inv'"
    absent "$tmp/o.csv"; no_temp
    partial_kept 2 o
}

# The same model under --solver rt: the step lands x on -8.8e-16 (x crossing 0 at t = 1 s) and
# one step moves z by -5.7e11, all values finite. It exited 0 with z = -5.7e11; the explosion
# rule (fixed.c: a step changing a state by more than 1e6 times its largest magnitude so far)
# stops it at the step after t = 1 s. The previous result stays, the rows up to 1 s are kept.
case_rt_pole() {
    inv_model
    echo previous >"$tmp/o.csv"
    run run "$tmp/inv.spool" --solver rt --step 1ms --stop 2 --sample 0.5 --no-progress -o "$tmp/o.csv"
    status_is 1
    err_has "state 'z' of model 'Inv' jumped from 7.98.* to -5.67.*e+11 in the step of 0.001 s ending at t = 1.001 s, more than 1e+06 times its largest magnitude so far"
    [ "$(cat "$tmp/o.csv")" = previous ] || fail "the previous result was overwritten"
    partial_kept 3 o; no_temp
    grep -q e+11 "$tmp/out" && fail "the exploded value reached standard output"
    # the opt-out lets it run on, as before
    run run "$tmp/inv.spool" --solver rt --step 1ms --stop 2 --sample 0.5 --no-progress --allow-nonfinite -o "$tmp/o.csv"
    status_is 0
    grep -q '^2,-5.67.*e+11$' "$tmp/o.csv" || fail "--allow-nonfinite did not write the exploded rows"
}

# Where a failed run would keep its rows must not be an input: -o r.csv --input r.partial.csv.
case_partial_is_input() {
    decay_model
    cp "$tmp/in.csv" "$tmp/r.partial.csv"; cp "$tmp/in.csv" "$tmp/in.orig"
    run run "$tmp/decay.spool" --input "$tmp/r.partial.csv" -o "$tmp/r.csv" --no-progress
    status_is 1; err_has "a failed run would keep its rows in .*r.partial.csv, which is the input file; nothing is written"
    cmp -s "$tmp/r.partial.csv" "$tmp/in.orig" || fail "the input changed"
    absent "$tmp/r.csv"
}

decay_model() {
    cat >"$tmp/decay.spool" <<'MODEL'
model Decay {
    input u = 0;
    parameter k: 1/s = 2;
    state x: 1 = 1;
    der(x) = -k * x + u;
    output y = x;
}
MODEL
    printf 'time,u\n0,0\n1,0\n' >"$tmp/in.csv"
}

# An output that is one of the run's inputs or the other output: exit 1, nothing written.
case_output_is_input() {
    decay_model
    cp "$tmp/in.csv" "$tmp/in.orig"; cp "$tmp/decay.spool" "$tmp/decay.orig"
    run run "$tmp/decay.spool" --input "$tmp/in.csv" -o "$tmp/in.csv" --no-progress
    status_is 1; err_has 'the output is the input file'
    cmp -s "$tmp/in.csv" "$tmp/in.orig" || fail "-o the --input file changed it"
    run run "$tmp/decay.spool" -o "$tmp/decay.spool" --no-progress
    status_is 1; err_has 'which the model was read from'
    cmp -s "$tmp/decay.spool" "$tmp/decay.orig" || fail "-o the model changed it"
    # through another name of the input (a symbolic link)
    ln -s in.csv "$tmp/alias.csv"
    run run "$tmp/decay.spool" --input "$tmp/in.csv" -o "$tmp/alias.csv" --no-progress
    status_is 1; err_has 'the output is the input file'
    cmp -s "$tmp/in.csv" "$tmp/in.orig" || fail "-o a link to the --input file changed it"
    run run "$tmp/decay.spool" -o "$tmp/a.csv" --jacobians "$tmp/a.csv" --no-progress
    status_is 1; err_has 'the --jacobians file is the output file'
    absent "$tmp/a.csv"; no_temp
}

# An imported file and a table CSV are inputs too.
case_output_is_import() {
    mkdir -p "$tmp/lib"
    cat >"$tmp/lib/gain.spool" <<'MODEL'
component Gain {
    parameter g = 2;
}
MODEL
    printf '0,0\n1,1\n' >"$tmp/lib/tab.csv"
    cat >"$tmp/top.spool" <<'MODEL'
import "lib/gain.spool";
model Top {
    Gain a;
    output y = a.g * table("lib/tab.csv", time);
}
MODEL
    cp "$tmp/lib/gain.spool" "$tmp/gain.orig"; cp "$tmp/lib/tab.csv" "$tmp/tab.orig"
    run run "$tmp/top.spool" --no-progress --stop 0.5 --sample 0.25
    status_is 0
    run run "$tmp/top.spool" -o "$tmp/lib/gain.spool" --no-progress
    status_is 1; err_has 'which the model was read from'
    cmp -s "$tmp/lib/gain.spool" "$tmp/gain.orig" || fail "-o the import changed it"
    run run "$tmp/top.spool" --jacobians "$tmp/lib/tab.csv" --no-progress
    status_is 1; err_has 'which the model was read from'
    cmp -s "$tmp/lib/tab.csv" "$tmp/tab.orig" || fail "--jacobians the table changed it"
}

# A symbolic link is written through to its target (the link stays a link); the mode of a file
# replaced is kept; a FIFO and /dev/stdout are written in place; a directory is refused.
case_output_special() {
    decay_model
    echo old >"$tmp/target.csv"; chmod 640 "$tmp/target.csv"
    ln -s target.csv "$tmp/link.csv"
    run run "$tmp/decay.spool" -o "$tmp/link.csv" --no-progress --stop 0.1 --sample 0.05
    status_is 0
    [ -L "$tmp/link.csv" ] || fail "the symbolic link was replaced"
    [ "$(head -n 1 "$tmp/target.csv")" = "time,y" ] || fail "the link's target was not written"
    [ "$(stat -c %a "$tmp/target.csv")" = 640 ] || fail "the mode of the replaced file changed"
    mkfifo "$tmp/fifo"
    cat "$tmp/fifo" >"$tmp/fifo.out" &
    reader=$!
    run run "$tmp/decay.spool" -o "$tmp/fifo" --no-progress --stop 0.1 --sample 0.05
    wait $reader
    status_is 0
    [ -p "$tmp/fifo" ] || fail "the FIFO was replaced"
    [ "$(wc -l <"$tmp/fifo.out")" -eq 4 ] || fail "the FIFO's reader did not get the 4 lines"
    "$spool" run "$tmp/decay.spool" -o /dev/stdout --no-progress --stop 0.1 --sample 0.05 >"$tmp/out" 2>"$tmp/err"
    echo $? >"$tmp/status"
    status_is 0
    [ "$(wc -l <"$tmp/out")" -eq 4 ] || fail "-o /dev/stdout did not write the 4 lines"
    mkdir "$tmp/dir.csv"
    run run "$tmp/decay.spool" -o "$tmp/dir.csv" --no-progress
    status_is 1; err_has 'is a directory'
    no_temp
}

# The kill test, as issue 12 gives it: a long run writing over an existing result, the signal
# 2 s after the start (4000 s at 1e-4 s, 4e7 rows: 6.9 s on the idle 2-core machine since the row
# writer formats its own numbers; 1000 s, the issue's, took 1.9 s and ended before the signal); the previous result intact, no temporary file or directory left, the
# simulator gone, exit 128 + the signal. SIGINT goes to the process group (as Ctrl-C does) or to
# spool alone, SIGTERM to spool alone. After 2 s a loaded machine may still be compiling, so the
# _writing cases send the signal 2 s after the simulator's temporary output appears (60 s at
# most): those always stop a run that is writing. kill_test SIG group|spool STATUS [writing]
kill_test() {
    sig=$1 target=$2 want=$3 when=${4:-start}
    decay_model
    mkdir -p "$tmp/tmpdir"
    echo previous >"$tmp/res.csv"
    TMPDIR="$tmp/tmpdir" setsid "$spool" run "$tmp/decay.spool" -o "$tmp/res.csv" --no-progress \
        --stop 4000 --sample 1e-4 --max-rows 5e7 >"$tmp/out" 2>"$tmp/err" &
    pid=$!
    if [ "$when" = writing ]; then
        i=0
        while ! ls "$tmp" | grep -q 'res.csv.tmp' && [ $i -lt 600 ]; do sleep 0.1; i=$((i + 1)); done
        ls "$tmp" | grep -q 'res.csv.tmp' || fail "no temporary output after 60 s"
    fi
    sleep 2
    if [ "$target" = group ]; then kill -"$sig" -"$pid"; else kill -"$sig" "$pid"; fi
    wait "$pid"
    echo $? >"$tmp/status"
    status_is "$want"
    sleep 1                                       # a stray simulator would rename by now
    [ "$(cat "$tmp/res.csv")" = previous ] || fail "the previous result was overwritten"
    no_temp
    absent "$tmp/res.partial.csv"                 # a stopped run is no failure to keep rows of
    [ -z "$(ls -A "$tmp/tmpdir")" ] || fail "the build directory was left: $(ls "$tmp/tmpdir")"
    pgrep -f "$tmp/tmpdir" >/dev/null && fail "the simulator still runs"
    err_has 'previous output (if any) is kept'
}
case_kill_sigint() {
    kill_test INT group 130
}
case_kill_sigint_spool() {
    kill_test INT spool 130
}
case_kill_sigterm() {
    kill_test TERM spool 143
}
case_kill_sigint_writing() {
    kill_test INT group 130 writing
}
case_kill_sigterm_writing() {
    kill_test TERM spool 143 writing
}

# Event rows count against the row bound: an every-block at 1 ms over a huge span stops within
# seconds (the rate after 131072 rows projects the total), --max-rows bounds and raises it, and
# a grid too fine is refused before anything is written.
case_row_bound() {
    cat >"$tmp/tick.spool" <<'MODEL'
model Tick {
    discrete n = 0;
    state x = 0;
    der(x) = 1;
    every 1 ms {
        n = n + 1;
    }
    output y = n;
}
MODEL
    run run "$tmp/tick.spool" --stop 1e6 --no-progress -o "$tmp/t.csv"
    status_is 1; err_has 'event rows included); at that rate it would write about 2e+09 rows'
    absent "$tmp/t.csv"; absent "$tmp/t.partial.csv"; no_temp
    run run "$tmp/tick.spool" --stop 1 --sample 0.5 --no-progress --max-rows 100 -o "$tmp/t.csv"
    status_is 1; err_has 'has written 100 rows by t = 0.05 s, the bound (--max-rows 100)'
    absent "$tmp/t.csv"
    # the header, the row at t0 and two rows per event (before and after it) at 1 ms ... 1 s: 2002 lines
    run run "$tmp/tick.spool" --stop 1 --sample 0.5 --no-progress --max-rows 5000 -o "$tmp/t.csv"
    status_is 0
    [ "$(wc -l <"$tmp/t.csv")" -eq 2002 ] || fail "expected 2002 lines, got $(wc -l <"$tmp/t.csv")"
    rm -f "$tmp/t.csv"
    run run "$tmp/tick.spool" --stop 1e300 --sample 1ms --no-progress -o "$tmp/t.csv"
    status_is 1; err_has 'would write 1e+303 rows, more than the bound'
    absent "$tmp/t.csv"
}

# Importing a FIFO, or checking one, refuses it at once instead of waiting for a writer
# (timeout 10 s: a hang fails the case, a refusal takes milliseconds).
case_import_fifo() {
    mkfifo "$tmp/lib.spool"
    printf 'import "lib.spool";\nmodel M {\n    input u = 0;\n    output y = u;\n}\n' >"$tmp/imp.spool"
    timeout 10 "$spool" check "$tmp/imp.spool" >"$tmp/out" 2>"$tmp/err"
    echo $? >"$tmp/status"
    status_is 1
    err_has "imp.spool:1:1: error: cannot read '.*lib.spool': not a regular file"
    timeout 10 "$spool" check "$tmp/lib.spool" >"$tmp/out" 2>"$tmp/err"
    echo $? >"$tmp/status"
    status_is 1; err_has "cannot read '.*lib.spool': not a regular file"
}

# A table() CSV that is a FIFO is refused at the call like a FIFO import, not waited on
# (it hung before: fopen blocks until a writer opens the FIFO; timeout 10 s fails a hang).
case_table_fifo() {
    mkfifo "$tmp/tab.csv"
    printf 'model T {\n    output y = table("tab.csv", time);\n}\n' >"$tmp/tab.spool"
    timeout 10 "$spool" check "$tmp/tab.spool" >"$tmp/out" 2>"$tmp/err"
    echo $? >"$tmp/status"
    status_is 1
    err_has "tab.spool:2:22: error: cannot read table file '.*tab.csv': not a regular file"
    [ -p "$tmp/tab.csv" ] || fail "the FIFO was replaced"
}

# A NUL byte inside a CSV cell ("16\0 00") is refused with file:line, not read as 16.
case_csv_nul() {
    decay_model
    printf 'time,u\n0,16\000 00\n1,0\n' >"$tmp/nul.csv"
    run run "$tmp/decay.spool" --input "$tmp/nul.csv" --no-progress
    status_is 1; err_has 'nul.csv:2: a NUL byte at column 5'
}

# Parameter bounds: the library's Volume declares V @positive, Orifice Cd @positive @max(1);
# --set outside them is refused before anything runs, inside them runs.
case_parameter_bounds() {
    rig="$(dirname "$0")/../../models/clutch_rig.spool"
    run run "$rig" --set pipe.V=-1e-3 --stop 1ms --no-progress -o "$tmp/r.csv"
    status_is 1
    err_has "parameter 'pipe.V' = -0.001 m3 is outside its bounds: it must be > 0 (set by --set); nothing is run"
    absent "$tmp/r.csv"; no_temp
    run run "$rig" --set pipe.V=0 --stop 1ms --no-progress -o "$tmp/r.csv"
    status_is 1; err_has "it must be > 0"
    run run "$rig" --set pipe.V=2e-3 --stop 1ms --sample 1ms --no-progress -o "$tmp/r.csv"
    status_is 0
}

# A model without equations: schedule.c copied from fs->eqs == NULL with length 0, which UBSan
# reports (this case fails in the sanitizer build, make sanitize, without the guard).
case_no_equations() {
    printf 'model M {\n    input u = 0;\n}\n' >"$tmp/empty.spool"
    run check "$tmp/empty.spool"
    status_is 0
    run compile "$tmp/empty.spool" -o "$tmp/empty"
    status_is 0
}

# CVODE's step limit (100000 steps per output interval) on a fast oscillator: the message names
# the state with the largest error estimate, the time and the step; no file is left.
case_cvode_too_much_work() {
    cat >"$tmp/osc.spool" <<'MODEL'
model Osc {
    state x = 1;
    state v = 0;
    der(x) = v;
    der(v) = -1e8 * x;
    output y = x;
}
MODEL
    run run "$tmp/osc.spool" --stop 100 --sample 100 --rtol 1e-10 --no-progress -o "$tmp/o.csv"
    status_is 1
    err_has "CVODE CV_TOO_MUCH_WORK at t = .* s, step .* s: state '[xv]' of model 'Osc' has the largest error estimate"
    absent "$tmp/o.csv"; no_temp
    partial_kept 1 o
}

if [ $# -eq 0 ]; then
    # shellcheck disable=SC2046  # one word per case name
    set -- $(sed -n 's/^case_\([a-z0-9_]*\)() {$/\1/p' "$0")
fi
for case in "$@"; do
    command -v "case_$case" >/dev/null 2>&1 || { echo "safety.sh: no case '$case'"; exit 2; }
    "case_$case"
done
exit $failed
