/*
** nan_ref.c: issue 10's status acceptance, through the generated API alone
** (ClutchRig.h of `spool compile models/clutch_rig.spool --step 1ms`, no
** runtime): the rig runs twice in the call order its header documents, once
** clean and once with NaN as the pressure reference for 10 steps from
** T_NAN. It checks that
**   1. ClutchRig_step returns 0 on every clean step and on every step before
**      and well after the NaN, and nonzero on each of the 10 steps that read
**      the NaN reference (issue 10 item 3: the status reports it, through the
**      input: the step's sum is the states and inputs);
**   2. ClutchRig_event never sets bit 1 of its result (a discrete variable
**      not finite after the instant: the check the step leaves to the
**      event), in either run: ClutchPID keeps its memory finite;
**   3. from 100 ms after the reference is valid again to the end of the run,
**      every output is within TOL of the clean run, and over the last 100 ms
**      within TOL_END (ClutchPID's anti-windup: neither the integral nor the
**      derivative filter keeps the NaN; with the PID of before, whose integral
**      stayed NaN, the command stuck at u_lo and this failed by ~100 %).
** Prints the largest deviations, scaled as in 3.
*/
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "ClutchRig.h"

enum {
    N_STEPS = 1500,                 /* 1.5 s: fill, engagement ramp, hold at 7 bar */
    K_NAN = 700,                    /* T_NAN = 0.7 s, on the engagement ramp (0.5 .. 0.9 s) */
    N_NAN = 10,                     /* steps whose reference is NaN */
    K_BACK = K_NAN + N_NAN + 100    /* 100 ms after the reference is valid again */
};

/* The deviation allowed, as a fraction of the output's largest magnitude in
   the clean run. 100 ms after the window: 1 % (the rig's verification limit,
   the NRMSE of the step against CVODE) for every output but the valve's own
   q_valve and L_spool, 5 % for those: the spool (2 g on a 1088 N/m spring in
   the loop) rings after any change of the command, the clean run's own
   profile changes included (the loop's ~40 Hz mode, see ClutchPID's N_d),
   and the command did differ while the reference was held; measured 3.4 %
   at 100 ms, 2 % at 150 ms, while the chamber pressure is within 0.1 %.
   Over the last 100 ms of the run (0.7 s later): 1e-5, which only a
   decaying difference meets (measured below 1e-6); memory the NaN poisoned
   would leave a lasting one (the PID of before: 98 %). */
#define TOL 0.01
#define TOL_VALVE 0.05
#define TOL_END 1e-5
enum { K_END = N_STEPS - 100 };

static int run(int inject, double y_out[][ClutchRig_NY], int *status, int *ev_nonfinite)
{
    ClutchRig_params p;
    ClutchRig_derived q;
    ClutchRig_inputs u;
    ClutchRig_state x;
    ClutchRig_discrete d;
    ClutchRig_work wk;
    ClutchRig_outputs y;
    const double h = ClutchRig_STEP;
    int n, ev;

    ClutchRig_params_default(&p);
    ClutchRig_params_derive(&p, &q);
    ClutchRig_inputs_default(0, &p, &q, &u);
    ClutchRig_init(0, &u, &p, &q, &x, &d, &wk);
    if ((ev = ClutchRig_event(0, &x, &d, &wk, &u, &p, &q)) < 0)
        return 1;
    *ev_nonfinite = (ev & 2) != 0;
    for (n = 0; n < N_STEPS; n++) {
        const double t = n * h, t1 = (n + 1) * h;
        /* the inputs at t for the step; the NaN for steps K_NAN .. K_NAN + N_NAN - 1 */
        ClutchRig_inputs_default(t, &p, &q, &u);
        if (inject && n >= K_NAN && n < K_NAN + N_NAN)
            u.ref = NAN;
        status[n] = ClutchRig_step(t, &x, &d, &wk, &u, &p, &q);
        /* the inputs at t1 for the events there (the 1 ms PID) */
        ClutchRig_inputs_default(t1, &p, &q, &u);
        if (inject && n + 1 >= K_NAN && n + 1 < K_NAN + N_NAN)
            u.ref = NAN;
        if ((ev = ClutchRig_event(t1, &x, &d, &wk, &u, &p, &q)) < 0)
            return 1;
        *ev_nonfinite += (ev & 2) != 0;
        ClutchRig_outputs_eval(t1, &x, &d, &wk, &u, &p, &q, &y, NULL);
        memcpy(y_out[n], &y, sizeof y);
    }
    return 0;
}

