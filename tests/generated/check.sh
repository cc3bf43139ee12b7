#!/bin/sh
# check.sh: the compiler's own output is a golden file. Regenerates the C of
# every model in models/ and examples/ and fails on any difference from
# generated/; then compiles each with the strictest flags of DESIGN.md §4.
# The same for each model's `compile --step 1ms` output (NAME_step, the
# real-time step, and the header and glue that go with it) against
# generated/step/, so a change of the step shows in a diff. No model is
# excluded: each --step compile (reference run included, verification skipped)
# takes 1 to 20 s here.
# usage: check.sh SPOOL SRC_DIR [--update]
set -u
spool=$1
src=$2
update=${3:-}
tmp=$(mktemp -d "${TMPDIR:-/tmp}/spool-gen.XXXXXX") || exit 1
trap 'rm -rf "$tmp"' EXIT INT TERM
cd "$src" || exit 1
pass=0
fail=0
for model in models/*.spool examples/*.spool; do
    [ -f "$model" ] || continue
    out="$tmp/$(basename "$model" .spool)"
    mkdir -p "$out"
    if ! "$spool" compile "$model" -o "$out" 2>"$out.err"; then
        echo "FAIL $model: spool compile failed"; cat "$out.err"; fail=$((fail + 1)); continue
    fi
    for f in "$out"/*; do
        name=$(basename "$f")
        if [ "$update" = "--update" ]; then
            cp "$f" "generated/$name"
        elif ! diff -u "generated/$name" "$f"; then
            echo "FAIL $model: generated/$name differs (run tests/generated/check.sh SPOOL . --update, then read the diff)"
            fail=$((fail + 1)); continue 2
        fi
    done
    # DESIGN.md §4: C99, -Wall -Wextra -Werror -pedantic, math.h only
    cname=$(ls "$out"/*.c | grep -v _spool.c)
    if ! cc -std=c99 -Wall -Wextra -Werror -pedantic -Wshadow -c "$cname" -o "$out/model.o"; then
        echo "FAIL $model: generated C does not compile with -Werror"; fail=$((fail + 1)); continue
    fi
    if grep -n '#include' "$cname" | grep -v -e '<math.h>' -e "\"$(basename "$cname" .c).h\""; then
        echo "FAIL $model: generated model includes more than math.h"; fail=$((fail + 1)); continue
    fi
    # no globals: no bytes in writable sections (.data*, .bss*, common); the
    # signal-name tables live in .rodata/.data.rel.ro, read-only once relocated
    if size -A "$out/model.o" | awk '($1 ~ /^\.(data|bss|tbss|tdata)/ && $1 !~ /^\.data\.rel\.ro/ && $2 > 0) { print; bad = 1 }
                                     END { exit !bad }' ||
       nm "$out/model.o" | awk '$(NF-1) == "C" { print; bad = 1 } END { exit !bad }'; then
        echo "FAIL $model: generated model has writable (global or static) data"; fail=$((fail + 1)); continue
    fi
    # no allocation, no I/O: everything it calls from outside is <math.h>
    extern=$(nm -u "$out/model.o" | awk '{ print $NF }' | grep -v -x -E \
        '(sqrt|exp|log|sin|cos|tan|tanh|atan|atan2|fabs|fmin|fmax|floor|pow)f?' || true)
    if [ -n "$extern" ]; then
        echo "FAIL $model: generated model calls outside <math.h>: $extern"; fail=$((fail + 1)); continue
    fi
    # fixed cost (DESIGN.md §4, issue 3): every loop runs to a literal bound, nothing exits early
    if ! sh "$src/tests/generated/fixed_loops.sh" "$cname"; then
        echo "FAIL $model: a loop whose trip count depends on data"; fail=$((fail + 1)); continue
    fi
    # the analytic Jacobian agrees with differences of the right-hand side
    mname=$(basename "$cname" .c)
    if ! cc -std=c99 -O1 -I"$out" -I"$src/runtime" -DMODEL_SYM="${mname}_model" "$cname" "$out/${mname}_spool.c" \
            "$src/tests/generated/jaccheck.c" -lm -o "$out/jaccheck" || ! "$out/jaccheck"; then
        echo "FAIL $model: Jacobian check"; fail=$((fail + 1)); continue
    fi
    # the real-time step of the same model (compile --step runs the stiffness
    # analysis): -Werror and fixed trip counts hold for NAME_step too
    mkdir -p "$out/rt"
    # --no-verify: the verification only prints, costs two thirds of the time
    # (at4: 49 s against 16 s) and has its own tests (stiff.*_verify, cli); the
    # reference run stays. It changes nothing in the output (every temporary
    # is named by what it computes; tests/rtplan verify_same), so
    # generated/step/ is `compile --step 1ms`'s output either way
    if ! "$spool" compile "$model" -o "$out/rt" --step 1ms --no-verify 2>"$out.rt.err"; then
        echo "FAIL $model: spool compile --step 1ms failed"; cat "$out.rt.err"; fail=$((fail + 1)); continue
    fi
    for f in "$out"/rt/*; do
        name=$(basename "$f")
        case $name in *.err|*.o) continue ;; esac
        if [ "$update" = "--update" ]; then
            mkdir -p generated/step
            cp "$f" "generated/step/$name"
        elif ! diff -u "generated/step/$name" "$f"; then
            echo "FAIL $model: generated/step/$name differs (run tests/generated/check.sh SPOOL . --update, then read the diff)"
            fail=$((fail + 1)); continue 2
        fi
    done
    if ! grep -q "_step(double t" "$out/rt/$(basename "$cname")" ||
       ! cc -std=c99 -Wall -Wextra -Werror -pedantic -Wshadow -c "$out/rt/$(basename "$cname")" -o "$out/rt/model.o" ||
       ! sh "$src/tests/generated/fixed_loops.sh" "$out/rt/$(basename "$cname")"; then
        echo "FAIL $model: the step function is missing, does not compile with -Werror, or loops on data"
        fail=$((fail + 1)); continue
    fi
    echo "ok   $model"
    pass=$((pass + 1))
done
echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
