# gears.awk: the gears of a result CSV (its column "gear") in the order they were commanded, a
# digit each ("1234"), over the rows up to time `until` (every row when it is not given):
#   awk [-v until=SECONDS] -f tests/lib/gears.awk RESULT.csv
BEGIN { FS = "," }
NR == 1 { for (i = 1; i <= NF; i++) if ($i == "gear") c = i; next }
until != "" && $1 > until + 0 { exit }
$c != g { g = $c; s = s g }
END { print s }
