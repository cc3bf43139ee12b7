/*
** fixed.c: fixed-step simulation: explicit Euler, classic RK4, or the model's own real-time step.
** Events are evaluated at every step boundary, as on the HIL target.
*/
#include "spoolrt.h"

#include <math.h>
#include <stdlib.h>
#include <stdio.h>
#include <string.h>

/* Whole number of steps of h in span, or -1 if span is not one (to 1e-6 of a step). */
static long whole_steps(double span, double h)
{
    double r = span / h;
    double k = floor(r + 0.5);
    return fabs(r - k) <= 1e-6 ? (long)k : -1;
}

/* The step at whose end output row i is due. */
static long output_step(const SpoolSim *s, long i)
{
    return whole_steps(spool_sim_tout(s, i) - s->t0, s->step);
}

/* Every output time must fall on a step boundary: rows are written there and nowhere else. */
static int check_grid(SpoolSim *s, long nstep)
{
    long i;
    if (nstep < 1) {
        spool_sim_error(s, "the span from %.10g s to %.10g s is not a whole number of steps of %.10g s",
                        s->t0, s->stop, s->step);
        return 1;
    }
    if (!s->times && whole_steps(s->sample, s->step) < 1) {
        spool_sim_error(s, "the output interval %.10g s is not a multiple of the step %.10g s",
                        s->sample, s->step);
        return 1;
    }
    for (i = 0; s->times && i < s->nout; i++)
        if (output_step(s, i) < 0) {
            spool_sim_error(s, "output time %.10g s is not a multiple of the step %.10g s after %.10g s",
                            spool_sim_tout(s, i), s->step, s->t0);
            return 1;
        }
    return 0;
}

/* A derivative that is NaN or infinite at t ends the run (spool_sim_finite). */
static int finite_rhs(SpoolSim *s, double t, const double *k)
{
    return spool_sim_finite(s, t, "derivative of state", s->m->states, k, s->m->n_x);
}

/* x += h * f(t, x); 0, or 1 after a non-finite derivative */
static int euler(SpoolSim *s, double t, double h, double *x, double *d, double *k1)
{
    const SpoolModel *m = s->m;
    int i;
    spool_sim_inputs(s, t, s->u);
    m->rhs(t, x, d, s->u, s->p, k1);
    if (finite_rhs(s, t, k1) != 0)
        return 1;
    for (i = 0; i < m->n_x; i++)
        x[i] += h * k1[i];
    return 0;
}

/* classic RK4: x += h/6 (k1 + 2 k2 + 2 k3 + k4), inputs taken at each stage's time;
   0, or 1 after a non-finite stage derivative */
static int rk4(SpoolSim *s, double t, double h, double *x, double *d, double *k)
{
    const SpoolModel *m = s->m;
    const int n = m->n_x;
    double *k1 = k, *k2 = k + n, *k3 = k + 2 * n, *k4 = k + 3 * n, *xt = k + 4 * n;
    const double *u = s->u;
    const double th = t + 0.5 * h, t1 = t + h;
    int i;

    spool_sim_inputs(s, t, s->u);
    m->rhs(t, x, d, u, s->p, k1);
    if (finite_rhs(s, t, k1) != 0)
        return 1;
    for (i = 0; i < n; i++)
        xt[i] = x[i] + 0.5 * h * k1[i];
    spool_sim_inputs(s, th, s->u);
    m->rhs(th, xt, d, u, s->p, k2);
    if (finite_rhs(s, th, k2) != 0)
        return 1;
    for (i = 0; i < n; i++)
        xt[i] = x[i] + 0.5 * h * k2[i];
    m->rhs(th, xt, d, u, s->p, k3);
    if (finite_rhs(s, th, k3) != 0)
        return 1;
    for (i = 0; i < n; i++)
        xt[i] = x[i] + h * k3[i];
    spool_sim_inputs(s, t1, s->u);
    m->rhs(t1, xt, d, u, s->p, k4);
    if (finite_rhs(s, t1, k4) != 0)
        return 1;
    for (i = 0; i < n; i++)
        x[i] += h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
    return 0;
}

/* NAME_step returned a nonzero status (a state after the step or an input
   it read not finite): name the first non-finite state (the loop after the
   step does, with its message) or input here; 1 to stop, 0 with
   --allow-nonfinite or when neither is. A discrete variable is the event's
   to report (spool_sim_event: bit 1 of its result). */
