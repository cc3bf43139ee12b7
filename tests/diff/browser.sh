#!/bin/sh
# browser.sh: the HTML report of spool diff in a headless browser (issue 11): Debian's chromium
# renders the page as a user opens it (index.html, HTML parser) and as XHTML (the XML parser,
# which turns any well-formedness error into a <parsererror> element), with the network closed.
# The DOM it dumps must hold the verdict, one plot per signal (--report-all) and one zoom for the
# failing signal, each plot with its five paths (tube, reference and run; the deviation's band
# and curve), every path drawn (d="M..."), no <parsererror>, no script, no element that loads
# anything (src=, href= other than an anchor); each standalone SVG must parse as XML too.
# usage: browser.sh SPOOL CHROMIUM
set -u
spool=$1
chromium=$2
. "$(dirname "$0")/../lib/case.sh"

# dom FILE OUT: the DOM chromium builds from FILE; a private profile, no sandbox (root in CI),
# no GPU, and every host name resolving nowhere and a dead proxy, so nothing can be fetched.
dom() {
    timeout 100 "$chromium" --headless --no-sandbox --disable-gpu --no-first-run --user-data-dir="$tmp/profile" \
        --host-resolver-rules="MAP * ~NOTFOUND" --proxy-server=127.0.0.1:9 \
        --dump-dom "file://$1" >"$2" 2>"$tmp/chromium.err"
    st=$?
    [ $st -eq 0 ] && [ -s "$2" ] || { bad "chromium on $1: exit $st, $(wc -c <"$2") bytes of DOM"; tail -n 5 "$tmp/chromium.err"; }
}

# REF: a ramp r, a step s at 0.5 s (two rows: before and after), a sine w; RUN: w moved by 0.01
# at t = 0.3 s (ten times its tube), so w fails and the report has its zoom plot.
awk 'BEGIN { print "time,r,s,w"
    for (i = 0; i <= 100; i++) { t = i / 100
        if (i == 50) printf "%.10g,%.10g,%.10g,%.10g\n", t, t, 0, sin(6.283185307 * t)
        printf "%.10g,%.10g,%.10g,%.10g\n", t, t, (i >= 50), sin(6.283185307 * t) } }' >"$tmp/ref.csv"
awk -F, 'BEGIN { OFS = "," } NR > 1 && $1 == 0.3 { $4 = $4 + 0.01 } { print }' "$tmp/ref.csv" >"$tmp/run.csv"
"$spool" diff "$tmp/ref.csv" "$tmp/run.csv" --report "$tmp/rep" --report-all >"$tmp/out" 2>&1
[ $? -eq 1 ] && ok "spool diff fails w" || { bad "spool diff's exit status"; cat "$tmp/out"; }
[ -f "$tmp/rep/index.html" ] || { bad "no report"; exit 1; }

dom "$tmp/rep/index.html" "$tmp/html.dom"
cp "$tmp/rep/index.html" "$tmp/rep/index.xhtml"
dom "$tmp/rep/index.xhtml" "$tmp/xhtml.dom"
for d in html xhtml; do
    f="$tmp/$d.dom"
    grep -q parsererror "$f" && bad "$d: the browser's parser reports errors: $(grep -o 'parsererror.\{0,300\}' "$f" | head -n 1)"
    grep -q 'FAIL: 1 of 3 signals' "$f" && ok "$d: the verdict" || bad "$d: no verdict 'FAIL: 1 of 3 signals'"
    # plots: the outer <svg xmlns=...> of each; paths inside each one
    awk 'BEGIN { RS = "<svg xmlns=\"http://www.w3.org/2000/svg\"" }
         NR > 1 { n = gsub(/<path /, "&"); m = gsub(/ d="M[0-9]/, "&"); print n, m }' "$f" >"$tmp/$d.paths"
    np=$(wc -l <"$tmp/$d.paths")
    [ "$np" -eq 4 ] && ok "$d: 4 plots (r, s, w and w's zoom)" || bad "$d: $np plots, expected 4"
    nbad=$(awk '$1 != 5 || $2 != 5' "$tmp/$d.paths" | wc -l)
    [ "$nbad" -eq 0 ] && ok "$d: every plot has its 5 paths, each drawn" \
        || bad "$d: plots without their 5 drawn paths (paths, drawn): $(tr '\n' ' ' <"$tmp/$d.paths")"
    if grep -o -i -e '<script' -e '<iframe' -e '<img' -e '<link' -e '<object' -e '<embed' -e ' src="[^"]*"' \
            -e ' href="[^#"][^"]*"' "$f" | head -n 3 | grep .; then
        bad "$d: the DOM loads or runs something"
    else
        ok "$d: no script, nothing loaded"
    fi
done
for s in r s w; do
    dom "$tmp/rep/$s.svg" "$tmp/$s.dom"
    if grep -q parsererror "$tmp/$s.dom"; then
        bad "$s.svg: the browser's XML parser reports errors"
    else
        ok "$s.svg parses"
    fi
    n=$(grep -o '<path ' "$tmp/$s.dom" | wc -l)
    [ "$n" -eq 5 ] && ok "$s.svg: 5 paths" || bad "$s.svg: $n paths, expected 5"
done
verdict
