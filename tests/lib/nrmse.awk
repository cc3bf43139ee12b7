# nrmse.awk: how far one column of a run is from a reference, as the NRMSE in % (the RMS
# difference over the reference's range), on the sample times both CSVs hold (of the rows at one
# time, an event's before and after, the first in each file):
#   awk -v k=COLUMN -v min=ROWS -f tests/lib/nrmse.awk REFERENCE.csv RUN.csv
# Prints "nan" when fewer than ROWS times are common or the reference is constant.
# (tests/at4/at4.sh, tests/at6/at6.sh: the 1 ms step against CVODE)
BEGIN { FS = "," }
FNR == 1 { f++; for (i = 1; i <= NF; i++) if ($i == k) c[f] = i; next }
f == 1 { if (!($1 in r)) { x = $c[1] + 0; r[$1] = x; if (n == 0 || x < mn) mn = x; if (n == 0 || x > mx) mx = x; n++ }; next }
($1 in r) && !($1 in seen) { seen[$1] = 1; d = $c[2] - r[$1]; se += d*d; m++ }
END { if (m < min + 0 || mx <= mn) print "nan"; else printf "%.3g", 100*sqrt(se/m)/(mx - mn) }
