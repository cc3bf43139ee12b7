/*
** run.c: spool_run, one simulation from options to a finished CSV.
** Resolves defaults and parameter overrides, initialises the model, dispatches to a solver.
*/
#define _POSIX_C_SOURCE 200809L
#include "spoolrt.h"

#include <float.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

enum { DEFAULT_OUTPUT_ROWS = 500 };               /* CVODE rows when no --sample is given */
#define DEFAULT_MAX_ROWS 20000000L                /* rows written at most without --max-rows */

static void vreport(const char *kind, const char *fmt, va_list ap)
{
    fprintf(stderr, "spool: %s: ", kind);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
}

void spool_error(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vreport("error", fmt, ap);
    va_end(ap);
}

void spool_warning(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vreport("warning", fmt, ap);
    va_end(ap);
}

/* A message during a run first ends a progress line redrawn on the terminal. */
static void break_progress_line(SpoolSim *s)
{
    if (s->tty && s->line_open) {
        fputc('\n', stderr);
        s->line_open = 0;
    }
}

void spool_sim_error(SpoolSim *s, const char *fmt, ...)
{
    va_list ap;
    break_progress_line(s);
    va_start(ap, fmt);
    vreport("error", fmt, ap);
    va_end(ap);
}

void spool_sim_warning(SpoolSim *s, const char *fmt, ...)
{
    va_list ap;
    break_progress_line(s);
    va_start(ap, fmt);
    vreport("warning", fmt, ap);
    va_end(ap);
}

static double wall_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void spool_sim_inputs(const SpoolSim *s, double t, double *u)
{
    const SpoolModel *m = s->m;
    int i;
    if (m->n_u == 0)
        return;
    if (m->input_defaults)
        m->input_defaults(t, s->p, u);
    else
        for (i = 0; i < m->n_u; i++)
            u[i] = 0;
    if (s->table)
        spool_table_eval(s->table, m->n_u, t, u);
}

/* The Jacobian at an output row, for --jacobians. Entries the model leaves
   out are structural zeros, as in cvode.c's cv_jac. */
static int jacobian_row(SpoolSim *s, double t, const double *x, double *d)
{
    const SpoolModel *m = s->m;
    const long nn = (long)m->n_x * m->n_x;
    long i;
    for (i = 0; i < nn; i++)
        s->J[i] = 0;
    if (m->n_x > 0)
        m->jac(t, x, d, s->u, s->p, s->J);
    return spool_jacobians_row(s->jac, t, x, s->J, m->n_x);
}

int spool_sim_finite(SpoolSim *s, double t, const char *what, const SpoolSignal *sig, const double *v, int n)
{
    const SpoolModel *m = s->m;
    int i, k;
    if (s->allow_nonfinite)
        return 0;
    for (i = 0; i < n; i++)
        if (!isfinite(v[i]))
            break;
    if (i == n)
        return 0;
    spool_sim_error(s, "%s '%s' of model '%s' is %g at t = %.10g s; the run stops "
                    "(--allow-nonfinite writes such rows)", what, sig[i].name, m->name, v[i], t);
    /* the inputs at t, which the value depends on (the parameters are --list's, with --set's changes) */
    if (m->n_u > 0) {
        double *u = calloc((size_t)m->n_u, sizeof *u);
        if (u) {
            spool_sim_inputs(s, t, u);
            fprintf(stderr, "  inputs at t:");
            for (k = 0; k < m->n_u && k < 16; k++)
                fprintf(stderr, " %s = %.10g", m->inputs[k].name, u[k]);
            fprintf(stderr, "%s\n", m->n_u > 16 ? " ..." : "");
            free(u);
        }
    }
    for (k = 0; k < s->o->nset; k++)
        fprintf(stderr, "  parameter set: %s = %.10g\n", s->o->set_names[k], s->o->set_values[k]);
    return 1;
}

/* Rows written so far against the bound: a regular grid is checked before
   the run (resolve_options); event rows only show as the run goes, so once
   ROW_PROJECTION rows are written the rate so far projects the total. */
