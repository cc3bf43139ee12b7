#!/bin/sh
# fuzz.sh: build the libFuzzer target with clang in BIN/build and run it for SECONDS over a
# seed corpus of every .spool in models/, examples/ and tests/errors/; fails on a crash, a
# leak, a sanitizer report or a hang (an input over 10 s). A crash leaves its input in
# BIN/crash-*: make it a case in tests/errors or a unit test.
# usage: fuzz.sh CLANG SRC BIN SECONDS
set -u
clang=$1 src=$2 bin=$3 seconds=$4
mkdir -p "$bin/corpus" || exit 1
cmake -S "$src" -B "$bin/build" -DCMAKE_C_COMPILER="$clang" -DSPOOL_FUZZ=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    >"$bin/configure.log" 2>&1 || { cat "$bin/configure.log"; echo "FAIL: configuring the fuzz build"; exit 1; }
cmake --build "$bin/build" --target spool_fuzz -j 2 >"$bin/build.log" 2>&1 \
    || { tail -n 40 "$bin/build.log"; echo "FAIL: building spool_fuzz"; exit 1; }
for f in "$src"/models/*.spool "$src"/models/lib/*.spool "$src"/examples/*.spool "$src"/tests/errors/*.spool; do
    [ -f "$f" ] && cp "$f" "$bin/corpus/$(echo "$f" | sed 's|.*/\([^/]*/[^/]*\)$|\1|; s|/|_|g')"
done
cd "$bin" || exit 1
# -close_fd_mask=2: the diagnostics of millions of bad inputs are not the finding
"$bin/build/tests/fuzz/spool_fuzz" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
    -close_fd_mask=2 -print_final_stats=1 "$bin/corpus" >"$bin/fuzz.log" 2>&1
rc=$?
tail -n 15 "$bin/fuzz.log"
[ $rc -eq 0 ] || { echo "FAIL: spool_fuzz exited $rc (input in $bin/crash-* or leak-* or timeout-*)"; exit 1; }
echo "PASS: $seconds s of libFuzzer over the front end, no crash"
