/*
** rig_four.c: models/four_rigs.spool (four valve + piston + PID sets on one pump) runs under
** CVODE, and each rig, on its own profile 0.1 s after the one before, tracks it as the single
** rig does: within 0.2 bar over its fill and engagement ramps.
*/
#define _POSIX_C_SOURCE 200809L
#include "simcheck.h"

#include <math.h>
#include <stdio.h>

static const double BAR = 1e5, LPM = 1e-3 / 60;

int main(int argc, char **argv)
{
    const char *args[] = { NULL, "--stop", "2", "--rtol", "1e-8", "--atol", "1e-10", "--sample", "0.001",
                           "--output", "four.csv", NULL };
    int rc, i, k;
    Csv c;

    sc_init(argc, argv, "rig_four");
    args[0] = sc_src("models/four_rigs.spool");
    rc = sc_run(NULL, "stderr.txt", args);
    if (!sc_check(rc == 0, "spool run exits 0 (got %d; see stderr.txt)", rc) || csv_read(sc_tmp("four.csv"), &c) != 0)
        return sc_finish();
    sc_check(fabs(csv_at(&c, c.nrow - 1, 0) - 2) < 1e-9, "the run reaches t = 2 s");
    for (k = 1; k <= 4; k++) {
        char np[32], nr[32], nq[32];
        int ip, ir, iq;
        double off = 0.1 * (k - 1), worst = 0, qpeak = 0;
        snprintf(np, sizeof np, "p_chamber%d", k);
        snprintf(nr, sizeof nr, "p_ref%d", k);
        snprintf(nq, sizeof nq, "q_valve%d", k);
        ip = csv_col(&c, np);
        ir = csv_col(&c, nr);
        iq = csv_col(&c, nq);
        if (ip < 0 || ir < 0 || iq < 0)
            break;
        for (i = 0; i < c.nrow; i++) {
            double t = csv_at(&c, i, 0);
            if (t >= 0.3 + off && t <= 0.9 + off)
                worst = fmax(worst, fabs(csv_at(&c, i, ip) - csv_at(&c, i, ir)));
            qpeak = fmax(qpeak, fabs(csv_at(&c, i, iq)));
        }
        sc_check(worst <= 0.2 * BAR, "rig %d: max |p - p_ref| over [%.1f, %.1f] s = %.4f bar (limit 0.2 bar)", k,
                 0.3 + off, 0.9 + off, worst / BAR);
        sc_check(qpeak < 4 * LPM, "rig %d: peak |valve flow| %.3f L/min (limit 4 L/min)", k, qpeak / LPM);
    }
    csv_free(&c);
    return sc_finish();
}