enum { ROW_PROJECTION = 100000 };

static int row_limit(SpoolSim *s, double t)
{
    double projected;
    s->rows++;
    if (s->rows > s->max_rows) {
        s->no_partial = 1;                        /* rows up to a bound are no finding to keep */
        spool_sim_error(s, "the run has written %ld rows by t = %.10g s, the bound (--max-rows %ld); "
                        "no result is written", s->rows - 1, t, s->max_rows);
        return 1;
    }
    if (s->rows >= ROW_PROJECTION && (s->rows & (s->rows - 1)) == 0 && t > s->t0) {
        projected = (double)s->rows * (s->stop - s->t0) / (t - s->t0);
        if (projected > (double)s->max_rows) {
            s->no_partial = 1;
            spool_sim_error(s, "at t = %.10g s the run has written %ld rows (event rows included); at that rate "
                            "it would write about %.3g rows up to %.10g s, more than the bound (--max-rows %ld); "
                            "no result is written", t, s->rows, projected, s->stop, s->max_rows);
            return 1;
        }
    }
    return 0;
}

int spool_sim_jacobian(SpoolSim *s, double t, const double *x, double *d)
{
    if (!s->jac || !s->o->jacobians_steps)
        return 0;
    spool_sim_inputs(s, t, s->u);
    return jacobian_row(s, t, x, d);
}

/* the row at t from s->y (with --all s->w) as evaluated for x, d */
static int row_write(SpoolSim *s, double t, const double *x, double *d)
{
    const SpoolModel *m = s->m;
    if (spool_sim_finite(s, t, "state", m->states, x, m->n_x) != 0 ||
        spool_sim_finite(s, t, "output", m->outputs, s->y, m->n_y) != 0 ||
        (s->all && spool_sim_finite(s, t, "variable", m->vars, s->w, m->n_w) != 0))
        return 1;
    if (s->jac && !s->o->jacobians_steps && jacobian_row(s, t, x, d) != 0)
        return 1;
    if (s->all ? spool_writer_row(s->out, t, s->w, m->n_w) : spool_writer_row(s->out, t, s->y, m->n_y)) {
        s->no_partial = 1;                        /* a write error: the file is not to be trusted */
        return 1;
    }
    s->written++;
    s->t_written = t;
    return 0;
}

int spool_sim_row(SpoolSim *s, double t, const double *x, double *d)
{
    if (row_limit(s, t) != 0)
        return 1;
    spool_sim_inputs(s, t, s->u);
    s->m->eval_outputs(t, x, d, s->u, s->p, s->y, s->all ? s->w : NULL);
    return row_write(s, t, x, d);
}

int spool_sim_row_evaluated(SpoolSim *s, double t, const double *x, double *d)
{
    return row_limit(s, t) != 0 || row_write(s, t, x, d) != 0;
}

/* The partial-output policy: a run that fails after writing rows (a NaN, an
   explosion, CVODE's failure, an event iteration that does not settle) keeps
   the rows up to the failure in OUT.partial.csv beside OUT, which is left as
   it was (the previous result, or nothing); the last line says so. Rows on
   standard output or a FIFO went out already; the line says how many. */
static void keep_partial(SpoolSim *s, SpoolWriter *out, int *have_out)
{
    char *kept;
    if (s->no_partial || s->o->no_partial || s->written == 0 || spool_writer_stopped())
        return;
    if (out->direct || !out->path) {
        spool_sim_error(s, "the %ld row%s up to t = %.10g s before the failure went to %s", s->written,
                        s->written == 1 ? "" : "s", s->t_written, out->path ? out->path : "standard output");
        return;
    }
    *have_out = 0;
    if (spool_writer_keep_partial(out, &kept) != 0)
        return;
    spool_sim_error(s, "the %ld row%s up to t = %.10g s before the failure %s kept in '%s'; '%s' is left as it was",
                    s->written, s->written == 1 ? "" : "s", s->t_written, s->written == 1 ? "is" : "are", kept,
                    s->o->output_csv);
    free(kept);
}