static int rt_status(SpoolSim *s, double t, const double *x)
{
    const SpoolModel *m = s->m;
    int i;
    if (s->allow_nonfinite)
        return 0;
    for (i = 0; i < m->n_x; i++)
        if (!isfinite(x[i]))
            return 0;                               /* the state check below says which, at t1 */
    return spool_sim_finite(s, t, "input (read by the step)", m->inputs, s->u, m->n_u);
}

#define RT_INVALID_FMT                                                                                       \
    "the step of model '%s' from t = %.10g s to %.10g s left the region where it is valid (a reduced "   \
    "state's quasi-steady equation near a fold, or a growing mode the step damps; docs/numerics.md "     \
    "§8-9); states after it: %s"

/* NAME_step's status bit 1: the step left the region where it is valid (a
   reduced state's quasi-steady equation near a fold or its mode slowing
   below its verified bound, or a block damping a growing mode: numerics.md
   §8-9). Warned once, with the time and the states after the step; the
   steps that follow are counted (the warning at the end of the run). With
   --on-invalid fail the first one is an error instead: 1, the run stops
   before its row (the rows before it stay, in OUTPUT.partial.csv). */
static int rt_invalid(SpoolSim *s, double t, double t1, const double *x, long *n, double *t_first)
{
    const SpoolModel *m = s->m;
    char list[512];
    size_t len = 0;
    int i;
    if (!s->invalid_fail && (*n)++ > 0)
        return 0;
    *t_first = t1;
    list[0] = '\0';
    for (i = 0; i < m->n_x && len + 40 < sizeof list; i++) {
        snprintf(list + len, sizeof list - len, "%s%s = %.6g", i ? ", " : "", m->states[i].name, x[i]);
        len = strlen(list);
    }
    if (s->invalid_fail)
        spool_sim_error(s, RT_INVALID_FMT "; the run stops (--on-invalid warn lets it go on)", m->name, t, t1, list);
    else
        spool_sim_warning(s, RT_INVALID_FMT, m->name, t, t1, list);
    return s->invalid_fail;
}

/*
** The explosion rule: a step that changes a state by more than EXPLODE times
** the largest magnitude the state had at any step boundary before stops the
** run, once that magnitude has reached the state's noise floor (its absolute
** tolerance: @atol, else --atol, else 1e-8). No step that resolves the
** solution does this: an explicit step moves a state by h |f|, a few times
** its size at most where the step is stable, and a linearly implicit one by
** about its distance to the fast mode's equilibrium. A stage that evaluates a
** derivative near a pole does: 1/x with x crossing 0 lands on x = 1e-15 and
** one step moves z by 1e12 (der(z) = 1/x gave z = -5.7e11, exit 0, before).
** Below the floor a state is exempt (a state resting at 0 that starts to
** move); --allow-nonfinite turns the rule off with the non-finite checks.
*/
#define EXPLODE 1e6

/* 0, or 1 after the error naming the first state that exploded from x0 to x
   in the step ending at t1; scale[] holds the magnitudes so far */
static int check_explosion(SpoolSim *s, double t1, const double *x0, const double *x, const double *scale)
{
    const SpoolModel *m = s->m;
    int i;
    for (i = 0; i < m->n_x; i++) {
        const double floor = s->model_atol ? m->atol[i] : s->atol;
        if (scale[i] >= floor && fabs(x[i] - x0[i]) > EXPLODE * scale[i]) {
            spool_sim_error(s, "state '%s' of model '%s' jumped from %.10g to %.10g in the step of %.10g s "
                            "ending at t = %.10g s, more than %g times its largest magnitude so far (%.10g): "
                            "a derivative near a pole (a division by a value crossing zero?) or a step too "
                            "long; the run stops (--allow-nonfinite lets it go on)",
                            m->states[i].name, m->name, x0[i], x[i], s->step, t1, EXPLODE, scale[i]);
            return 1;
        }
    }
    return 0;
}

