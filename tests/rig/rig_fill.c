/*
** rig_fill.c: models/clutch_rig.spool under CVODE tracks the §4.2 fill profile as the thesis
** reports (within 0.2 bar over fill and engagement), strokes the piston 0.7 mm onto the plates,
** keeps the valve flow below the 4 L/min of the rig's smallest orifice, and its pump has the
** 16.2 cm3/rev that eq. 2.6 gives with Table 2.1; the piston breaks away at §4.2's 1.68 bar
** (the assumed return spring preload of clutch.spool), and the 1 ms PID does not limit-cycle at
** the 7 bar hold (the assumed 400 mL chamber that the 0.2 bar rests on, clutch.spool).
*/
#define _POSIX_C_SOURCE 200809L
#include "simcheck.h"

#include <math.h>
#include <stdio.h>
#include <time.h>

/* The profile of models/lib/clutch.spool (fill_profile, ORDER PROFILE): bleed 0-0.3 s, fill ramp
   0.3-0.5 s (1.68 -> 1.97 -> 1.91 bar), engagement ramp 0.5-0.9 s (to 7 bar). */
static const double T_FILL = 0.3, T_ENG = 0.5, T_HIGH = 0.9;
/* The last 0.1 s of the 7 bar hold (0.9-1.2 s), 0.2 s after the engagement ramp: steady state. */
static const double T_SS0 = 1.1, T_SS1 = 1.2;
static const double BAR = 1e5, LPM = 1e-3 / 60;

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