int spool_sim_event(SpoolSim *s, double t, double *x, double *d, const double *u)
{
    const SpoolModel *m = s->m;
    int r, k, n = 0;
    int *flip;
    char list[1024];
    size_t len = 0;
    if (!m->event)
        return 0;
    r = m->event(t, x, d, u, s->p);
    if (r >= 0 && (r & 2) && !s->allow_nonfinite) {
        /* bit 1: a discrete variable is NaN or infinite after the instant
           (the check NAME_step leaves to NAME_event: only the events write d) */
        spool_sim_error(s, "model '%s': a discrete variable is NaN or infinite after the event at t = %.10g s "
                        "(a when or every body assigned it); the run stops (--allow-nonfinite lets it go on)",
                        m->name, t);
        return -1;
    }
    if (r >= 0)
        return r & 1;
    list[0] = '\0';
    flip = m->n_cond > 0 && m->event_flips ? calloc((size_t)m->n_cond, sizeof *flip) : NULL;
    if (flip) {
        m->event_flips(t, x, d, u, s->p, flip);
        for (k = 0; k < m->n_cond && len + 4 < sizeof list; k++) {
            const SpoolSignal *c = &m->conds[k];
            if (!flip[k])
                continue;
            snprintf(list + len, sizeof list - len, "%s'%s'%s%s%s", n++ ? ", " : "", c->name,
                     c->doc && c->doc[0] ? " (" : "", c->doc ? c->doc : "", c->doc && c->doc[0] ? ")" : "");
            len = strlen(list);
        }
        free(flip);
    }
    spool_sim_error(s, "model '%s': the event iteration at t = %.10g s does not settle (no fixed point in its "
                    "bound of passes)%s%s", m->name, t, n ? "; still changing: " : "", list);
    return -1;
}

/* Did the event at t change what a row shows? x0 and d0 are the state and
   the discrete memory before it, x and d after, u the inputs at t. A state
   that moved shows; discrete memory only in the slots s->ev_slots lists
   (those the outputs read, m->d_shown; all of them with --all or without
   the table; the work area never), and only then are the outputs (with
   --all every variable) evaluated from d0 and from d and compared bit for
   bit. So a 1 ms PID's memory that no output reads makes no row and costs
   no evaluation. Both solvers' event-row policy (cvode.c at sample
   instants, fixed.c at every step boundary). 0, 1 for a state, 2 for an
   output, with s->y (s->w) evaluated after the event for the row. */
int spool_sim_row_changed(SpoolSim *s, double t, const double *x0, const double *d0, const double *x, double *d,
                          const double *u)
{
    const SpoolModel *m = s->m;
    const size_t nv = (size_t)(s->all ? m->n_w : m->n_y);
    const size_t nb = (size_t)m->n_y + (size_t)m->n_w;   /* spool_run allocates 2 nb + n_d */
    double *before = s->ev_rows, *after = s->ev_rows + nb, *dc = s->ev_rows + 2 * nb;
    int k;
    if (memcmp(x, x0, sizeof *x * (size_t)m->n_x) != 0)
        return 1;
    for (k = 0; k < s->n_ev_slots; k++)
        if (memcmp(&d[s->ev_slots[k]], &d0[s->ev_slots[k]], sizeof *d) != 0)
            break;
    if (k == s->n_ev_slots)
        return 0;
    memcpy(dc, d0, sizeof *dc * (size_t)m->n_d);   /* eval_outputs writes the work area */
    m->eval_outputs(t, x, dc, u, s->p, s->all ? after : before, s->all ? before : NULL);
    /* after the event: into the row's own vectors, for spool_sim_row_evaluated */
    m->eval_outputs(t, x, d, u, s->p, s->y, s->all ? s->w : NULL);
    return memcmp(before, s->all ? s->w : s->y, sizeof *before * nv) != 0 ? 2 : 0;
}

double spool_sim_tout(const SpoolSim *s, long i)
{
    if (s->times)
        return s->times[i];
    if (i == s->nout - 1)
        return s->stop;                           /* the last row lands exactly on stop */
    return s->t0 + (double)(i + 1) * s->sample;
}

