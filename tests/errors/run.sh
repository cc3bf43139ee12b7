#!/bin/sh
# run.sh: the diagnostics corpus. Each NAME.spool here breaks one rule; NAME.err
# is the exact standard error of `spool check NAME.spool` run in this directory.
#
# usage: run.sh SPOOL SRC_DIR [--update] [NAME...]
#   Checks every NAME.spool of SRC_DIR (or only the NAMEs given): exit status 1,
#   nothing on standard output, standard error equal to NAME.err (shown as a
#   diff -u when not), and no file created. The cases run in a copy of SRC_DIR,
#   so nothing is written beside the sources.
#   --update rewrites NAME.err from the compiler's output instead; read the
#   diff (git diff tests/errors) before committing it.
set -u

if [ $# -lt 2 ]; then
    echo "usage: run.sh SPOOL SRC_DIR [--update] [NAME...]" >&2
    exit 2
fi
spool=$1
src=$2
shift 2
update=0
if [ "${1:-}" = --update ]; then
    update=1
    shift
fi
case $spool in
/*) ;;
*) spool=$(pwd)/$spool ;;
esac
case $src in
/*) ;;
*) src=$(pwd)/$src ;;
esac

tmp=$(mktemp -d "${TMPDIR:-/tmp}/spool-errors-XXXXXX") || exit 1
trap 'rm -rf "$tmp"' EXIT
trap 'exit 1' HUP INT TERM
# the corpus without the .err files, which no case reads
copy_corpus() {
    mkdir "$tmp/work" "$tmp/tmp" &&
        (cd "$src" && set -- && for f in *; do
            case $f in *.err) ;; *) set -- "$@" "$f" ;; esac
        done && cp -R "$@" "$tmp/work/")
}
copy_corpus || exit 1
listing() { (cd "$tmp/work" && find . -print | LC_ALL=C sort); }
listing >"$tmp/before"

if [ $# -eq 0 ]; then
    # shellcheck disable=SC2046 # case names hold no blanks
    set -- $(cd "$src" && for f in *.spool; do echo "${f%.spool}"; done | LC_ALL=C sort)
fi

passed=0
failed=0
for name; do
    problems=
    if [ ! -f "$src/$name.spool" ]; then
        echo "FAIL $name: there is no $name.spool in $src"
        failed=$((failed + 1))
        continue
    fi
    # the case runs from the copy of the corpus, with a private TMPDIR
    (cd "$tmp/work" && TMPDIR="$tmp/tmp" exec "$spool" check "$name.spool") >"$tmp/out" 2>"$tmp/err"
    status=$?

    [ "$status" -eq 1 ] || problems="$problems exit status $status (expected 1);"
    [ ! -s "$tmp/out" ] || problems="$problems output on standard output;"
    listing >"$tmp/after"
    : >"$tmp/files"
    if ! cmp -s "$tmp/before" "$tmp/after" || [ -n "$(ls -A "$tmp/tmp")" ]; then
        problems="$problems files were created or removed;"
        # shellcheck disable=SC2012 # names for a reader, not parsed
        { diff "$tmp/before" "$tmp/after"; ls -A "$tmp/tmp" | sed 's/^/> (in TMPDIR) /'; } >"$tmp/files"
        # start the next case from a clean copy
        rm -rf "$tmp/work" "$tmp/tmp" && copy_corpus
    fi

    if [ "$update" -eq 1 ]; then
        if [ -n "$problems" ]; then
            echo "FAIL $name:$problems $name.err not written"
            failed=$((failed + 1))
        else
            cmp -s "$tmp/err" "$src/$name.err" 2>/dev/null || echo "updated $name.err"
            cp "$tmp/err" "$src/$name.err"
            passed=$((passed + 1))
        fi
        continue
    fi

    if [ ! -f "$src/$name.err" ]; then
        problems="$problems no $name.err (generate it with --update, then read it);"
    elif ! cmp -s "$src/$name.err" "$tmp/err"; then
        problems="$problems standard error differs from $name.err;"
    fi
    if [ -n "$problems" ]; then
        echo "FAIL $name:$problems"
        if [ -f "$src/$name.err" ]; then
            diff -u "$src/$name.err" "$tmp/err"
        else
            cat "$tmp/err"
        fi
        if [ -s "$tmp/files" ]; then
            echo "--- files (> created, < removed):"
            grep '^[<>]' "$tmp/files"
        fi
        if [ -s "$tmp/out" ]; then
            echo "--- standard output:"
            cat "$tmp/out"
        fi
        failed=$((failed + 1))
    else
        passed=$((passed + 1))
    fi
done

echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
