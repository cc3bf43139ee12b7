/*
** compare.h: golden-output regression: read result CSVs, compare a run with a reference inside
** a tolerance tube, plot them as SVG and write an HTML report. Sections follow the files.
*/
#ifndef COMPARE_H
#define COMPARE_H

#include "spoolc.h"

/* Exit codes of spool diff, plot and golden. */
enum { CMP_PASS = 0, CMP_FAIL = 1, CMP_BAD_INPUT = 2 };

/* -------------------------------------------------------------- table.c */

#include "table.h"                                /* the reader, shared with compiler/verify.c */

/* ----------------------------------------------------------- tolerance.c */

/* The tolerance of one signal: the tube is abs + rel*|ref| wide in value
   and time_tol in time; nrmse < 0: no bound on the NRMSE. */
typedef struct Tol {
    double abs, rel, time_tol, nrmse;
    int ignore;                                   /* not compared */
    int nrmse_mean;                               /* the bound is on RMSE/|mean of REF| (the DCT paper's form), not RMSE/range */
} Tol;

/* One line of a tolerance file: a glob and the keys it sets. */
typedef struct TolRule {
    const char *glob;
    Tol set;                                      /* the values of the keys in mask */
    unsigned mask;                                /* TOL_* bits */
    long line;
} TolRule;
enum { TOL_ABS = 1, TOL_REL = 2, TOL_TIME = 4, TOL_NRMSE = 8, TOL_IGNORE = 16, TOL_NRMSE_BY = 32 };

typedef struct TolSet {
    TolRule *rule;
    int nrule, cap;
} TolSet;

/* Read a tolerance file (docs/regression.md) into ts. 0, or CMP_BAD_INPUT
   after a "path:line:col: error:" message. */
int tol_read(Arena *a, const char *path, TolSet *ts);
/* The tolerance of signal name: base, then every rule whose glob matches,
   in file order (a later line wins for the keys it sets), then the
   command line's keys (over in its mask). */
Tol tol_for(const TolSet *ts, const char *name, Tol base, const TolRule *over);
/* Does glob (with * and ?) match the whole of name? */
int tol_glob(const char *glob, const char *name);

/* --------------------------------------------------------------- tube.c */

/* The instants of two tables merged: u runs over the union of both files'
   instants (equal within eps), each with the rows each file has there. */
typedef struct Align {
    long n;                                       /* instants in the union */
    double *t;
    long *ref_a, *ref_b;                          /* REF's rows at t: a..b; -1: none, see ref_seg */
    long *run_a, *run_b;                          /* RUN's rows, or the segment a -> a+1 (run_b = -1) */
    double *run_w;                                /* interpolation weight of row a+1 when run_b < 0 */
    long ncommon;                                 /* instants present in both files */
    double t0, t1;                                /* the span both files cover */
} Align;

/* The verdict on one signal. */
typedef struct SigResult {
    const char *name;
    int jref, jrun;                               /* columns; jrun -1: missing in RUN */
    Tol tol;
    int pass;
    int nan_run, nan_ref;                         /* a NaN or infinity was met (at worst_t) */
    long outside;                                 /* instants with RUN outside the tube */
    long checked;                                 /* instants checked */
    double worst_ratio;                           /* largest |deviation| / tolerance */
    double worst_t, worst_dev, worst_tol;         /* where, how far outside the band, the tolerance there */
    double nrmse;                                 /* RMSE / (max - min of REF), on common instants */
    double rmse, rmse_mean;                       /* RMSE, and RMSE / |mean of REF| (the DCT paper's) */
    long nrmse_n;
    int nrmse_ok;
} SigResult;

/* Per-instant arrays tube_signal fills for a plot (each al->n long). */
typedef struct TubeTrace {
    double *lo, *hi;                              /* the tube: band -+ tolerance */
    double *ref, *run;                            /* REF and RUN after the event at each instant */
    double *dev;                                  /* RUN's distance outside the band (signed) */
    double *tol;                                  /* the tolerance there */
} TubeTrace;

/* Merge the instants of ref and run. 0, or CMP_BAD_INPUT (no common span). */
int tube_align(const Table *ref, const Table *run, Align *al);
void tube_align_free(Align *al);
/* Compare column r->jref of ref with r->jrun of run under r->tol; fills r.
   With tr, also the per-instant trace (arrays allocated here, see tube_trace_free). */
void tube_signal(const Table *ref, const Table *run, const Align *al, SigResult *r, TubeTrace *tr);
void tube_trace_free(TubeTrace *tr);

/* --------------------------------------------------------------- plot.c */

/* One panel of a plot: up to three curves over the same instants. */
typedef struct PlotPanel {
    const char *title;
    long n;
    const double *t;
    const double *ref, *run;                      /* NULL: not drawn */
    const double *lo, *hi;                        /* the tube, NULL: none */
    const char *ref_label, *run_label;
    const char *tube_label;                       /* NULL: "tube" */
    double mark_t;                                /* a vertical marker (the worst instant), NAN: none */
} PlotPanel;

/* z as XML text (&, <, >, " escaped). */
void plot_xml_text(FILE *f, const char *z);
/* Write panels stacked into one SVG document, width x (height per panel)
   pixels; t0..t1 is the time axis (t0 == t1: the panels' span). */
void plot_svg(FILE *f, const PlotPanel *p, int npanel, int width, int height, double t0, double t1);

/* --------------------------------------------------------------- html.c */

/* Write DIR/index.html (self-contained: the SVGs inline, no script) and
   DIR/NAME.svg for each signal shown; span_ok 0: RUN does not cover REF's
   time span. 0, or 1 after an error message. */
int html_report(const char *dir, const char *refpath, const char *runpath, const Table *ref,
                const Table *run, const Align *al, SigResult *res, int nres, int all, int span_ok);

/* ---------------------------------------------------------------- cmd.c */

/* spool diff, spool plot, and the comparison of spool golden (main.c). */
int cmp_diff(Arena *a, const Args *o);
int cmp_plot(Arena *a, const Args *o);
/* spool golden: run the model through pipeline (main.c's, with o->cmd set
   to CMD_RUN and the output to a temporary file), then compare or update. */
int cmp_golden(Arena *a, Args *o, int (*pipeline)(Arena *, const Args *));

#endif