/* Progress appears only once a run has taken more than a second, at most
   every half second; on a terminal one line is redrawn with \r, in a log
   a new line is written at most once per tenth of the run. */
static void progress_line(SpoolSim *s, double t, double now, const char *end)
{
    char line[160];
    double frac = (t - s->t0) / (s->stop - s->t0);
    snprintf(line, sizeof line, "spool: %s %3.0f%% (t = %.6g s of %.6g s), %.1f s elapsed",
             s->m->name, 100 * frac, t, s->stop, now - s->wall0);
    /* a redrawn line is padded so a shorter one covers the longer before it */
    if (s->tty)
        fprintf(stderr, "\r%-72s%s", line, end);
    else
        fprintf(stderr, "%s%s", line, end);
    fflush(stderr);
}

void spool_sim_progress(SpoolSim *s, double t)
{
    double now;
    int decile;
    if (!s->progress)
        return;
    now = wall_now();
    if (now - s->wall0 < 1.0 || now - s->wall_last < 0.5)
        return;
    if (!s->tty) {
        decile = (int)(10 * (t - s->t0) / (s->stop - s->t0));
        if (decile <= s->decile_last)
            return;
        s->decile_last = decile;
    }
    progress_line(s, t, now, s->tty ? "" : "\n");
    s->wall_last = now;
    s->shown = 1;
    s->line_open = s->tty;
}

/* After a finished run the last line says 100 %; after a failed one an open
   terminal line is only ended. */
static void progress_done(SpoolSim *s, int ok)
{
    if (s->shown && ok)
        progress_line(s, s->stop, wall_now(), "\n");
    else
        break_progress_line(s);
    s->line_open = 0;
}

/* Explicit output times: those after t0, strictly increasing, none after stop. */
static int resolve_times(SpoolSim *s, double **out)
{
    const SpoolRunOptions *o = s->o;
    double *t = malloc((size_t)o->ntimes * sizeof *t);
    long n = 0;
    int i;

    if (!t) {
        spool_error("out of memory");
        return 1;
    }
    for (i = 1; i < o->ntimes; i++)
        if (!(o->times[i] > o->times[i - 1])) {
            spool_error("output times must increase: %.10g follows %.10g", o->times[i], o->times[i - 1]);
            free(t);
            return 1;
        }
    for (i = 0; i < o->ntimes; i++) {
        double ti = o->times[i];
        if (!isfinite(ti) || ti < s->t0 || ti > s->stop) {
            spool_error("output time %.10g is outside the simulated span [%.10g, %.10g]",
                        ti, s->t0, s->stop);
            free(t);
            return 1;
        }
        if (ti > s->t0)                            /* the row at t0 is always written */
            t[n++] = ti;
    }
    *out = t;
    s->times = t;
    s->nout = n;
    return 0;
}