int spool_solve_fixed(SpoolSim *s, double *x, double *d)
{
    const SpoolModel *m = s->m;
    const double h = s->step;
    const long nstep = whole_steps(s->stop - s->t0, h);
    double *k = NULL;
    long n, iout = 0, next_out, ninvalid = 0;
    double t_invalid = 0;
    double u_at = NAN;                              /* the time s->u holds the inputs of */
    int rc = 1, i;

    if (check_grid(s, nstep) != 0)
        return 1;
    /* the stages, then the state before the step, every state's largest
       magnitude so far, and the state and discrete memory before the event */
    k = calloc((size_t)(8 * m->n_x + m->n_d + 1), sizeof *k);
    if (!k) {
        spool_sim_error(s, "out of memory");
        return 1;
    }
    next_out = s->nout > 0 ? output_step(s, 0) : -1;

    for (n = 1; n <= nstep; n++) {
        /* times from the step count, not by summing h, so t = stop exactly at the end */
        const double t = s->t0 + (double)(n - 1) * h;
        const double t1 = n == nstep ? s->stop : s->t0 + (double)n * h;
        int changed = 0, check = 1;               /* check: look for a non-finite state */
        double *x0 = k + 5 * m->n_x, *scale = k + 6 * m->n_x, *xe = k + 7 * m->n_x, *de = k + 8 * m->n_x;

        for (i = 0; i < m->n_x; i++) {
            const double a = fabs(x[i]);
            x0[i] = x[i];
            if (a > scale[i])                       /* fmax's result, NaN kept out too, without its call */
                scale[i] = a;
        }
        switch (m->n_x > 0 ? s->solver : SPOOL_RT) {
        case SPOOL_EULER:
            if (euler(s, t, t1 - t, x, d, k) != 0)
                goto done;
            break;
        case SPOOL_RK4:
            if (rk4(s, t, t1 - t, x, d, k) != 0)
                goto done;
            break;
        default:                                    /* SPOOL_RT: inputs sampled at the step's start */
            if (!m->rt_step)
                break;                              /* no states and no step function: events only */
            if (u_at != t)                          /* else the last step's events left them at t */
                spool_sim_inputs(s, t, s->u);
            {
                /* the status says whether a state is not finite (bit 0): the
                   states are searched for it only then (one test per step,
                   not n_x); bit 1: the step left its valid region */
                const int st = m->rt_step(t, x, d, s->u, s->p);
                check = (st & 1) != 0;
                if (check && rt_status(s, t, x) != 0)
                    goto done;
                if ((st & 2) && rt_invalid(s, t, t1, x, &ninvalid, &t_invalid) != 0)
                    goto done;
            }
            break;
        }
        for (i = 0; check && i < m->n_x && !s->allow_nonfinite; i++)
            if (!isfinite(x[i])) {
                spool_sim_error(s, "state '%s' became %g at t = %.10g s (is the step %.10g s too long "
                                "for this model?); the run stops", m->states[i].name, x[i], t1, h);
                goto done;
            }
        if (!s->allow_nonfinite && check_explosion(s, t1, x0, x, scale) != 0)
            goto done;
        /* a step function that handles its events itself leaves event() nothing to do */
        if (m->event) {
            spool_sim_inputs(s, t1, s->u);
            u_at = t1;
            memcpy(xe, x, sizeof *xe * (size_t)m->n_x);
            memcpy(de, d, sizeof *de * (size_t)m->n_d);
            changed = spool_sim_event(s, t1, x, d, s->u);
            if (changed < 0)
                goto done;
            /* a row off the output grid only where the event changed what a
               row shows, none for discrete memory alone (a 1 ms PID's) */
            if (changed && n != next_out)
                changed = spool_sim_row_changed(s, t1, xe, de, x, d, s->u);
        }
        if (n == next_out || changed) {
            /* 2 (only off the grid): spool_sim_row_changed has evaluated this row's outputs */
            if ((changed == 2 ? spool_sim_row_evaluated(s, t1, x, d) : spool_sim_row(s, t1, x, d)) != 0)
                goto done;
        }
        if (n == next_out)
            next_out = ++iout < s->nout ? output_step(s, iout) : -1;
        if ((n & 255) == 0)
            spool_sim_progress(s, t1);
    }
    rc = 0;
done:
    if (ninvalid > 1)
        spool_sim_warning(s, "%ld steps of model '%s' left the region where the step is valid, the first ending at "
                          "t = %.10g s", ninvalid, m->name, t_invalid);
    free(k);
    return rc;
}
