/*
** sim_rig_steady.c: the start transient of the clutch rig without and with a steady start.
** models/clutch_rig.spool starts its line at the relief setting and its spool and piston at 0,
** which are no equilibrium: in the first millisecond the line pressure climbs and the spool moves.
** tests/sim/models/clutch_rig_steady.spool is the same rig with initial equations der(x) = 0 for
** all six states: before the PID's first sample at 1 ms nothing may move.
*/
#define _POSIX_C_SOURCE 200809L
#include "simcheck.h"

#include <math.h>
#include <stdio.h>

int main(int argc, char **argv)
{
    int rc, i, n = 0;
    Csv c;
    double dline_before = 0, dL_before = 0, dline = 0, dL = 0, dx = 0, dP = 0;
    double m_pipe = 0, m_L = 0, m_v = 0, m_x = 0, m_pv = 0, m_P = 0;

    sc_init(argc, argv, "rig_steady");
    {
        const char *a[] = { sc_src("models/clutch_rig.spool"), "--rtol", "1e-10", "--stop", "0.001", "--sample", "1e-4",
                            "--output", "before.csv", NULL };
        rc = sc_run(NULL, "before.txt", a);
    }
    if (!sc_check(rc == 0, "the rig runs (exit %d)", rc) || csv_read(sc_tmp("before.csv"), &c) != 0)
        return sc_finish();
    {
        int it = csv_col(&c, "time"), ipl = csv_col(&c, "p_line_out"), iL = csv_col(&c, "L_spool");
        if (it < 0 || ipl < 0 || iL < 0)
            return sc_finish();
        for (i = 0; i < c.nrow && csv_at(&c, i, it) < 0.001 - 1e-12; i++) {
            dline_before = fmax(dline_before, fabs(csv_at(&c, i, ipl) - csv_at(&c, 0, ipl)));
            dL_before = fmax(dL_before, fabs(csv_at(&c, i, iL) - csv_at(&c, 0, iL)));
        }
    }
    csv_free(&c);
    printf("rig as it is, first ms: line pressure moves %.6g Pa, spool %.6g m\n", dline_before, dL_before);

    {
        const char *a[] = { sc_src("tests/sim/models/clutch_rig_steady.spool"), "--rtol", "1e-10", "--stop", "0.001",
                            "--sample", "1e-4", "--output", "after.csv", NULL };
        rc = sc_run(NULL, "after.txt", a);
    }
    if (!sc_check(rc == 0, "the steady variant runs (exit %d; see after.txt)", rc) || csv_read(sc_tmp("after.csv"), &c) != 0)
        return sc_finish();
    {
        int it = csv_col(&c, "time"), ipl = csv_col(&c, "p_line_out"), iL = csv_col(&c, "L_spool");
        int ix = csv_col(&c, "x_piston"), iP = csv_col(&c, "p_chamber");
        int c1 = csv_col(&c, "d_pipe"), c2 = csv_col(&c, "d_L"), c3 = csv_col(&c, "d_v"), c4 = csv_col(&c, "d_x");
        int c5 = csv_col(&c, "d_pv"), c6 = csv_col(&c, "d_P");
        if (it < 0 || ipl < 0 || iL < 0 || ix < 0 || iP < 0 || c1 < 0 || c2 < 0 || c3 < 0 || c4 < 0 || c5 < 0 || c6 < 0)
            return sc_finish();
        /* rows before the PID's first sample at 1 ms (its event changes the valve command) */
        for (i = 0; i < c.nrow && csv_at(&c, i, it) < 0.001 - 1e-12; i++, n++) {
            dline = fmax(dline, fabs(csv_at(&c, i, ipl) - csv_at(&c, 0, ipl)));
            dL = fmax(dL, fabs(csv_at(&c, i, iL) - csv_at(&c, 0, iL)));
            dx = fmax(dx, fabs(csv_at(&c, i, ix) - csv_at(&c, 0, ix)));
            dP = fmax(dP, fabs(csv_at(&c, i, iP) - csv_at(&c, 0, iP)));
            m_pipe = fmax(m_pipe, fabs(csv_at(&c, i, c1)));
            m_L = fmax(m_L, fabs(csv_at(&c, i, c2)));
            m_v = fmax(m_v, fabs(csv_at(&c, i, c3)));
            m_x = fmax(m_x, fabs(csv_at(&c, i, c4)));
            m_pv = fmax(m_pv, fabs(csv_at(&c, i, c5)));
            m_P = fmax(m_P, fabs(csv_at(&c, i, c6)));
        }
        printf("steady start: line pressure %.10g Pa, spool %.6g m; first ms: max |der| pipe.p %.3g Pa/s, prv.L %.3g m/s, "
               "prv.v %.3g m/s2, piston.x %.3g m/s, piston.v %.3g m/s2, piston.P %.3g Pa/s\n",
               csv_at(&c, 0, ipl), csv_at(&c, 0, iL), m_pipe, m_L, m_v, m_x, m_pv, m_P);
    }
    csv_free(&c);
    /* Limits: a drift of less than 1 mPa and 1 nm over the millisecond, far below what the
       rig moves without the initial equations (hundreds of bar per second, mm of spool). The
       derivatives themselves are rounding: the force balances of the spool and the piston sum
       terms of 10 N (1e-13 relative in their accelerations is ~1e-11 m/s2). */
    sc_check(n >= 10, "%d rows before the first sample", n);
    sc_check(dline_before > 1e3 && dL_before > 1e-5, "without initial equations the rig moves: line %.3g Pa, spool %.3g m",
             dline_before, dL_before);
    sc_check(dline <= 1e-3 && dP <= 1e-3, "steady start: line pressure moves %.3g Pa, chamber %.3g Pa (limit 1e-3 Pa)",
             dline, dP);
    sc_check(dL <= 1e-9 && dx <= 1e-9, "steady start: spool moves %.3g m, piston %.3g m (limit 1e-9 m)", dL, dx);
    sc_check(m_pipe <= 1 && m_P <= 1 && m_L <= 1e-6 && m_x <= 1e-6 && m_v <= 1e-6 && m_pv <= 1e-6,
             "steady start: derivatives at most 1 Pa/s (pressures), 1e-6 m/s and 1e-6 m/s2");
    return sc_finish();
}
