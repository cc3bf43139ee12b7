/*
** cvode.c: offline integration with SUNDIALS CVODE (BDF, Newton, dense LU, analytic Jacobian).
** Between CVode calls it writes rows at output times and applies events at roots and sample instants.
*/
#include "spoolrt.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunlinsol/sunlinsol_klu.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunmatrix/sunmatrix_sparse.h>

#if !defined(SUNDIALS_DOUBLE_PRECISION)
#error "libspoolrt needs SUNDIALS built for double precision: model vectors are double"
#endif

enum { MAX_STEPS_PER_CALL = 100000 };             /* CVODE's default of 500 is too few for long output intervals */
enum { MAX_ROOT_STORM = 1000 };
enum { MAX_STEP_FRACTION = 100 };                /* CVODE's step at most span/100 */                   /* roots within 1e-9 of the span in a row: a sliding mode */

/* What the CVODE callbacks need; d is constant between events. */
typedef struct Cv {
    SpoolSim *s;
    const SpoolModel *m;
    double *d;
    double *u;                        /* inputs at the callback's t */
    char msg[512];                    /* CVODE's last error message */
    N_Vector y;                       /* the state vector, for cv_explain */
    int bad;                          /* first state whose derivative was not finite, or -1 */
    double bad_t, bad_v;              /* where, and its value */
    int bad_x;                        /* a state CVODE passed that was not finite itself, or -1 */
    double bad_xv;
    int big_x;                        /* the largest state in magnitude CVODE passed then */
    double big_xv;
    long *jcp, *jrv;                  /* KLU: the model's CSC pattern (jac_pattern), or NULL */
    double ok_t;                      /* the last t at which cv_rhs gave finite derivatives */
    long reinits;                     /* CVodeReInit calls, for SPOOL_CVSTATS */
    long tally[6];                    /* CVODE's counters summed over its restarts */
    int fresh;                        /* CVODE has not stepped since its last (re)start */
} Cv;

static int all_finite(const double *v, long n)
{
    long i;
    for (i = 0; i < n; i++)
        if (!isfinite(v[i]))
            return 0;
    return 1;
}

/* ---------------------------------------------------- failures, in the model's terms */

/* Keep the latest non-finite derivative the right-hand side gave, for the
   message if CVODE gives up (it first retries with smaller steps). */
static void cv_note_nonfinite(Cv *c, double t, const double *x, const double *dx)
{
    int i;
    c->bad_x = -1;
    for (i = 0; i < c->m->n_x; i++)
        if (!isfinite(x[i])) {
            c->bad_x = i;                 /* CVODE's own trial state: not the model's doing */
            c->bad_xv = x[i];
            break;
        }
    c->big_x = 0;
    for (i = 1; i < c->m->n_x; i++)
        if (fabs(x[i]) > fabs(x[c->big_x]))
            c->big_x = i;
    c->big_xv = c->m->n_x > 0 ? x[c->big_x] : 0;
    for (i = 0; i < c->m->n_x; i++)
        if (!isfinite(dx[i])) {
            c->bad = i;
            c->bad_t = t;
            c->bad_v = dx[i];
            return;
        }
}

/* The state with the largest weighted local error estimate of the last
   (failed) step, or -1 if CVODE cannot tell. */
static int cv_worst_state(void *mem, const SpoolModel *m, SUNContext ctx, double *err)
{
    N_Vector e = N_VNew_Serial((sunindextype)m->n_x, ctx), w = N_VNew_Serial((sunindextype)m->n_x, ctx);
    int i, worst = -1;
    double big = -1;
    if (e && w && CVodeGetEstLocalErrors(mem, e) == CV_SUCCESS && CVodeGetErrWeights(mem, w) == CV_SUCCESS)
        for (i = 0; i < m->n_x; i++) {
            double v = fabs(NV_Ith_S(e, i) * NV_Ith_S(w, i));
            if (!(v <= big)) {                     /* a NaN estimate is the worst */
                big = v;
                worst = i;
                *err = NV_Ith_S(e, i);
            }
        }
    if (e)
        N_VDestroy(e);
    if (w)
        N_VDestroy(w);
    return worst;
}

/* For a failed corrector: the state whose weighted derivative at CVODE's
   current point is largest (the one running away), or -1. */
static int cv_fastest_state(Cv *c, void *mem, SUNContext ctx, double t, double *rate)
{
    const SpoolModel *m = c->m;
    N_Vector f = N_VNew_Serial((sunindextype)m->n_x, ctx), w = N_VNew_Serial((sunindextype)m->n_x, ctx);
    int i, worst = -1;
    double big = -1;
    if (f && w && CVodeGetErrWeights(mem, w) == CV_SUCCESS) {
        spool_sim_inputs(c->s, t, c->u);
        m->rhs(t, N_VGetArrayPointer(c->y), c->d, c->u, c->s->p, N_VGetArrayPointer(f));
        for (i = 0; i < m->n_x; i++) {
            double v = fabs(NV_Ith_S(f, i) * NV_Ith_S(w, i));
            if (!(v <= big)) {
                big = v;
                worst = i;
                *rate = NV_Ith_S(f, i);
            }
        }
    }
    if (f)
        N_VDestroy(f);
    if (w)
        N_VDestroy(w);
    return worst;
}

/* A failed CVode call said in the model's terms: which state, at what time
   and step size; CVODE's own text follows on a second line. */
