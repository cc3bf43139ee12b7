/*
** verify.c: how far the generated real-time step is from CVODE. Reads the two result CSVs of a
** verification run (driver_verify_runs) and computes the NRMSE of every state and output.
*/
#include "spoolc.h"
#include "table.h"                                /* compare/table.c, the reader of spool diff */

#include <math.h>

/*
** NRMSE_i = sqrt(mean over the common instants of (run - ref)^2) / scale_i,
** the DCT paper's validation metric with a floor on its denominator:
** scale_i is the largest of the reference's range (max - min; its magnitude
** max |ref| if it is constant), the signal's @nominal, and for a state (or a
** signal that is an alias of one) its absolute tolerance. A short horizon
** may see a signal cover a sliver of its operating range, the range of the
** DCT metric, which @nominal states; and a signal whose range lies under its
** absolute tolerance is rounding noise that the reference cannot resolve
** (numerics.md, the verification). What the scale was is kept in by[i].
** A non-finite value of the run makes the signal's NRMSE infinite.
*/
int verify_compare(const char *ref_path, const char *run_path, VerifyResult *r)
{
    Table ref, run;
    int i, rc = 1;
    long j, k;

    if (table_read_two(ref_path, &ref, run_path, &run) != 0)
        return 1;
    r->rows = 0;
    r->worst = -1;
    for (i = 0; i < r->n; i++) {
        int cr = table_col(&ref, r->name[i]), cu = table_col(&run, r->name[i]);
        const double *tref = ref.col[ref.tcol], *trun = run.col[run.tcol];
        double lo = INFINITY, hi = -INFINITY, big = 0, sum = 0;
        int m = 0;
        if (cr < 0 || cu < 0 || cr == ref.tcol || cu == run.tcol) {
            diag_plain_error("internal error: signal '%s' missing from a verification result", r->name[i]);
            goto done;
        }
        for (j = 0, k = 0; j < ref.nrow && k < run.nrow;) {
            double tr, tu, tol;
            while (j + 1 < ref.nrow && tref[j + 1] == tref[j])
                j++;                              /* of an event's rows, the one after it */
            while (k + 1 < run.nrow && trun[k + 1] == trun[k])
                k++;
            tr = tref[j];
            tu = trun[k];
            tol = 1e-9 * fmax(fabs(tr), 1e-3);
            if (tr < tu - tol) {
                j++;
                continue;
            }
            if (tu < tr - tol) {
                k++;
                continue;
            }
            {
                double x = ref.col[cr][j], y = run.col[cu][k];
                lo = fmin(lo, x);
                hi = fmax(hi, x);
                big = fmax(big, fabs(x));
                sum += isfinite(y) ? (y - x) * (y - x) : INFINITY;
                m++;
            }
            j++;
            k++;
        }
        if (m == 0) {
            diag_plain_error("internal error: no common instants in the verification results");
            goto done;
        }
        r->rows = m;
        r->rmse[i] = sqrt(sum / m);
        r->scale[i] = hi > lo ? hi - lo : big;
        r->by[i] = hi > lo ? 'r' : 'm';
        if (r->nominal[i] > r->scale[i]) {
            r->scale[i] = r->nominal[i];
            r->by[i] = 'n';
        }
        if (r->atol[i] > r->scale[i]) {
            r->scale[i] = r->atol[i];
            r->by[i] = 'a';
        }
        if (!(r->scale[i] > 0)) {
            r->scale[i] = 1;                      /* 0 throughout, no floor: the error itself */
            r->by[i] = '1';
        }
        r->nrmse[i] = r->rmse[i] / r->scale[i];
        if (!(r->nrmse[i] == r->nrmse[i]))
            r->nrmse[i] = INFINITY;
        if (i >= r->judged && (r->worst < 0 || r->nrmse[i] > r->nrmse[r->worst]))
            r->worst = i;
    }
    rc = 0;
done:
    table_free(&ref);
    table_free(&run);
    return rc;
}

/* The step of eo run and compared with CVODE into r, in a temporary
   directory of its own. 0 ok, 1 after an error. */
static int verify_run(Arena *a, const Schedule *s, const EmitOptions *eo, const char *path, double horizon,
                      const char *input, VerifyResult *r)
{
    char *dir = driver_tempdir(a);
    int rc = 1;
    if (!dir)
        return 1;
    if (driver_verify_runs(a, s, eo, path, dir, horizon, input, r) == 0)
        rc = r->failed ? 0 : verify_compare(arena_printf(a, "%s/reference.csv", dir),
                                            arena_printf(a, "%s/step.csv", dir), r);
    if (driver_remove_tree(dir) != 0)
        fprintf(stderr, "spool: warning: cannot remove temporary directory '%s'\n", dir);
    return rc;
}

