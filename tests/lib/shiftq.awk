# shiftq.awk: the shift quality (issue 8) of the 4-speed automatic (models/at4.spool) from a result
# CSV with the columns time, gear, shift_phase, lk_C1R, lk_C123, lk_C34, lk_C24, w_turbine and
# w_output:   awk -f tests/lib/shiftq.awk RESULT.csv   (tests/at4/at4.sh, bench/at4_ftp75.sh)
# Per shift, from the command (gear changes) to the new gear's two clutches locked, the other two
# released ("whole"), and the torque + inertia phases: from the earlier of the torque phase's start
# (shift_phase 2) and the speed ratio's departure by 2 % from the old gear's (a down-shift's
# inertia phase begins in the fill), to the same end.
# Prints "shift A-B at T s: ..." per shift, "type A-B n N max_whole W max_ti X mean_whole .
# mean_ti . thesis W_th X_th" per type, then "superseded N".
BEGIN { FS = ","
    ex[1] = 1 + 78/56; ex[2] = 1 + 78/56 - 78*88/(56*(42+88)); ex[3] = 1; ex[4] = 88/(42+88)
    e[1] = "1100"; e[2] = "0101"; e[3] = "0110"; e[4] = "0011"
    th["1-2"] = "0.94 0.23"; th["2-3"] = "0.844 0.141"; th["3-4"] = "1.55 0.145"
    th["2-1"] = "0.725 0.229"; th["3-2"] = "1.15 0.25"; th["4-3"] = "0.847 0.244" }
NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next }
{ t = $c["time"] + 0; g = $c["gear"] + 0; ph = $c["shift_phase"] + 0
  lk = sprintf("%d%d%d%d", $c["lk_C1R"] > 0.5, $c["lk_C123"] > 0.5, $c["lk_C34"] > 0.5, $c["lk_C24"] > 0.5)
  if (NR == 2) { pg = g; next }
  if (g != pg) {
      if (open) { printf "shift %s at %.3f s: superseded before it completed\n", ty, tc; bad++ }
      ty = pg "-" g; tc = t; open = 1; tti = -1; gold = pg; gnew = g; pg = g }
  if (!open) next
  wo = $c["w_output"] + 0; r = (wo > 5) ? $c["w_turbine"]/wo : ex[gold]
  d = (r - ex[gold])/ex[gold]; if (d < 0) d = -d
  if (tti < 0 && (ph == 2 || d > 0.02)) tti = t
  if (lk == e[gnew]) {
      if (tti < 0) tti = t
      w = t - tc; ti = t - tti; open = 0
      printf "shift %s at %.3f s: whole %.3f s, torque+inertia %.3f s\n", ty, tc, w, ti
      n[ty]++; if (w > mw[ty]) mw[ty] = w; if (ti > mti[ty]) mti[ty] = ti; sw[ty] += w; sti[ty] += ti } }
END { if (open) printf "shift %s at %.3f s: not complete at the end\n", ty, tc
      split("1-2 2-3 3-4 4-3 3-2 2-1", ord, " ")
      for (k = 1; k <= 6; k++) { ty = ord[k]; split(th[ty], a, " ")
          if (n[ty] > 0) printf "type %s n %d max_whole %.3f max_ti %.3f mean_whole %.3f mean_ti %.3f thesis %s %s\n",
                                ty, n[ty], mw[ty], mti[ty], sw[ty]/n[ty], sti[ty]/n[ty], a[1], a[2]
          else printf "type %s n 0 max_whole nan max_ti nan mean_whole nan mean_ti nan thesis %s %s\n", ty, a[1], a[2] }
      printf "superseded %d\n", bad + 0 }