static void cv_explain(Cv *c, void *mem, SUNContext ctx, int flag, double tret)
{
    SpoolSim *s = c->s;
    const SpoolModel *m = c->m;
    char *name = CVodeGetReturnFlagName(flag);
    double tcur = tret, h = 0, err = 0;
    int k;
    CVodeGetCurrentTime(mem, &tcur);
    CVodeGetCurrentStep(mem, &h);
    if ((flag == CV_FIRST_RHSFUNC_ERR || flag == CV_REPTD_RHSFUNC_ERR || flag == CV_RHSFUNC_FAIL ||
         flag == CV_CONV_FAILURE) && c->bad >= 0 && c->bad_x >= 0)
        spool_sim_error(s, "CVODE's trial value of state '%s' of model '%s' was %g at t = %.10g s (step %.3g s): the "
                        "integration diverged, the model's functions did not fail (CVODE %s); the run stops",
                        m->states[c->bad_x].name, m->name, c->bad_xv, c->bad_t, h, name ? name : "?");
    else if ((flag == CV_FIRST_RHSFUNC_ERR || flag == CV_REPTD_RHSFUNC_ERR || flag == CV_RHSFUNC_FAIL ||
         flag == CV_CONV_FAILURE) && c->bad >= 0)
        spool_sim_error(s, "derivative of state '%s' of model '%s' is %g at t = %.10g s (CVODE %s, step %.3g s; "
                        "its trial state's largest entry %s = %g); the run stops", m->states[c->bad].name, m->name,
                        c->bad_v, c->bad_t, name ? name : "?", h, m->states[c->big_x].name, c->big_xv);
    else if (flag == CV_CONV_FAILURE && (k = cv_fastest_state(c, mem, ctx, tcur, &err)) >= 0)
        spool_sim_error(s, "CVODE %s at t = %.10g s, step %.3g s: state '%s' of model '%s' changes fastest "
                        "(derivative %.3g %s/s at %s = %.10g%s%s); the run stops",
                        name ? name : "?", tcur, h, m->states[k].name, m->name, err,
                        m->states[k].unit[0] ? m->states[k].unit : "1", m->states[k].name, NV_Ith_S(c->y, k),
                        m->states[k].unit[0] ? " " : "", m->states[k].unit);
    else if ((flag == CV_ERR_FAILURE || flag == CV_TOO_MUCH_WORK) &&
             (k = cv_worst_state(mem, m, ctx, &err)) >= 0)
        spool_sim_error(s, "CVODE %s at t = %.10g s, step %.3g s: state '%s' of model '%s' has the largest "
                        "error estimate (%.3g%s%s, at %s = %.10g%s%s); the run stops",
                        name ? name : "?", tcur, h, m->states[k].name, m->name, err,
                        m->states[k].unit[0] ? " " : "", m->states[k].unit, m->states[k].name, NV_Ith_S(c->y, k),
                        m->states[k].unit[0] ? " " : "", m->states[k].unit);
    else
        spool_sim_error(s, "CVODE %s at t = %.10g s, step %.3g s; the run stops",
                        name ? name : "?", tcur, h);
    if (c->msg[0])
        fprintf(stderr, "  CVODE: %s\n", c->msg);
    for (k = 0; k < s->o->nset; k++)
        fprintf(stderr, "  parameter set: %s = %.10g\n", s->o->set_names[k], s->o->set_values[k]);
    free(name);
}

/* A positive return value tells CVODE the failure is recoverable: it retries
   with a smaller step, which is what a NaN from a too-long trial step needs.
   Once the trial time is within rounding (64 ulps) of the last time the
   derivatives were finite, no shorter step can avoid it, and the failure is
   final (-1): der(z) = sqrt(x) with x reaching 0 at t = 1 is NaN just after
   it, and CVODE, retrying at steps of 1e-17 that cannot move t, went on to
   accept steps past it (with --times 2: exit 0, z frozen from t = 1 on). */
static int cv_rhs(sunrealtype t, N_Vector y, N_Vector ydot, void *data)
{
    Cv *c = data;
    double *dx = N_VGetArrayPointer(ydot);
    spool_sim_inputs(c->s, t, c->u);
    c->m->rhs(t, N_VGetArrayPointer(y), c->d, c->u, c->s->p, dx);
    if (all_finite(dx, c->m->n_x)) {
        c->ok_t = t;
        return 0;
    }
    cv_note_nonfinite(c, t, N_VGetArrayPointer(y), dx);
    return fabs(t - c->ok_t) <= 64 * DBL_EPSILON * fabs(t) ? -1 : 1;
}

static int cv_jac(sunrealtype t, N_Vector y, N_Vector fy, SUNMatrix J, void *data,
                  N_Vector tmp1, N_Vector tmp2, N_Vector tmp3)
{
    Cv *c = data;
    long n = (long)c->m->n_x;
    (void)fy;
    (void)tmp1;
    (void)tmp2;
    (void)tmp3;
    /* SUNDIALS dense storage is column-major with leading dimension n,
       exactly the J[i + j*n_x] layout of the contract; entries the model
       leaves out are structural zeros */
    if (SUNMatZero(J) != 0)
        return -1;
    spool_sim_inputs(c->s, t, c->u);
    c->m->jac(t, N_VGetArrayPointer(y), c->d, c->u, c->s->p, SM_DATA_D(J));
    return all_finite(SM_DATA_D(J), n * n) ? 0 : 1;
}

static int cv_check(Cv *c, int flag, const char *call);
static int cv_null(Cv *c, const void *p, const char *call);

/* The sparse Jacobian for KLU: the model's CSC pattern and its values. */
static int cv_jac_sparse(sunrealtype t, N_Vector y, N_Vector fy, SUNMatrix J, void *data,
                         N_Vector tmp1, N_Vector tmp2, N_Vector tmp3)
{
    Cv *c = data;
    long n = (long)c->m->n_x, k;
    sunindextype *cp = SUNSparseMatrix_IndexPointers(J), *rv = SUNSparseMatrix_IndexValues(J);
    (void)fy;
    (void)tmp1;
    (void)tmp2;
    (void)tmp3;
    for (k = 0; k <= n; k++)
        cp[k] = (sunindextype)c->jcp[k];
    for (k = 0; k < c->m->jac_nnz; k++)
        rv[k] = (sunindextype)c->jrv[k];
    spool_sim_inputs(c->s, t, c->u);
    c->m->jac_csc(t, N_VGetArrayPointer(y), c->d, c->u, c->s->p, SUNSparseMatrix_Data(J));
    return all_finite(SUNSparseMatrix_Data(J), c->m->jac_nnz) ? 0 : 1;
}

/* Rule: CVODE's linear solver is KLU on the model's CSC Jacobian when the
   model was emitted sparse and has at least SPOOL_KLU_MIN states (measured:
   docs/numerics.md §6), dense LU otherwise; SPOOL_LINSOL=dense or klu in the
   environment overrides the choice (for that measurement). */