/* The root of v's class in the union-find cls. */
static int class_root(int *cls, int v)
{
    while (cls[v] != v) {
        cls[v] = cls[cls[v]];
        v = cls[v];
    }
    return v;
}

/* x or -x, x a state or an algebraic variable: x's index, else -1. */
static int signed_var_of(const FlatSystem *fs, const Expr *e)
{
    if (e->kind == EX_NEG)
        e = e->a[0];
    return e->kind == EX_VAR && (fs->vars[e->var].kind == VK_STATE || fs->vars[e->var].kind == VK_ALG) ? e->var : -1;
}

/*
** The classes of variables that are one signal up to sign: alias
** elimination's (alias_of) and the equations x = y, x = -y that it keeps
** (an output that reads a state, output W: J = W_cl; not der(x) = y, not a
** parameter's value). cls[v] is v's class.
*/
static int *signal_classes(Arena *a, const FlatSystem *fs)
{
    int *cls = arena_alloc(a, sizeof *cls * (size_t)(fs->nvars + 1)), i;
    for (i = 0; i < fs->nvars; i++)
        cls[i] = i;
    for (i = 0; i < fs->nvars; i++)
        if (fs->vars[i].alias_of >= 0)
            cls[class_root(cls, i)] = class_root(cls, fs->vars[i].alias_of);
    for (i = 0; i < fs->neqs; i++) {
        int x = signed_var_of(fs, fs->eqs[i].lhs), y = signed_var_of(fs, fs->eqs[i].rhs);
        if (!fs->eqs[i].removed && x >= 0 && y >= 0)
            cls[class_root(cls, x)] = class_root(cls, y);
    }
    for (i = 0; i < fs->nvars; i++)
        cls[i] = class_root(cls, i);
    return cls;
}

/* The states and outputs of s, the signals a verification compares. */
void verify_signals(Arena *a, const Schedule *s, VerifyResult *r)
{
    const FlatSystem *fs = s->fs;
    double *nom = arena_alloc(a, sizeof *nom * (size_t)(fs->nvars + 1));
    double *tol = arena_alloc(a, sizeof *tol * (size_t)(fs->nvars + 1));
    int *cls = signal_classes(a, fs), i;
    memset(r, 0, sizeof *r);
    for (i = 0; i < fs->nvars; i++)
        nom[i] = tol[i] = 0;
    for (i = 0; i < fs->nvars; i++) {                 /* per class: the largest @nominal, its state's atol */
        const FlatVar *v = &fs->vars[i];
        int c = cls[i];
        nom[c] = fmax(nom[c], v->nominal);
        if (v->kind == VK_STATE)
            tol[c] = fmax(tol[c], v->atol > 0 ? v->atol : 1e-8);   /* the runtime's default atol */
    }
    r->n = s->nstates + fs->noutputs;
    r->name = arena_alloc(a, sizeof *r->name * (size_t)(r->n + 1));
    r->nrmse = arena_alloc(a, sizeof *r->nrmse * (size_t)(r->n + 1));
    r->rmse = arena_alloc(a, sizeof *r->rmse * (size_t)(r->n + 1));
    r->scale = arena_alloc(a, sizeof *r->scale * (size_t)(r->n + 1));
    r->nominal = arena_alloc(a, sizeof *r->nominal * (size_t)(r->n + 1));
    r->atol = arena_alloc(a, sizeof *r->atol * (size_t)(r->n + 1));
    r->by = arena_alloc(a, (size_t)(r->n + 1));
    for (i = 0; i < s->nstates; i++) {
        r->name[i] = fs->vars[s->states[i]].name;
        r->nominal[i] = nom[cls[s->states[i]]];
        r->atol[i] = tol[cls[s->states[i]]];
    }
    for (i = 0; i < fs->noutputs; i++) {
        r->name[s->nstates + i] = fs->outputs[i].name;
        r->nominal[s->nstates + i] = nom[cls[fs->outputs[i].var]];
        r->atol[s->nstates + i] = tol[cls[fs->outputs[i].var]];
    }
    r->nstates = s->nstates;
    r->judged = fs->noutputs ? s->nstates : 0;    /* what the model delivers: its outputs, else its states */
    r->worst = -1;
}

/* The groups of eo with every state of group from made implicit; NULL if
   none is in from. */
