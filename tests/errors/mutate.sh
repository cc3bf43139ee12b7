#!/bin/sh
# mutate.sh: the compiler survives garbage. Damaged copies of the example models
# (bytes and tokens deleted, duplicated, swapped, inserted; fixed seed) are
# checked one by one under `timeout 10`: each must end with exit status 0 or 1,
# never a signal, an internal error, a sanitizer report or a timeout.
#
# usage: mutate.sh SPOOL MUTATE REPO_ROOT [COUNT [SEED]]
#   MUTATE is the mutate program (mutate.c); COUNT defaults to 200, SEED to 1.
#   Failing mutants are kept in a directory named at the end.
set -u

if [ $# -lt 3 ]; then
    echo "usage: mutate.sh SPOOL MUTATE REPO_ROOT [COUNT [SEED]]" >&2
    exit 2
fi
spool=$1
mutate=$2
repo=$3
count=${4:-200}
seed=${5:-1}

tmp=$(mktemp -d "${TMPDIR:-/tmp}/spool-mutate-XXXXXX") || exit 1
trap 'rm -rf "$tmp"' EXIT
trap 'exit 1' HUP INT TERM
mkdir "$tmp/in" "$tmp/run" || exit 1

set --
for f in "$repo"/examples/*.spool "$repo"/models/*.spool; do
    [ -f "$f" ] && set -- "$@" "$f"
done
if [ $# -eq 0 ]; then
    echo "mutate.sh: no models under $repo/examples or $repo/models" >&2
    exit 1
fi
"$mutate" "$seed" "$count" "$tmp/in" "$@" >"$tmp/list" || exit 1

passed=0
failed=0
kept=
while IFS='	' read -r mutant from; do
    # -I: the examples' imports ("../models/lib/...") resolve from the copies too
    (cd "$tmp/run" && exec timeout 10 "$spool" check "$mutant" -I "$repo/examples" \
        --dump-ast --dump-flat --dump-blt) </dev/null >/dev/null 2>"$tmp/err"
    status=$?
    why=
    case $status in
    0 | 1)
        # sanitizer builds report through standard error and exit 1
        if grep -q 'internal error' "$tmp/err"; then
            why="internal error"
        elif grep -q -e 'Sanitizer' -e 'runtime error:' "$tmp/err"; then
            why="sanitizer report"
        fi
        ;;
    124) why="timed out after 10 s" ;;
    *) why="exit status $status" ;;
    esac
    if [ -n "$why" ]; then
        if [ -z "$kept" ]; then
            kept=$(mktemp -d "${TMPDIR:-/tmp}/spool-mutants-XXXXXX") || kept=$tmp
        fi
        cp "$mutant" "$kept/"
        echo "FAIL $(basename "$mutant") (from $from): $why"
        head -n 5 "$tmp/err"
        failed=$((failed + 1))
    else
        passed=$((passed + 1))
    fi
done <"$tmp/list"

[ -z "$kept" ] || echo "failing mutants kept in $kept (regenerate all: $mutate $seed $count DIR FILES...)"
echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