enum { SPOOL_KLU_MIN = 32 };

static int setup_linear_solver(Cv *c, void *mem, N_Vector y, SUNContext ctx, SUNMatrix *A, SUNLinearSolver *LS)
{
    const SpoolModel *m = c->m;
    const sunindextype n = (sunindextype)m->n_x;
    const char *force = getenv("SPOOL_LINSOL");
    int klu = m->jac_csc && m->jac_pattern && m->jac_nnz > 0 && m->n_x >= SPOOL_KLU_MIN;
    if (force && strcmp(force, "dense") == 0)
        klu = 0;
    else if (force && strcmp(force, "klu") == 0)
        klu = m->jac_csc && m->jac_pattern && m->jac_nnz > 0;
    if (klu) {
        c->jcp = calloc((size_t)m->n_x + 1, sizeof *c->jcp);
        c->jrv = calloc((size_t)m->jac_nnz + 1, sizeof *c->jrv);
        if (cv_null(c, c->jcp, "allocating the Jacobian pattern") || cv_null(c, c->jrv, "allocating the Jacobian pattern"))
            return 1;
        m->jac_pattern(c->jcp, c->jrv);
        *A = SUNSparseMatrix(n, n, (sunindextype)m->jac_nnz, CSC_MAT, ctx);
        if (cv_null(c, *A, "SUNSparseMatrix"))
            return 1;
        *LS = SUNLinSol_KLU(y, *A, ctx);
        if (cv_null(c, *LS, "SUNLinSol_KLU"))
            return 1;
        if (cv_check(c, CVodeSetLinearSolver(mem, *LS, *A), "CVodeSetLinearSolver"))
            return 1;
        return cv_check(c, CVodeSetJacFn(mem, cv_jac_sparse), "CVodeSetJacFn");
    }
    *A = SUNDenseMatrix(n, n, ctx);
    if (cv_null(c, *A, "SUNDenseMatrix"))
        return 1;
    *LS = SUNLinSol_Dense(y, *A, ctx);
    if (cv_null(c, *LS, "SUNLinSol_Dense"))
        return 1;
    if (cv_check(c, CVodeSetLinearSolver(mem, *LS, *A), "CVodeSetLinearSolver"))
        return 1;
    /* without an analytic Jacobian CVODE falls back to difference quotients */
    return m->jac && cv_check(c, CVodeSetJacFn(mem, cv_jac), "CVodeSetJacFn");
}

static int cv_roots(sunrealtype t, N_Vector y, sunrealtype *g, void *data)
{
    Cv *c = data;
    spool_sim_inputs(c->s, t, c->u);
    c->m->roots(t, N_VGetArrayPointer(y), c->d, c->u, c->s->p, g);
    return 0;
}

/* CVODE's messages: warnings are passed on, errors kept for the one line
   that reports the failed call. */
static void cv_message(int code, const char *module, const char *function, char *msg, void *data)
{
    Cv *c = data;
    if (code == CV_WARNING) {
        spool_sim_warning(c->s, "%s: %s: %s", module, function, msg);
        return;
    }
    snprintf(c->msg, sizeof c->msg, "%s", msg);
}

static int cv_check(Cv *c, int flag, const char *call)
{
    char *name;
    if (flag >= 0)
        return 0;
    name = CVodeGetReturnFlagName(flag);
    spool_sim_error(c->s, "CVODE: %s failed (%s)%s%s", call, name ? name : "?",
                    c->msg[0] ? ": " : "", c->msg);
    free(name);
    return 1;
}

static int cv_null(Cv *c, const void *p, const char *call)
{
    if (p)
        return 0;
    spool_sim_error(c->s, "CVODE: %s failed (out of memory?)", call);
    return 1;
}

/* The next sample instant of the model's every-blocks. An output time
   within a few ulps of it moves onto it: t0 + 6*0.05 and 3*0.1 differ in the
   last bit and should make one instant, and the model must see its own. */
static double next_sample(const SpoolModel *m, double t, const double *d, double *tout)
{
    double ts = m->next_sample ? m->next_sample(t, d) : HUGE_VAL;
    if (fabs(ts - *tout) <= 8 * DBL_EPSILON * fabs(*tout))
        *tout = ts;
    return ts;
}

/* The contract wants a later instant; anything else would stall the loop. */
static void bad_sample(SpoolSim *s, double t, double ts)
{
    spool_sim_error(s, "model '%s': next_sample(%.17g) returned %.17g, which is not later",
                    s->m->name, t, ts);
}

/* ---------------------------------------------------------------- n_x == 0 */

/* The side of zero g is on; 0 is a side of its own: a held relation
   x > 0 changes both where x reaches 0 (x >= 0) and where it leaves it. */
static int side(double g)
{
    return (g > 0) - (g < 0);
}

static int any_crossed(const double *g0, const double *g1, int n)
{
    int i;
    for (i = 0; i < n; i++)
        if (side(g0[i]) != side(g1[i]))
            return 1;
    return 0;
}

/* The first t in (lo, hi] where some g changes side with respect to g0 (at
   lo), by bisection down to adjacent doubles. g1 holds g at hi and is left
   at the returned time; g0 may be overwritten (the caller recomputes it). */
static double bisect_roots(Cv *c, double *x, double lo, double hi, double *g0, double *g1)
{
    const SpoolModel *m = c->m;
    for (;;) {
        double mid = lo + 0.5 * (hi - lo);
        if (!(mid > lo && mid < hi))
            break;
        spool_sim_inputs(c->s, mid, c->u);
        m->roots(mid, x, c->d, c->u, c->s->p, g1);
        if (any_crossed(g0, g1, m->n_z))
            hi = mid;
        else
            lo = mid;
    }
    spool_sim_inputs(c->s, hi, c->u);
    m->roots(hi, x, c->d, c->u, c->s->p, g1);
    /* a function that passes through 0 at hi (t - 0.237) leaves it at the
       next double: one event there, not one on 0 and one just after */
    {
        double t2 = nextafter(hi, HUGE_VAL);
        int i, zero = 0, through = 1;
        for (i = 0; i < m->n_z; i++)
            zero |= g1[i] == 0 && side(g0[i]) != 0;
        if (zero) {
            spool_sim_inputs(c->s, t2, c->u);
            m->roots(t2, x, c->d, c->u, c->s->p, g0);
            for (i = 0; i < m->n_z; i++)
                if (g1[i] == 0 && g0[i] == 0)
                    through = 0;
            if (through) {
                memcpy(g1, g0, sizeof *g1 * (size_t)m->n_z);
                return t2;
            }
            spool_sim_inputs(c->s, hi, c->u);
        }
    }
    return hi;
}

