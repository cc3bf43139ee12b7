/*
** check_clutch.c: tests/clutch/lock_release.spool, a clutch closing between a driven inertia
** (0.05 kg*m2 at 100 rad/s) and a free one (0.1 kg*m2 at rest), then released by a torque ramp.
** Under CVODE: the inertias synchronise at the speed momentum conservation gives, the slip is
** then exactly 0 and the speeds equal to 1e-9; the clutch releases when the torque it passes,
** Jb/(Ja + Jb) of the ramp, reaches the static capacity mu_s*n*R_mean*F (eq. 2.25), within 1 %;
** one lock and one release, a bounded number of event instants. At the 1 ms real-time step: the
** same lock and release, the slip below 1e-3 rad/s while locked, nothing diverges.
*/
#define _POSIX_C_SOURCE 200809L
#include "simcheck.h"

#include <math.h>
#include <stdio.h>

/* tests/clutch/lock_release.spool and models/lib/clutch_lock.spool, SI units */
static const double JA = 0.05, JB = 0.1, WA0 = 100, WB0 = 0;
static const double MU_S = 0.13, N_PL = 10, R_MEAN = 0.0321, F_MAX = 2000;
static const double T_RAMP = 0.3, K_RAMP = 1000;

typedef struct Cols { int t, wa, wb, slip, tau, cap, tin, locked, nl, nr; } Cols;

static int cols(const Csv *c, Cols *k)
{
    k->t = csv_col(c, "time"); k->wa = csv_col(c, "w_a"); k->wb = csv_col(c, "w_b"); k->slip = csv_col(c, "slip");
    k->tau = csv_col(c, "tau"); k->cap = csv_col(c, "cap"); k->tin = csv_col(c, "tau_in");
    k->locked = csv_col(c, "locked"); k->nl = csv_col(c, "n_lock"); k->nr = csv_col(c, "n_release");
    return k->t >= 0 && k->wa >= 0 && k->wb >= 0 && k->slip >= 0 && k->tau >= 0 && k->cap >= 0 && k->tin >= 0
           && k->locked >= 0 && k->nl >= 0 && k->nr >= 0;
}

/* One run: lock and release instants (first row with the new mode), worst slips while locked
   (skip: seconds after the lock not counted for the speed difference), event instants. */
typedef struct Run { double t_lock, t_rel, tin_rel, tau_rel, w_lock, slip, dw, dw_after, end_wa; int nl, nr, nev, rows; } Run;

static int scan(const char *csv, double skip, Run *r)
{
    Csv c;
    Cols k;
    int i, was = 0;
    r->t_lock = r->t_rel = -1;
    r->tin_rel = r->tau_rel = r->w_lock = r->slip = r->dw = r->dw_after = 0;
    r->nev = 0;
    if (csv_read(csv, &c) != 0 || !cols(&c, &k))
        return 1;
    for (i = 0; i < c.nrow; i++) {
        double t = csv_at(&c, i, k.t);
        int lk = csv_at(&c, i, k.locked) > 0.5;
        if (i > 0 && t == csv_at(&c, i - 1, k.t))
            r->nev++;                             /* a second row at one instant: an event changed something */
        if (lk && !was && r->t_lock < 0) {
            r->t_lock = t;
            r->w_lock = csv_at(&c, i, k.wb);
        }
        if (!lk && was && r->t_rel < 0) {
            r->t_rel = t;
            r->tin_rel = csv_at(&c, i, k.tin);
            r->tau_rel = csv_at(&c, i - 1, k.tau);  /* what it held just before letting go */
        }
        if (lk) {
            double dw = fabs(csv_at(&c, i, k.wa) - csv_at(&c, i, k.wb));
            r->slip = fmax(r->slip, fabs(csv_at(&c, i, k.slip)));
            r->dw = fmax(r->dw, dw / fmax(fabs(csv_at(&c, i, k.wb)), 1));
            if (t >= r->t_lock + skip)
                r->dw_after = fmax(r->dw_after, dw);
        }
        was = lk;
    }
    r->nl = (int)csv_at(&c, c.nrow - 1, k.nl);
    r->nr = (int)csv_at(&c, c.nrow - 1, k.nr);
    r->end_wa = csv_at(&c, c.nrow - 1, k.wa);
    r->rows = c.nrow;
    csv_free(&c);
    return 0;
}