static int *groups_without(Arena *a, const Schedule *s, const int *group, int from)
{
    int *g = arena_alloc(a, sizeof *g * (size_t)(s->nstates + 1)), i, any = 0;
    for (i = 0; i < s->nstates; i++) {
        g[i] = group[i] == from ? GROUP_IMPLICIT : group[i];
        any |= group[i] == from;
    }
    return any ? g : NULL;
}

/*
** The verification of NAME_step: the step against CVODE over the reference
** horizon; above the tolerance, the same with the explicit states made
** implicit and with the reduced ones made implicit, so the report can say
** which group's choice the error comes from. Runs on the schedules as
** derived, before parameter hoisting, which moves parameter-only work out of
** the step without changing what it computes.
*/
int verify_step(Arena *a, FlatSystem *fs, const Schedule *s, const EmitOptions *eo, const char *path, double horizon,
                const char *input, Verification *v)
{
    static const int from[2] = {GROUP_EXPLICIT, GROUP_REDUCED};
    int k;

    verify_signals(a, s, &v->main);
    if (verify_run(a, s, eo, path, horizon, input, &v->main) != 0)
        return 1;
    v->nalt = 0;
    if (!verify_exceeds(v))
        return 0;
    for (k = 0; k < 2; k++) {
        int *g = groups_without(a, s, eo->group, from[k]);
        EmitOptions alt = *eo;
        VerifyResult *r = &v->alt[v->nalt];
        if (!g)
            continue;
        alt.group = g;
        alt.rt = sched_build_rt(fs, s, g);
        if (diag_errors())
            return 1;
        alt.plan = rtplan_build(a, s, &alt);
        verify_signals(a, s, r);
        if (verify_run(a, s, &alt, path, horizon, input, r) != 0)
            return 1;
        v->alt_from[v->nalt++] = from[k];
    }
    return 0;
}

int verify_exceeds(const Verification *v)
{
    return v->main.failed || (v->main.worst >= 0 && !(v->main.nrmse[v->main.worst] <= v->tol));
}

static const char *const verify_group[] = {"explicit", "implicit", "reduced"};   /* ORDER GROUP */

/* What signal i's RMSE was divided by: "range 0.00072", "nominal 1e+06". */
static const char *scale_text(Arena *a, const VerifyResult *r, int i)
{
    const char *by = r->by[i] == 'r' ? "range" : r->by[i] == 'm' ? "magnitude" : r->by[i] == 'n' ? "nominal" :
                     r->by[i] == 'a' ? "atol" : "1";
    return r->by[i] == '1' ? "1" : arena_printf(a, "%s %.3g", by, r->scale[i]);
}

/* "0.75 % (piston.x: RMSE 3.1e-06 / range 0.00072)", or how the run failed. */
static const char *worst_text(Arena *a, const VerifyResult *r)
{
    int w = r->worst;
    if (r->failed)
        return "the step's run failed";
    if (w < 0)
        return "nothing to compare";
    return arena_printf(a, "worst NRMSE %.3g %% (%s: RMSE %.3g / %s)", 100 * r->nrmse[w], r->name[w], r->rmse[w],
                        scale_text(a, r, w));
}

void verify_print(FILE *f, Arena *a, const Verification *v, double step, int full)
{
    const VerifyResult *r = &v->main;
    const char *what = arena_printf(a, "the %g s step against CVODE (rtol 1e-8) from 0 to %g s, %d instants: %s, limit %g %%",
                                    step, r->stop, r->rows, worst_text(a, r), 100 * v->tol);
    int i;
    if (full)
        fprintf(f, "verification: %s%s\n", what, verify_exceeds(v) ? " (above it)" : "");
    else
        fprintf(f, "spool: %s: verification: %s%s\n", v->strict ? "error" : "warning", what,
                v->strict ? "; no code is written" : "");
    if (full && !r->failed && r->judged)
        fputs("  (the model's outputs are held to the limit; its states are shown)\n", f);
    if (full && !r->failed)
        for (i = 0; i < r->n; i++)
            fprintf(f, "  %-6s %-24s %-9.3g %% RMSE %-9.3g / %s\n", i < r->nstates ? "state" : "output", r->name[i],
                    100 * r->nrmse[i], r->rmse[i], scale_text(a, r, i));
    for (i = 0; i < v->nalt; i++)
        fprintf(f, "%s with the %s states implicit instead: %s\n", full ? " " : "spool: note:", verify_group[v->alt_from[i]],
                worst_text(a, &v->alt[i]));
}
