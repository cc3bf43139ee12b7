/*
** spool.h: the contract between generated model code and the Spool runtime.
** A generated NAME_spool.c fills one SpoolModel; the runtime drives it.
*/
#ifndef SPOOL_RUNTIME_H
#define SPOOL_RUNTIME_H

#include <stddef.h>

/* One named signal of a model, for CSV headers and input matching. */
typedef struct SpoolSignal {
    const char *name;                 /* model path, e.g. "piston.x" */
    const char *unit;                 /* SI unit text, "" when undeclared */
    const char *doc;                  /* default value or description, may be "" */
} SpoolSignal;

/*
** All vectors are plain double arrays in the order of the signal tables:
**   x  states (n_x)           d  n_d doubles: the discrete memory (discrete
**   u  inputs (n_u)              variables, previous values of when-conditions,
**   p  n_p doubles: the          next sample instants of every-blocks, held
**      tunable parameters,       relations), then the last n_work of them: the
**      then the last             solver's work area (Newton warm starts)
**      n_derived of them:     y  outputs (n_y)
**      the values derive()    w  every state, variable and output (n_w)
**      computes from them
** The generated NAME_spool.c maps them onto the structs of NAME.h: p onto
** NAME_params and NAME_derived (at p + NAME_NP), d onto NAME_discrete and
** NAME_work (at d + NAME_ND). A caller allocates n_p and n_d doubles, sets
** only the first n_p - n_derived of p (then calls derive) and writes none of
** d. Functions that take d as `double *` but are not init, event or
** event_flips write only its work area; the discrete memory they read.
*/
typedef struct SpoolModel {
    const char *name;
    int n_x, n_u, n_y, n_p, n_d, n_z, n_w;
    const SpoolSignal *states, *inputs, *outputs, *params, *vars;
    double step;                      /* h baked into rt_step(), seconds; 0 if none */
    const double *atol;               /* per-state absolute tolerance, or NULL */

    /* parameter defaults, derived values computed (p[0..n_p-1]) */
    void (*defaults)(double *p);
    /* recompute the derived values p[n_p-n_derived..n_p-1] from the tunable
       p[0..n_p-n_derived-1] after one of them was changed */
    void (*derive)(double *p);
    /* default input values at time t (used for inputs the CSV does not give) */
    void (*input_defaults)(double t, const double *p, double *u);
    /* start values of states and discrete memory at t0 */
    void (*init)(double t0, const double *u, const double *p, double *x, double *d);
    /* dx = f(t, x, d, u, p); d: its work area is written (warm starts) */
    void (*rhs)(double t, const double *x, double *d, const double *u,
                const double *p, double *dx);
    /* J[i + j*n_x] = d dx_i / d x_j  (column-major, as SUNDIALS dense) */
    void (*jac)(double t, const double *x, double *d, const double *u,
                const double *p, double *J);
    /* zero-crossing functions g[0..n_z-1] */
    void (*roots)(double t, const double *x, double *d, const double *u,
                  const double *p, double *g);
    /* apply when/every bodies whose condition became true (or whose sample
       instant is t); updates x (reinit) and d. Returns 1 if x or any
       discrete variable changed (the integrator must restart), else 0.
       The runtime calls it at t0 after init, at every root and sample
       instant (CVODE), and after every fixed step; it must find out itself
       which bodies are due (pre-values and next instants kept in d). On 1
       CVODE is restarted and a second CSV row is written at the same t.
       It iterates until nothing changes (held relations included); -1 if
       that did not happen within its bound: the run stops with an error.
       Bit 1 (2) of a result >= 0: a discrete variable is NaN or infinite
       after the instant (the run stops unless --allow-nonfinite); bit 0 is
       the change. A hand-written event may return 0 or 1 only. */
    int (*event)(double t, double *x, double *d, const double *u, const double *p);
    /* next sample instant of an every-block strictly after t; HUGE_VAL if none */
    double (*next_sample)(double t, const double *d);
    /* outputs y and all variables w (w may be NULL). Named eval_outputs, not
       outputs, because the signal table above is already called outputs. */
    void (*eval_outputs)(double t, const double *x, double *d, const double *u,
                         const double *p, double *y, double *w);
    /* one fixed real-time step of length step (NAME_step), or NULL when not
       generated; rt_step because the double step above holds its length.
       Returns 0, or nonzero when a state after the step or an input is NaN
       or infinite (the caller names which). It changes x and the work area
       of d, never the discrete memory: event() tests that (bit 1). */
    int (*rt_step)(double t, double *x, double *d, const double *u, const double *p);
    /* initial equations (0 and NULLs without): n_ieq of them, each as its
       text (name), "" and "file:line" (doc); ieq_state[k] is the index in x
       of the k-th state they released from its start value. init_check,
       called after init: 0 if init's Newton iteration converged, else 1 +
       the k of the state with the largest last correction; res[0..n_ieq-1]
       the residuals, res[n_ieq..2*n_ieq-1] the last corrections. */
    int n_ieq;
    const SpoolSignal *ieqs;
    const int *ieq_state;
    int (*init_check)(double t0, const double *u, const double *p, double *x, double *d, double *res);
    /* The conditions of the event iteration, for its message when event()
       returns -1 (it did not settle in its bound): n_cond signals, name the
       condition's text, doc its source line; the when and every blocks in
       declaration order, then the held relations. May be 0 and NULL. */
    int n_cond;
    const SpoolSignal *conds;
    /* after event() returned -1: flip[k] = 1 (flip holds n_cond) for each
       condition still changing over a few more passes; may be NULL */
    void (*event_flips)(double t, double *x, double *d, const double *u, const double *p, int *flip);
    /* Parameter bounds (@min, @max, @positive), n_p each, or NULL for none:
       p_lo[j] <= p[j] <= p_hi[j]; @positive is p_lo = the least positive
       double (4.9e-324), so that >= means > 0; -DBL_MAX/DBL_MAX: unbounded */
    const double *p_lo, *p_hi;
    /* The Jacobian over its jac_nnz structural nonzeros, compressed sparse
       column (as SUNDIALS' CSC matrices), for models emitted sparse (more
       than 16 states with a symbolic Jacobian; else 0 and NULLs): column j
       holds val[k], row rowval[k], k in colptr[j] .. colptr[j+1]-1. */
    long jac_nnz;
    void (*jac_pattern)(long *colptr, long *rowval);
    void (*jac_csc)(double t, const double *x, double *d, const double *u,
                    const double *p, double *val);
    /* How many of the n_p values of p are derived (computed by derive, not to
       be set; their signals follow the tunable ones in params), and how many
       of the n_d values of d are the work area. 0 for a model without. */
    int n_derived, n_work;
    /* n_d - n_work flags, or NULL (every slot counts): d_shown[k] is 1 if
       the outputs (eval_outputs without w) read d[k]. An event that changed
       only slots with 0 changed no output: the runtime writes no row for it
       off the output grid and does not evaluate the outputs to find out. */
    const unsigned char *d_shown;
} SpoolModel;