static int resolve_options(SpoolSim *s)
{
    const SpoolModel *m = s->m;
    const SpoolRunOptions *o = s->o;
    double r;

    s->solver = o->solver;
    s->allow_nonfinite = o->allow_nonfinite;
    s->invalid_fail = o->invalid_fail;
    /* the bound on rows: --max-rows, else DEFAULT_MAX_ROWS (about 2 GB of a ten-column CSV) */
    s->max_rows = o->max_rows >= 1 ? (o->max_rows < 9e18 ? (long)o->max_rows : LONG_MAX) : DEFAULT_MAX_ROWS;
    s->t0 = o->t0;
    s->stop = o->stop;
    if (!isfinite(s->t0) || !isfinite(s->stop) || !(s->stop > s->t0)) {
        spool_error("the stop time %.10g s must come after the start time %.10g s", s->stop, s->t0);
        return 1;
    }
    s->rtol = o->rtol > 0 ? o->rtol : 1e-6;
    s->model_atol = !(o->atol > 0) && m->atol != NULL;
    s->atol = o->atol > 0 ? o->atol : 1e-8;

    switch (s->solver) {
    case SPOOL_CVODE:
    case SPOOL_EULER:
    case SPOOL_RK4:
        if (m->n_x > 0 && !m->rhs) {
            spool_error("model '%s' has no right-hand side function", m->name);
            return 1;
        }
        break;
    case SPOOL_RT:
        if (!m->rt_step) {
            spool_error("model '%s' has no real-time step function (solver rt); "
                        "use euler, rk4 or cvode", m->name);
            return 1;
        }
        break;
    default:
        spool_error("unknown solver %d", (int)s->solver);
        return 1;
    }

    /* the fixed step: given, else the one baked into the model, else 1 ms */
    s->step = o->step > 0 ? o->step : m->step > 0 ? m->step : 1e-3;
    if (s->solver == SPOOL_RT) {
        /* the generated step function integrates over its own, compiled-in h */
        if (!(m->step > 0)) {
            spool_error("model '%s' does not say which step its step function takes", m->name);
            return 1;
        }
        if (o->step > 0 && fabs(o->step - m->step) > 1e-9 * m->step) {
            spool_error("the step function of model '%s' is compiled for a step of %.10g s, "
                        "not %.10g s", m->name, m->step, o->step);
            return 1;
        }
        s->step = m->step;
    }

    if (o->times && o->ntimes > 0) {
        s->sample = 0;
    } else {
        s->sample = o->sample > 0 ? o->sample
                  : s->solver == SPOOL_CVODE ? (s->stop - s->t0) / DEFAULT_OUTPUT_ROWS
                  : s->step;
        r = (s->stop - s->t0) / s->sample;
        if (!(r < (double)s->max_rows)) {
            spool_error("an output interval of %.10g s over %.10g s would write %.3g rows, more than the bound "
                        "(--max-rows %ld); nothing is written", s->sample, s->stop - s->t0, r, s->max_rows);
            return 1;
        }
        s->nout = (long)ceil(r - 1e-9 * r);       /* a last partial interval still ends on stop */
        if (s->nout < 1)
            s->nout = 1;
    }
    return 0;
}

/* --set name=value: names must be parameters of the model */
/* A parameter computed from others is recomputed by derive(): setting it
   would silently do nothing, so say which ones to set instead. */
static int check_overrides_kept(const SpoolModel *m, const SpoolRunOptions *o, const double *p)
{
    int i, j;
    for (i = 0; i < o->nset; i++)
        for (j = 0; j < m->n_p; j++)
            if (strcmp(m->params[j].name, o->set_names[i]) == 0 && !(p[j] == o->set_values[i])) {
                spool_error("parameter '%s' is computed from other parameters (%s); set those instead",
                            o->set_names[i], m->params[j].doc ? m->params[j].doc : "");
                return 1;
            }
    return 0;
}

/* Every parameter inside its declared bounds, after --set and derive(): a
   negative volume or mass would run to meaningless results. */
static int check_bounds(const SpoolModel *m, const SpoolRunOptions *o, const double *p)
{
    int j, i, set;
    char lo[48] = "", hi[48] = "";
    if (!m->p_lo || !m->p_hi)
        return 0;
    for (j = 0; j < m->n_p; j++) {
        if (p[j] >= m->p_lo[j] && p[j] <= m->p_hi[j])
            continue;
        for (i = 0, set = 0; i < o->nset; i++)
            set |= strcmp(o->set_names[i], m->params[j].name) == 0;
        if (m->p_lo[j] > 0 && nextafter(m->p_lo[j], 0) == 0)
            snprintf(lo, sizeof lo, "> 0");
        else if (m->p_lo[j] > -DBL_MAX)
            snprintf(lo, sizeof lo, ">= %.10g", m->p_lo[j]);
        if (m->p_hi[j] < DBL_MAX)
            snprintf(hi, sizeof hi, "<= %.10g", m->p_hi[j]);
        spool_error("parameter '%s' = %.10g%s%s is outside its bounds: it must be %s%s%s (%s); nothing is run",
                    m->params[j].name, p[j], m->params[j].unit[0] && strcmp(m->params[j].unit, "1") != 0 ? " " : "",
                    strcmp(m->params[j].unit, "1") != 0 ? m->params[j].unit : "", lo, lo[0] && hi[0] ? " and " : "", hi,
                    set ? "set by --set" : "computed from other parameters or its default");
        return 1;
    }
    return 0;
}

