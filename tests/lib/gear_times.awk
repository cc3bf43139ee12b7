# gear_times.awk: how far apart two runs of the 4-speed automatic change gear: the largest
# difference, in s, between the times at which each run engages its k-th gear (their column
# "gear"; the first is the gear of the first row); "nan" when the two sequences of gears differ,
# in order or in number, or the reference never changes gear:
#   awk -f tests/lib/gear_times.awk REFERENCE.csv RUN.csv   (tests/at4/at4.sh)
BEGIN { FS = "," }
FNR == 1 { f++; for (i = 1; i <= NF; i++) if ($i == "gear") c = i; g = ""; next }
$c != g { g = $c; n[f]++; t[f, n[f]] = $1; v[f, n[f]] = g }
END { if (n[1] < 2 || n[1] != n[2]) { print "nan"; exit }
      for (k = 1; k <= n[1]; k++) {
          if (v[1, k] != v[2, k]) { print "nan"; exit }
          d = t[1, k] - t[2, k]; if (d < 0) d = -d; if (d > big) big = d }
      printf "%.3f\n", big }
