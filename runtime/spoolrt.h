/*
** spoolrt.h: internal interfaces between the files of libspoolrt.
** Sections are named after the file that implements them; generated code never includes this.
*/
#ifndef SPOOLRT_H
#define SPOOLRT_H

#include <stdio.h>

#include "spool.h"

#if defined(__GNUC__)
#define SPOOL_PRINTF_LIKE(f, a) __attribute__((format(printf, f, a)))
#else
#define SPOOL_PRINTF_LIKE(f, a)
#endif

/* ------------------------------------------------------------------ csv.c */

/* An input CSV, read whole: nrow samples of ncol value columns. */
typedef struct SpoolTable {
    const char *path;                 /* for messages */
    int nrow, ncol;
    double *time;                     /* nrow, strictly increasing */
    double *val;                      /* nrow * ncol, row-major */
    int *col;                         /* per model input: its value column, or -1 */
} SpoolTable;

/* Read and check path against m's inputs. Returns 0, or 1 after an error message. */
int spool_table_read(SpoolTable *tab, const SpoolModel *m, const char *path);
/* Overwrite the inputs the table provides with their values at t (linear,
   clamped at both ends); other entries of u are left alone. */
void spool_table_eval(const SpoolTable *tab, int n_u, double t, double *u);
void spool_table_free(SpoolTable *tab);

/* An output CSV being written. With a path it goes to a temporary file that
   is renamed onto the path by spool_writer_commit, so the path only ever
   holds a complete result. */
typedef struct SpoolWriter {
    FILE *f;
    const char *path;                 /* NULL: stdout */
    char *tmp;                        /* temporary file name, NULL for stdout or a direct write */
    char *target;                     /* what is renamed onto: path, or the end of its symbolic links */
    int direct;                       /* a FIFO, character device or /dev/ name: written in place */
} SpoolWriter;

/* Refuse (1 after an error) an output that is an input or the other output:
   the run's files compared after symbolic links (dev and inode when they exist). */
int spool_outputs_check(const SpoolRunOptions *o);

/* SIGINT, SIGTERM and SIGHUP remove the registered temporary files and end
   the process by the signal (spool_main installs it); register/unregister
   are done by spool_writer_create, commit and discard */
void spool_writer_signals(void);
void spool_writer_register(char *tmp);
void spool_writer_unregister(const char *tmp);
int spool_writer_stopped(void);

/* the temporary file (or stdout) without a header; spool_writer_open adds the CSV header */
int spool_writer_create(SpoolWriter *w, const char *path);
int spool_writer_open(SpoolWriter *w, const char *path, const SpoolSignal *sig, int n);
int spool_writer_row(SpoolWriter *w, double t, const double *v, int n);
/* The text printf("%.10g", v) gives (a result row's value), into b (24 bytes
   are enough, no NUL written): its length, or 0 where printf itself must
   print v (NaN, infinity, within 1e-6 of a rounding tie in the tenth digit,
   and every fraction where long double has fewer than 64 mantissa bits). */
int spool_format_10g(char *b, double v);
int spool_writer_commit(SpoolWriter *w);            /* 0, or 1 after an error message */
void spool_writer_discard(SpoolWriter *w);          /* remove the temporary file */
/* The name the rows of a failed run are kept under: PATH with ".partial"
   before a ".csv" ending, else appended (fresh, or NULL without memory). */
char *spool_partial_name(const char *path);
/* A failed run's rows: the temporary file closed and renamed to
   spool_partial_name(target); the path itself is left as it was. 0, or 1
   after an error (the temporary then removed). */
int spool_writer_keep_partial(SpoolWriter *w, char **kept);

/* The --jacobians file, written through a SpoolWriter like a result:
     # spool jacobians n=N
     # states NAME_1 ... NAME_N
     t x_1 ... x_N J_11 J_21 ... J_NN        one line per output row
   J column-major (J[i + j*N] = d dx_i / d x_j, as SpoolModel.jac fills it),
   every number %.17g, separated by one blank. */
int spool_jacobians_open(SpoolWriter *w, const char *path, const SpoolSignal *states, int n);
int spool_jacobians_row(SpoolWriter *w, double t, const double *x, const double *J, int n);

/* ------------------------------------------------------------------ run.c */

/* One simulation in progress: the options resolved, the model's vectors and
   the output schedule. Solvers receive it and write rows through it. */
