#!/bin/sh
# nrmse.sh REF.csv RUN.csv COLUMN...: how far RUN is from REF, column by
# column, on the instants both files have (at an instant with two rows, an
# event's, the row after the event counts). One line per column:
#   NAME NRMSE% RMSE/mean% INSTANTS
# with NRMSE = RMSE / (max - min of REF), the metric of the DCT paper's
# validation table. Exit 1 if a file or a column is missing.
set -u
[ $# -ge 3 ] || { echo "usage: nrmse.sh REF.csv RUN.csv COLUMN..." >&2; exit 2; }
ref=$1 run=$2
shift 2
for f in "$ref" "$run"; do
    [ -r "$f" ] || { echo "nrmse.sh: cannot read '$f'" >&2; exit 1; }
done
awk -F, -v want="$*" '
    BEGIN { n = split(want, name, " ") }
    FNR == 1 {
        for (i = 1; i <= NF; i++) col[FILENAME, $i] = i
        for (k = 1; k <= n; k++)
            if (!((FILENAME, name[k]) in col)) { printf "nrmse.sh: %s has no column %s\n", FILENAME, name[k] > "/dev/stderr"; bad = 1; exit 1 }
        next
    }
    FILENAME == ARGV[1] { t = sprintf("%.9g", $1); for (k = 1; k <= n; k++) ref[t, k] = $(col[FILENAME, name[k]]); seen[t] = 1; next }
    { t = sprintf("%.9g", $1); for (k = 1; k <= n; k++) val[t, k] = $(col[FILENAME, name[k]]) }
    END {
        if (bad) exit 1
        for (k = 1; k <= n; k++) {
            lo = 1e300; hi = -1e300; s = 0; m = 0; c = 0
            for (t in seen) if ((t, k) in val) {
                r = ref[t, k]; d = val[t, k] - r; s += d * d; m += r; c++
                if (r < lo) lo = r; if (r > hi) hi = r
            }
            if (c == 0) { printf "nrmse.sh: no instant in common\n" > "/dev/stderr"; exit 1 }
            rmse = sqrt(s / c); mean = m / c; if (mean < 0) mean = -mean
            printf "%s %.4f %.4f %d\n", name[k], (hi > lo ? 100 * rmse / (hi - lo) : 0), (mean > 0 ? 100 * rmse / mean : 0), c
        }
    }' "$ref" "$run"
