#!/bin/sh
# at4_ftp75.sh: the whole FTP-75 (1877 s) on models/at4_ftp75.spool (not a
# test: it prints). The suite's tests/at4 case ftp75 runs the first 60 s
# under CVODE only: each clutch's 1 ms PID still restarts CVODE at every
# sample (its new valve command is a jump of the valve spool's acceleration,
# docs/numerics.md §6), so CVODE takes about 1 s of CPU per simulated second
# while driving (0.4 s at rest; measured over the first 190 s, on a loaded
# machine), about half an hour for the whole cycle; before the chattering
# roots of the clutches' friction laws kept CVODE's history it was 2.6 s. Prints the wall time, the RMS speed
# error, the highest engine speed, the shifts and the time in each gear, and
# the shift quality of every type (tests/at4/at4.sh's shiftq).
# usage: bench/at4_ftp75.sh [BUILD_DIR]   SOLVER=cvode for CVODE (rtol 1e-6) instead of the 1 ms step;
#        OUT=FILE keeps the result CSV (for bench/at4_ftp75_compare.sh)
set -eu
build=${1:-build}
spool="$build/compiler/spool"
tmp=$(mktemp -d "${TMPDIR:-/tmp}/spool-ftp.XXXXXX")
trap 'rm -rf "$tmp"' EXIT INT TERM
solver=${SOLVER:-rt}
if [ "$solver" = rt ]; then args="--solver rt --step 1ms"; else args="--rtol 1e-6"; fi
t0=$(date +%s.%N)
"$spool" run models/at4_ftp75.spool $args --stop 1877 --sample 0.01 --no-progress --output "$tmp/f.csv"
t1=$(date +%s.%N)
[ -n "${OUT:-}" ] && cp "$tmp/f.csv" "$OUT"
echo "at4_ftp75 ($solver): 1877 s in $(awk "BEGIN { print $t1 - $t0 }") s wall (compile, analysis and run)"
awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next }
    { t = $c["time"]; if (t == pt) next; dt = t - pt
      e = $c["v_vehicle"] - $c["v_ref"]; se += e*e*dt; T += dt
      w = $c["w_engine"] + 0; if (w > wmax) wmax = w
      g = $c["gear"] + 0; tg[pg] += dt
      if (NR > 2 && g != pg) { ns++; if (g > pg) nu++; else nd++ }
      pg = g; pt = t }
    END { printf "to %.1f s: RMS speed error %.4f m/s, max engine speed %.1f rpm, %d shifts (%d up, %d down), time in gear 1/2/3/4: %.1f / %.1f / %.1f / %.1f s\n",
          T, sqrt(se/T), wmax*60/(2*3.14159265358979), ns, nu, nd, tg[1], tg[2], tg[3], tg[4] }' "$tmp/f.csv"
sed -n '/^shiftq() {/,/^}/p' tests/at4/at4.sh >"$tmp/sq.sh"
echo 'shiftq "$1"' >>"$tmp/sq.sh"
sh "$tmp/sq.sh" "$tmp/f.csv" | grep -v '^shift .*: whole'