int main(int argc, char **argv)
{
    const double cap = MU_S * N_PL * R_MEAN * F_MAX;          /* eq. 2.25 at full force */
    const double tin_rel = cap * (JA + JB) / JB;              /* the ramp's torque that loads the clutch to cap */
    const double w_sync = (JA * WA0 + JB * WB0) / (JA + JB);  /* momentum before the ramp starts */
    Run cv, rt;
    int rc;

    sc_init(argc, argv, "clutch");
    printf("capacity %.6g N*m, release at driving torque %.6g N*m (t = %.6g s), synchronous speed %.10g rad/s\n", cap,
           tin_rel, T_RAMP + tin_rel / K_RAMP, w_sync);
    {
        const char *a[] = { sc_src("tests/clutch/lock_release.spool"), "--rtol", "1e-10", "--stop", "0.6", "--sample",
                            "1e-3", "--output", "cvode.csv", NULL };
        rc = sc_run(NULL, "cvode.txt", a);
    }
    if (!sc_check(rc == 0, "CVODE run exits 0 (%d)", rc) || scan(sc_tmp("cvode.csv"), 0, &cv) != 0)
        return sc_finish();
    printf("CVODE: lock at %.9g s, release at %.9g s (driving %.6g N*m, held %.6g N*m), %d event instants\n", cv.t_lock,
           cv.t_rel, cv.tin_rel, cv.tau_rel, cv.nev);
    sc_check(cv.t_lock > 0 && cv.t_lock < T_RAMP, "the clutch locks before the ramp (at %g s)", cv.t_lock);
    /* rtol 1e-10 on the integration; the CSV's 10 digits add 5e-11 relative */
    sc_check(sc_relerr(cv.w_lock, w_sync) <= 1e-9, "locked speed %.10g rad/s, momentum gives %.10g (rel %.2e, limit 1e-9)",
             cv.w_lock, w_sync, sc_relerr(cv.w_lock, w_sync));
    sc_check(cv.slip == 0, "slip state exactly 0 while locked (max %g)", cv.slip);
    sc_check(cv.dw <= 1e-9, "w_a/w_b = 1 to %.2e while locked (limit 1e-9)", cv.dw);
    sc_check(cv.t_rel > 0 && sc_relerr(cv.tin_rel, tin_rel) <= 0.01,
             "release at driving torque %.6g N*m, capacity gives %.6g (rel %.2e, limit 1 %%)", cv.tin_rel, tin_rel,
             sc_relerr(cv.tin_rel, tin_rel));
    sc_check(sc_relerr(cv.tau_rel, cap) <= 0.01, "held %.6g N*m when it let go, capacity %.6g N*m (limit 1 %%)", cv.tau_rel,
             cap);
    /* one lock and one release; each is one instant with a second row, plus the ramp's own root */
    sc_check(cv.nl == 1 && cv.nr == 1 && cv.nev <= 4, "%d lock, %d release, %d event instants with a change (limit 4)",
             cv.nl, cv.nr, cv.nev);

    {
        const char *a[] = { sc_src("tests/clutch/lock_release.spool"), "--solver", "rt", "--stop", "0.6", "--sample",
                            "1e-3", "--output", "rt.csv", NULL };
        rc = sc_run(NULL, "rt.txt", a);
    }
    if (!sc_check(rc == 0, "1 ms real-time run exits 0 (%d)", rc) || scan(sc_tmp("rt.csv"), 0.02, &rt) != 0)
        return sc_finish();
    printf("1 ms step: lock at %.6g s, release at %.6g s (driving %.6g N*m), speed difference 20 ms after lock %.3g rad/s\n",
           rt.t_lock, rt.t_rel, rt.tin_rel, rt.dw_after);
    sc_check(rt.nl == 1 && rt.nr == 1, "1 ms step: %d lock, %d release", rt.nl, rt.nr);
    sc_check(fabs(rt.t_lock - cv.t_lock) <= 2e-3, "1 ms step locks within 2 steps of CVODE (%g s vs %g s)", rt.t_lock,
             cv.t_lock);
    sc_check(rt.slip == 0 && rt.dw_after <= 1e-3,
             "1 ms step, locked: slip state %g, |w_a - w_b| from 20 ms after the lock %.3g rad/s (limit 1e-3)", rt.slip,
             rt.dw_after);
    /* the release instant is a step boundary: the ramp moves 1 N*m per step, 0.8 % of the torque */
    sc_check(rt.t_rel > 0 && sc_relerr(rt.tin_rel, tin_rel) <= 0.01,
             "1 ms step releases at driving torque %.6g N*m (rel %.2e, limit 1 %%)", rt.tin_rel, sc_relerr(rt.tin_rel, tin_rel));
    sc_check(isfinite(rt.end_wa) && sc_relerr(rt.end_wa, cv.end_wa) <= 0.01,
             "stable: w_a(0.6 s) = %.6g rad/s at 1 ms, %.6g under CVODE (limit 1 %%)", rt.end_wa, cv.end_wa);

    /* The overload (tests/clutch/overload.spool): finite from the first call (the tearing once
       divided by the torque equation's coefficient of s, 0 while slipping). Locked, the clutch
       would hold Ja*300/(Ja + Jb) = 100 N*m > 83.46 N*m: it must let go at once. Under CVODE
       at the root t_check = 1 us after the lock (the runtime does not iterate events at one
       instant, so the clutch asks for that root itself), at 1 ms at the step after the lock. */
    {
        const char *a[] = { sc_src("tests/clutch/overload.spool"), "--stop", "0.05", "--sample", "1e-3", "--output",
                            "over_cv.csv", NULL };
        const char *b[] = { sc_src("tests/clutch/overload.spool"), "--solver", "rt", "--stop", "0.05", "--sample", "1e-3",
                            "--output", "over_rt.csv", NULL };
        Run ov;
        rc = sc_run(NULL, "over_cv.txt", a);
        if (sc_check(rc == 0, "overload under CVODE exits 0 (%d; see over_cv.txt)", rc) && scan(sc_tmp("over_cv.csv"), 0, &ov) == 0)
            sc_check(isfinite(ov.end_wa) && ov.nl == 1 && ov.nr == 1 && ov.t_rel > ov.t_lock && ov.t_rel - ov.t_lock <= 2e-6,
                     "overload under CVODE: finite (w_a(0.05 s) = %g), lock at %.9g s, release at %.9g s, %d lock, %d release",
                     ov.end_wa, ov.t_lock, ov.t_rel, ov.nl, ov.nr);
        rc = sc_run(NULL, "over_rt.txt", b);
        if (sc_check(rc == 0, "overload at 1 ms exits 0 (%d)", rc) && scan(sc_tmp("over_rt.csv"), 0, &ov) == 0)
            sc_check(ov.nl == 1 && ov.nr == 1 && ov.t_rel > ov.t_lock && ov.t_rel - ov.t_lock <= 1.5e-3,
                     "overload at 1 ms: lock at %g s, release at %g s (one step later), %d lock, %d release", ov.t_lock,
                     ov.t_rel, ov.nl, ov.nr);
    }
    return sc_finish();
}