typedef struct SpoolSim {
    const SpoolModel *m;
    const SpoolRunOptions *o;
    SpoolSolver solver;
    double t0, stop;
    double step;                      /* resolved fixed step (fixed solvers) */
    double rtol, atol;                /* resolved scalar tolerances (CVODE) */
    int model_atol;                   /* use m->atol per state */
    const double *p;                  /* parameters after overrides and derive */
    const SpoolTable *table;          /* input CSV, or NULL */
    SpoolWriter *out;
    SpoolWriter *jac;                 /* --jacobians, or NULL */
    double *J;                        /* n_x * n_x scratch for it */
    /* output schedule: times[0..nout-1], or the grid t0 + (i+1)*sample whose last point is stop */
    const double *times;
    double sample;
    long nout;
    double *u, *y, *w;                /* scratch for rows */
    double *ev_rows;                  /* scratch for spool_sim_row_changed */
    int *ev_slots, n_ev_slots;        /* the slots of d it compares (spool_run) */
    int all;
    /* progress */
    int progress, tty, shown;
    int line_open;                    /* a \r-redrawn progress line awaits its newline */
    double wall0, wall_last;          /* seconds on the monotonic clock */
    int decile_last;
    /* safety: see spool_sim_finite and spool_sim_row */
    int allow_nonfinite;
    long rows, max_rows;              /* rows written (all files' rows count once), their bound */
    /* the partial-output policy (spool_run): a run that fails after written rows
       keeps them in OUT.partial.csv, unless the failure is the row bound or a write error */
    long written;                     /* result rows written, the last at t_written */
    double t_written;
    int no_partial;
    int invalid_fail;                 /* --on-invalid fail: a step outside its valid region stops the run */
} SpoolSim;

void spool_error(const char *fmt, ...) SPOOL_PRINTF_LIKE(1, 2);
void spool_warning(const char *fmt, ...) SPOOL_PRINTF_LIKE(1, 2);
/* messages during a run: like spool_error, but they end a progress line first */
void spool_sim_error(SpoolSim *s, const char *fmt, ...) SPOOL_PRINTF_LIKE(2, 3);
void spool_sim_warning(SpoolSim *s, const char *fmt, ...) SPOOL_PRINTF_LIKE(2, 3);
/* inputs at t: the model's defaults, overwritten by the CSV columns */
void spool_sim_inputs(const SpoolSim *s, double t, double *u);
/* --jacobians-steps: the Jacobian row at an internal CVODE step (t, x); 0 (also
   without the option), or 1 after a write error */
int spool_sim_jacobian(SpoolSim *s, double t, const double *x, double *d);
/* write one output row for the state x, d at t; 0, or 1 after an error */
int spool_sim_row(SpoolSim *s, double t, const double *x, double *d);
/* 0 if v[0..n-1] are finite (or --allow-nonfinite), else 1 after an error
   naming the first non-finite entry (what: "state", "output", "derivative of
   state", ...), the time and the model's inputs at t */
int spool_sim_finite(SpoolSim *s, double t, const char *what, const SpoolSignal *sig, const double *v, int n);
/* the i-th output time after t0, i in [0, nout) */
double spool_sim_tout(const SpoolSim *s, long i);
/* m->event at t with the inputs u (at t): 1 if it changed x or d, 0 if not,
   -1 after an error message naming the conditions that keep changing when
   the event iteration did not settle */
int spool_sim_event(SpoolSim *s, double t, double *x, double *d, const double *u);
/* the row at t for x, d whose outputs (with --all variables) are already in
   s->y (s->w): after spool_sim_row_changed returned 2; 0, or 1 after an error */
int spool_sim_row_evaluated(SpoolSim *s, double t, const double *x, double *d);
/* Did the event at t, which took the state x0 and discrete memory d0 to x
   and d (inputs u at t), change what a row shows (a state, an output, with
   --all a variable)? 0 if not, 1 if a state moved, 2 if an output did
   (s->y and s->w then hold the values after the event, as spool_sim_row
   would evaluate them): the rows written at event instants */
int spool_sim_row_changed(SpoolSim *s, double t, const double *x0, const double *d0, const double *x, double *d,
                          const double *u);
/* report that simulated time t has been reached */
void spool_sim_progress(SpoolSim *s, double t);

/* ---------------------------------------------------------------- cvode.c */

/* Integrate from s->t0 (row and initial event already done) to s->stop. */
int spool_solve_cvode(SpoolSim *s, double *x, double *d);

/* ---------------------------------------------------------------- fixed.c */

/* Euler, RK4 or the model's own step function, at s->step. */
int spool_solve_fixed(SpoolSim *s, double *x, double *d);

#endif