/* A model without states: outputs at the output times, events at sample
   instants and where a zero-crossing function of t and u changes sign. */
static int solve_algebraic(SpoolSim *s, double *x, double *d)
{
    const SpoolModel *m = s->m;
    const int nz = m->roots ? m->n_z : 0;
    double *g0 = calloc((size_t)(nz + 1), sizeof *g0);
    double *g1 = calloc((size_t)(nz + 1), sizeof *g1);
    double t = s->t0;
    long iout = 0;
    int rc = 1;
    Cv c;

    c.s = s;
    c.m = m;
    c.d = d;
    c.u = s->u;
    c.msg[0] = '\0';
    c.bad = -1;
    c.y = NULL;
    if (!g0 || !g1) {
        spool_sim_error(s, "out of memory");
        goto done;
    }
    if (nz) {
        spool_sim_inputs(s, t, c.u);
        m->roots(t, x, d, c.u, s->p, g0);
    }
    while (t < s->stop) {
        double tout = iout < s->nout ? spool_sim_tout(s, iout) : s->stop;
        double ts = next_sample(m, t, d, &tout);
        double target = ts < tout ? ts : tout;
        int root = 0, at_out, at_sample;

        if (!(ts > t)) {
            bad_sample(s, t, ts);
            goto done;
        }

        if (nz) {
            spool_sim_inputs(s, target, c.u);
            m->roots(target, x, d, c.u, s->p, g1);
            if (any_crossed(g0, g1, nz)) {
                target = bisect_roots(&c, x, t, target, g0, g1);
                root = 1;
            }
        }
        t = target;
        at_out = iout < s->nout && t >= tout;     /* a root just past zero may step over tout by an ulp */
        at_sample = t == ts;
        if (at_out || root || at_sample) {
            if (spool_sim_row(s, t, x, d) != 0)
                goto done;
        }
        if ((root || at_sample) && m->event) {
            int ev;
            spool_sim_inputs(s, t, c.u);
            ev = spool_sim_event(s, t, x, d, c.u);
            if (ev < 0 || (ev && spool_sim_row(s, t, x, d) != 0))
                goto done;
        }
        if (at_out)
            iout++;
        if (nz) {
            spool_sim_inputs(s, t, c.u);
            m->roots(t, x, d, c.u, s->p, g0);
        }
        spool_sim_progress(s, t);
    }
    rc = 0;
done:
    free(g1);
    free(g0);
    return rc;
}

/* ---------------------------------------------------------------- CVODE */

/* CVODE's counters since its last (re)start, added to c->tally: steps,
   right-hand sides, Jacobians, linear setups, error-test and convergence
   failures. */
static void cv_count(Cv *c, void *mem)
{
    long v[6] = { 0, 0, 0, 0, 0, 0 };
    int k;
    CVodeGetNumSteps(mem, &v[0]);
    CVodeGetNumRhsEvals(mem, &v[1]);
    CVodeGetNumJacEvals(mem, &v[2]);
    CVodeGetNumLinSolvSetups(mem, &v[3]);
    CVodeGetNumErrTestFails(mem, &v[4]);
    CVodeGetNumNonlinSolvConvFails(mem, &v[5]);
    for (k = 0; k < 6; k++)
        c->tally[k] += v[k];
}

/* Restart CVODE at t from y: order 1, a first step from its own estimate. */
static int cv_reinit(Cv *c, void *mem, double t, N_Vector y)
{
    cv_count(c, mem);
    c->reinits++;
    c->fresh = 1;
    return cv_check(c, CVodeReInit(mem, t, y), "CVodeReInit");
}

/* SPOOL_CVSTATS set in the environment: CVODE's counters over the run on
   standard error, for measuring what a model's events cost. */
static void cv_stats(Cv *c, void *mem)
{
    if (!getenv("SPOOL_CVSTATS"))
        return;
    cv_count(c, mem);
    fprintf(stderr, "spool: CVODE: %ld steps, %ld right-hand sides, %ld Jacobians, %ld setups, "
            "%ld error-test and %ld convergence failures, %ld restarts\n",
            c->tally[0], c->tally[1], c->tally[2], c->tally[3], c->tally[4], c->tally[5], c->reinits);
}

typedef struct Side Side;
static int leave_zero(Cv *c, Side *sd, double *t, double *x, double *d, int *moved);

/* After CVODE (re)starts at t: while an event where a function leaves zero
   changes something, write the row after it and restart there (bounded:
   each pass needs a function that is 0 at the new restart). */
static int restart_off_zero(Cv *c, void *mem, Side *sd, double *t, double *x, double *d, N_Vector y)
{
    int pass, moved;
    for (pass = 0; pass < 8; pass++) {
        if (leave_zero(c, sd, t, x, d, &moved) != 0)
            return 1;
        if (!moved)
            return 0;
        if (spool_sim_row(c->s, *t, x, d) != 0 || cv_reinit(c, mem, *t, y))
            return 1;
    }
    return 0;
}

/* Scratch of the crossing-side search. */
struct Side {
    int *dir;                         /* CVODE's rootsfound: +1 rising, -1 falling, 0 */
    double *g;
    double *f;                        /* n_x: the derivatives, for leave_zero */
    N_Vector ytry;
    N_Vector wt;                      /* CVODE's error weights, for history_holds */
};

/* Does every function CVODE reports crossed have the sign of its crossing? */
static int on_side(const double *g, const int *dir, int n)
{
    int k;
    for (k = 0; k < n; k++)
        if ((dir[k] > 0 && !(g[k] > 0)) || (dir[k] < 0 && !(g[k] < 0)))
            return 0;
    return 1;
}