static int apply_overrides(const SpoolModel *m, const SpoolRunOptions *o, double *p)
{
    int i, j;
    for (i = 0; i < o->nset; i++) {
        for (j = 0; j < m->n_p; j++)
            if (strcmp(m->params[j].name, o->set_names[i]) == 0)
                break;
        if (j == m->n_p) {
            spool_error("model '%s' has no parameter '%s' (--list shows them)", m->name,
                        o->set_names[i]);
            return 1;
        }
        if (j >= m->n_p - m->n_derived) {          /* derive() overwrites it (spool.h) */
            spool_error("parameter '%s' is computed from other parameters (%s); set those instead",
                        o->set_names[i], m->params[j].doc ? m->params[j].doc : "");
            return 1;
        }
        if (!isfinite(o->set_values[i])) {
            spool_error("parameter '%s' cannot be set to %g", o->set_names[i], o->set_values[i]);
            return 1;
        }
        p[j] = o->set_values[i];
    }
    return 0;
}

/* calloc of at least one element, so empty vectors are valid pointers */
static double *vec(size_t n)
{
    return calloc(n ? n : 1, sizeof(double));
}

/* The initial equations' Newton iteration did not converge: say which
   state moved last and by how much, and each equation's residual. */
static int init_failed(const SpoolModel *m, double t0, const double *u, const double *p, double *x, double *d)
{
    double *res = vec(2 * m->n_ieq);
    int k, i;
    if (!res) {
        spool_error("out of memory");
        return 1;
    }
    k = m->init_check(t0, u, p, x, d, res);
    if (k > 0) {
        int xi = m->ieq_state[k - 1];
        spool_error("the initial equations did not converge from the start values: state '%s' = %.10g %s, "
                    "last Newton correction %.3g %s",
                    m->states[xi].name, x[xi], m->states[xi].unit, res[m->n_ieq + k - 1], m->states[xi].unit);
        for (i = 0; i < m->n_ieq; i++)
            fprintf(stderr, "  %s: initial equation %s: residual %.3g\n", m->ieqs[i].doc, m->ieqs[i].name, res[i]);
        fprintf(stderr, "  (the start values are the iteration's first guess: start nearer the solution)\n");
    }
    free(res);
    return k > 0;
}

