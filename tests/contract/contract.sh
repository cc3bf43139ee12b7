#!/bin/sh
# contract.sh: the generated-code contract of issue 10 (docs/generated-code.md),
# case by case, on the rig and examples/series_orifices.spool (a Newton block:
# a work area) compiled with and without --step, and on every file of generated/.
# usage: contract.sh SPOOL SRC_DIR CASE
set -u
spool=$1
src=$2
case=$3
. "$(dirname "$0")/../lib/case.sh"
cd "$src" || exit 1

# compile MODEL.spool into $tmp/NAME (plain) and $tmp/NAME_step (--step 1ms)
both() {
    "$spool" compile "$1" -o "$tmp/$2" 2>"$tmp/$2.err" || { bad "spool compile $1 failed"; cat "$tmp/$2.err"; return 1; }
    "$spool" compile "$1" -o "$tmp/$2_step" --step 1ms 2>"$tmp/$2_step.err" ||
        { bad "spool compile $1 --step 1ms failed"; cat "$tmp/$2_step.err"; return 1; }
}

# NAME_params, its size and the tunable part of the signal table are the same
# with and without --step (a calibration tool works from struct offsets);
# NAME_discrete keeps its fields' offsets
case_params_layout() {
    for m in models/clutch_rig.spool:ClutchRig examples/series_orifices.spool:SeriesOrifices; do
        file=${m%%:*} name=${m#*:}
        both "$file" "$name" || continue
        for d in "$name" "${name}_step"; do
            sed -n "/^typedef struct ${name}_params {/,/^} ${name}_params;/p" "$tmp/$d/$name.h" >"$tmp/$d.params"
            grep "^#define ${name}_NP " "$tmp/$d/$name.h" >>"$tmp/$d.params"
        done
        [ "$(grep -c '^    double ' "$tmp/$name.params")" -gt 0 ] || { bad "$name: no NAME_params in $name.h"; continue; }
        if diff -u "$tmp/$name.params" "$tmp/${name}_step.params"; then
            ok "$name: ${name}_params identical with and without --step ($(grep -c '^    double ' "$tmp/$name.params") fields)"
        else
            bad "$name: ${name}_params differs with --step"
        fi
        # tunable parameters only: no field of NAME_params is a derived value or a hoisted subexpression
        if grep -E '^    double .*(hoisted| = )' "$tmp/$name.params"; then
            bad "$name: a derived value in ${name}_params"
        else
            ok "$name: ${name}_params holds tunable parameters only"
        fi
        # NAME_discrete: --step keeps every field at its offset and only appends the held
        # relations of the real-time system that the full one lacks (numerics.md §6)
        for d in "$name" "${name}_step"; do
            sed -n "/^typedef struct ${name}_discrete {/,/^} ${name}_discrete;/p" "$tmp/$d/$name.h" |
                grep '^    double ' | grep -v '^    double unused_;' >"$tmp/$d.disc"
        done
        nd=$(wc -l <"$tmp/$name.disc")
        ns=$(wc -l <"$tmp/${name}_step.disc")
        if head -n "$nd" "$tmp/${name}_step.disc" | cmp -s - "$tmp/$name.disc" &&
            ! tail -n +"$((nd + 1))" "$tmp/${name}_step.disc" | grep -v 'held relation'; then
            ok "$name: ${name}_discrete with --step: the $nd fields at their offsets, then $((ns - nd)) held relations"
        else
            bad "$name: ${name}_discrete with --step moves a field or adds one that is no held relation"
        fi
    done
}

# No identifier starts with _ followed by _ or a capital letter (reserved in
# C), in any file of generated/ or of the --step outputs; outside string
# literals too, so the check is over the whole text
case_reserved() {
    both models/clutch_rig.spool ClutchRig || return
    both examples/series_orifices.spool SeriesOrifices || return
    n=0
    for f in generated/* "$tmp"/ClutchRig*/* "$tmp"/SeriesOrifices*/*; do
        n=$((n + 1))
        if grep -n -E '(^|[^A-Za-z0-9_])_[_A-Z]' "$f" >"$tmp/hits"; then
            bad "$f: reserved identifiers: $(head -n 3 "$tmp/hits")"
        fi
    done
    [ "$n" -gt 10 ] && [ "$fail" -eq 0 ] && ok "no reserved identifier in $n generated files"
}

# Every function NAME.c defines is static unless NAME.h declares it; the
# header's units are printed (no "[-]"); the glue casts away no const
case_static_units_const() {
    both models/clutch_rig.spool ClutchRig || return
    both examples/series_orifices.spool SeriesOrifices || return
    for d in "$tmp"/ClutchRig "$tmp"/ClutchRig_step "$tmp"/SeriesOrifices "$tmp"/SeriesOrifices_step generated; do
        for c in "$d"/*.c; do
            case $c in *_spool.c) continue ;; esac
            h=${c%.c}.h
            # a definition at file scope: a line that starts with a type and has a '(' (no ';')
            grep -E '^(const |unsigned )?[a-z][a-z_]* \*?[A-Za-z_][A-Za-z0-9_]*\(' "$c" | grep -v ';' |
                sed -E 's/^[^(]* \*?([A-Za-z_][A-Za-z0-9_]*)\(.*/\1/' | while read -r fn; do
                    grep -q -E "[ *]$fn\(" "$h" || echo "$fn"
                done >"$tmp/extern"
            if [ -s "$tmp/extern" ]; then
                bad "$c: external functions not in $(basename "$h"): $(tr '\n' ' ' <"$tmp/extern")"
            fi
            if grep -n '\[-\]' "$h" >"$tmp/dash"; then
                bad "$h: a unit printed as [-]: $(head -n 2 "$tmp/dash")"
            fi
        done
        for g in "$d"/*_spool.c; do
            if grep -n -E '\(double \*\)d|\(void \*\)\(double \*\)' "$g" >"$tmp/casts"; then
                bad "$g: casts away const: $(head -n 2 "$tmp/casts")"
            fi
        done
    done
    [ "$fail" -eq 0 ] && ok "helpers static, units printed, no const cast away (ClutchRig, SeriesOrifices, generated/)"
    # the hoisted subexpressions are q_<index>, their expression in the comment
    if grep -q -E '^    double q_[0-9]+;  /\* \[[^]]+\] hoisted: ' "$tmp/ClutchRig_step/ClutchRig.h"; then
        ok "hoisted subexpressions named q_<index>, unit and expression in the comment"
    else
        bad "no q_<index> field with its unit and expression in ClutchRig_derived"
    fi
}

# The status (issue 10 item 3): a NaN reference for 10 steps is reported and
# the rig recovers within 100 ms (nan_ref.c, the generated API called directly)
case_nan_status() {
    "$spool" compile models/clutch_rig.spool -o "$tmp/rig" --step 1ms 2>"$tmp/rig.err" ||
        { bad "spool compile --step 1ms failed"; cat "$tmp/rig.err"; return; }
    cc -std=c99 -O2 -Wall -Wextra -Werror -pedantic -I"$tmp/rig" "$tmp/rig/ClutchRig.c" "$src/tests/contract/nan_ref.c" \
        -lm -o "$tmp/nan_ref" || { bad "nan_ref.c does not build against the generated API"; return; }
    if "$tmp/nan_ref" >"$tmp/nan.out"; then
        ok "$(grep '^ClutchRig:' "$tmp/nan.out")"
    else
        bad "$(cat "$tmp/nan.out")"
    fi
    # and the runtime's rt solver names the input and the time when the step
    # reports it (the CSV reader refuses NaN cells: an input default makes it;
    # the state stays finite, so only the status can tell)
    cat >"$tmp/nanin.spool" <<'M'
// An input that turns NaN after 5 ms while the state stays finite.
model NanInput {
    input r = sqrt(5 ms - time);
    state x = 0;
    der(x) = -x/(1 s) + (if r > 0 then 1 else 0)/(1 s);
    output y = x;
}
M
    if "$spool" run "$tmp/nanin.spool" --solver rt --step 1ms --stop 0.02 --output "$tmp/out.csv" --no-progress \
            2>"$tmp/run.err"; then
        bad "spool run --solver rt with a NaN input succeeded"
    elif grep -q "^spool: error: input (read by the step) 'r' of model 'NanInput' is -\{0,1\}nan at t = 0.006 s" "$tmp/run.err"; then
        ok "spool run --solver rt stops on the status: $(grep -m1 'read by the step' "$tmp/run.err")"
    else
        bad "spool run --solver rt: $(cat "$tmp/run.err")"
    fi
    [ ! -e "$tmp/out.csv" ] && ok "no result written" || bad "a result was written after the NaN"
}

# A discrete variable that turns NaN is the event's to report (NAME_step
# takes d const; the step's status sums the states and inputs only): bit 1
# of NAME_event's result, and spool run stops on it with the time, under
# CVODE and --solver rt alike, writing no result; --allow-nonfinite goes on.
case_nan_discrete() {
    cat >"$tmp/nand.spool" <<'M'
// A sampled memory that turns NaN at 6 ms while the state stays finite.
model NanDiscrete {
    discrete z: 1 = 0;
    state x = 0;
    every 1 ms { z = sqrt((5.5 ms - time)/(1 s)); }
    der(x) = -x/(1 s);
    output y = x;
}
M
    "$spool" compile "$tmp/nand.spool" -o "$tmp/nd" --step 1ms --horizon 5ms --no-verify 2>"$tmp/c.err" ||
        { bad "spool compile --step failed: $(cat "$tmp/c.err")"; return; }
    sed -n '/^int NanDiscrete_event(/,/^}/p' "$tmp/nd/NanDiscrete.c" >"$tmp/event.c"
    grep -q 'const double sum = d->z;' "$tmp/event.c" && grep -q 'changed |= (sum - sum != 0) << 1;' "$tmp/event.c" &&
        ok "NanDiscrete_event tests the discrete variables" || bad "no discrete test in NanDiscrete_event"
    sed -n '/^int NanDiscrete_step(/,/^}/p' "$tmp/nd/NanDiscrete.c" >"$tmp/step.c"
    grep -q 'const double sum = ' "$tmp/step.c" && ! grep -q 'd->z' "$tmp/step.c" &&
        ok "the step's status sum leaves the discrete variable out" || bad "the step's status: $(grep -A1 'status:' "$tmp/step.c")"
    # (the reference run of the partition stops before the NaN: --horizon 5ms)
    for solver in cvode rt; do
        rm -f "$tmp/out.csv"
        opt=""; [ $solver = rt ] && opt="--step 1ms --horizon 5ms --no-verify"
        if "$spool" run "$tmp/nand.spool" --solver $solver $opt --stop 0.02 --output "$tmp/out.csv" \
                --no-progress 2>"$tmp/run.err"; then
            bad "--solver $solver with a NaN discrete variable succeeded"
        elif grep -q "^spool: error: model 'NanDiscrete': a discrete variable is NaN or infinite after the event at t = 0.006 s" \
                "$tmp/run.err"; then
            ok "--solver $solver stops: $(head -n 1 "$tmp/run.err")"
        else
            bad "--solver $solver: $(cat "$tmp/run.err")"
        fi
        [ ! -e "$tmp/out.csv" ] && ok "--solver $solver: no result written" || bad "--solver $solver: a result was written"
    done
    "$spool" run "$tmp/nand.spool" --solver rt --step 1ms --horizon 5ms --no-verify --stop 0.02 --allow-nonfinite --output "$tmp/out.csv" \
            --no-progress 2>"$tmp/run.err" && ok "--allow-nonfinite runs on" || bad "--allow-nonfinite: $(cat "$tmp/run.err")"
}

run_case "$case"
