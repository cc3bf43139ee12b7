#!/bin/sh
# run.sh: golden stage dumps. For every model file examples/*.spool and
# models/*.spool, the output of `spool check FILE --dump-ast`, `--dump-flat`,
# `--dump-alias`, `--dump-index` and `--dump-blt`, run from the repository
# root, must equal the golden files tests/golden/DIR_NAME.ast, .flat, .alias,
# .index and .blt (examples/robertson.spool -> examples_robertson.flat). See
# README.md.
#
# usage: run.sh SPOOL REPO_ROOT [--update]
#   Prints a diff -u for each dump that differs, then "N passed, N failed".
#   --update rewrites the goldens (and removes those of deleted models);
#   read the diff (git diff tests/golden) before committing.
set -u

if [ $# -lt 2 ]; then
    echo "usage: run.sh SPOOL REPO_ROOT [--update]" >&2
    exit 2
fi
spool=$1
repo=$2
update=0
[ "${3:-}" = --update ] && update=1
case $spool in
/*) ;;
*) spool=$(pwd)/$spool ;;
esac
cd "$repo" || exit 1
golden=tests/golden

tmp=$(mktemp -d "${TMPDIR:-/tmp}/spool-golden-XXXXXX") || exit 1
trap 'rm -rf "$tmp"' EXIT
trap 'exit 1' HUP INT TERM

passed=0
failed=0
: >"$tmp/names"
for model in examples/*.spool models/*.spool; do
    [ -f "$model" ] || continue
    base=$(echo "${model%.spool}" | tr / _)
    echo "$base" >>"$tmp/names"
    for dump in ast flat alias index blt; do
        want=$golden/$base.$dump
        "$spool" check "$model" --dump-$dump >"$tmp/out" 2>"$tmp/err" </dev/null
        status=$?
        if [ "$status" -ne 0 ] || [ -s "$tmp/err" ]; then
            echo "FAIL $model --dump-$dump: exit status $status, expected 0 with nothing on standard error"
            cat "$tmp/err"
            failed=$((failed + 1))
            continue
        fi
        if [ "$update" -eq 1 ]; then
            cmp -s "$tmp/out" "$want" 2>/dev/null || echo "updated $want"
            cp "$tmp/out" "$want"
            passed=$((passed + 1))
        elif [ ! -f "$want" ]; then
            echo "FAIL $model --dump-$dump: no $want (write it with --update, then read it)"
            failed=$((failed + 1))
        elif ! cmp -s "$want" "$tmp/out"; then
            echo "FAIL $model --dump-$dump: differs from $want"
            diff -u "$want" "$tmp/out"
            failed=$((failed + 1))
        else
            passed=$((passed + 1))
        fi
    done
done

# goldens whose model file is gone
for f in "$golden"/*.ast "$golden"/*.flat "$golden"/*.alias "$golden"/*.index "$golden"/*.blt; do
    [ -f "$f" ] || continue
    b=${f##*/}
    b=${b%.*}
    grep -qxF "$b" "$tmp/names" && continue
    if [ "$update" -eq 1 ]; then
        rm -f "$f"
        echo "removed $f: no model file for it"
    else
        echo "FAIL $f: no model file for it (examples/ or models/); --update removes it"
        failed=$((failed + 1))
    fi
done

echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