int main(void)
{
    static double clean[N_STEPS][ClutchRig_NY], bad[N_STEPS][ClutchRig_NY];
    static int st_clean[N_STEPS], st_bad[N_STEPS];
    double scale[ClutchRig_NY] = { 0 }, tol[ClutchRig_NY], worst = 0, worst_end = 0;
    int n, i, fail = 0, late = 0, worst_i = 0, worst_n = 0, reported = 0, ev_clean = 0, ev_bad = 0;

    if (run(0, clean, st_clean, &ev_clean) != 0 || run(1, bad, st_bad, &ev_bad) != 0) {
        printf("FAIL: the event iteration did not settle\n");
        return 1;
    }
    if (ev_clean != 0 || ev_bad != 0) {
        printf("FAIL: ClutchRig_event reported a non-finite discrete variable (bit 1) %d times in the clean run, "
               "%d times in the NaN run\n", ev_clean, ev_bad);
        fail = 1;
    }
    for (n = 0; n < N_STEPS; n++) {
        if (st_clean[n] != 0) {
            printf("FAIL: the clean run's step %d (t = %g s) returned %d\n", n, n * ClutchRig_STEP, st_clean[n]);
            return 1;
        }
        for (i = 0; i < ClutchRig_NY; i++)
            scale[i] = fmax(scale[i], fabs(clean[n][i]));
    }
    for (i = 0; i < ClutchRig_NY; i++)
        tol[i] = strcmp(ClutchRig_output_names[i], "q_valve") == 0 || strcmp(ClutchRig_output_names[i], "L_spool") == 0
                     ? TOL_VALVE : TOL;
    for (n = 0; n < N_STEPS; n++) {
        int in_nan = n >= K_NAN && n < K_NAN + N_NAN;
        reported += in_nan && st_bad[n] != 0;
        if (in_nan && st_bad[n] == 0) {
            printf("FAIL: step %d (t = %g s) read a NaN reference and returned 0\n", n, n * ClutchRig_STEP);
            fail = 1;
        }
        if (!in_nan && st_bad[n] != 0) {
            printf("FAIL: step %d (t = %g s) outside the NaN window returned %d\n", n, n * ClutchRig_STEP, st_bad[n]);
            fail = 1;
        }
    }
    for (n = K_BACK; n < N_STEPS; n++)
        for (i = 0; i < ClutchRig_NY; i++) {
            double dev = fabs(bad[n][i] - clean[n][i]) / (scale[i] > 0 ? scale[i] : 1);
            if (!(dev <= tol[i])) {
                if (!late)
                    printf("FAIL: %s deviates %.3g %% at t = %g s, limit %g %%\n", ClutchRig_output_names[i], 100 * dev,
                           (n + 1) * ClutchRig_STEP, 100 * tol[i]);
                late = 1;
            }
            if (!(dev <= worst)) {
                worst = dev;
                worst_i = i;
                worst_n = n;
            }
            if (n >= K_END && !(dev <= worst_end))
                worst_end = dev;
        }
    printf("ClutchRig: %d of %d NaN steps reported by the status; from %g s on, the largest deviation from the clean "
           "run is %.3g %% (%s at t = %g s), limit %g %% (%g %% for q_valve, L_spool); from %g s on %.3g %%, "
           "limit %g %%\n", reported, N_NAN, K_BACK * ClutchRig_STEP, 100 * worst, ClutchRig_output_names[worst_i],
           (worst_n + 1) * ClutchRig_STEP, 100 * TOL, 100 * TOL_VALVE, K_END * ClutchRig_STEP, 100 * worst_end,
           100 * TOL_END);
    if (late || !(worst_end <= TOL_END)) {
        printf("FAIL: the rig did not recover within 100 ms after the NaN reference\n");
        fail = 1;
    }
    if (!fail)
        printf("PASS\n");
    return fail;
}
