/*
** check_wet.c: the wet clutch of models/lib/clutch_wet.spool (Rotational flanges, the lock's
** constraint differentiated by index reduction) in tests/at4/wet_lock_release.spool and
** tests/at4/wet_overload.spool. Under CVODE: the inertias synchronise at the speed momentum
** conservation gives, the slip (here the speeds' difference itself) stays below 1e-9 rad/s while
** locked, the release comes when the torque passed reaches the static capacity of eq. 2.25 within
** 1 %, with one lock, one release and a bounded number of event instants. At the 1 ms real-time
** step: the same lock and release, the slip below 1e-3 rad/s from 20 ms after the lock.
*/
#define _POSIX_C_SOURCE 200809L
#include "simcheck.h"

#include <math.h>
#include <stdio.h>

/* tests/at4/wet_lock_release.spool and models/lib/clutch_wet.spool, SI units */
static const double JA = 0.05, JB = 0.1, WA0 = 100, WB0 = 0;
static const double MU_S = 0.13, N_PL = 10, R_MEAN = 0.0321, F_MAX = 2000;
static const double T_RAMP = 0.3, K_RAMP = 1000;

enum { MAX_EV = 16 };                                     /* event instants a run keeps the times of */

typedef struct Run { double t_lock, t_rel, tin_rel, tau_rel, w_lock, slip, slip_after, end_wa, t_ev[MAX_EV]; int nl, nr, nev; } Run;

/* One run: lock and release instants, worst slip while locked (all of it, and from skip
   seconds after the lock on), event instants (rows repeating a time). */
static int scan(const char *csv, double skip, Run *r)
{
    Csv c;
    int i, was = 0, kt, kwa, kwb, ks, ktau, ktin, klk, knl, knr;
    r->t_lock = r->t_rel = -1;
    r->tin_rel = r->tau_rel = r->w_lock = r->slip = r->slip_after = 0;
    r->nev = 0;
    if (csv_read(csv, &c) != 0)
        return 1;
    kt = csv_col(&c, "time"); kwa = csv_col(&c, "w_a"); kwb = csv_col(&c, "w_b"); ks = csv_col(&c, "slip");
    ktau = csv_col(&c, "tau"); ktin = csv_col(&c, "tau_in"); klk = csv_col(&c, "locked");
    knl = csv_col(&c, "n_lock"); knr = csv_col(&c, "n_release");
    if (kt < 0 || kwa < 0 || kwb < 0 || ks < 0 || ktau < 0 || ktin < 0 || klk < 0 || knl < 0 || knr < 0 || c.nrow < 2) {
        csv_free(&c);
        return 1;
    }
    for (i = 0; i < c.nrow; i++) {
        double t = csv_at(&c, i, kt);
        int lk = csv_at(&c, i, klk) > 0.5;
        if (i > 0 && t == csv_at(&c, i - 1, kt)) {
            if (r->nev < MAX_EV)
                r->t_ev[r->nev] = t;
            r->nev++;
        }
        if (lk && !was && r->t_lock < 0) {
            r->t_lock = t;
            r->w_lock = csv_at(&c, i, kwb);
        }
        if (!lk && was && r->t_rel < 0) {
            r->t_rel = t;
            r->tin_rel = csv_at(&c, i, ktin);
            r->tau_rel = csv_at(&c, i - 1, ktau);
        }
        if (lk && r->t_rel < 0) {
            double s = fabs(csv_at(&c, i, ks));
            r->slip = fmax(r->slip, s);
            if (t >= r->t_lock + skip)
                r->slip_after = fmax(r->slip_after, s);
        }
        was = lk;
    }
    r->nl = (int)csv_at(&c, c.nrow - 1, knl);
    r->nr = (int)csv_at(&c, c.nrow - 1, knr);
    r->end_wa = csv_at(&c, c.nrow - 1, kwa);
    csv_free(&c);
    return 0;
}

