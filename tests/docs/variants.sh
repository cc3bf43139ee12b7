#!/bin/sh
# variants.sh: docs/variants.md, "a new variant is a model file". Every
# ```spool block whose first line is "// from: FILE" must be a run of
# consecutive lines of FILE (the rest of the block, byte for byte), so the page
# cannot drift from the model it explains; each model FILE named there must pass
# spool check (a model; a library file through the model that imports it),
# and models/at6.spool must compile to C that builds with the
# flags of DESIGN.md §4 (-std=c99 -Wall -Wextra -Werror -pedantic).
# usage: variants.sh SPOOL REPO_ROOT     prints "N passed, N failed"
set -u
spool=$1
repo=$2
case $spool in
/*) ;;
*) spool=$(pwd)/$spool ;;
esac
. "$(dirname "$0")/../lib/case.sh"
cd "$repo" || exit 1
doc=docs/variants.md

# tmp/xK.name holds FILE, tmp/xK.text the block without its first line
awk -v dir="$tmp" '
    /^```spool$/ { inb = 1; first = 1; next }
    /^```$/ && inb { inb = 0; if (name != "") close(text); name = ""; next }
    inb && first { first = 0
        if ($0 ~ /^\/\/ from: [A-Za-z0-9_\/.]+\.spool$/) {
            n++; name = substr($0, 10); text = dir "/x" n ".text"
            print name > (dir "/x" n ".name"); close(dir "/x" n ".name"); printf "" > text }
        next }
    inb && name != "" { print > text }' "$doc"

count=0
for f in "$tmp"/x*.name; do
    [ -f "$f" ] || continue
    count=$((count + 1))
    k=${f%.name}
    file=$(cat "$f")
    [ -f "$file" ] || { bad "$doc: excerpt $count names $file, which does not exist"; continue; }
    # a run of consecutive lines: some line of FILE starts the excerpt and the
    # following lines all match
    if awk 'NR == FNR { x[++n] = $0; next } { y[++m] = $0 }
            END { for (s = 1; s + n - 1 <= m; s++) { for (i = 1; i <= n && y[s + i - 1] == x[i]; i++) ; if (i > n) exit 0 }
                  exit 1 }' "$k.text" "$file"; then
        ok "excerpt $count ($(wc -l <"$k.text") lines) is a run of lines of $file"
    else
        bad "excerpt $count is not a run of lines of $file (the page or the file changed)"
    fi
    echo "$file" >>"$tmp/files"
done
[ "$count" -ge 4 ] && ok "$count excerpts on the page" || bad "only $count excerpts found on $doc"

# library files hold no model: they are checked through the models that import them
for file in $(sort -u "$tmp/files" 2>/dev/null | grep -v '/lib/'); do
    "$spool" check "$file" >"$tmp/check.log" 2>&1 && ok "spool check $file" || { bad "spool check $file"; cat "$tmp/check.log"; }
done
mkdir -p "$tmp/c"
if "$spool" compile models/at6.spool -o "$tmp/c" 2>"$tmp/compile.log" &&
   cc -std=c99 -Wall -Wextra -Werror -pedantic -c "$tmp/c/AT6.c" -o "$tmp/c/AT6.o" 2>>"$tmp/compile.log"; then
    ok "models/at6.spool compiles, and its C builds with -std=c99 -Werror -pedantic"
else
    bad "models/at6.spool does not compile"; cat "$tmp/compile.log"
fi
verdict