int main(int argc, char **argv)
{
    const char *args[] = { NULL, "--solver", "cvode", "--stop", "2", "--rtol", "1e-8", "--atol", "1e-10",
                           "--sample", "0.001", "--output", "rig.csv", NULL };
    int rc, i, it, ip, ir, ix, iq, id, i_worst = 0;
    double t0, wall, worst = 0, worst_fill = 0, qmax = 0, qmin = 0, x0 = 0, x_fill = 0, d_disp;
    double p_break = -1, t_break = -1, ss_min = INFINITY, ss_max = -INFINITY, creep = 0;
    Csv c;

    sc_init(argc, argv, "rig_fill");
    args[0] = sc_src("models/clutch_rig.spool");
    t0 = now();
    rc = sc_run(NULL, "stderr.txt", args);
    wall = now() - t0;
    printf("  compile + CVODE run: %.2f s wall\n", wall);
    /* (a) */
    if (!sc_check(rc == 0, "spool run exits 0 (got %d; see stderr.txt)", rc) || csv_read(sc_tmp("rig.csv"), &c) != 0)
        return sc_finish();
    it = 0;
    ip = csv_col(&c, "p_chamber");
    ir = csv_col(&c, "p_ref");
    ix = csv_col(&c, "x_piston");
    iq = csv_col(&c, "q_valve");
    id = csv_col(&c, "D_pump");
    if (ip < 0 || ir < 0 || ix < 0 || iq < 0 || id < 0) {
        csv_free(&c);
        return sc_finish();
    }
    sc_check(fabs(csv_at(&c, c.nrow - 1, it) - 2) < 1e-9, "the run reaches t = 2 s (last row at %.9g s)",
             csv_at(&c, c.nrow - 1, it));

    x0 = csv_at(&c, 0, ix);
    for (i = 0; i < c.nrow; i++) {
        double t = csv_at(&c, i, it), e = fabs(csv_at(&c, i, ip) - csv_at(&c, i, ir)), q = csv_at(&c, i, iq);
        /* every row counts, both rows of an event instant included */
        if (t >= T_FILL && t <= T_HIGH && e > worst) {
            worst = e;
            i_worst = i;
        }
        if (t >= T_FILL && t <= T_ENG)
            worst_fill = fmax(worst_fill, e);
        if (t <= T_ENG)
            x_fill = csv_at(&c, i, ix);           /* the last row at or before the end of the fill ramp */
        qmax = fmax(qmax, q);
        qmin = fmin(qmin, q);
        if (t < T_FILL && csv_at(&c, i, ip) < 1.6 * BAR)
            creep = fmax(creep, csv_at(&c, i, ix) - x0);
        if (t_break < 0 && csv_at(&c, i, ix) - x0 > 50e-6) {
            t_break = t;
            p_break = csv_at(&c, i, ip);
        }
        if (t >= T_SS0 && t <= T_SS1) {
            ss_min = fmin(ss_min, csv_at(&c, i, ip));
            ss_max = fmax(ss_max, csv_at(&c, i, ip));
        }
    }

    /* (b) thesis §4.2: "maximum error less than 0.2 bar" during clutch fill and engagement. The
       window starts with the fill ramp (the first 0.3 s bring the empty chamber up to the 1.6 bar
       bleed level with the valve wide open) and ends where the engagement ramp reaches 7 bar. */
    sc_check(worst <= 0.2 * BAR, "max |p_chamber - p_ref| over [%g, %g] s = %.4f bar at t = %.4f s (limit 0.2 bar; "
             "fill ramp alone %.4f bar)", T_FILL, T_HIGH, worst / BAR, csv_at(&c, i_worst, it), worst_fill / BAR);

    /* (c) §4.2: the piston "should travel 0.7 mm" to complete the fill. By the end of the fill ramp it
       rests on the plates (x_fill = 0.7 mm) and squeezes them by the little the 1.91 bar leave after
       the return spring: travel 0.7 mm, -0.01/+0.05 mm. */
    sc_check(x_fill - x0 >= 0.69e-3 && x_fill - x0 <= 0.75e-3,
             "piston travel by t = %g s: %.4f mm (expected 0.69 ... 0.75 mm)", T_ENG, (x_fill - x0) * 1e3);

    /* (d) §4.2: peak flow 3.67 L/min, and 4 L/min through the smallest orifice of the circuit */
    sc_check(qmax < 4 * LPM && -qmin < 4 * LPM, "valve flow into the chamber %.3f ... %.3f L/min (limit |q| < 4 L/min)",
             qmin / LPM, qmax / LPM);

    /* (e) eq. 2.6 with Table 2.1 (center distance read as 0.007445 m): 16.2 cm3/rev */
    d_disp = csv_at(&c, 0, id) * 1e6;
    sc_check(fabs(d_disp - 16.2) <= 0.1, "pump displacement %.4f cm3/rev (expected 16.2 +- 0.1)", d_disp);

    /* (f) §4.2: "the clutch piston does not move until the pressure reaches about 1.68 bar". Below
       the 1.6 bar bleed level it has moved less than 0.03 mm (the smooth seal friction lets it creep
       at about v_eps = 1 mm/s under a net force below its static level: measured 0.013 mm), and
       the chamber pressure where it has travelled 0.05 mm (it breaks away, then runs at ~2 mm/s)
       is 1.68 +- 0.08 bar (0.08 bar: the creep before and the 20-30 ms it takes to the 0.05 mm;
       measured 1.70 bar). With Table 2.1's printed preload it was on the plates by 1.18 bar. */
    sc_check(creep < 0.03e-3, "piston travel while p_chamber < 1.6 bar in the bleed: %.4f mm (limit 0.03 mm)", creep * 1e3);
    sc_check(p_break >= 1.60 * BAR && p_break <= 1.76 * BAR,
             "piston breakaway (0.05 mm of travel) at t = %.4f s, p_chamber = %.4f bar (expected 1.60 ... 1.76 bar)",
             t_break, p_break / BAR);

    /* (g) no limit cycle: at the 7 bar hold the pressure's peak-to-peak over [T_SS0, T_SS1] stays
       below 0.02 bar (0.3 % of 7 bar; measured 0.007 bar, the engagement ramp's ringing decaying).
       A loop that limit-cycles fails it by far: with a 300 mL chamber the same window shows 0.32 bar,
       with 100 mL 1.5 bar. */
    sc_check(ss_max - ss_min < 0.02 * BAR, "p_chamber peak-to-peak over [%g, %g] s at the 7 bar hold: %.5f bar (limit 0.02 bar)",
             T_SS0, T_SS1, (ss_max - ss_min) / BAR);

    csv_free(&c);
    return sc_finish();
}