/* Is some zero-crossing function exactly 0 at t (after an event that
   changed nothing)? */
static int stays_zero(Cv *c, Side *sd, double t, double *x, double *d)
{
    int k;
    spool_sim_inputs(c->s, t, c->u);
    c->m->roots(t, x, d, c->u, c->s->p, sd->g);
    for (k = 0; k < c->m->n_z; k++)
        if (sd->g[k] == 0)
            return 1;
    return 0;
}

/* What an event instant had before its event: state, discrete memory,
   zero-crossing functions and derivatives, to tell what the event changed
   (a row shows it where spool_sim_row_changed says so). */
typedef struct Before {
    double *x, *d, *g, *f;
} Before;

static void before_event(Cv *c, double t, const double *x, double *d, Before *b)
{
    const SpoolModel *m = c->m;
    memcpy(b->x, x, sizeof *x * (size_t)m->n_x);
    memcpy(b->d, d, sizeof *d * (size_t)m->n_d);
    if (m->roots && m->n_z > 0)
        m->roots(t, x, d, c->u, c->s->p, b->g);   /* what CVODE holds as g at t */
    m->rhs(t, x, d, c->u, c->s->p, b->f);
}

/*
** May CVODE go on from its history after an event at the sample instant t
** (CVODE's stop time, where its step ends; never a root) that changed d but
** left x alone? Its history (the Nordsieck array of x and its scaled
** derivatives) stays a valid past of x; what the event can break is
**   - its g at t: a function whose side the event moved (0 being a side of
**     its own) would give a false or lost root in the next step; a
**     function 0 before and after, such as the force of an open clutch, is
**     one CVODE no longer watches;
**   - the derivative: a jump of x' over the next step of h (the one CVODE
**     has chosen) adds about h*(x'_after - x'_before) to the local error
**     estimate; up to a tenth of the tolerance (weighted RMS) the next step
**     passes its error test as if nothing happened, while a larger jump (a
**     PID's new valve command on a valve spool of a few grams: 1e4 times the
**     tolerance at h = 1e-4 s) fails it until CVODE gives up, and needs the
**     restart. A relation switched where its branches agree (abs(w) at
**     w = 0, a kink) keeps the history.
** The error test still controls every later step, so keeping is a matter of
** cost, not of accuracy.
*/
static int history_holds(Cv *c, void *mem, Side *sd, double t, double *x, double *d, const Before *b)
{
    const SpoolModel *m = c->m;
    double h = 0, jump = 0, size = 0, *w, *f = N_VGetArrayPointer(sd->ytry);
    int k;
    spool_sim_inputs(c->s, t, c->u);
    if (m->roots && m->n_z > 0) {
        m->roots(t, x, d, c->u, c->s->p, sd->g);
        for (k = 0; k < m->n_z; k++)
            if (side(sd->g[k]) != side(b->g[k]))
                return 0;
    }
    if (CVodeGetCurrentStep(mem, &h) != CV_SUCCESS || CVodeGetErrWeights(mem, sd->wt) != CV_SUCCESS)
        return 0;
    m->rhs(t, x, d, c->u, c->s->p, f);
    w = N_VGetArrayPointer(sd->wt);
    for (k = 0; k < m->n_x; k++) {
        double e = (f[k] - b->f[k]) * w[k], v = f[k] * w[k];
        jump += e * e;
        size += v * v;
    }
    jump = sqrt(jump / m->n_x);
    size = sqrt(size / m->n_x);
    return isfinite(jump) && jump <= c->s->rtol * size && fabs(h) * jump <= 0.1;
}

/*
** A zero-crossing function exactly 0 where CVODE starts or restarts (x = 0
** at t0 under sign(x); a reinit(v, 0)) is one CVODE watches only from its
** first nonzero value on: it would leave zero unreported, and a held
** relation (x > 0) keep the value it had at 0. Look ahead along x' by 1, 2,
** 4, ... ulps of the span, up to 1e-9 of it: at the first point where such a
** function has left zero, run the event there (the state by explicit Euler
** over that dt). If it changes something, that point becomes the restart:
** t, x moved, *moved set; else nothing moves. d is the caller's.
*/
static int leave_zero(Cv *c, Side *sd, double *t, double *x, double *d, int *moved)
{
    SpoolSim *s = c->s;
    const SpoolModel *m = c->m;
    const int nz = m->n_z, nx = m->n_x;
    double *xt = N_VGetArrayPointer(sd->ytry), span = s->stop - s->t0, dt;
    int k, i, any = 0, ev;
    *moved = 0;
    spool_sim_inputs(s, *t, c->u);
    m->roots(*t, x, d, c->u, s->p, sd->g);
    for (k = 0; k < nz; k++)
        any |= (sd->dir[k] = sd->g[k] == 0);
    if (!any)
        return 0;
    m->rhs(*t, x, d, c->u, s->p, sd->f);
    for (dt = span * DBL_EPSILON; dt <= 1e-9 * span; dt *= 2) {
        double tt = *t + dt;
        int left = 0;
        if (!(tt > *t))
            continue;
        for (i = 0; i < nx; i++)
            xt[i] = x[i] + dt * sd->f[i];
        spool_sim_inputs(s, tt, c->u);
        m->roots(tt, xt, d, c->u, s->p, sd->g);
        for (k = 0; k < nz; k++)
            left |= sd->dir[k] && sd->g[k] != 0;
        if (!left)
            continue;
        ev = spool_sim_event(s, tt, xt, d, c->u);
        if (ev < 0)
            return 1;
        if (ev) {
            *t = tt;
            memcpy(x, xt, sizeof *x * (size_t)nx);
            *moved = 1;
        }
        return 0;
    }
    return 0;
}

