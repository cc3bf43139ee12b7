#!/bin/sh
# at4_ftp75_compare.sh: the 1 ms step's FTP-75 against CVODE's (not a test:
# it prints). Takes the two result CSVs of bench/at4_ftp75.sh (OUT=FILE) and
# prints, over the whole of them, the NRMSE of the 1 ms run on v_vehicle,
# w_engine, w_turbine (issue 8's goal: at most 1 %) and on each clutch
# pressure (at most 2 %), and whether the two gear sequences are the same
# (else where they part).
# NRMSE: the RMS difference on the times both CSVs hold (the last row of
# each time: the values after an event), over the range of the CVODE signal.
# usage: bench/at4_ftp75_compare.sh CVODE.csv RT.csv
#   e.g. SOLVER=cvode OUT=/tmp/cv.csv sh bench/at4_ftp75.sh build
#        OUT=/tmp/rt.csv sh bench/at4_ftp75.sh build
#        sh bench/at4_ftp75_compare.sh /tmp/cv.csv /tmp/rt.csv
set -eu
cv=$1
rt=$2
for k in v_vehicle:1 w_engine:1 w_turbine:1 p_C1R:2 p_C123:2 p_C34:2 p_C24:2; do
    col=${k%:*}
    lim=${k#*:}
    awk -F, -v k="$col" -v lim="$lim" 'FNR == 1 { f++; for (i = 1; i <= NF; i++) if ($i == k) c[f] = i; next }
        f == 1 { x = $c[1] + 0; r[$1] = x; if (n == 0 || x < mn) mn = x; if (n == 0 || x > mx) mx = x; n++; next }
        ($1 in r) { v[$1] = $c[2] + 0 }
        END { for (t in v) { d = v[t] - r[t]; se += d*d; m++; if (d < 0) d = -d; if (d > big) { big = d; tb = t } }
              if (m == 0 || mx <= mn) { printf "%s: no common rows or a constant signal\n", k; exit }
              e = 100*sqrt(se/m)/(mx - mn)
              printf "%-9s NRMSE %.3g %% of its range %.4g (goal <= %s %%: %s), largest difference %.4g at t = %s s, %d common times\n",
                     k, e, mx - mn, lim, e <= lim ? "met" : "MISSED", big, tb, m }' "$cv" "$rt"
done
# the gear sequences: one character per gear engaged, in order
seq() { awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "gear") c = i; next }
    $c != g { g = $c; printf "%s %s\n", $1, g }' "$1"; }
seq "$cv" >"${TMPDIR:-/tmp}/at4cmp.$$.cv"
seq "$rt" >"${TMPDIR:-/tmp}/at4cmp.$$.rt"
awk 'FNR == 1 { f++ } f == 1 { a[++na] = $2; ta[na] = $1; next } { b[++nb] = $2; tb[nb] = $1 }
    END { for (i = 1; i <= na && i <= nb; i++) if (a[i] != b[i]) break
          if (i > na && i > nb) {
              im = 1
              for (i = 2; i <= na; i++) { d = ta[i] - tb[i]; if (d < 0) d = -d; if (d >= dm) { dm = d; im = i } }
              printf "gear sequences: the same, %d gear changes; the largest time apart %.3f s (change %d, at %s s under CVODE)\n",
                     na - 1, dm, im - 1, ta[im] }
          else if (i > na || i > nb)
              printf "gear sequences: the same over the %d entries of the shorter (CVODE %d, 1 ms %d: one run ends earlier)\n",
                     i - 1, na, nb
          else printf "gear sequences: differ at entry %d of %d (CVODE) / %d (1 ms): CVODE gear %s at %s s, 1 ms gear %s at %s s\n",
                      i, na, nb, a[i], ta[i], b[i], tb[i] }' "${TMPDIR:-/tmp}/at4cmp.$$.cv" "${TMPDIR:-/tmp}/at4cmp.$$.rt"
rm -f "${TMPDIR:-/tmp}/at4cmp.$$.cv" "${TMPDIR:-/tmp}/at4cmp.$$.rt"