int main(int argc, char **argv)
{
    const double cap = MU_S * N_PL * R_MEAN * F_MAX;          /* eq. 2.25 at full force */
    const double tin_rel = cap * (JA + JB) / JB;              /* the ramp's torque that loads the clutch to cap */
    const double w_sync = (JA * WA0 + JB * WB0) / (JA + JB);  /* momentum before the ramp starts */
    Run cv, rt, ov;
    int rc, i;

    sc_init(argc, argv, "at4_wet");
    printf("capacity %.6g N*m, release at driving torque %.6g N*m (t = %.6g s), synchronous speed %.10g rad/s\n", cap,
           tin_rel, T_RAMP + tin_rel / K_RAMP, w_sync);
    {
        const char *a[] = { sc_src("tests/at4/wet_lock_release.spool"), "--rtol", "1e-10", "--stop", "0.6", "--sample",
                            "1e-3", "--output", "cvode.csv", NULL };
        rc = sc_run(NULL, "cvode.txt", a);
    }
    if (!sc_check(rc == 0, "CVODE run exits 0 (%d)", rc) || !sc_check(scan(sc_tmp("cvode.csv"), 0, &cv) == 0, "CVODE CSV read"))
        return sc_finish();
    printf("CVODE: lock at %.9g s, release at %.9g s (driving %.6g N*m, held %.6g N*m), %d event instants, slip %.3g rad/s\n",
           cv.t_lock, cv.t_rel, cv.tin_rel, cv.tau_rel, cv.nev, cv.slip);
    printf("CVODE: event instants at");
    for (i = 0; i < cv.nev && i < MAX_EV; i++)
        printf(" %.10g", cv.t_ev[i]);
    printf(" s\n");
    sc_check(cv.t_lock > 0 && cv.t_lock < T_RAMP, "the clutch locks before the ramp (at %g s)", cv.t_lock);
    /* rtol 1e-10 on the integration; the CSV's 10 digits add 5e-11 relative */
    sc_check(sc_relerr(cv.w_lock, w_sync) <= 1e-9, "locked speed %.10g rad/s, momentum gives %.10g (rel %.2e, limit 1e-9)",
             cv.w_lock, w_sync, sc_relerr(cv.w_lock, w_sync));
    /* the slip is the difference of the two inertias' states: what the lock's root left
       (rounding of 33 rad/s, ~1e-14) decaying with T_lock; 1e-9 rad/s is 3e-11 of the speed */
    sc_check(cv.slip <= 1e-9, "slip while locked at most %.3g rad/s (limit 1e-9)", cv.slip);
    sc_check(cv.t_rel > 0 && sc_relerr(cv.tin_rel, tin_rel) <= 0.01,
             "release at driving torque %.6g N*m, capacity gives %.6g (rel %.2e, limit 1 %%)", cv.tin_rel, tin_rel,
             sc_relerr(cv.tin_rel, tin_rel));
    sc_check(sc_relerr(cv.tau_rel, cap) <= 0.01, "held %.6g N*m when it let go, capacity %.6g N*m (limit 1 %%)", cv.tau_rel,
             cap);
    /* the event instants (rows repeating a time) at --sample 1e-3: the force ramp's min() at
       0.05 s, the lock (0.0698 s), the torque ramp's time > t_ramp at 0.3 s, the release
       (0.42519 s), and three of the held abs(w_rel) in wet_mu (its g is w_rel), which while
       locked watches the difference of the two inertias' speeds though only the slipping branch
       reads it: at 0.078 s it settles from the lock's -3.6e-14 rad/s to 0, at 0.37 s it rounds
       to -7.1e-15 rad/s (one ulp of the 49.7 rad/s speeds) and at 0.37014 s back to 0. The
       settling and the first of the pair are found at output times, where CVODE evaluates g on
       its interpolated state: at --sample 7e-4 the settling is at 0.0784 s and the pair does not
       occur (5 instants), at 1e-2 the same at 0.08 s, at 2e-3 the pair is at 0.382 s (7).
       Limit 7: the model's four, the settling and one pair; the rounding moves neither the lock
       nor the release nor the speeds (checked above and below). */
    sc_check(cv.nl == 1 && cv.nr == 1 && cv.nev <= 7, "%d lock, %d release, %d event instants with a change (limit 7: the force ramp, the lock, the torque ramp, the release, the locked slip settling to 0 and one pair of its one-ulp rounding through zero)",
             cv.nl, cv.nr, cv.nev);

    {
        const char *a[] = { sc_src("tests/at4/wet_lock_release.spool"), "--solver", "rt", "--step", "1ms", "--stop", "0.6",
                            "--sample", "1e-3", "--output", "rt.csv", NULL };
        rc = sc_run(NULL, "rt.txt", a);
    }
    if (!sc_check(rc == 0, "1 ms real-time run exits 0 (%d)", rc) || !sc_check(scan(sc_tmp("rt.csv"), 0.02, &rt) == 0, "rt CSV read"))
        return sc_finish();
    printf("1 ms step: lock at %.6g s, release at %.6g s (driving %.6g N*m), slip at lock %.3g, 20 ms after %.3g rad/s\n",
           rt.t_lock, rt.t_rel, rt.tin_rel, rt.slip, rt.slip_after);
    sc_check(rt.nl == 1 && rt.nr == 1, "1 ms step: %d lock, %d release", rt.nl, rt.nr);
    sc_check(fabs(rt.t_lock - cv.t_lock) <= 2e-3, "1 ms step locks within 2 steps of CVODE (%g s vs %g s)", rt.t_lock,
             cv.t_lock);
    /* the step that crosses zero leaves up to one step's change of slip (0.3 rad/s here), which
       decays with T_lock = 1 ms: after 20 ms it is far below 1e-3 rad/s */
    sc_check(rt.slip_after <= 1e-3, "1 ms step, locked: slip from 20 ms after the lock %.3g rad/s (limit 1e-3)",
             rt.slip_after);
    /* the release instant is a step boundary: the ramp moves 1 N*m per step, 0.8 % of the torque */
    sc_check(rt.t_rel > 0 && sc_relerr(rt.tin_rel, tin_rel) <= 0.01,
             "1 ms step releases at driving torque %.6g N*m (rel %.2e, limit 1 %%)", rt.tin_rel, sc_relerr(rt.tin_rel, tin_rel));
    sc_check(isfinite(rt.end_wa) && sc_relerr(rt.end_wa, cv.end_wa) <= 0.01,
             "stable: w_a(0.6 s) = %.6g rad/s at 1 ms, %.6g under CVODE (limit 1 %%)", rt.end_wa, cv.end_wa);

    {
        const char *a[] = { sc_src("tests/at4/wet_overload.spool"), "--stop", "0.05", "--sample", "1e-3", "--output",
                            "over_cv.csv", NULL };
        rc = sc_run(NULL, "over_cv.txt", a);
        if (sc_check(rc == 0, "overload under CVODE exits 0 (%d)", rc) && scan(sc_tmp("over_cv.csv"), 0, &ov) == 0)
            sc_check(isfinite(ov.end_wa) && ov.nl == 1 && ov.nr == 1 && ov.t_rel > ov.t_lock && ov.t_rel - ov.t_lock <= 2e-6,
                     "overload under CVODE: lock at %.9g s, release at %.9g s, %d lock, %d release", ov.t_lock, ov.t_rel,
                     ov.nl, ov.nr);
    }
    return sc_finish();
}