/*
** CVODE's root lies within its tolerance of the crossing, on either side
** of it or on zero, so g there can still give the relation its old value
** (x > 0.5 false at x = 0.5 exactly) and the event would be lost. The
** crossing's direction is known (rootsfound), so the event instant moves
** forward along CVODE's own interpolant, within the step it took and the
** fuzz CVodeGetDky allows past it, by 1, 2, 4, ... ulps of t, to the first
** point where every crossed function has its new sign: the state the
** event sees agrees with the crossing. t and x are left alone when no
** such point is found (the event is then evaluated at CVODE's root).
*/
static int cross_side(Cv *c, void *mem, Side *sd, double *t, double *x)
{
    const SpoolModel *m = c->m;
    const int nz = m->n_z;
    double tn, hu, tmax, dt, *xt = N_VGetArrayPointer(sd->ytry);
    int k;
    if (cv_check(c, CVodeGetRootInfo(mem, sd->dir), "CVodeGetRootInfo"))
        return 1;
    spool_sim_inputs(c->s, *t, c->u);
    m->roots(*t, x, c->d, c->u, c->s->p, sd->g);
    if (on_side(sd->g, sd->dir, nz))
        return 0;
    if (CVodeGetCurrentTime(mem, &tn) < 0 || CVodeGetLastStep(mem, &hu) < 0)
        return 0;
    tmax = tn + 50 * DBL_EPSILON * (fabs(tn) + fabs(hu));   /* half of CVodeGetDky's fuzz */
    dt = fabs(*t) * DBL_EPSILON > DBL_MIN ? fabs(*t) * DBL_EPSILON : DBL_MIN;
    for (k = 0; k < 1100; k++, dt *= 2) {
        double tt = *t + dt < tmax ? *t + dt : tmax;
        if (!(tt > *t) || CVodeGetDky(mem, tt, 0, sd->ytry) < 0)
            return 0;
        spool_sim_inputs(c->s, tt, c->u);
        m->roots(tt, xt, c->d, c->u, c->s->p, sd->g);
        if (on_side(sd->g, sd->dir, nz)) {
            *t = tt;
            memcpy(x, xt, sizeof *x * (size_t)m->n_x);
            return 0;
        }
        if (tt >= tmax)
            return 0;
    }
    return 0;
}

/* The rows at the output times before tr that the first step after a
   (re)start passed on its way to a root at tr, interpolated (CV_NORMAL
   would have written them the same way). */
static int out_rows(Cv *c, void *mem, Side *sd, double tr, long *iout)
{
    SpoolSim *s = c->s;
    double *xt = N_VGetArrayPointer(sd->ytry);
    while (*iout < s->nout && spool_sim_tout(s, *iout) < tr) {
        double to = spool_sim_tout(s, *iout);
        if (cv_check(c, CVodeGetDky(mem, to, 0, sd->ytry), "CVodeGetDky") || spool_sim_row(s, to, xt, c->d) != 0)
            return 1;
        spool_sim_progress(s, to);
        (*iout)++;
    }
    return 0;
}

/*
** --jacobians-steps: CVode(target, CV_NORMAL) taken one internal step at a
** time (CV_ONE_STEP), the Jacobian written at each step's end, so the file
** follows the trajectory CVODE resolved (a fold VDPOL crosses between two
** output rows is in it). The steps are those CV_NORMAL takes: a step past
** target is interpolated back to it (CVodeGetDky), as CV_NORMAL does, and a
** target the last step already passed is interpolated without a step.
** Returns CVode's flag, or JAC_WRITE_FAILED after the writer's error.
*/
#define JAC_WRITE_FAILED (-1000)

static int cv_steps(Cv *c, void *mem, double target, N_Vector y, double *x, double *tret)
{
    for (;;) {
        sunrealtype tcur = 0;
        int flag;
        if (CVodeGetCurrentTime(mem, &tcur) == CV_SUCCESS && tcur >= target && tcur > *tret) {
            flag = CVodeGetDky(mem, target, 0, y);
            *tret = target;
            return flag;
        }
        flag = CVode(mem, target, y, tret, CV_ONE_STEP);
        if (flag < 0 || flag == CV_TOO_CLOSE)
            return flag;
        if (spool_sim_jacobian(c->s, *tret, x, c->d) != 0)
            return JAC_WRITE_FAILED;
        if (flag != CV_SUCCESS)
            return flag;                            /* a root or the stop time: as CV_NORMAL returns them */
        if (*tret >= target) {
            flag = CVodeGetDky(mem, target, 0, y);
            *tret = target;
            return flag;
        }
    }
}

/* CVode(target, CV_NORMAL), or with --jacobians-steps one internal step at a time (cv_steps). */
static int cv_advance(Cv *c, void *mem, double target, N_Vector y, double *x, double *tret)
{
    return c->s->o->jacobians_steps ? cv_steps(c, mem, target, y, x, tret) : CVode(mem, target, y, tret, CV_NORMAL);
}

