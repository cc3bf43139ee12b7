# ftp75.awk: the figures of a drive cycle run of the 4-speed automatic (models/at4_ftp75.spool)
# from its result CSV (columns time, v_vehicle, v_ref, w_engine, gear), each sample time once:
#   awk -f tests/lib/ftp75.awk RESULT.csv   (tests/at4/at4.sh, bench/at4_ftp75.sh)
# prints "RMS MAX_RPM SHIFTS UP DOWN T1 T2 T3 T4 T": the RMS speed error in m/s (time-weighted),
# the highest engine speed in rpm, the shifts (up, down), the time in each gear and the time run, s.
BEGIN { FS = "," }
NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next }
{ t = $c["time"]; if (t == pt) next; dt = t - pt
  e = $c["v_vehicle"] - $c["v_ref"]; se += e*e*dt; T += dt
  w = $c["w_engine"] + 0; if (w > wmax) wmax = w
  g = $c["gear"] + 0; tg[pg] += dt
  if (NR > 2 && g != pg) { ns++; if (g > pg) nu++; else nd++ }
  pg = g; pt = t }
END { printf "%.4f %.1f %d %d %d %.1f %.1f %.1f %.1f %.1f\n", sqrt(se/T), wmax*60/(2*3.14159265358979), ns, nu, nd,
      tg[1], tg[2], tg[3], tg[4], T }
