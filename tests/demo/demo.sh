#!/bin/sh
# demo.sh: scripts/demo_ftp75.sh, what `make demo DEMO=ftp75` runs, over the
# FTP-75's first 8 s, at rest before the launch (each second of the 4-speed
# under CVODE costs about 2 s of CPU; tests/at4's ftp75 case drives 60 s and
# 140 s of the cycle with its shifts):
# it exits 0, prints each figure for both runs with numbers in the ranges a
# working run gives, and writes the two CSVs and the SVG.
# usage: demo.sh SPOOL SRC_DIR
set -u
spool=$1
src=$2
. "$(dirname "$0")/../lib/case.sh"
cd "$src" || exit 1
if sh scripts/demo_ftp75.sh "$spool" "$tmp/out" 8 >"$tmp/log" 2>&1; then ok "demo_ftp75.sh exits 0"; else bad "demo_ftp75.sh failed"; fi
cat "$tmp/log"
for f in ftp75.csv ftp75-rt.csv ftp75.svg; do
    [ -s "$tmp/out/$f" ] && ok "$f written" || bad "$f missing"
done
for run in "CVODE" "1 ms step"; do
    # the FTP-75 starts with 20 s at rest: an RMS error under 1 m/s (issue 8's
    # limit), the engine idling between 600 and 2800 rpm, no shift yet
    awk -v r="$run" 'index($0, r ": 8.0 s, RMS speed error ") == 1 {
            split($0, a, "RMS speed error "); split(a[2], b, " "); rms = b[1]
            split($0, c, "max engine speed "); split(c[2], d, " "); rpm = d[1]
            split($0, e, "("); split(e[2], f, " "); up = f[1]
            found = 1; exit !(rms + 0 < 1 && rpm + 0 > 600 && rpm + 0 < 2800 && up + 0 == 0) }
        END { if (!found) exit 1 }' "$tmp/log" \
        && ok "$run: figures printed and in range" || bad "$run: figure line missing or out of range"
done
for s in v_vehicle w_engine w_turbine; do
    # 1 %: issue 8's NRMSE limit for the 1 ms step
    awk -v s="$s" '$1 == "NRMSE" && $2 == s ":" { found = 1; exit !($3 + 0 <= 1) } END { if (!found) exit 1 }' "$tmp/log" \
        && ok "NRMSE of $s printed and at most 1 %" || bad "NRMSE of $s missing or above 1 %"
done
verdict