/*
** The loop lands on three kinds of instants:
**   output times     reached with CV_NORMAL, i.e. interpolated from CVODE's
**                    history, so the output grid does not change the solution;
**   sample instants  of every-blocks, from m->next_sample; CVODE may not step
**                    across them (a stop time), since the block changes d there;
**   roots            of m->roots, located by CVODE.
** At a root a row is written, then m->event runs; only when it reports a
** change is CVODE reinitialised and a second row written at the same time
** with the values after the event (a held relation that switched changes
** the derivatives). At a sample instant m->event runs, and CVODE is
** reinitialised only when the event made a state jump or moved a
** zero-crossing function to another side: a change of discrete memory
** alone makes the right-hand side discontinuous at a step boundary CVODE
** lands on (the stop time), which its error test handles, and CVODE's
** history of x and its g at t stay valid (a 1 ms PID would otherwise
** restart it every millisecond). A sample instant writes the rows before
** and after its event only at an output time or where a state jumped.
** Events that change nothing keep the integrator's history, so a run with
** only such events takes the very steps an uninterrupted CVODE run takes.
*/
int spool_solve_cvode(SpoolSim *s, double *x, double *d)
{
    const SpoolModel *m = s->m;
    const sunindextype n = (sunindextype)m->n_x;
    SUNContext ctx = NULL;
    N_Vector y = NULL, abstol = NULL;
    SUNMatrix A = NULL;
    SUNLinearSolver LS = NULL;
    void *mem = NULL;
    Cv c;
    Side sd;
    Before sb;
    double t = s->t0, tstop = NAN;                /* tstop: the stop time CVODE holds, NAN if none */
    double storm_t = s->t0;                       /* start of the current run of close roots */
    long storm_n = 0;
    long iout = 0;
    int rc = 1, flag, i;

    if (m->n_x == 0)
        return solve_algebraic(s, x, d);

    c.s = s;
    c.m = m;
    c.d = d;
    c.u = NULL;
    c.msg[0] = '\0';
    c.bad = -1;
    c.bad_x = -1;
    c.y = NULL;
    c.jcp = c.jrv = NULL;
    c.ok_t = NAN;
    c.reinits = 0;
    c.fresh = 1;
    memset(c.tally, 0, sizeof c.tally);
    c.u = calloc((size_t)(m->n_u + 1), sizeof *c.u);
    sd.dir = calloc((size_t)(m->n_z + 1), sizeof *sd.dir);
    sd.g = calloc((size_t)(m->n_z + 1), sizeof *sd.g);
    sd.f = calloc((size_t)(m->n_x + 1), sizeof *sd.f);
    sd.ytry = NULL;
    sd.wt = NULL;
    sb.x = calloc((size_t)m->n_x + 1, sizeof *sb.x);
    sb.f = calloc((size_t)m->n_x + 1, sizeof *sb.f);
    sb.d = calloc((size_t)m->n_d + 1, sizeof *sb.d);
    sb.g = calloc((size_t)m->n_z + 1, sizeof *sb.g);
    if (cv_null(&c, c.u, "allocating inputs") || cv_null(&c, sd.dir, "allocating roots") ||
        cv_null(&c, sd.g, "allocating roots") || cv_null(&c, sd.f, "allocating roots") ||
        cv_null(&c, sb.x, "allocating event scratch") || cv_null(&c, sb.d, "allocating event scratch") ||
        cv_null(&c, sb.g, "allocating event scratch") || cv_null(&c, sb.f, "allocating event scratch"))
        goto done;

    flag = SUNContext_Create(NULL, &ctx);
    if (flag != 0) {
        spool_sim_error(s, "CVODE: SUNContext_Create failed (%d)", flag);
        goto done;
    }
    /* y wraps x: after every CVode call x holds the state at the returned t */
    y = N_VMake_Serial(n, x, ctx);
    if (cv_null(&c, y, "N_VMake_Serial"))
        goto done;
    c.y = y;
    sd.ytry = N_VNew_Serial(n, ctx);
    if (cv_null(&c, sd.ytry, "N_VNew_Serial"))
        goto done;
    sd.wt = N_VNew_Serial(n, ctx);
    if (cv_null(&c, sd.wt, "N_VNew_Serial"))
        goto done;
    mem = CVodeCreate(CV_BDF, ctx);
    if (cv_null(&c, mem, "CVodeCreate"))
        goto done;
    if (cv_check(&c, CVodeSetErrHandlerFn(mem, cv_message, &c), "CVodeSetErrHandlerFn"))
        goto done;
    if (cv_check(&c, CVodeInit(mem, cv_rhs, s->t0, y), "CVodeInit"))
        goto done;
    if (cv_check(&c, CVodeSetUserData(mem, &c), "CVodeSetUserData"))
        goto done;
    if (s->model_atol) {
        abstol = N_VNew_Serial(n, ctx);
        if (cv_null(&c, abstol, "N_VNew_Serial"))
            goto done;
        for (i = 0; i < m->n_x; i++)
            NV_Ith_S(abstol, i) = m->atol[i];
        flag = CVodeSVtolerances(mem, s->rtol, abstol);
    } else {
        flag = CVodeSStolerances(mem, s->rtol, s->atol);
    }
    if (cv_check(&c, flag, "setting tolerances"))
        goto done;
    if (m->n_z > 0 && m->roots &&
        cv_check(&c, CVodeRootInit(mem, m->n_z, cv_roots), "CVodeRootInit"))
        goto done;
    /* a zero-crossing function that is 0 where CVODE restarts is no mistake
       of the model: reinit(v, 0) at a stick leaves v*dir at 0 until it slips */
    if (m->n_z > 0 && m->roots && cv_check(&c, CVodeSetNoInactiveRootWarn(mem), "CVodeSetNoInactiveRootWarn"))
        goto done;
    if (setup_linear_solver(&c, mem, y, ctx, &A, &LS))
        goto done;
    if (cv_check(&c, CVodeSetMaxNumSteps(mem, MAX_STEPS_PER_CALL), "CVodeSetMaxNumSteps"))
        goto done;
    /* a step at most 1/MAX_STEP_FRACTION of the span: with the first step
       no longer bounded by the first output time, a model whose derivatives
       are 0 (a stuck mass) takes steps growing 10000 times, 10 times, ...
       and a zero-crossing function of time that crosses and comes back
       within one of them (F0 sin(2 pi t) > Fc) is never seen */
    if (cv_check(&c, CVodeSetMaxStep(mem, (s->stop - s->t0) / MAX_STEP_FRACTION), "CVodeSetMaxStep"))
        goto done;

    if (m->n_z > 0 && m->roots && restart_off_zero(&c, mem, &sd, &t, x, d, y) != 0)
        goto done;
    while (t < s->stop) {
        double tout = iout < s->nout ? spool_sim_tout(s, iout) : s->stop;
        double ts = next_sample(m, t, d, &tout);
        double target = ts < tout ? ts : tout, tret = t;
        int at_out, at_sample, root;

        if (!(ts > t)) {
            bad_sample(s, t, ts);
            goto done;
        }

        /* a model with sample clocks always runs under a stop time: the next
           instant, or the end of the run once the next instant lies beyond it
           (CVODE 6.4 cannot clear a stop time, and one left behind the current
           t makes the next CVode call fail) */
        if (ts < HUGE_VAL) {
            double want = ts <= s->stop ? ts : s->stop;
            if (!(want == tstop)) {
                if (cv_check(&c, CVodeSetStopTime(mem, want), "CVodeSetStopTime"))
                    goto done;
                tstop = want;
            }
        }
        c.msg[0] = '\0';
        if (c.fresh) {
            /* the first step after a (re)start: CVODE's estimate of it looks
               at the first target, so the output grid would change it; one
               step towards the next instant the model itself sets (its stop
               time, or the end of the run) makes it a matter of the model
               and the tolerances, then the loop goes on as before */
            double far = !isnan(tstop) ? tstop : s->stop;
            c.fresh = 0;
            flag = CVode(mem, far, y, &tret, CV_ONE_STEP);
            if (flag >= 0 && flag != CV_TOO_CLOSE && s->o->jacobians_steps && spool_sim_jacobian(s, tret, x, d) != 0)
                goto done;
            if (flag == CV_SUCCESS) {
                if (!(tret < target))
                    flag = cv_advance(&c, mem, target, y, x, &tret);   /* interpolated: target lies in the step */
                else
                    t = tret;
            }
            if (flag == CV_ROOT_RETURN && tret > target) {
                if (out_rows(&c, mem, &sd, tret, &iout) != 0)
                    goto done;
                tout = iout < s->nout ? spool_sim_tout(s, iout) : s->stop;
            }
            if (flag == CV_SUCCESS && tret < target) {
                spool_sim_progress(s, t);
                continue;
            }
        } else
            flag = cv_advance(&c, mem, target, y, x, &tret);
        if (flag == JAC_WRITE_FAILED)
            goto done;
        if (flag == CV_TOO_CLOSE) {
            /* target lies within rounding of t (a root just before a sample
               instant, say): the state cannot move, so take it as reached
               and restart CVODE there */
            tret = target;
            if (cv_reinit(&c, mem, tret, y))
                goto done;
            tstop = NAN;
            flag = CV_SUCCESS;
        }
        if (flag < 0) {
            cv_explain(&c, mem, ctx, flag, tret);
            goto done;
        }
        if (flag == CV_TSTOP_RETURN) {
            tstop = NAN;                            /* CVODE drops a stop time once reached */
            if (tret == t)
                continue;                           /* a stop time met again at the instant just handled */
        }
        t = tret;
        root = flag == CV_ROOT_RETURN;
        if (root && cross_side(&c, mem, &sd, &t, x) != 0)
            goto done;
        /* held relations switch only at events: a relation whose new branch
           drives its function straight back (Coulomb friction at rest) is a
           sliding mode, and its roots crowd together without end (Zeno) */
        if (root) {
            if (t - storm_t > 1e-9 * (s->stop - s->t0)) {
                storm_t = t;
                storm_n = 0;
            } else if (++storm_n >= MAX_ROOT_STORM) {
                spool_sim_error(s, "model '%s': %d zero crossings within %.3g s at t = %.10g s: a relation switches "
                                "back and forth (a sliding mode, such as Coulomb friction at rest); model the mode "
                                "it slides in (a stick state) instead", m->name, MAX_ROOT_STORM, t - storm_t, t);
                goto done;
            }
        }
        at_sample = t == ts;
        at_out = iout < s->nout && (t == tout || (root && t > tout));   /* a root moved onto its new side */
        if (at_out || root) {
            if (spool_sim_row(s, t, x, d) != 0)
                goto done;
        }
        if ((root || at_sample) && m->event) {
            int ev, jumped, keep, shown;
            spool_sim_inputs(s, t, c.u);
            before_event(&c, t, x, d, &sb);
            ev = spool_sim_event(s, t, x, d, c.u);
            if (ev < 0)
                goto done;
            if (ev) {
                jumped = memcmp(x, sb.x, sizeof *x * (size_t)m->n_x) != 0;
                /* only at a sample instant, CVODE's stop time, where its
                   internal step ends: a root lies inside CVODE's last step,
                   whose end (past the root) was integrated with the relation
                   the event just switched; kept there, the rig's integrator
                   failed its error test down to 7e-11 s steps at 2.5 ms */
                keep = !jumped && !root && history_holds(&c, mem, &sd, t, x, d, &sb);
                /* rows: before and after the event where it changed what a
                   row shows, none for discrete memory alone; at a root or an
                   output time the row before is written already, so that
                   instant has its one row even when nothing shown changed */
                spool_sim_inputs(s, t, c.u);
                shown = spool_sim_row_changed(s, t, sb.x, sb.d, x, d, c.u);
                if (!root && !at_out && shown && spool_sim_row(s, t, sb.x, sb.d) != 0)
                    goto done;
                if (shown && spool_sim_row(s, t, x, d) != 0)
                    goto done;
                if (!keep) {
                    if (cv_reinit(&c, mem, t, y))
                        goto done;
                    tstop = NAN;                    /* set it again for the restarted integrator */
                    if (m->roots && restart_off_zero(&c, mem, &sd, &t, x, d, y) != 0)
                        goto done;
                }
            } else if (root && stays_zero(&c, &sd, t, x, d)) {
                /* a crossed function that stays 0 (abs(w) once w is held at
                   0): CVODE would stop on it ("root found at and very near
                   t"); restarted, it ignores it until it leaves zero */
                if (cv_reinit(&c, mem, t, y))
                    goto done;
                tstop = NAN;
                if (restart_off_zero(&c, mem, &sd, &t, x, d, y) != 0)
                    goto done;
            }
        }
        if (at_out)
            iout++;
        /* a crossing whose function stayed at 0 can lie past more than one
           output time when moved onto its new side: those rows are the one at t */
        while (iout < s->nout && spool_sim_tout(s, iout) < t)
            iout++;
        spool_sim_progress(s, t);
    }
    rc = 0;

done:
    if (mem)
        cv_stats(&c, mem);
    free(c.jcp);
    free(c.jrv);
    if (LS)
        SUNLinSolFree(LS);
    if (A)
        SUNMatDestroy(A);
    if (abstol)
        N_VDestroy(abstol);
    if (mem)
        CVodeFree(&mem);
    if (sd.wt)
        N_VDestroy(sd.wt);
    if (sd.ytry)
        N_VDestroy(sd.ytry);
    if (y)
        N_VDestroy(y);
    if (ctx)
        SUNContext_Free(&ctx);
    free(sb.f);
    free(sb.g);
    free(sb.d);
    free(sb.x);
    free(sd.f);
    free(sd.g);
    free(sd.dir);
    free(c.u);
    return rc;
}
