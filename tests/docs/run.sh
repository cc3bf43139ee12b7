#!/bin/sh
# run.sh: the examples of docs/language.md that live in examples/ are the files
# there, and their commands print what the page says. A ```spool block whose
# first line is "// file: examples/NAME.spool" must equal examples/NAME.spool
# (the block without that line); every "$ spool run examples/..." or
# "$ spool check examples/..." line in a plain block is run from the
# repository root, and its standard output must equal the lines below it, up
# to the next "$" line or the end of the block, byte for byte (the page shows
# what this build prints, so any change of a result is a change of the page).
#
# usage: run.sh SPOOL REPO_ROOT     prints a diff per mismatch, then "N passed, N failed"
set -u
spool=$1
repo=$2
case $spool in
/*) ;;
*) spool=$(pwd)/$spool ;;
esac
cd "$repo" || exit 1
doc=docs/language.md
tmp=$(mktemp -d "${TMPDIR:-/tmp}/spool-docs-XXXXXX") || exit 1
trap 'rm -rf "$tmp"' EXIT
trap 'exit 1' HUP INT TERM

# Split the page into numbered pieces: tmp/fK.name + tmp/fK.text (examples),
# tmp/cK.cmd + tmp/cK.out (commands and their expected output).
awk -v dir="$tmp" '
    function close_cmd() { if (cmd != "") { close(out); cmd = "" } }
    /^```spool$/ { inspool = 1; first = 1; next }
    /^```/ && !inspool && !inplain { inplain = 1; next }
    /^```$/ && inspool { if (fname != "") close(ftext); inspool = 0; fname = ""; next }
    /^```$/ && inplain { close_cmd(); inplain = 0; next }
    inspool && first {
        first = 0
        if ($0 ~ /^\/\/ file: examples\/[A-Za-z0-9_]+\.spool$/) {
            nf++; fname = substr($0, 10); ftext = dir "/f" nf ".text"
            print fname > (dir "/f" nf ".name"); close(dir "/f" nf ".name")
            printf "" > ftext
        }
        next
    }
    inspool && fname != "" { print > ftext; next }
    inplain && /^\$ spool (run|check) examples\// {
        close_cmd(); nc++; cmd = substr($0, 3); out = dir "/c" nc ".out"
        print cmd > (dir "/c" nc ".cmd"); close(dir "/c" nc ".cmd"); printf "" > out; next
    }
    inplain && /^\$/ { close_cmd(); next }
    inplain && cmd != "" { print > out }
' "$doc"

passed=0
failed=0
for n in "$tmp"/f*.name; do
    [ -f "$n" ] || continue
    k=${n%.name}
    file=$(cat "$n")
    if cmp -s "$k.text" "$file"; then
        passed=$((passed + 1))
    else
        echo "FAIL $doc: the example $file differs from the file"
        diff -u "$file" "$k.text"
        failed=$((failed + 1))
    fi
done
for c in "$tmp"/c*.cmd; do
    [ -f "$c" ] || continue
    k=${c%.cmd}
    cmd=$(cat "$c")
    # a page may cut the output with one '| head -N' or '| tail -N'
    filter=cat
    case $cmd in
    *" | head -"[0-9]* | *" | tail -"[0-9]*) filter=${cmd##* | }; base=${cmd% | *} ;;
    *) base=$cmd ;;
    esac
    # shellcheck disable=SC2086  # the command is split into words as a shell would
    set -- $base
    shift
    # shellcheck disable=SC2086
    "$spool" "$@" 2>"$k.err" </dev/null | $filter >"$k.got"
    if cmp -s "$k.got" "$k.out"; then
        passed=$((passed + 1))
    else
        echo "FAIL $doc: \$ $cmd prints other than the page says"
        diff -u "$k.out" "$k.got"
        cat "$k.err"
        failed=$((failed + 1))
    fi
done
if [ $((passed + failed)) -eq 0 ]; then
    echo "FAIL $doc: no example from examples/ found"
    failed=1
fi
echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
