#!/bin/sh
# diff.sh: the time of spool diff on two results of the size of an 1877 s FTP-75
# run at a 1 ms grid: 1 877 001 rows, time and 10 signals, printed as the
# runtime prints (%.10g). RUN differs from REF by a small relative error in
# three signals and a gear that steps 0.4 ms late every second, inside the tube
# (time-tol 1 ms), so every instant is compared to the end. Not a test: it
# prints the wall and CPU times of RUNS runs (default 5) and their medians, and
# the load average, which on a shared machine is most of the wall time.
# usage: bench/diff.sh [BUILD_DIR]
set -eu
build=${1:-build}
spool="$build/compiler/spool"
runs=${RUNS:-5}
tmp=$(mktemp -d "${TMPDIR:-/tmp}/spool-bench-diff.XXXXXX")
trap 'rm -rf "$tmp"' EXIT INT TERM
secs() { date +%s.%N; }
# gen FILE SHIFT ERR: signals of a drive cycle's kind: speeds, pressures, a
# gear (steps once a second, SHIFT s late), flows
gen() {
    awk -v shift="$2" -v err="$3" 'BEGIN {
        print "time,v_vehicle,w_engine,p_clutch1,p_clutch2,q_valve,gear,T_oil,torque,x_piston,u_valve"
        for (i = 0; i <= 1877000; i++) {
            t = i / 1000
            v = 15 + 10 * sin(t / 40) + 3 * sin(t / 7)
            g = int((t - shift) % 5) + 1
            printf "%.10g,%.10g,%.10g,%.10g,%.10g,%.10g,%.10g,%.10g,%.10g,%.10g,%.10g\n", t,
                v * (1 + err), 200 + 30 * sin(t / 3), 9e5 * (0.5 + 0.5 * sin(t)), 9e5 * (0.5 - 0.5 * sin(t)) + err * 1e3,
                6e-5 * sin(t * 3), g, 353 + 20 * (1 - exp(-t / 600)), 150 * sin(t / 2) * (1 + err),
                7.7e-4 * (0.5 + 0.5 * sin(t * 2)), 3 * (0.5 + 0.5 * cos(t))
        } }' >"$1"
}
t0=$(secs)
gen "$tmp/ref.csv" 0 0
gen "$tmp/run.csv" 0.0004 1e-5
t1=$(secs)
echo "generated 2 x $(($(wc -l <"$tmp/ref.csv") - 1)) rows, $(du -m "$tmp/ref.csv" | cut -f1) MB each, in $(awk "BEGIN { print $t1 - $t0 }") s"
"$spool" diff "$tmp/ref.csv" "$tmp/run.csv" --time-tol 1ms --rel 1e-4 --abs 1e-9 >"$tmp/out" || true
cat "$tmp/out"
i=0
: >"$tmp/times"
while [ $i -lt "$runs" ]; do
    /usr/bin/time -f "%e %U %S" -a -o "$tmp/times" \
        "$spool" diff "$tmp/ref.csv" "$tmp/run.csv" --time-tol 1ms --rel 1e-4 --abs 1e-9 >/dev/null || true
    i=$((i + 1))
done
median() { sort -n | awk '{ a[NR] = $1 } END { print a[int((NR + 1) / 2)] }'; }
echo "spool diff, 1877001 rows x 10 signals, $runs runs (wall user sys, s):"
cat "$tmp/times"
echo "median wall $(cut -d' ' -f1 "$tmp/times" | median) s, median CPU (user+sys) $(awk '{ print $2 + $3 }' "$tmp/times" | median) s; load average $(cut -d' ' -f1-3 /proc/loadavg) on $(nproc) cores"