int spool_run(const SpoolModel *m, const SpoolRunOptions *o)
{
    SpoolSim s;
    SpoolTable table;
    SpoolWriter out, jac;
    double *p = NULL, *x = NULL, *d = NULL, *u = NULL, *y = NULL, *w = NULL, *times = NULL, *J = NULL;
    double *ev_rows = NULL;
    int *ev_slots = NULL;
    int rc = 1, have_table = 0, have_out = 0, have_jac = 0, i;

    memset(&s, 0, sizeof s);
    s.m = m;
    s.o = o;
    s.all = o->all;
    if (!m->init || !m->eval_outputs) {
        spool_error("model '%s' lacks an init or eval_outputs function", m->name);
        return 1;
    }
    if (s.all && m->n_w > 0 && !m->vars) {
        spool_error("model '%s' has no table of variables for --all", m->name);
        return 1;
    }
    if (o->jacobians && m->n_x > 0 && !m->jac) {
        spool_error("model '%s' has no Jacobian function for --jacobians", m->name);
        return 1;
    }
    if (spool_outputs_check(o) != 0)
        return 1;
    if (o->jacobians_steps && (!o->jacobians || o->solver != SPOOL_CVODE)) {
        spool_error("--jacobians-steps needs --jacobians FILE and --solver cvode");
        return 1;
    }
    if (resolve_options(&s) != 0)
        goto done;
    if (o->times && o->ntimes > 0 && resolve_times(&s, &times) != 0)
        goto done;

    p = vec(m->n_p);
    x = vec(m->n_x);
    d = vec(m->n_d);
    u = vec(m->n_u);
    y = vec(m->n_y);
    w = vec(m->n_w);
    /* spool_sim_row_changed's values before and after an event, and d before it */
    ev_rows = vec(2 * ((size_t)m->n_y + (size_t)m->n_w) + (size_t)m->n_d);
    ev_slots = calloc((size_t)m->n_d + 1, sizeof *ev_slots);
    if (!p || !x || !d || !u || !y || !w || !ev_rows || !ev_slots) {
        spool_error("out of memory");
        goto done;
    }
    if (m->defaults)
        m->defaults(p);
    if (apply_overrides(m, o, p) != 0)
        goto done;
    if (m->derive)
        m->derive(p);
    if (check_overrides_kept(m, o, p) != 0 || check_bounds(m, o, p) != 0)
        goto done;
    s.p = p;
    s.u = u;
    s.y = y;
    s.w = w;
    s.ev_rows = ev_rows;
    /* the discrete memory a row shows (spool.h, d_shown): all of it with
       --all or without the table, never the work area */
    s.ev_slots = ev_slots;
    for (i = 0; i < m->n_d - m->n_work; i++)
        if (s.all || !m->d_shown || m->d_shown[i])
            ev_slots[s.n_ev_slots++] = i;

    if (o->input_csv) {
        if (spool_table_read(&table, m, o->input_csv) != 0)
            goto done;
        have_table = 1;
        s.table = &table;
    }
    /* the initial equations are solved before any output exists */
    if (m->init_check) {
        spool_sim_inputs(&s, s.t0, u);
        m->init(s.t0, u, p, x, d);
        if (init_failed(m, s.t0, u, p, x, d))
            goto done;
    }
    if (s.all ? spool_writer_open(&out, o->output_csv, m->vars, m->n_w)
              : spool_writer_open(&out, o->output_csv, m->outputs, m->n_y))
        goto done;
    have_out = 1;
    s.out = &out;
    if (o->jacobians) {
        J = vec((size_t)m->n_x * (size_t)m->n_x);  /* an int product overflows at 46 341 states */
        if (!J) {
            spool_error("out of memory");
            goto done;
        }
        if (spool_jacobians_open(&jac, o->jacobians, m->states, m->n_x) != 0)
            goto done;
        have_jac = 1;
        s.jac = &jac;
        s.J = J;
    }

    s.progress = o->progress;
    s.tty = isatty(STDERR_FILENO);
    s.wall0 = s.wall_last = wall_now();
    s.decile_last = -1;

    if (!m->init_check) {
        spool_sim_inputs(&s, s.t0, u);
        m->init(s.t0, u, p, x, d);
    }
    /* t0 is an event instant like any other: every-blocks sampled at t0 and
       when-conditions true from the start act before the first row */
    if (spool_sim_event(&s, s.t0, x, d, u) < 0)
        goto done;
    if (spool_sim_row(&s, s.t0, x, d) != 0)
        goto done;

    if (s.solver == SPOOL_CVODE)
        rc = spool_solve_cvode(&s, x, d);
    else
        rc = spool_solve_fixed(&s, x, d);
    progress_done(&s, rc == 0);
    if (rc != 0)
        keep_partial(&s, &out, &have_out);
    /* the side file first: the result appears only when both are complete */
    if (rc == 0 && have_jac) {
        have_jac = 0;
        rc = spool_writer_commit(&jac);
    }
    if (rc == 0) {
        have_out = 0;
        rc = spool_writer_commit(&out);
    }

done:
    if (have_jac)
        spool_writer_discard(&jac);
    if (have_out)
        spool_writer_discard(&out);
    if (have_table)
        spool_table_free(&table);
    free(J);
    free(ev_slots);
    free(ev_rows);
    free(w);
    free(y);
    free(u);
    free(d);
    free(x);
    free(p);
    free(times);
    return rc ? 1 : 0;
}