/* ---- runtime services (libspoolrt) ---- */

typedef enum { SPOOL_CVODE, SPOOL_EULER, SPOOL_RK4, SPOOL_RT } SpoolSolver;

typedef struct SpoolRunOptions {
    SpoolSolver solver;
    double t0, stop;                  /* seconds */
    double step;                      /* fixed step for euler/rk4; <= 0: the model's step, else 1 ms */
    double sample;                    /* output interval; <= 0: every step (fixed) or (stop - t0)/500 */
    const double *times;              /* explicit output times (overrides sample), or NULL */
    int ntimes;
    double rtol, atol;                /* CVODE; rtol <= 0: 1e-6; atol <= 0: model atol or 1e-8 */
    const char *input_csv;            /* NULL: defaults only */
    const char *output_csv;           /* NULL: stdout */
    const char *jacobians;            /* --jacobians: file of t, x and J at every output row, or NULL */
    int all;                          /* write every variable, not only outputs */
    int progress;                     /* show progress on stderr for runs > 1 s */
    const char **set_names;           /* parameter overrides name=value */
    const double *set_values;
    int nset;
    int allow_nonfinite;              /* --allow-nonfinite: write NaN/Inf rows instead of stopping */
    double max_rows;                  /* --max-rows: bound on written rows, event rows included; <= 0: default */
    int no_partial;                   /* --no-partial: a failed run keeps no OUT.partial.csv */
    int invalid_fail;                 /* --on-invalid fail: NAME_step's status bit 1 (outside its valid
                                         region) stops a --solver rt run, exit 1; 0: a warning */
    int jacobians_steps;              /* --jacobians-steps: --jacobians at every internal CVODE step
                                         (and root), not at the output rows; CVODE only */
} SpoolRunOptions;

/* Run a simulation and write the CSV. Returns 0, or 1 after printing an
   error message "spool: error: ..." to stderr. */
int spool_run(const SpoolModel *m, const SpoolRunOptions *o);

/* Command-line front end of a linked simulator: parses the options of
   `spool run` and calls spool_run. */
int spool_main(const SpoolModel *m, int argc, char **argv);

/* Real-time runner (rt.c, `spool rt`): m->rt_step on a periodic loop of the
   monotonic clock, inputs and outputs over UDP, TET statistics at the end.
   Returns the exit status: 0, 1 after an error or a failed step, 128 + the
   signal after SIGINT or SIGTERM (the statistics printed in every case). */
int spool_rt_main(const SpoolModel *m, int argc, char **argv);

#endif
