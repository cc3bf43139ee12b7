/*
** emit.c: write the scheduled model as C99: NAME.h (structs, entry points),
** NAME.c (the model, math.h only, no allocation, no globals) and NAME_spool.c.
*/
#define _POSIX_C_SOURCE 200809L
#include "spoolc.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>


typedef enum { ROLE_NONE, ROLE_X, ROLE_W, ROLE_P, ROLE_Q, ROLE_U, ROLE_D } Role;

typedef struct Emit {
    const Schedule *s;
    const FlatSystem *fs;
    const EmitOptions *o;
    Arena *a;
    const char *M;                                /* model name, the symbol prefix */
    const char **field;                           /* per var: C field name in its struct */
    Role *role;
    int *order;                                   /* per var: index in its struct */
    int nx, nu, ny, np, nq, nd, nw, nz;           /* struct sizes (np: tunable, nq: derived; nd: discrete vars only) */
    int used_tables;                              /* interpolation helpers printed: 1 lin1, 2 slope1, 4 lin2 */
    unsigned char *tab_used;                      /* per table: its lookups printed, the same bits */
    int *dparam_order;
    int ndparam;
    int use_pre_copy;                             /* namer: pre(v) reads pre.v, discrete reads d-> */
    char *pre_used;                               /* per var: read as pre-> (the event's NAME_pre holds it) */
    int nnewton;                                  /* unknowns of Newton blocks: warm starts in d */
    Expr **held;                                  /* held relations, d->rel_k (numerics.md §6) */
    int nheld, capheld;
    int *held_slot, capslot;                      /* per node id: k + 1, or 0 */
    char *held_seen;                              /* per node id: visited by collect_held */
    char *feeds;                                  /* per var: read by a held relation or when condition */
    int live;                                     /* print relations as computed (event updates) */
    char *core;                                   /* per step: needed by rhs/roots/events */
    int ncore;
    char *evmask;                                 /* per step: needed by the events' conditions and actions */
    int nevent;
    char *heldmask;                               /* per step: needed by the held relations (part of evmask) */
    int nheldsteps;
    char *outmask;                                /* per step: needed by the outputs */
    char *outneed;                                /* per var: read by those steps (emit_d_shown) */
    int noutsteps;
    int nreststeps;                               /* event steps the held relations do not read */
    int roots_by_event;                           /* NAME_roots solves with the event's solves (compute_core) */
    int *col_of, *slot, ncol;                     /* sensitivity layout, see sens() */
    char *nwvar;                                  /* per var: unknown of some Newton block (warm start in d) */
    const Schedule *rt;                           /* the real-time system, or NULL: no NAME_step */
    const RtPlan *plan;                           /* and its plan (rtplan.c) */
    char *rt_core;                                /* per rt step: needed for the derivatives */
    char *rt_refresh;                             /* per rt step: needed for the reduced states */
    int nrefresh;
    OpCount *count;                               /* when set: count the operations emitted */
    int mult;                                     /* times the current statement runs (Newton iterations) */
    int *seen, capseen, gen;                      /* nodes counted in the current CSE scope */
    int gen_outer;                                /* and in the block that encloses it (a Newton loop's) */
    int gen_last;                                 /* the largest generation given out */
    CseSet *cse;
    int *aff_tag, *aff_val, capaff, aff_gen;      /* newton_linear's memo, by node id */
    int part_macro;                               /* NAME_PART defined in the file being written */
    int event_code;                               /* emitting the event code (event_fast) */
} Emit;

/* ------------------------------------------------------------ names */

static const char *sanitize(Arena *a, const char *name)
{
    size_t n = strlen(name), i, k = 0;
    char *out = arena_alloc(a, n + 2);
    for (i = 0; i < n; i++) {
        char c = name[i];
        if ((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_')
            out[k++] = c;
        else if (c == '.' || c == '(' || c == '[')   /* "c[2].n" -> c_2_n */
            out[k++] = '_';
    }
    out[k] = '\0';
    if (out[0] == '_' && (out[1] == '_' || (out[1] >= 'A' && out[1] <= 'Z'))) {
        memmove(out + 1, out, k + 1);            /* "_X" and "__x" are reserved in C: "v_X" */
        out[0] = 'v';
    }
    return out;
}

/* Field names unique within each struct. */
static unsigned field_hash(int role, const char *s)
{
    unsigned h = 2166136261u ^ (unsigned)role;
    for (; *s; s++)
        h = (h ^ (unsigned char)*s) * 16777619u;
    return h;
}

static void assign_fields(Emit *em)
{
    const FlatSystem *fs = em->fs;
    int i, j;
    /* the fields given so far, by role and name (index + 1, at most half
       full): a name already taken in its struct gets _i, in linear time */
    size_t cap = 16, at;
    int *taken;
    while (cap < 2 * (size_t)fs->nvars)
        cap *= 2;
    taken = arena_alloc(em->a, sizeof *taken * cap);
    em->field = arena_alloc(em->a, sizeof(char *) * (size_t)(fs->nvars + 1));
    em->role = arena_alloc(em->a, sizeof(Role) * (size_t)(fs->nvars + 1));
    em->order = arena_alloc(em->a, sizeof(int) * (size_t)(fs->nvars + 1));
    for (i = 0; i < fs->nvars; i++) {
        const FlatVar *v = &fs->vars[i];
        Role r = ROLE_NONE;
        switch (v->kind) {
        case VK_STATE: r = ROLE_X; em->order[i] = em->nx++; break;
        case VK_DER: r = ROLE_W; em->order[i] = em->nw++; break;
        case VK_ALG: if (v->alias_of < 0) { r = ROLE_W; em->order[i] = em->nw++; } break;
        case VK_PARAM: r = ROLE_P; em->order[i] = em->np++; break;
        case VK_DPARAM: r = ROLE_Q; em->order[i] = em->nq++; break;
        case VK_INPUT: r = ROLE_U; em->order[i] = em->nu++; break;
        case VK_DISCRETE: r = ROLE_D; em->order[i] = em->nd++; break;
        }
        em->role[i] = r;
        /* a hoisted subexpression (named by its text in parentheses) is
           q_<index in NAME_derived>: a field name never made of expression text */
        em->field[i] = r == ROLE_Q && v->name[0] == '(' ? arena_printf(em->a, "q_%d", em->order[i])
                                                        : sanitize(em->a, v->name);
        for (at = field_hash(r, em->field[i]) & (cap - 1); (j = taken[at]) != 0; at = (at + 1) & (cap - 1))
            if (em->role[j - 1] == r && strcmp(em->field[j - 1], em->field[i]) == 0)
                break;
        if (j) {
            em->field[i] = arena_printf(em->a, "%s_%d", em->field[i], i);
            for (at = field_hash(r, em->field[i]) & (cap - 1); taken[at]; at = (at + 1) & (cap - 1))
                ;
        }
        taken[at] = i + 1;
    }
}

/* How a table's generated lookups find x's interval on an axis of n
   strictly increasing breakpoints xs: *iters bisections (NAME_bisectN; 0:
   the one interval) or, where *inv > 0, NAME_guess. Bisection needs
   ceil(log2(n-1)) halvings: the candidate range hi - lo starts at n - 1 and
   after each one is at most ceil((hi - lo) / 2), so after that many it is
   1. Where the axis allows it, an O(1) guess replaces them:
   e = (x - xs[0]) * inv clamped to [0, n-2], i = (int)e, then one step down
   where x < xs[i] and one up where x >= xs[i+1]. That gives the bisection's
   index for every x if the guess is within one interval of it. The guess is
   non-decreasing in x (a rounded subtraction, a product with inv > 0, the
   clamps), so on [xs[k], xs[k+1]) it lies between its values at xs[k] and
   at the double just below xs[k+1]; both are checked here, for every k, in
   the same double arithmetic: e(xs[k]) >= k - 1/2 and e(below xs[k+1]) <
   k + 3/2 make the guess k-1, k or k+1. The half interval of margin on
   each side is for a C compiler that rounds the two operations otherwise
   (excess precision: its e differs from this one by a few ulps of n, far
   less). A uniform grid has e within rounding of k (the FTP-75 trace:
   exactly k), and so does a grid whose spacing varies by less than the
   margin. Below 4 points (at most one halving) bisection stays. */
static void table_axis(const double *xs, int n, int *iters, double *inv)
{
    int k;
    *iters = 0;
    while ((1UL << *iters) < (unsigned long)(n - 1))
        ++*iters;
    *inv = n >= 4 ? (double)(n - 1) / (xs[n - 1] - xs[0]) : 0;
    if (!(*inv > 0 && isfinite(*inv)))
        *inv = 0;
    for (k = 0; *inv > 0 && k < n - 1; k++) {
        double lo = (xs[k] - xs[0]) * *inv, hi = (nextafter(xs[k + 1], -HUGE_VAL) - xs[0]) * *inv;
        if (!(lo >= k - 0.5 && hi < k + 1.5))
            *inv = 0;
    }
}

static void namer(void *ctx, FILE *f, const Expr *e)
{
    Emit *em = ctx;
    int v = e->var;
    switch (e->kind) {
    case EX_TIME:
        fputs("t", f);
        return;
    case EX_PRE:
        fprintf(f, em->use_pre_copy ? "pre->%s" : "d->%s", em->field[v]);
        if (em->use_pre_copy)
            em->pre_used[v] = 1;
        return;
    case EX_VAR:
        switch (em->role[v]) {
        case ROLE_X: fprintf(f, "x->%s", em->field[v]); return;
        case ROLE_W: fprintf(f, "w->%s", em->field[v]); return;
        case ROLE_P: fprintf(f, "p->%s", em->field[v]); return;
        case ROLE_Q: fprintf(f, "q->%s", em->field[v]); return;
        case ROLE_U: fprintf(f, "u->%s", em->field[v]); return;
        case ROLE_D: fprintf(f, "d->%s", em->field[v]); return;
        default: INTERNAL("no storage for '%s'", em->fs->vars[v].name);
        }
    case EX_TABLE1:
    case EX_TABLE1D: {
        int bit = e->kind == EX_TABLE1 ? 1 : 2;
        em->used_tables |= bit;
        em->tab_used[e->table] |= bit;
        fprintf(f, "%s_t%d_%s(", em->M, e->table, bit == 1 ? "lin1" : "slope1");
        cse_print_c(em->cse, f, e->a[0], namer, em, "double");
        fputs(")", f);
        return;
    }
    case EX_TABLE2:
    case EX_TABLE2DX:
    case EX_TABLE2DY:
        em->used_tables |= 4;
        em->tab_used[e->table] |= 4;
        fprintf(f, "%s_t%d_lin2(%d, ", em->M, e->table, e->kind == EX_TABLE2 ? 0 : e->kind == EX_TABLE2DX ? 1 : 2);
        cse_print_c(em->cse, f, e->a[0], namer, em, "double");
        fputs(", ", f);
        cse_print_c(em->cse, f, e->a[1], namer, em, "double");
        fputs(")", f);
        return;
    default:
        INTERNAL("namer: kind %d", (int)e->kind);
    }
}

static void print_expr(Emit *em, FILE *f, const Expr *e, const char *indent)
{
    cse_emit_needed(em->cse, f, e, namer, em, indent, "double");
}

static void line_comment(FILE *f, Span s)
{
    int line, col;
    const SrcFile *sf = s.file >= 0 ? diag_file(s.file) : NULL;
    diag_line_col(s, &line, &col);
    if (sf)
        fprintf(f, "  /* %s:%d */", sf->path, line);
}

static const char *unit_text(Arena *a, const FlatVar *v)
{
    char buf[128];
    if (!v->has_unit)
        return "";
    return arena_strdup(a, dim_str(v->unit.dim, buf, sizeof buf));
}

/* The dimension of e from the declared units of the variables it reads, for
   the comment of a hoisted subexpression: 0 if some variable has no unit or
   an operation mixes dimensions (then the comment says so, not "[-]"). */
static int infer_dim(const FlatSystem *fs, const Expr *e, Dim *out)
{
    Dim a, b;
    int i;
    switch (e->kind) {
    case EX_NUM:
        return *out = unit_one().dim, 1;
    case EX_VAR:
        if (!fs->vars[e->var].has_unit)
            return 0;
        return *out = fs->vars[e->var].unit.dim, 1;
    case EX_NEG:
        return infer_dim(fs, e->a[0], out);
    case EX_ADD: case EX_SUB:
        return infer_dim(fs, e->a[0], &a) && infer_dim(fs, e->a[1], &b) && dim_eq(a, b) && (*out = a, 1);
    case EX_MUL: case EX_DIV:
        if (!infer_dim(fs, e->a[0], &a) || !infer_dim(fs, e->a[1], &b))
            return 0;
        return *out = e->kind == EX_MUL ? dim_mul(a, b) : dim_div(a, b), 1;
    case EX_POW:
        if (e->a[1]->kind != EX_NUM || !infer_dim(fs, e->a[0], &a))
            return 0;
        return *out = dim_pow(a, e->a[1]->num), 1;
    case EX_CALL:
        switch (e->fn) {
        case FN_SQRT:
            return infer_dim(fs, e->a[0], &a) && (*out = dim_pow(a, 0.5), 1);
        case FN_ABS: case FN_MIN: case FN_MAX:
            return infer_dim(fs, e->a[0], out);
        default:                                  /* exp, log, sin, ..., sign: dimensionless */
            for (i = 0; i < e->nargs; i++)
                if (!infer_dim(fs, e->a[i], &a))
                    return 0;
            return *out = unit_one().dim, 1;
        }
    default:
        return 0;
    }
}

/* "[unit]" for a struct field's comment: the declared unit, the unit a
   derived value's expression gives, or what is known when there is none */
static const char *field_unit(Emit *em, const FlatVar *v)
{
    char buf[128];
    Dim d;
    if (v->has_unit)
        return arena_printf(em->a, "[%s]", unit_text(em->a, v));
    if (v->kind == VK_DPARAM && v->start && infer_dim(em->fs, v->start, &d))
        return arena_printf(em->a, "[%s]", dim_str(d, buf, sizeof buf));
    if (v->kind == VK_DPARAM && v->name[0] == '(')
        return "[unit not inferred: a variable in it has none]";
    return "[no unit declared]";
}

/* a C string literal body: the names have no quotes or backslashes, but be safe */
static void c_string(FILE *f, const char *s)
{
    fputc('"', f);
    for (; *s; s++) {
        if (*s == '"' || *s == '\\')
            fputc('\\', f);
        fputc(*s, f);
    }
    fputc('"', f);
}

/* ------------------------------------------------------------ header */

static void struct_of(Emit *em, FILE *f, Role r, const char *tname, const char *what, int count)
{
    const FlatSystem *fs = em->fs;
    int i;
    fprintf(f, "/* %s */\ntypedef struct %s_%s {\n", what, em->M, tname);
    for (i = 0; i < fs->nvars; i++) {
        const FlatVar *v = &fs->vars[i];
        if (em->role[i] != r)
            continue;
        if (v->kind == VK_DPARAM && v->name[0] == '(')   /* hoisted: no name but its expression */
            fprintf(f, "    double %s;  /* %s hoisted: ", em->field[i], field_unit(em, v));
        else
            fprintf(f, "    double %s;  /* %s %s", em->field[i], v->name, field_unit(em, v));
        if (v->kind == VK_PARAM && v->start) {
            fputs(" default ", f);
            expr_print(f, v->start, flat_name_var, (void *)fs);
        } else if (v->kind == VK_DPARAM && v->name[0] == '(') {
            expr_print(f, v->start, flat_name_var, (void *)fs);
        } else if (v->kind == VK_DPARAM) {
            fputs(" = ", f);
            expr_print(f, v->start, flat_name_var, (void *)fs);
        }
        fputs(" */\n", f);
    }
    if (count == 0)
        fputs("    double unused_;  /* C forbids empty structs */\n", f);
    fprintf(f, "} %s_%s;\n\n", em->M, tname);
}

static int emit_jac_is_sparse(const Schedule *s);

/* The arguments every model function takes after t (api.md's contract):
   the states (written when x_out), the discrete memory (written when d_out:
   only the event iteration and init change it), the solver's work area
   (Newton warm starts, written by every solve), inputs, tunable parameters
   and the values derived from them. */
static const char *model_args(Emit *em, int x_out, int d_out)
{
    const char *M = em->M;
    return arena_printf(em->a, "%s%s_state *x, %s%s_discrete *d, %s_work *wk, const %s_inputs *u,\n"
                               "    const %s_params *p, const %s_derived *q",
                        x_out ? "" : "const ", M, d_out ? "" : "const ", M, M, M, M, M);
}

static void emit_header(Emit *em, FILE *f)
{
    const FlatSystem *fs = em->fs;
    const char *M = em->M;
    int i, nwhen = 0, nevery = 0;
    for (i = 0; i < fs->nwhens; i++) {
        if (fs->whens[i].period > 0)
            nevery++;
        else
            nwhen++;
    }
    fprintf(f, "/*\n** %s.h: generated by spool %s from %s; do not edit.\n"
               "** Entry points and data layout of model %s (SI units throughout).\n*/\n",
            M, SPOOL_VERSION, fs->file, M);
    fprintf(f, "#ifndef %s_H\n#define %s_H\n\n", M, M);
    fprintf(f, "#define %s_NX %d  /* states */\n", M, em->nx);
    fprintf(f, "#define %s_NU %d  /* inputs */\n", M, em->nu);
    fprintf(f, "#define %s_NY %d  /* outputs */\n", M, em->ny);
    fprintf(f, "#define %s_NP %d  /* tunable parameters (%s_params) */\n", M, em->np, M);
    fprintf(f, "#define %s_NQ %d  /* values derived from them (%s_derived) */\n", M, em->nq, M);
    fprintf(f, "#define %s_ND %d  /* discrete memory: %d variables, %d when conditions, %d sample clocks, %d held relations */\n",
            M, em->nd + nwhen + nevery + em->nheld, em->nd, nwhen, nevery, em->nheld);
    fprintf(f, "#define %s_NK %d  /* solver work area (%s_work): Newton warm starts */\n", M, em->nnewton, M);
    fprintf(f, "#define %s_NZ %d  /* zero-crossing functions */\n", M, em->nz);
    fprintf(f, "#define %s_NW %d  /* algebraic variables and derivatives */\n", M, em->nw);
    if (em->rt)
        fprintf(f, "#define %s_STEP %.17g  /* fixed step of %s_step, s */\n\n", M, em->o->step, M);
    else
        fputc('\n', f);                           /* no %s_step: spool compile --step H emits one */

    fprintf(f, "/*\n** Calling order (every function is reentrant: all data lives in the caller's structs):\n"
               "**   %s_params_default(&p);            defaults of the tunable parameters, then set any of them\n"
               "**   %s_params_derive(&p, &q);         after every change of p, before any other call\n"
               "**   %s_inputs_default(t0, &p, &q, &u); or the caller's own inputs\n"
               "**   %s_init(t0, &u, &p, &q, &x, &d, &wk);\n"
               "**   %s_event(t0, &x, &d, &wk, &u, &p, &q);  events due at t0\n", M, M, M, M, M);
    if (em->rt)
        fprintf(f, "**   per step, t = t0 + n*%s_STEP, with the inputs at t:\n"
                   "**     status = %s_step(t, &x, &d, &wk, &u, &p, &q);   0 ok; 1: a state or input not finite; 2: outside the valid region\n"
                   "**     (inputs at t + %s_STEP) %s_event(t + %s_STEP, &x, &d, &wk, &u, &p, &q);\n"
                   "**     %s_outputs_eval(t + %s_STEP, &x, &d, &wk, &u, &p, &q, &y, NULL);\n", M, M, M, M, M, M, M);
    else
        fprintf(f, "**   then an integrator on %s_rhs, %s_roots and %s_event (spool compile --step H adds\n"
                   "**   %s_step), %s_outputs_eval at each output time.\n", M, M, M, M, M);
    fprintf(f, "** p holds the tunable parameters alone, in declaration order, the same with and without\n"
               "** --step; q, d and wk are the model's own: the caller keeps them but never writes them.\n*/\n\n");
    struct_of(em, f, ROLE_P, "params", "Tunable parameters, in declaration order: set them, then call _params_derive.", em->np);
    struct_of(em, f, ROLE_Q, "derived", "Derived values, filled by _params_derive: parameters computed from others, then\n"
              "   parameter-only subexpressions of the equations (q_<index>), never to be set.", em->nq);
    struct_of(em, f, ROLE_X, "state", "Continuous states.", em->nx);
    struct_of(em, f, ROLE_U, "inputs", "Inputs.", em->nu);
    fprintf(f, "/* Outputs. */\ntypedef struct %s_outputs {\n", M);
    for (i = 0; i < fs->noutputs; i++) {
        const FlatVar *v = &fs->vars[fs->outputs[i].var];
        fprintf(f, "    double %s;  /* %s %s */\n", sanitize(em->a, fs->outputs[i].name), fs->outputs[i].name,
                field_unit(em, v));
    }
    if (fs->noutputs == 0)
        fputs("    double unused_;  /* C forbids empty structs */\n", f);
    fprintf(f, "} %s_outputs;\n\n", M);
    fprintf(f, "/* Discrete memory: discrete variables, previous when conditions, next sample instants,\n"
               "   held relations (changed only by %s_init and %s_event). */\n", M, M);
    fprintf(f, "typedef struct %s_discrete {\n", M);
    for (i = 0; i < fs->nvars; i++)
        if (em->role[i] == ROLE_D)
            fprintf(f, "    double %s;  /* %s %s */\n", em->field[i], fs->vars[i].name, field_unit(em, &fs->vars[i]));
    for (i = 0; i < fs->nwhens; i++)
        fprintf(f, "    double %s_%d;  /* %s */\n", fs->whens[i].period > 0 ? "next_sample" : "when_pre", i,
                fs->whens[i].period > 0 ? "next instant of an every block, s" : "condition at the last event, 0 or 1");
    for (i = 0; i < em->nheld; i++) {
        fprintf(f, "    double rel_%d;  /* held relation ", i);
        expr_print(f, em->held[i], flat_name_var, (void *)fs);
        fputs(", 0 or 1 */\n", f);
    }
    if (em->nd + fs->nwhens + em->nheld == 0)
        fputs("    double unused_;  /* C forbids empty structs */\n", f);
    fprintf(f, "} %s_discrete;\n\n", M);
    fprintf(f, "/* Solver work area: each Newton block's last solution, its next start (any values will\n"
               "   do; %s_init sets them). */\ntypedef struct %s_work {\n", M, M);
    for (i = 0; i < fs->nvars; i++)
        if (em->nwvar[i])
            fprintf(f, "    double nw_%s;  /* Newton warm start of %s */\n", em->field[i], fs->vars[i].name);
    if (em->nnewton == 0)
        fputs("    double unused_;  /* C forbids empty structs */\n", f);
    fprintf(f, "} %s_work;\n\n", M);
    struct_of(em, f, ROLE_W, "vars", "Algebraic variables and derivatives, as computed by the model.", em->nw);

    fprintf(f, "void %s_params_default(%s_params *p);\n", M, M);
    fprintf(f, "void %s_params_derive(const %s_params *p, %s_derived *q);\n", M, M, M);
    fprintf(f, "void %s_inputs_default(double t, const %s_params *p, const %s_derived *q, %s_inputs *u);\n", M, M, M, M);
    fprintf(f, "void %s_init(double t0, const %s_inputs *u, const %s_params *p, const %s_derived *q, %s_state *x,\n"
               "    %s_discrete *d, %s_work *wk);\n", M, M, M, M, M, M, M);
    fprintf(f, "void %s_rhs(double t, %s, %s_state *dx);\n", M, model_args(em, 0, 0), M);
    fprintf(f, "/* jac[i + j*%s_NX] = d dx_i / d x_j (column-major, as SUNDIALS dense matrices); returns 1. */\n", M);
    fprintf(f, "int %s_jac(double t, %s, double *jac);\n", M, model_args(em, 0, 0));
    fprintf(f, "void %s_roots(double t, %s, double *g);\n", M, model_args(em, 0, 0));
    if (emit_jac_is_sparse(em->s)) {
        fprintf(f, "/* The Jacobian over its %zu structural nonzeros, compressed sparse column (as SUNDIALS'\n"
                   "   CSC matrices): column j's entries are val[k], row rowval[k], for k in colptr[j] ..\n"
                   "   colptr[j+1]-1 (colptr has %s_NX + 1 entries, rowval %s_JAC_NNZ). */\n", em->s->jac_nnz, M, M);
        fprintf(f, "#define %s_JAC_NNZ %zu\n", M, em->s->jac_nnz);
        fprintf(f, "void %s_jac_pattern(long *colptr, long *rowval);\n", M);
        fprintf(f, "int %s_jac_csc(double t, %s, double *val);\n", M, model_args(em, 0, 0));
    }
    fprintf(f, "/* The event iteration at t: -1 if it did not settle, else bit 0 (1) if something changed and\n"
               "   bit 1 (2) if a discrete variable is NaN or infinite after it (one sum, tested once). */\n");
    fprintf(f, "int %s_event(double t, %s);\n", M, model_args(em, 1, 1));
    fprintf(f, "/* After %s_event returned -1: flip[k] = 1 for each condition (whens, then held relations)\n"
               "   that still changes over four more iterations. */\n", M);
    fprintf(f, "void %s_event_flips(double t, %s,\n    int *flip);\n", M, model_args(em, 1, 1));
    fprintf(f, "double %s_next_sample(double t, const %s_discrete *d);\n", M, M);
    if (em->s->ninit)
        fprintf(f, "/* After %s_init: 0 if its Newton iteration on the initial equations converged, else 1 + k\n"
                   "   for the k-th state they released (in state order) with the largest last correction;\n"
                   "   res[0..%d] = the residuals of the initial equations, res[%d..%d] = the last corrections. */\n"
                   "int %s_init_check(double t0, const %s_inputs *u, const %s_params *p, const %s_derived *q, %s_state *x,\n"
                   "    %s_discrete *d, %s_work *wk, double *res);\n",
                M, em->s->ninit - 1, em->s->ninit, 2 * em->s->ninit - 1, M, M, M, M, M, M, M);
    if (em->rt)
        fprintf(f, "/* One fixed step of %s_STEP s: the real-time scheme (spool report shows the partition).\n"
                   "   Returns bit 0 (1) when a state after the step or an input at t is NaN or infinite (one\n"
                   "   sum over them, tested once: a fixed cost; a sum beyond 1.8e308 also counts) and bit 1 (2)\n"
                   "   when the step left the region where it is valid (docs/generated-code.md). */\n"
                   "int %s_step(double t, %s);\n",
                M, M, model_args(em, 1, 0));
    fprintf(f, "/* The outputs y and, when w is not NULL, every variable. */\n");
    fprintf(f, "void %s_outputs_eval(double t, %s,\n    %s_outputs *y, %s_vars *w);\n\n", M, model_args(em, 0, 0), M, M);
    fprintf(f, "/* Signal tables: model paths and SI units, in struct order. */\n");
    fprintf(f, "extern const char *const %s_state_names[], *const %s_state_units[];\n", M, M);
    fprintf(f, "extern const char *const %s_input_names[], *const %s_input_units[];\n", M, M);
    fprintf(f, "extern const char *const %s_output_names[], *const %s_output_units[];\n", M, M);
    fprintf(f, "extern const char *const %s_param_names[], *const %s_param_units[];\n\n", M, M);
    fprintf(f, "#endif\n");
}

/* ------------------------------------------------------------ source */

static void emit_tables(Emit *em, FILE *f)
{
    const FlatSystem *fs = em->fs;
    const char *M = em->M;
    int i, k, *it, guess = 0;
    unsigned long bisect = 0;                     /* bit k: the k-bisection search is needed */
    double *inv;
    const int lin1 = em->used_tables & 1, slope1 = em->used_tables & 2, lin2 = em->used_tables & 4;
    for (i = 0; i < fs->ntables; i++) {
        const FlatTable *t = &fs->tables[i];
        int nz = t->dims == 2 ? t->nx * t->ny : t->nx;
        fprintf(f, "/* table %d: %s */\n", i, t->origin);
        fprintf(f, "static const double %s_t%d_x[%d] = {", M, i, t->nx);
        for (k = 0; k < t->nx; k++)
            fprintf(f, "%s%.17g", k ? ", " : "", t->x[k]);
        fputs("};\n", f);
        if (t->dims == 2) {
            fprintf(f, "static const double %s_t%d_y[%d] = {", M, i, t->ny);
            for (k = 0; k < t->ny; k++)
                fprintf(f, "%s%.17g", k ? ", " : "", t->y[k]);
            fputs("};\n", f);
        }
        fprintf(f, "static const double %s_t%d_z[%d] = {", M, i, nz);
        for (k = 0; k < nz; k++)
            fprintf(f, "%s%s%.17g", k ? ", " : "", k && k % 8 == 0 ? "\n    " : "", t->z[k]);
        fputs("};\n\n", f);
    }
    if (!fs->ntables || !em->used_tables)
        return;
    /* interpolation helpers: static, and only those the code calls
       (emit_source prints the model first and the helpers above it): the
       interval searches the used tables' axes need (table_axis), the
       interpolations on a given interval, then each table's lookups */
    it = arena_alloc(em->a, sizeof *it * 2 * (size_t)fs->ntables);
    inv = arena_alloc(em->a, sizeof *inv * 2 * (size_t)fs->ntables);
    for (i = 0; i < fs->ntables; i++) {
        const FlatTable *t = &fs->tables[i];
        it[2 * i + 1] = 0;
        inv[2 * i + 1] = 0;
        if (!em->tab_used[i])
            continue;
        table_axis(t->x, t->nx, &it[2 * i], &inv[2 * i]);
        if (t->dims == 2)
            table_axis(t->y, t->ny, &it[2 * i + 1], &inv[2 * i + 1]);
        for (k = 2 * i; k < 2 * i + t->dims; k++) {
            guess |= inv[k] > 0;
            bisect |= inv[k] > 0 || it[k] == 0 ? 0 : 1UL << it[k];
        }
    }
    for (k = 1; k < 32; k++)
        if (bisect >> k & 1)
            fprintf(f,
                    "/* index i with xs[i] <= x < xs[i+1] for xs[0] <= x < xs[n-1] (0 below and for NaN,\n"
                    "   n-2 above): %d bisection%s, a fixed trip count, enough for n <= %lu points\n"
                    "   (ceil(log2(n-1))) */\n"
                    "static int %s_bisect%d(const double *xs, int n, double x)\n"
                    "{\n"
                    "    int lo = 0, hi = n - 1, k;\n"
                    "    for (k = 0; k < %d; k++) {\n"
                    "        int mid = (lo + hi) / 2;\n"
                    "        int up = x >= xs[mid];\n"
                    "        lo = up ? mid : lo;\n"
                    "        hi = up ? hi : mid;\n"
                    "    }\n"
                    "    return lo;\n"
                    "}\n\n", k, k == 1 ? "" : "s", (1UL << k) + 1, M, k, k);
    if (guess)
        fprintf(f,
                "/* the same index in O(1) on an axis where the compiler checked that the guess\n"
                "   (x - xs[0]) * inv is within one interval of it everywhere (docs/generated-code.md):\n"
                "   the guess clamped to [0, n-2], then one step down and one up where it is off */\n"
                "static int %s_guess(const double *xs, int n, double inv, double x)\n"
                "{\n"
                "    double e = (x - xs[0]) * inv;\n"
                "    int i;\n"
                "    e = e > 0 ? e : 0;\n"
                "    e = e < n - 2 ? e : n - 2;\n"
                "    i = (int)e;\n"
                "    i -= (i > 0) & (x < xs[i]);\n"
                "    i += (i < n - 2) & (x >= xs[i + 1]);\n"
                "    return i;\n"
                "}\n\n", M);
    if (lin1)
    fprintf(f,
            "/* 1-D linear interpolation on interval i (x's), constant beyond the ends */\n"
            "static double %s_lin1(const double *xs, const double *zs, int n, int i, double x)\n"
            "{\n"
            "    if (x <= xs[0])\n"
            "        return zs[0];\n"
            "    if (x >= xs[n - 1])\n"
            "        return zs[n - 1];\n"
            "    return zs[i] + (zs[i + 1] - zs[i]) * (x - xs[i]) / (xs[i + 1] - xs[i]);\n"
            "}\n\n", M);
    if (slope1)
    fprintf(f,
            "/* slope of %s_lin1 at x (0 beyond the ends; used by the Jacobian) */\n"
            "static double %s_slope1(const double *xs, const double *zs, int n, int i, double x)\n"
            "{\n"
            "    if (x <= xs[0] || x >= xs[n - 1])\n"
            "        return 0;\n"
            "    return (zs[i + 1] - zs[i]) / (xs[i + 1] - xs[i]);\n"
            "}\n\n", M, M);
    if (lin2)
    fprintf(f,
            "/* bilinear interpolation on zs[i*ny + j] on intervals i, j (x's and y's), clamped;\n"
            "   what: 0 value, 1 d/dx, 2 d/dy */\n"
            "static double %s_lin2(const double *xs, const double *ys, const double *zs, int nx, int ny, int i, int j,\n"
            "    int what, double x, double y)\n"
            "{\n"
            "    double fx, fy, z00, z01, z10, z11, inx = 1, iny = 1;\n"
            "    if (x <= xs[0]) { x = xs[0]; inx = 0; }\n"
            "    if (x >= xs[nx - 1]) { x = xs[nx - 1]; inx = 0; }\n"
            "    if (y <= ys[0]) { y = ys[0]; iny = 0; }\n"
            "    if (y >= ys[ny - 1]) { y = ys[ny - 1]; iny = 0; }\n"
            "    fx = (x - xs[i]) / (xs[i + 1] - xs[i]);\n"
            "    fy = (y - ys[j]) / (ys[j + 1] - ys[j]);\n"
            "    z00 = zs[i * ny + j]; z01 = zs[i * ny + j + 1];\n"
            "    z10 = zs[(i + 1) * ny + j]; z11 = zs[(i + 1) * ny + j + 1];\n"
            "    if (what == 1)\n"
            "        return inx * ((1 - fy) * (z10 - z00) + fy * (z11 - z01)) / (xs[i + 1] - xs[i]);\n"
            "    if (what == 2)\n"
            "        return iny * ((1 - fx) * (z01 - z00) + fx * (z11 - z10)) / (ys[j + 1] - ys[j]);\n"
            "    return (1 - fx) * (1 - fy) * z00 + (1 - fx) * fy * z01 + fx * (1 - fy) * z10 + fx * fy * z11;\n"
            "}\n\n", M);
    /* each table's lookups: its interval index (for any x: the clamps
       above leave the index of the nearest end) and the interpolation */
    for (i = 0; i < fs->ntables; i++) {
        const FlatTable *t = &fs->tables[i];
        int b;
        if (!em->tab_used[i])
            continue;
        fprintf(f, "/* table %d's lookups: ", i);
        for (k = 2 * i; k < 2 * i + t->dims; k++) {
            if (t->dims == 2)
                fprintf(f, "%s", k == 2 * i ? "x " : "; y ");
            if (inv[k] > 0)
                fprintf(f, "%d points, the O(1) index", k == 2 * i ? t->nx : t->ny);
            else if (it[k] == 0)
                fprintf(f, "%d points, one interval", k == 2 * i ? t->nx : t->ny);
            else
                fprintf(f, "%d points, %d bisection%s", k == 2 * i ? t->nx : t->ny, it[k], it[k] == 1 ? "" : "s");
        }
        fputs(" */\n", f);
        for (b = 1; b <= 4; b *= 2) {
            if (!(em->tab_used[i] & b))
                continue;
            if (b == 4)
                fprintf(f, "static double %s_t%d_lin2(int what, double x, double y)\n{\n"
                           "    return %s_lin2(%s_t%d_x, %s_t%d_y, %s_t%d_z, %d, %d,\n        ",
                        M, i, M, M, i, M, i, M, i, t->nx, t->ny);
            else
                fprintf(f, "static double %s_t%d_%s(double x)\n{\n    return %s_%s(%s_t%d_x, %s_t%d_z, %d, ",
                        M, i, b == 1 ? "lin1" : "slope1", M, b == 1 ? "lin1" : "slope1", M, i, M, i, t->nx);
            for (k = 2 * i; k < 2 * i + (b == 4 ? 2 : 1); k++) {
                const char *ax = k == 2 * i ? "x" : "y";
                int n = k == 2 * i ? t->nx : t->ny;
                if (inv[k] > 0)
                    fprintf(f, "%s_guess(%s_t%d_%s, %d, %.17g, %s), ", M, M, i, ax, n, inv[k], ax);
                else if (it[k] > 0)
                    fprintf(f, "%s_bisect%d(%s_t%d_%s, %d, %s), ", M, it[k], M, i, ax, n, ax);
                else
                    fputs("0, ", f);
            }
            fputs(b == 4 ? "what, x, y);\n}\n\n" : "x);\n}\n\n", f);
        }
    }
}

/* Whether the code being emitted is the event code (NAME_solve_held,
   NAME_solve_event, NAME_held_update, NAME_event_once, NAME_roots' functions)
   and may round otherwise than NAME_solve: its linear blocks without the
   refinement (linear_passes), its divisions by parameters as products
   (recip_of). Only where NAME_roots computes the zero-crossing functions
   from the event's own solves, or there are none: CVODE's roots and the
   relations the event evaluates are then the same bits; else a crossing
   one rounding apart could be lost. */
static int event_fast(const Emit *em)
{
    return em->event_code && (em->roots_by_event || em->s->nroots == 0);
}

/* cse_set_recip's callback: in the fast event code a division by a
   parameter c is a product with the derived value 1/c (sched_hoist_params,
   fs->recip) */
static const char *recip_of(void *ctx, const Expr *c)
{
    Emit *em = ctx;
    const FlatSystem *fs = em->fs;
    if (!event_fast(em) || c->kind != EX_VAR || c->var >= fs->nrecip || fs->recip[c->var] < 0)
        return NULL;
    return arena_printf(em->a, "q->%s", em->field[fs->recip[c->var]]);
}

/* The slot of a held relation, -1 for any other node (and for every
   node while the event code prints relations as computed). */
static int held_of(void *ctx, const Expr *e)
{
    const Emit *em = ctx;
    if (em->live || e->id >= em->capslot)
        return -1;
    return em->held_slot[e->id] - 1;
}

/* Held relations: every continuous <, <=, >, >= in the solved blocks,
   residuals, derivatives and Jacobians of both systems (the operands'
   own relations too), each once. == and != are computed where they are
   used (a held x == 0 would be false for good). */
static void collect_held(Emit *em, Expr *e)
{
    int i;
    if (!e || e->nargs == 0)
        return;
    if (e->id >= em->capslot) {
        int old = em->capslot, cap = em->capslot;
        em->held_slot = arena_grow(em->a, em->held_slot, &em->capslot, e->id + 1, sizeof *em->held_slot);
        em->held_seen = arena_grow(em->a, em->held_seen, &cap, e->id + 1, 1);
        memset(em->held_slot + old, 0, sizeof *em->held_slot * (size_t)(em->capslot - old));
        memset(em->held_seen + old, 0, (size_t)(em->capslot - old));
    }
    if (em->held_seen[e->id])
        return;
    em->held_seen[e->id] = 1;
    if (e->kind >= EX_LT && e->kind <= EX_GE && sched_continuous(em->fs, e)) {
        em->held = arena_grow(em->a, em->held, &em->capheld, em->nheld + 1, sizeof *em->held);
        em->held[em->nheld++] = e;
        em->held_slot[e->id] = em->nheld;
    }
    for (i = 0; i < e->nargs; i++)
        collect_held(em, e->a[i]);
}

static void collect_held_schedule(Emit *em, const Schedule *sch)
{
    int i, j;
    size_t k;
    for (i = 0; i < sch->nsteps; i++) {
        const SchedStep *st = &sch->steps[i];
        for (j = 0; j < st->n; j++)
            collect_held(em, st->kind == SK_ASSIGN ? st->value[j] : st->resid[j]);
        for (j = 0; st->kind == SK_NEWTON && j < st->n * st->n; j++)
            collect_held(em, st->jac[j]);
    }
    for (i = 0; sch->der && i < sch->nstates; i++)
        collect_held(em, sch->der[i]);
    for (i = 0; sch->jac && i < sch->nstates * sch->nstates; i++)
        collect_held(em, sch->jac[i]);
    for (k = 0; !sch->jac && sch->jac_val && k < sch->jac_nnz; k++)
        collect_held(em, sch->jac_val[k]);
}

/* assignments "target = expr;" with CSE temporaries in one C block */
/* A new C scope for CSE temporaries; counting follows the same scopes, so a
   node shared inside one scope is counted once, as it is computed once. */
static void scope_reset(Emit *em)
{
    cse_reset_scope(em->cse);
    em->gen = ++em->gen_last;
}

/* Operations of e not yet computed in this scope, times em->mult. */
static void count_expr(Emit *em, const Expr *e)
{
    OpCount *c = em->count;
    long m = em->mult > 0 ? em->mult : 1;
    int i;
    if (e->id >= em->capseen) {
        int old = em->capseen;
        em->seen = arena_grow(em->a, em->seen, &em->capseen, e->id + 1, sizeof *em->seen);
        memset(em->seen + old, 0, sizeof *em->seen * (size_t)(em->capseen - old));
    }
    if (em->seen[e->id] == em->gen || (em->gen_outer && em->seen[e->id] == em->gen_outer))
        return;
    em->seen[e->id] = em->gen;
    if (held_of(em, e) >= 0)
        return;                                   /* read from d: no operation */
    for (i = 0; i < e->nargs; i++)
        count_expr(em, e->a[i]);
    switch (e->kind) {
    case EX_NEG: case EX_ADD: case EX_SUB: c->add += m; break;
    case EX_MUL: c->mul += m; break;
    case EX_DIV: c->div += m; break;
    case EX_POW: {                                /* as c_pow prints it (expr.c) */
        double k = e->a[1]->kind == EX_NUM ? e->a[1]->num : 0;
        if (e->a[1]->kind != EX_NUM || !(k == 2 || k == 3 || k == -1 || k == -2 || k == 0.5))
            c->transc += m;
        else if (k == 0.5)
            c->sqrt += m;
        else if (k == 2 || k == 3)
            c->mul += m * (long)(k - 1);
        else {
            c->div += m;
            c->mul += m * (k == -2);
        }
        break;
    }
    case EX_LT: case EX_LE: case EX_GT: case EX_GE: case EX_EQ: case EX_NE:
    case EX_AND: case EX_OR: case EX_NOT: c->cmp += m; break;
    case EX_CALL:
        if (e->fn == FN_SQRT)
            c->sqrt += m;
        else if (e->fn == FN_ABS || e->fn == FN_SIGN || e->fn == FN_MIN || e->fn == FN_MAX)
            c->cmp += m;
        else
            c->transc += m;
        break;
    case EX_TABLE1: case EX_TABLE1D: case EX_TABLE2: case EX_TABLE2DX: case EX_TABLE2DY: {
        int d2 = e->kind >= EX_TABLE2;                /* clamps, bisection, interpolation */
        c->cmp += m * ((d2 ? 2 : 1) * 5 + 2);
        c->add += m * (d2 ? 12 : 3);
        c->mul += m * (d2 ? 10 : 1);
        c->div += m * (d2 ? 2 : 1);
        break;
    }
    default:
        break;
    }
}

static void count_fixed(Emit *em, long add, long mul, long div, long cmp)
{
    if (!em->count)
        return;
    em->count->add += add;
    em->count->mul += mul;
    em->count->div += div;
    em->count->cmp += cmp;
}

/* emit_assign for an expression already given to cse_add_root (so that
   nodes shared with later roots of the same scope get temporaries). */
static void emit_assign_rooted(Emit *em, FILE *f, const char *indent, const char *target, const Expr *e, Span where)
{
    if (em->count)
        count_expr(em, e);
    print_expr(em, f, e, indent);
    fprintf(f, "%s%s = ", indent, target);
    cse_print_c(em->cse, f, e, namer, em, "double");
    fputc(';', f);
    line_comment(f, where);
    fputc('\n', f);
}

static void emit_assign(Emit *em, FILE *f, const char *indent, const char *target, const Expr *e, Span where)
{
    cse_add_root(em->cse, (Expr *)e);
    emit_assign_rooted(em, f, indent, target, e, where);
}

/* Where a solved unknown is stored: w, or x for a reduced state (the
   real-time solve writes its quasi-steady value into the state struct). */
static const char *wref(Emit *em, int v)
{
    return arena_printf(em->a, "%s->%s", em->role[v] == ROLE_X ? "x" : "w", em->field[v]);
}

/* Solve J dz = r in place for nrhs right-hand sides (row-major J of n*n, r
   and dz of n*nrhs; loop variables i, c, m declared by the caller): Gaussian elimination with partial
   pivoting, every loop bound a compile-time constant. */
static void emit_dense_solve(Emit *em, FILE *f, int n, int nrhs)
{
    int c, i;
    long m = em->mult > 0 ? em->mult : 1;
    for (c = 0; c < n; c++) {                     /* the operations the loops below perform */
        count_fixed(em, 0, 0, 0, m * (n - c));
        for (i = c + 1; i < n; i++)
            count_fixed(em, m * (n - c + nrhs), m * (n - c + nrhs), m, 0);
    }
    for (i = 0; i < n; i++)
        count_fixed(em, m * nrhs * (n - i - 1), m * nrhs * (n - i - 1), m * nrhs, 0);
    fprintf(f,
            "            for (c = 0; c < %d; c++) {          /* eliminate column c */\n"
            "                int piv = c;\n"
            "                for (i = c + 1; i < %d; i++)\n"
            "                    piv = fabs(J[i * %d + c]) > fabs(J[piv * %d + c]) ? i : piv;\n"
            "                for (m = 0; m < %d; m++) {\n"
            "                    double tmp = J[c * %d + m]; J[c * %d + m] = J[piv * %d + m]; J[piv * %d + m] = tmp;\n"
            "                }\n"
            "                for (m = 0; m < %d; m++) {\n"
            "                    double tmp = r[c * %d + m]; r[c * %d + m] = r[piv * %d + m]; r[piv * %d + m] = tmp;\n"
            "                }\n"
            "                if (J[c * %d + c] == 0)\n"
            "                    J[c * %d + c] = 1e-300;\n"
            "                for (i = c + 1; i < %d; i++) {\n"
            "                    double l = J[i * %d + c] / J[c * %d + c];\n"
            "                    for (m = c; m < %d; m++)\n"
            "                        J[i * %d + m] -= l * J[c * %d + m];\n"
            "                    for (m = 0; m < %d; m++)\n"
            "                        r[i * %d + m] -= l * r[c * %d + m];\n"
            "                }\n"
            "            }\n",
            n, n, n, n, n, n, n, n, n, nrhs, nrhs, nrhs, nrhs, nrhs, n, n, n, n, n, n, n, n, nrhs, nrhs, nrhs);
    fprintf(f,
            "            for (i = %d - 1; i >= 0; i--)          /* back substitution */\n"
            "                for (c = 0; c < %d; c++) {\n"
            "                    double acc = r[i * %d + c];\n"
            "                    for (m = i + 1; m < %d; m++)\n"
            "                        acc -= J[i * %d + m] * dz[m * %d + c];\n"
            "                    dz[i * %d + c] = acc / J[i * %d + i];\n"
            "                }\n",
            n, nrhs, nrhs, n, n, nrhs, nrhs, n);
}

/* How e depends on the unknowns of Newton step st: 0 not at all, 1
   affinely (sums, negations, products and quotients by what does not read
   them, branches on conditions that do not), 2 otherwise. A held relation
   is read from d, a constant here. Memoised by node id for this step. */
static int affine_rec(Emit *em, const SchedStep *st, const Expr *e)
{
    int r = 0, r0, r1, i;
    if (e->id >= em->capaff) {
        int cap = em->capaff;                     /* both grow alike; arena memory is zeroed */
        em->aff_tag = arena_grow(em->a, em->aff_tag, &em->capaff, e->id + 1, sizeof *em->aff_tag);
        em->aff_val = arena_grow(em->a, em->aff_val, &cap, e->id + 1, sizeof *em->aff_val);
    }
    if (em->aff_tag[e->id] == em->aff_gen)
        return em->aff_val[e->id];
    if (held_of(em, e) >= 0)
        r = 0;
    else
        switch (e->kind) {
        case EX_VAR:
            for (i = 0; i < st->n; i++)
                r |= st->vars[i] == e->var;
            break;
        case EX_NEG:
            r = affine_rec(em, st, e->a[0]);
            break;
        case EX_ADD: case EX_SUB:
            r0 = affine_rec(em, st, e->a[0]);
            r1 = affine_rec(em, st, e->a[1]);
            r = r0 > r1 ? r0 : r1;
            break;
        case EX_MUL:
            r0 = affine_rec(em, st, e->a[0]);
            r1 = affine_rec(em, st, e->a[1]);
            r = r0 == 0 ? r1 : r1 == 0 ? r0 : 2;
            break;
        case EX_DIV:
            r0 = affine_rec(em, st, e->a[0]);
            r = affine_rec(em, st, e->a[1]) ? 2 : r0;
            break;
        case EX_IF:
            r0 = affine_rec(em, st, e->a[1]);
            r1 = affine_rec(em, st, e->a[2]);
            r = affine_rec(em, st, e->a[0]) ? 2 : r0 > r1 ? r0 : r1;
            break;
        default:
            for (i = 0; i < e->nargs; i++)
                r |= affine_rec(em, st, e->a[i]) ? 2 : 0;
            break;
        }
    em->aff_tag[e->id] = em->aff_gen;
    em->aff_val[e->id] = r;
    return r;
}

/* A Newton block whose residuals are affine in its unknowns is linear: one
   solve from 0 is its exact solution, no iterations (the clutches' torques
   and the accelerations of a gear train: 1 solve, not NEWTON_ITERS). */
static int newton_linear(Emit *em, const SchedStep *st)
{
    int j;
    em->aff_gen++;
    for (j = 0; j < st->n; j++)
        if (affine_rec(em, st, st->resid[j]) > 1)
            return 0;
    return 1;
}

/* The stages of a straight-line factorisation of J with partial pivoting,
   the multipliers kept where the entries they eliminate were. cols == 0
   (emit_dense_factor_line): the pivot rows in pv, rows exchanged from column
   c on (each multiplier stays by position at its elimination); cols > 0
   (emit_dense_solve_cols): rows exchanged whole (each multiplier moves with
   its row), pr following them, and the count of the cols columns'
   eliminations, which that solve's loops make later. */
static void emit_factor_stages(Emit *em, FILE *f, int n, int cols)
{
    int c, i, m;
    for (c = 0; c < n; c++) {
        if (!cols || c < n - 1)                   /* the last column has no choice (and n = 1 no piv) */
            fprintf(f, "        piv = %d;\n", c);
        for (i = c + 1; i < n; i++)
            fprintf(f, "        piv = fabs(J[%d]) > fabs(J[piv * %d + %d]) ? %d : piv;\n", i * n + c, n, c, i);
        if (!cols)
            fprintf(f, "        pv[%d] = piv;\n", c);
        for (m = cols ? 0 : c; m < n && c < n - 1; m++)
            fprintf(f, "        tmp = J[%d]; J[%d] = J[piv * %d + %d]; J[piv * %d + %d] = tmp;\n", c * n + m, c * n + m, n,
                    m, n, m);
        if (cols && c < n - 1)
            fprintf(f, "        k = pr[%d]; pr[%d] = pr[piv]; pr[piv] = k;\n", c, c);
        fprintf(f, "        qd[%d] = 1.0 / (J[%d] != 0 ? J[%d] : 1e-300);\n", c, c * n + c, c * n + c);
        count_fixed(em, 0, 0, 1, n - c);
        for (i = c + 1; i < n; i++) {
            fprintf(f, "        l = J[%d] * qd[%d];\n        J[%d] = l;\n", i * n + c, c, i * n + c);
            for (m = c + 1; m < n; m++)
                fprintf(f, "        J[%d] -= l * J[%d];\n", i * n + m, c * n + m);
            count_fixed(em, n - c - 1 + cols, n - c + cols, 0, 0);
        }
    }
}

/* The index of a row's entry in emit_dense_solve_cols's loops over the
   columns: "m" for the row at offset 0, else "OFF + m". */
static const char *col_at(Emit *em, int off)
{
    return off ? arena_printf(em->a, "%d + m", off) : "m";
}

/* A straight-line solve for nrhs > 1 right-hand sides (a linear block with
   its sensitivities: AT4's clutch block, 5 unknowns and 12 columns), each
   column with the arithmetic of emit_dense_solve_line in the same order,
   the same bits: J is factored first,
   its rows exchanged whole so that each multiplier, kept where its entry
   was eliminated, moves with its row, and pr[k] follows which row of r is
   at position k; then each row of the columns is one loop over them, read
   through pr (no exchange of r's rows at a data-dependent index, 4 x 12
   loads and stores through piv in the clutch block), the eliminations and
   the back substitution in the loop body. The loops have a fixed trip count
   (every statement still runs on every call); gcc -O2 runs them on whole
   vector registers. The eliminated columns go into dz, the back substitution
   works in place: no array beside the caller's r and dz. Declares what it uses. */
static void emit_dense_solve_cols(Emit *em, FILE *f, int n, int nrhs)
{
    int c, i, m;
    fprintf(f, "        {   /* Gaussian elimination of J, partial pivoting, straight-line; then the %d columns of r "
               "in loops, its rows read in the pivots' order pr */\n"
               "        int %sm, pr[%d];\n        double %sqd[%d];\n", nrhs, n > 1 ? "piv, k, " : "", n,
            n > 1 ? "tmp, l, " : "", n);
    for (i = 0; i < n; i++)
        fprintf(f, "        pr[%d] = %d;\n", i, i);
    emit_factor_stages(em, f, n, nrhs);
    /* the eliminations on r, in the order of the stages, into dz; the last
       row's loop also takes its back substitution's product with qd (the
       same operations in the same order, one loop over the columns less) */
    for (i = 0; i < n; i++) {
        fprintf(f, "        for (m = 0; m < %d; m++)\n            dz[%s] = %sr[pr[%d] * %d + m]", nrhs, col_at(em, i * nrhs),
                i == n - 1 ? "(" : "", i, nrhs);
        for (c = 0; c < i; c++)
            fprintf(f, " - J[%d] * dz[%s]", i * n + c, col_at(em, c * nrhs));
        if (i == n - 1)
            fprintf(f, ") * qd[%d]", i);
        fprintf(f, ";\n");
    }
    count_fixed(em, 0, nrhs, 0, 0);
    for (i = n - 2; i >= 0; i--) {                /* the rest of the back substitution, in place */
        fprintf(f, "        for (m = 0; m < %d; m++)\n            dz[%s] = (dz[%s]", nrhs, col_at(em, i * nrhs),
                col_at(em, i * nrhs));
        for (m = i + 1; m < n; m++)
            fprintf(f, " - J[%d] * dz[%s]", i * n + m, col_at(em, m * nrhs));
        fprintf(f, ") * qd[%d];\n", i);
        count_fixed(em, (long)nrhs * (n - i - 1), (long)nrhs * (n - i), 0, 0);
    }
    fprintf(f, "        }\n");
}

/* The factorisation of J, straight-line, with partial pivoting: the pivot
   rows in pv, the multipliers where the eliminated entries were (column
   c's below its pivot, kept by position at its elimination, as the rows
   are swapped from column c on only). emit_dense_subst_line then applies
   the same row exchanges and eliminations to a right-hand side, and the
   back substitution: emit_dense_solve_line is the two; a linear block
   whose J is the same in both of its passes factors once and substitutes
   per pass (emit_linear_block). The caller declares pv[n] and qd[n]. */
static void emit_dense_factor_line(Emit *em, FILE *f, int n)
{
    fprintf(f, "        {   /* Gaussian elimination of J, partial pivoting, straight-line: pv, multipliers, qd */\n"
               "        int piv;\n%s", n > 1 ? "        double tmp, l;\n" : "");
    emit_factor_stages(em, f, n, 0);
    fprintf(f, "        }\n");
}

/* J dz = r for one r with emit_dense_factor_line's factors (iterations'
   indent: inside the block's loop). */
static void emit_dense_subst_line(Emit *em, FILE *f, int n)
{
    long k = em->mult > 0 ? em->mult : 1;
    int c, i, m;
    fprintf(f, "            {   /* the factors' row exchanges and eliminations on r, then back substitution */\n%s",
            n > 1 ? "            double tmp;\n" : "");
    for (c = 0; c < n - 1; c++) {
        fprintf(f, "            tmp = r[%d]; r[%d] = r[pv[%d]]; r[pv[%d]] = tmp;\n", c, c, c, c);
        for (i = c + 1; i < n; i++)
            fprintf(f, "            r[%d] -= J[%d] * r[%d];\n", i, i * n + c, c);
        count_fixed(em, k * (n - c - 1), k * (n - c - 1), 0, 0);
    }
    for (i = n - 1; i >= 0; i--) {
        fprintf(f, "            dz[%d] = (r[%d]", i, i);
        for (m = i + 1; m < n; m++)
            fprintf(f, " - J[%d] * dz[%d]", i * n + m, m);
        fprintf(f, ") * qd[%d];\n", i);
        count_fixed(em, k * (n - i - 1), k * (n - i), 0, 0);
    }
    fprintf(f, "            }\n");
}

/* emit_dense_solve as straight-line code, for one right-hand side (a
   linear block whose J reads its unknowns, or the step's without
   sensitivity columns): emit_dense_factor_line, then emit_dense_subst_line
   with those factors, the same partial pivoting (the pivot row a
   data-dependent index, every statement run on every call) and one
   reciprocal per pivot instead of a division per entry of the back
   substitution. Declares what it uses. */
static void emit_dense_solve_line(Emit *em, FILE *f, int n)
{
    fprintf(f, "        {   /* Gaussian elimination, partial pivoting, straight-line */\n"
               "        double qd[%d];\n        int pv[%d];\n", n, n);
    emit_dense_factor_line(em, f, n);
    emit_dense_subst_line(em, f, n);
    fprintf(f, "        }\n");
}

/* A linear block's iterations: the solve from 0, then one refinement with
   the residual at that solution. One solve alone is exact in exact
   arithmetic, but AT4's clutch block (a locked clutch's stiff coefficient)
   then leaves rounding noise that a central difference of the right-hand
   side sees (tests/generated's Jacobian check: 3e-7 where the derivative is
   0); the refinement removes it. NAME_step's own solve needs none (its
   error is the step's, orders above rounding), nor do the event's solves
   (NAME_solve_held, NAME_solve_event: event_fast), whose values only the
   held relations, the when conditions and their bodies read: a comparison
   that rounding decides is decided by rounding with or without it. */
enum { LINEAR_ITERS = 2 };

/* The passes of a linear block where it is being emitted */
static int linear_passes(const Emit *em)
{
    return event_fast(em) ? 1 : LINEAR_ITERS;
}

/* A nested C block for a Newton or linear block: what the enclosing code
   named stays visible in it, what it names is forgotten at block_leave
   (counted as its own generation); block_enter's result and *gen_outer go
   to block_leave. */
static int block_enter(Emit *em, int *gen_outer)
{
    int saved = cse_enter(em->cse);
    *gen_outer = em->gen_outer;
    em->gen_outer = em->gen;
    em->gen = ++em->gen_last;
    return saved;
}

static void block_leave(Emit *em, int saved, int gen_outer)
{
    cse_leave(em->cse, saved);
    em->gen = em->gen_outer;
    em->gen_outer = gen_outer;
}

/* The end of a block's iteration loop (emit_newton, emit_linear_block):
   each unknown takes its update, the loop's CSE scope closes (cse_enter
   gave saved, the enclosing generation gen_outer), and a finite solution
   becomes the next call's warm start. */
static void emit_block_end(Emit *em, FILE *f, const SchedStep *st, int iters, int saved, int gen_outer)
{
    int j, n = st->n;
    for (j = 0; j < n; j++)
        fprintf(f, "            %s -= dz[%d];\n", wref(em, st->vars[j]), j);
    count_fixed(em, (long)iters * n, 0, 0, n);
    em->mult = 1;
    block_leave(em, saved, gen_outer);
    fprintf(f, "        }\n");
    for (j = 0; j < n; j++)
        fprintf(f, "        if (%s - %s == 0)  /* keep only finite solutions (inf - inf and NaN are not 0) */\n            wk->nw_%s = %s;\n", wref(em, st->vars[j]),
                wref(em, st->vars[j]), em->field[st->vars[j]], wref(em, st->vars[j]));
    fprintf(f, "    }\n");
}

/* Whether no entry of the linear block's J reads one of its unknowns (an
   affine residual's derivative is free of them unless its expression keeps
   a term like z*0), so that J is the same in both passes. */
static int jac_free(Emit *em, const SchedStep *st)
{
    int j;
    em->aff_gen++;
    for (j = 0; j < st->n * st->n; j++)
        if (affine_rec(em, st, st->jac[j]) != 0)
            return 0;
    return 1;
}

/* The largest parts of e that do not read the block's unknowns, as
   temporaries before the block, at the scope of the function that solves
   it (hoist_block_free): counted once more, so
   that each is shared, and printed with what it needs (and counted, for the
   step's operation count). The residuals then read them instead of
   computing them in both passes, and in the step the code after the block
   reads them too (the AT4's clutch block: each clutch's smoothed slip,
   which the clutch torques after it need again). Leaves and held
   relations stay where they are. The caller bumps em->aff_gen. */
static void hoist_free(Emit *em, FILE *f, const SchedStep *st, Expr *e, const char *indent)
{
    int i;
    if (e->nargs == 0 || held_of(em, e) >= 0)
        return;
    if (affine_rec(em, st, e) == 0) {
        cse_add_root(em->cse, e);
        if (em->count)
            count_expr(em, e);
        cse_emit_needed(em->cse, f, e, namer, em, indent, "double");
        return;
    }
    for (i = 0; i < e->nargs; i++)
        hoist_free(em, f, st, e->a[i], indent);
}

/* hoist_free of every residual of linear block st, before its C block */
static void hoist_block_free(Emit *em, FILE *f, const SchedStep *st)
{
    int j;
    em->aff_gen++;
    for (j = 0; j < st->n; j++)
        hoist_free(em, f, st, st->resid[j], "    ");
}

/* A linear block whose J does not read its unknowns (jac_free): J and its
   factors once, then linear_passes() passes of the residual and the
   substitution with those factors, the first from 0. The same bits as the
   passes that compute and factor J each time (J has the same value in
   both), for the work of the residuals twice and J once: the event's solve
   at every 1 ms step of the AT4 carries its clutch block. J's temporaries
   are free of the unknowns, so the residuals may share them from before
   the loop. */
static void emit_linear_block(Emit *em, FILE *f, const SchedStep *st)
{
    const FlatSystem *fs = em->fs;
    int n = st->n, passes = linear_passes(em), j, saved, gen_outer;
    hoist_block_free(em, f, st);                  /* before the block: the code after it may read them too */
    fprintf(f, "    {   /* linear block (residuals affine in its unknowns, J free of them): J factored once, a solve "
               "from 0%s:", passes > 1 ? " and one refinement" : "");
    for (j = 0; j < n; j++)
        fprintf(f, " %s", fs->vars[st->vars[j]].name);
    fprintf(f, " */\n        double r[%d], J[%d], dz[%d], qd[%d];\n        int it, pv[%d];\n", n, n * n, n, n, n);
    for (j = 0; j < n; j++)
        fprintf(f, "        %s = 0.0;\n", wref(em, st->vars[j]));
    /* one C block for J and the loop: its temporaries are not visible after it */
    saved = block_enter(em, &gen_outer);
    for (j = 0; j < n; j++)
        cse_add_root(em->cse, st->resid[j]);
    for (j = 0; j < n * n; j++)
        cse_add_root(em->cse, st->jac[j]);
    for (j = 0; j < n * n; j++)
        emit_assign_rooted(em, f, "        ", arena_printf(em->a, "J[%d]", j), st->jac[j], NO_SPAN);
    emit_dense_factor_line(em, f, n);
    fprintf(f, "        for (it = 0; it < %d; it++) {\n", passes);
    em->mult = passes;
    for (j = 0; j < n; j++)
        emit_assign_rooted(em, f, "            ", arena_printf(em->a, "r[%d]", j), st->resid[j],
                           fs->eqs[st->eqs[j]].span);
    scope_reset(em);
    emit_dense_subst_line(em, f, n);
    emit_block_end(em, f, st, passes, saved, gen_outer);
}

/* Newton block: n residuals, fixed iteration count (LINEAR_ITERS for a
   linear one), Gaussian elimination with partial pivoting over
   compile-time bounds (straight-line for a linear one). */
static void emit_newton(Emit *em, FILE *f, const SchedStep *st)
{
    const FlatSystem *fs = em->fs;
    int n = st->n, lin = newton_linear(em, st), iters = lin ? linear_passes(em) : NEWTON_ITERS, j, k, saved, gen_outer;
    if (lin && jac_free(em, st)) {
        emit_linear_block(em, f, st);
        return;
    }
    fprintf(f, "    {   /* %s:", !lin ? "Newton block" : iters > 1 ? "linear block (residuals affine in its unknowns): a "
                                     "solve from 0 and one refinement" : "linear block (residuals affine in its unknowns): a solve from 0");
    for (j = 0; j < n; j++)
        fprintf(f, " %s", fs->vars[st->vars[j]].name);
    fprintf(f, " */\n        double r[%d], J[%d], dz[%d];\n", n, n * n, n);
    fprintf(f, lin ? "        int it;\n" : "        int it, i, c, m;\n");
    for (j = 0; j < n; j++)
        if (lin)
            fprintf(f, "        %s = 0.0;\n", wref(em, st->vars[j]));
        else
            fprintf(f, "        %s = wk->nw_%s;  /* warm start: the last solution */\n", wref(em, st->vars[j]),
                    em->field[st->vars[j]]);
    fprintf(f, "        for (it = 0; it < %d; it++) {\n", iters);
    em->mult = iters;                             /* the body below runs that often */
    /* a nested C block: what the enclosing code named is visible in it, what
       it names is not visible after it (counted: its own generation) */
    saved = block_enter(em, &gen_outer);
    /* residuals and Jacobian share their subexpressions: every root is
       counted before any is printed */
    for (j = 0; j < n; j++)
        cse_add_root(em->cse, st->resid[j]);
    for (j = 0; j < n * n; j++)
        cse_add_root(em->cse, st->jac[j]);
    for (j = 0; j < n; j++)
        emit_assign_rooted(em, f, "            ", arena_printf(em->a, "r[%d]", j), st->resid[j],
                           fs->eqs[st->eqs[j]].span);
    for (j = 0; j < n; j++)
        for (k = 0; k < n; k++)
            emit_assign_rooted(em, f, "            ", arena_printf(em->a, "J[%d]", j * n + k), st->jac[j * n + k],
                               NO_SPAN);
    scope_reset(em);
    if (lin)
        emit_dense_solve_line(em, f, n);
    else
        emit_dense_solve(em, f, n, 1);
    emit_block_end(em, f, st, iters, saved, gen_outer);
}

static void fn_head(Emit *em, FILE *f, const char *ret, const char *name, const char *rest)
{
    const char *M = em->M;
    fprintf(f, "%s %s_%s(double t, %s%s)\n{\n", ret, M, name, model_args(em, 0, 0), rest);
}

/* Rule: a function body of more than EMIT_SPLIT statements is printed as
   functions NAME_<fn>_part<k> of EMIT_PART statements each, every one its
   own CSE scope, which the function calls in order; shorter bodies print
   inline (every model of models/ and examples/: the AT4's 425 parameter
   defaults are the longest). gcc -O2 spends time per statement that grows
   with the size of its basic block (alias walking for every load past the
   stores before it, PRE, SLP over runs of stores): bench/scale.sh's chain of
   1000 volumes, whose solve has 8000 statements and its defaults 10000,
   took 52 s of CPU in gcc as single functions. A temporary shared across
   parts is computed again in each: the same expression, the same value. */
#define EMIT_SPLIT 1024
#define EMIT_PART 128

/* What a parted function's parts take: their parameter list, the caller's
   arguments and the casts to void that keep -Wunused-parameter quiet. */
typedef struct Parted {
    const char *name;                             /* the function's name after NAME_ */
    const char *params;                           /* "NAME_params *p" */
    const char *args;                             /* "p" */
    const char *unused;                           /* "(void)p;" */
} Parted;

typedef void (*EmitItem)(Emit *em, FILE *f, int k, void *ctx);

/* "NAME_PART void NAME_<fn>_part<k>(": static, and out of line where the
   compiler takes the hint, as gcc puts a static function called once back
   into its caller whatever its size (and -O2 then spends as long on the
   whole as before); the macro once per file, before its first part. */
static void part_head(Emit *em, FILE *f, const char *name, int part)
{
    if (!em->part_macro)
        fprintf(f, "/* a part of a long function, kept out of line (its caller is as long as before otherwise) */\n"
                   "#if defined(__GNUC__)\n#define %s_PART static __attribute__((noinline))\n#else\n"
                   "#define %s_PART static\n#endif\n\n", em->M, em->M);
    em->part_macro = 1;
    fprintf(f, "%s_PART void %s_%s_part%d(", em->M, em->M, name, part);
}

/* The parts of a body of n statements (item prints the k-th), before the
   function that calls them; how many, 0 when the body prints inline. */
static int emit_parts(Emit *em, FILE *f, const Parted *pt, int n, EmitItem item, void *ctx)
{
    int k, i, part = 0;
    if (n <= EMIT_SPLIT)
        return 0;
    for (k = 0; k < n; k += EMIT_PART, part++) {
        int end = k + EMIT_PART < n ? k + EMIT_PART : n;
        part_head(em, f, pt->name, part);
        fprintf(f, "%s)\n{\n    %s\n", pt->params, pt->unused);
        scope_reset(em);
        for (i = k; i < end; i++)
            item(em, f, i, ctx);
        fprintf(f, "}\n\n");
    }
    return part;
}

/* The body: the calls of its parts, or its n statements in one CSE scope. */
static void emit_body(Emit *em, FILE *f, const Parted *pt, int nparts, int n, EmitItem item, void *ctx)
{
    int k;
    scope_reset(em);
    if (!nparts)
        for (k = 0; k < n; k++)
            item(em, f, k, ctx);
    for (k = 0; k < nparts; k++)
        fprintf(f, "    %s_%s_part%d(%s);\n", em->M, pt->name, k, pt->args);
}

/* The parts' signature for a function of the model's arguments (fn_head)
   with the extra parameter extra ("NAME_vars *w") passed as arg ("w"). */
static Parted model_parted(Emit *em, const char *name, const char *extra, const char *arg)
{
    Parted pt;
    pt.name = name;
    pt.params = arena_printf(em->a, "double t, %s, %s", model_args(em, 0, 0), extra);
    pt.args = arena_printf(em->a, "t, x, d, wk, u, p, q, %s", arg);
    pt.unused = arena_printf(em->a, "(void)t; (void)x; (void)d; (void)wk; (void)u; (void)p; (void)q; (void)%s;", arg);
    return pt;
}

/* NAME_solve computes every variable (outputs, --all); the core variant only
   what the derivatives, zero crossings and events need, for the calls the
   integrator makes over and over. The core steps depend on no other step, so
   NAME_solve is the core followed by the rest. */
/* The steps of sch selected by mask (all when mask is NULL), in order, in
   one CSE scope: assignments and Newton blocks. */
static void emit_steps(Emit *em, FILE *f, const Schedule *sch, const char *mask)
{
    int i;
    scope_reset(em);
    for (i = 0; i < sch->nsteps; i++) {
        const SchedStep *st = &sch->steps[i];
        if (mask && !mask[i])
            continue;
        if (st->kind == SK_ASSIGN)
            emit_assign(em, f, "    ", wref(em, st->vars[0]), st->value[0], em->fs->eqs[st->eqs[0]].span);
        else
            emit_newton(em, f, st);
    }
}

/* the k-th of the steps ctx lists: an assignment or a Newton block */
static void solve_item(Emit *em, FILE *f, int k, void *ctx)
{
    const SchedStep *st = &em->s->steps[((int *)ctx)[k]];
    if (st->kind == SK_ASSIGN)
        emit_assign(em, f, "    ", wref(em, st->vars[0]), st->value[0], em->fs->eqs[st->eqs[0]].span);
    else
        emit_newton(em, f, st);
}

static void emit_solve(Emit *em, FILE *f, int core_only)
{
    const Schedule *s = em->s;
    int split = em->ncore < s->nsteps, i, n = 0, nparts;
    const char *name = core_only ? "solve_core" : "solve";
    int *steps = arena_alloc(em->a, sizeof(int) * (size_t)(s->nsteps + 1));
    Parted pt = model_parted(em, name, arena_printf(em->a, "%s_vars *w", em->M), "w");
    for (i = 0; i < s->nsteps; i++)
        if (!split || (core_only ? em->core[i] : !em->core[i]))
            steps[n++] = i;
    nparts = emit_parts(em, f, &pt, n, solve_item, steps);
    fputs("static ", f);                          /* a helper: outputs_eval is the entry point */
    fn_head(em, f, "void", name, arena_printf(em->a, ", %s_vars *w", em->M));
    fprintf(f, "    (void)t; (void)x; (void)d; (void)wk; (void)u; (void)p; (void)q; (void)w;\n");
    if (!core_only && split)
        fprintf(f, "    %s_solve_core(t, x, d, wk, u, p, q, w);\n", em->M);
    emit_body(em, f, &pt, nparts, n, solve_item, steps);
    fprintf(f, "}\n\n");
}

/* static NAME_solve_outputs: the steps the outputs read, in order, in parts
   like NAME_solve; NAME_outputs_eval without the vars (each row, and the
   runtime's test whether an event changed a row) calls it instead. Not
   emitted when the outputs read every step. */
static void emit_solve_outputs(Emit *em, FILE *f)
{
    const Schedule *s = em->s;
    int i, n = 0, nparts;
    int *steps;
    Parted pt;
    if (em->noutsteps == s->nsteps)
        return;
    steps = arena_alloc(em->a, sizeof(int) * (size_t)(s->nsteps + 1));
    pt = model_parted(em, "solve_outputs", arena_printf(em->a, "%s_vars *w", em->M), "w");
    for (i = 0; i < s->nsteps; i++)
        if (em->outmask[i])
            steps[n++] = i;
    nparts = emit_parts(em, f, &pt, n, solve_item, steps);
    fputs("static ", f);
    fn_head(em, f, "void", "solve_outputs", arena_printf(em->a, ", %s_vars *w", em->M));
    fprintf(f, "    (void)t; (void)x; (void)d; (void)wk; (void)u; (void)p; (void)q; (void)w;\n");
    emit_body(em, f, &pt, nparts, n, solve_item, steps);
    fprintf(f, "}\n\n");
}

static const char *core_fn(const Emit *em)
{
    return em->ncore < em->s->nsteps ? "solve_core" : "solve";
}

typedef struct CoreCtx {
    char *need;                                   /* per var */
} CoreCtx;

static void core_mark(void *ctx, int var)
{
    ((CoreCtx *)ctx)->need[var] = 1;
}

/* mask the steps of sch that compute a var in need, and what they read in
   turn (need grows); returns how many. */
static int mark_needed(const Schedule *sch, char *need, char *mask)
{
    CoreCtx c;
    int i, j, n = 0;
    c.need = need;
    for (i = sch->nsteps - 1; i >= 0; i--) {
        const SchedStep *st = &sch->steps[i];
        for (j = 0; j < st->n; j++)
            mask[i] |= need[st->vars[j]];
        if (!mask[i])
            continue;
        n++;
        for (j = 0; j < st->n; j++)
            expr_each_var(st->kind == SK_ASSIGN ? st->value[j] : st->resid[j], core_mark, &c);
    }
    return n;
}

/* Whether the model has the event's solves (emit_solve_event): when
   clauses or held relations, and steps they read */
static int event_solves(const Emit *em)
{
    return (em->fs->nwhens || em->nheld) && em->nevent > 0;
}

/* The steps the integrator needs (core: backwards from the derivatives and
   the zero crossings) and those NAME_event needs (from the when conditions
   and the when/every bodies); NAME_event computes its own. */
static void compute_core(Emit *em)
{
    const Schedule *s = em->s;
    const FlatSystem *fs = em->fs;
    CoreCtx c, e;
    int i, j;
    c.need = arena_alloc(em->a, (size_t)fs->nvars + 1);
    e.need = arena_alloc(em->a, (size_t)fs->nvars + 1);
    for (i = 0; i < fs->nvars; i++)
        c.need[i] = fs->vars[i].kind == VK_DER;
    for (i = 0; i < s->nroots; i++)
        expr_each_var(s->roots[i], core_mark, &c);
    for (i = 0; i < em->nheld; i++)
        expr_each_var(em->held[i], core_mark, &e);
    for (i = 0; i < fs->nwhens; i++) {
        if (fs->whens[i].cond)
            expr_each_var(fs->whens[i].cond, core_mark, &e);
        for (j = 0; j < fs->whens[i].nacts; j++)
            expr_each_var(fs->whens[i].acts[j].value, core_mark, &e);
    }
    em->core = arena_alloc(em->a, (size_t)s->nsteps + 1);
    em->ncore = mark_needed(s, c.need, em->core);
    em->evmask = arena_alloc(em->a, (size_t)s->nsteps + 1);
    em->nevent = mark_needed(s, e.need, em->evmask);
    /* of those, the ones the held relations read: a pass whose relations
       change stops after them (emit_event) */
    e.need = arena_alloc(em->a, (size_t)fs->nvars + 1);
    for (i = 0; i < em->nheld; i++)
        expr_each_var(em->held[i], core_mark, &e);
    em->heldmask = arena_alloc(em->a, (size_t)s->nsteps + 1);
    em->nheldsteps = mark_needed(s, e.need, em->heldmask);
    /* the steps the outputs read (NAME_outputs_eval without the vars) */
    e.need = arena_alloc(em->a, (size_t)fs->nvars + 1);
    for (i = 0; i < fs->noutputs; i++) {
        const int v = fs->outputs[i].var;
        e.need[v] = 1;
        if (fs->vars[v].alias_of >= 0)
            e.need[fs->vars[v].alias_of] = 1;
    }
    em->outmask = arena_alloc(em->a, (size_t)s->nsteps + 1);
    em->noutsteps = mark_needed(s, e.need, em->outmask);
    em->outneed = e.need;
    em->nreststeps = 0;
    for (i = 0; i < s->nsteps; i++)
        em->nreststeps += em->evmask[i] && !em->heldmask[i];
    /* what the relations and conditions read, through the blocks: an event
       assignment to anything else needs no further pass */
    e.need = em->feeds = arena_alloc(em->a, (size_t)fs->nvars + 1);
    for (i = 0; i < em->nheld; i++)
        expr_each_var(em->held[i], core_mark, &e);
    for (i = 0; i < fs->nwhens; i++)
        if (fs->whens[i].cond)
            expr_each_var(fs->whens[i].cond, core_mark, &e);
    (void)mark_needed(s, e.need, arena_alloc(em->a, (size_t)s->nsteps + 1));
    /* NAME_roots computes the zero-crossing functions from the event's own
       solves where those hold every step the roots read: the functions
       CVODE locates and the relations and conditions the event then
       evaluates are then the same bits (the event's solves make one pass,
       the core two: a crossing one rounding apart could be lost) */
    e.need = arena_alloc(em->a, (size_t)fs->nvars + 1);
    for (i = 0; i < s->nroots; i++)
        expr_each_var(s->roots[i], core_mark, &e);
    {
        char *rootmask = arena_alloc(em->a, (size_t)s->nsteps + 1);
        (void)mark_needed(s, e.need, rootmask);
        em->roots_by_event = s->nroots > 0 && event_solves(em);
        for (i = 0; i < s->nsteps && em->roots_by_event; i++)
            em->roots_by_event = !rootmask[i] || em->evmask[i];
    }
}

/* dx of the k-th state from the solve's vars (ctx: "wv." or in a part "w->") */
static void rhs_item(Emit *em, FILE *f, int k, void *ctx)
{
    int sv = em->s->states[k];
    fprintf(f, "    dx->%s = %s%s;\n", em->field[sv], (const char *)ctx, em->field[em->fs->vars[sv].partner]);
}

static void emit_rhs(Emit *em, FILE *f)
{
    const Schedule *s = em->s;
    Parted pt;
    int nparts;
    pt.name = "rhs";
    pt.params = arena_printf(em->a, "const %s_vars *w, %s_state *dx", em->M, em->M);
    pt.args = "&wv, dx";
    pt.unused = "(void)w; (void)dx;";
    nparts = emit_parts(em, f, &pt, s->nstates, rhs_item, "w->");
    fn_head(em, f, "void", "rhs", arena_printf(em->a, ", %s_state *dx", em->M));
    fprintf(f, "    %s_vars wv;\n    %s_%s(t, x, d, wk, u, p, q, &wv);\n", em->M, em->M, core_fn(em));
    emit_body(em, f, &pt, nparts, s->nstates, rhs_item, "wv.");
    if (!s->nstates)
        fputs("    (void)dx;\n", f);
    fprintf(f, "}\n\n");
}

/* "<pre><expr><post>" with the CSE temporaries it needs first */
static void emit_stmt(Emit *em, FILE *f, const char *indent, const char *pre, const Expr *e, const char *post)
{
    if (em->count)
        count_expr(em, e);
    cse_add_root(em->cse, (Expr *)e);
    print_expr(em, f, e, indent);
    fprintf(f, "%s%s", indent, pre);
    cse_print_c(em->cse, f, e, namer, em, "double");
    fprintf(f, "%s\n", post);
}

/* Sensitivity of a var to seeded state number col: "sx[k*NCOL + col]" for
   seed k, "sw[slot*NCOL + col]" for an unknown of the schedule, NULL for what
   is constant (parameters, inputs, unseeded states). */
static const char *sens(Emit *em, int v)
{
    if (em->col_of[v] >= 0)
        return arena_printf(em->a, "sx[%d + col]", em->col_of[v] * em->ncol);
    if (em->slot[v] >= 0)
        return arena_printf(em->a, "sw[%d + col]", em->slot[v] * em->ncol);
    return NULL;
}

typedef struct VarList {
    int *v;
    int n, cap;
    Arena *a;
} VarList;

static void varlist_add(void *ctx, int var)
{
    VarList *l = ctx;
    l->v = arena_grow(l->a, l->v, &l->cap, l->n + 1, sizeof *l->v);
    l->v[l->n++] = var;
}

/* d value / d x_j by the chain rule through every scheduled block (forward
   mode, one seeded column per state): an assigned var's sensitivity is the
   sum of its partials times its operands' sensitivities; a Newton block's
   unknowns solve Jb * s_z = -(partials of the residuals outside the block). */
/* The sensitivity code for the steps of sch selected by mask, after w holds
   the solution: declares nothing, uses sx, sw, col, i, c, m. */
static void emit_sens_steps(Emit *em, FILE *f, const Schedule *sch, const char *mask)
{
    const FlatSystem *fs = em->fs;
    int nc = em->ncol, i, j, k;
    for (i = 0; i < sch->nsteps; i++) {
        const SchedStep *st = &sch->steps[i];
        VarList vl;
        if (!mask[i])
            continue;
        scope_reset(em);
        fputs("    {\n", f);
        if (st->kind == SK_ASSIGN) {
            const char **sv;
            int np = 0;
            memset(&vl, 0, sizeof vl);
            vl.a = em->a;
            expr_each_var(st->value[0], varlist_add, &vl);
            sv = arena_alloc(em->a, sizeof(char *) * (size_t)(vl.n + 1));
            fprintf(f, "        double part[%d];\n", vl.n ? vl.n : 1);
            for (k = 0; k < vl.n; k++) {
                Expr *part;
                if (!sens(em, vl.v[k]))
                    continue;
                part = expr_diff(fs->pool, st->value[0], vl.v[k]);
                if (expr_is_num(part, 0))
                    continue;
                emit_stmt(em, f, "        ", arena_printf(em->a, "part[%d] = ", np), part, ";");
                sv[np++] = sens(em, vl.v[k]);
            }
            fprintf(f, "        for (col = 0; col < %d; col++)\n            %s = 0", nc, sens(em, st->vars[0]));
            for (k = 0; k < np; k++)
                fprintf(f, "\n                + part[%d] * %s", k, sv[k]);
            count_fixed(em, (long)nc * np, (long)nc * np, 0, 0);
            if (!np)
                fputs(";\n        (void)part", f);
            fputs(";\n", f);
        } else {
            int n = st->n;
            fprintf(f, "        double r[%d], J[%d], dz[%d];\n", n * nc, n * n, n * nc);
            for (j = 0; j < n; j++) {
                memset(&vl, 0, sizeof vl);
                vl.a = em->a;
                expr_each_var(st->resid[j], varlist_add, &vl);
                fprintf(f, "        for (col = 0; col < %d; col++)\n            r[%d * %d + col] = 0;\n", nc, j, nc);
                for (k = 0; k < vl.n; k++) {
                    const char *sv = sens(em, vl.v[k]);
                    int inblock = 0, q;
                    Expr *part;
                    for (q = 0; q < n; q++)
                        inblock |= st->vars[q] == vl.v[k];
                    if (!sv || inblock)
                        continue;
                    part = expr_diff(fs->pool, st->resid[j], vl.v[k]);
                    if (expr_is_num(part, 0))
                        continue;
                    emit_stmt(em, f, "        ", "{\n            const double pr = ", part, ";");
                    fprintf(f, "            for (col = 0; col < %d; col++)\n                r[%d * %d + col] -= pr * %s;\n        }\n",
                            nc, j, nc, sv);
                    count_fixed(em, nc, nc, 0, 0);
                }
                for (k = 0; k < n; k++)
                    emit_assign(em, f, "        ", arena_printf(em->a, "J[%d]", j * n + k), st->jac[j * n + k], NO_SPAN);
            }
            emit_dense_solve(em, f, n, nc);
            for (j = 0; j < n; j++)
                fprintf(f, "        for (col = 0; col < %d; col++)\n            %s = dz[%d * %d + col];\n", nc,
                        sens(em, st->vars[j]), j, nc);
        }
        fputs("    }\n", f);
    }
}

/* Slots for the sensitivities of every unknown the steps of sch solve. */
static int assign_slots(Emit *em, const Schedule *sch)
{
    int i, j, n = 0;
    for (i = 0; i < em->fs->nvars; i++)
        em->slot[i] = -1;
    for (i = 0; i < sch->nsteps; i++)
        for (j = 0; j < sch->steps[i].n; j++)
            em->slot[sch->steps[i].vars[j]] = n++;
    return n;
}

/* d value / d x_j by the chain rule through every scheduled block (forward
   mode over all state columns at once): an assigned var's sensitivity is the
   sum of its partials times its operands' sensitivities; a Newton block's
   unknowns solve Jb * s_z = -(partials of the residuals outside the block).
   Each partial is evaluated once and applied to every column. */
/* Rule: the forward sensitivities live on the generated function's stack
   (DESIGN.md §4: no malloc, no globals), sx and sw one double per column
   for each state and each unknown, a Newton block's r and dz one for each of
   its unknowns. Where all nx columns at once would take more than
   EMIT_SENS_STACK doubles (256 KB), the columns are taken in chunks of ncol
   (c0 the first of the chunk), the partials evaluated again for each chunk:
   a 1000-state model with a Newton block would otherwise ask for over 8 MB,
   the whole of a default stack. */
#define EMIT_SENS_STACK 32768

static void emit_jac_forward(Emit *em, FILE *f)
{
    const Schedule *s = em->s;
    const FlatSystem *fs = em->fs;
    int nx = em->nx, i, nslot, nc, maxn = 0;
    size_t per_col;
    for (i = 0; i < fs->nvars; i++)
        em->col_of[i] = em->role[i] == ROLE_X ? em->order[i] : -1;
    nslot = assign_slots(em, s);
    for (i = 0; i < s->nsteps; i++)
        if (s->steps[i].kind != SK_ASSIGN && s->steps[i].n > maxn)
            maxn = s->steps[i].n;
    per_col = (size_t)nx + (size_t)nslot + 2 * (size_t)maxn;
    nc = per_col * (size_t)nx <= EMIT_SENS_STACK ? nx : (int)(EMIT_SENS_STACK / per_col);
    if (nc < 1)
        nc = 1;
    em->ncol = nc;
    fprintf(f, "    %s_vars wv, *w = &wv;\n    double sx[%zu], sw[%zu];\n    int col, i, c, m%s;\n", em->M,
            nx > 0 ? (size_t)nx * (size_t)nc : 1, nslot > 0 && nx > 0 ? (size_t)nslot * (size_t)nc : 1,
            nc < nx ? ", c0" : "");
    fprintf(f, "    %s_%s(t, x, d, wk, u, p, q, w);\n", em->M, core_fn(em));
    fprintf(f, "    (void)i; (void)c; (void)m;\n");
    if (nc < nx)
        fprintf(f, "    for (c0 = 0; c0 < %d; c0 += %d) {  /* the columns c0 .. c0 + %d, EMIT_SENS_STACK */\n",
                nx, nc, nc - 1);
    /* one pass: column col is state col; in chunks, state c0 + col */
    fprintf(f, "    for (i = 0; i < %zu; i++)\n        sx[i] = i / %d == %si %% %d;\n", (size_t)nx * (size_t)nc, nc,
            nc < nx ? "c0 + " : "", nc);
    emit_sens_steps(em, f, s, em->core);
    for (i = 0; i < s->nstates; i++)
        fprintf(f, "    for (col = 0; col < %d%s; col++)  /* d der(%s) / d x_%s */\n        jac[%d + %s * %d] = %s;\n",
                nc, nc < nx ? arena_printf(em->a, " && c0 + col < %d", nx) : "", fs->vars[s->states[i]].name,
                nc < nx ? "(c0+col)" : "col", i, nc < nx ? "(c0 + col)" : "col", nx,
                sens(em, fs->vars[s->states[i]].partner));
    fprintf(f, "%s    return 1;\n}\n", nc < nx ? "    }\n" : "");
}

static void mark_newton(Emit *em, const Schedule *sch)
{
    int i, j;
    for (i = 0; i < sch->nsteps; i++)
        if (sch->steps[i].kind == SK_NEWTON)
            for (j = 0; j < sch->steps[i].n; j++)
                if (!em->nwvar[sch->steps[i].vars[j]]++)
                    em->nnewton++;
    for (i = 0; i < em->fs->nvars; i++)
        em->nwvar[i] = em->nwvar[i] != 0;
}

/* Backwards over sch from the vars marked in need: which steps are needed. */

static int is_reduced(const Emit *em, int v)
{
    return em->role[v] == ROLE_X && em->rt->fs->vars[v].kind != VK_STATE;
}

/* The real-time step needs the derivatives of the integrated states and the
   quasi-steady values of the reduced ones (so outputs read current values);
   after the update, only the reduced states are refreshed. */
static void compute_rt_masks(Emit *em)
{
    const Schedule *rt = em->rt;
    const FlatSystem *fs = em->fs;
    char *need = arena_alloc(em->a, (size_t)fs->nvars + 1);
    int i;
    em->rt_core = arena_alloc(em->a, (size_t)rt->nsteps + 1);
    em->rt_refresh = arena_alloc(em->a, (size_t)rt->nsteps + 1);
    for (i = 0; i < rt->nstates; i++)
        need[fs->vars[rt->states[i]].partner] = 1;
    for (i = 0; i < fs->nvars; i++)
        need[i] |= is_reduced(em, i);
    mark_needed(rt, need, em->rt_core);
    need = arena_alloc(em->a, (size_t)fs->nvars + 1);
    for (i = 0; i < fs->nvars; i++)
        need[i] = is_reduced(em, i);
    em->nrefresh = mark_needed(rt, need, em->rt_refresh);
}

/* The reduced states that are aliases of solved unknowns, copied into x. */
static void emit_reduced_aliases(Emit *em, FILE *f)
{
    const FlatSystem *fs = em->fs, *rfs = em->rt->fs;
    int i;
    for (i = 0; i < fs->nvars; i++) {
        int r = rfs->vars[i].alias_of;
        if (!is_reduced(em, i) || r < 0)
            continue;
        fprintf(f, "    x->%s = %s%s;  /* reduced state, alias of %s */\n", em->field[i],
                rfs->vars[i].alias_sign < 0 ? "-" : "", wref(em, r), fs->vars[r].name);
    }
}

/* static void NAME_rt_NAME(...): the steps of the real-time system in mask;
   reduced states land in x (aliases of them copied last). */
static void emit_rt_solve(Emit *em, FILE *f, const char *name, const char *mask)
{
    const Schedule *rt = em->rt;
    const char *M = em->M;
    fprintf(f, "static void %s_%s(double t, %s, %s_vars *w)\n{\n", M, name, model_args(em, 1, 0), M);
    fprintf(f, "    (void)t; (void)x; (void)d; (void)wk; (void)u; (void)p; (void)q; (void)w;\n");
    emit_steps(em, f, rt, mask);
    emit_reduced_aliases(em, f);
    fprintf(f, "}\n\n");
}

/* ------------------------------------------------ straight-line sparse LU */

/* The stored entries of a block's matrices, from the plan (rtplan.c): A_ij of
   block b in matrix a ("a": I - gamma*h*J or I - h*J, "e": ROS2's I - h*J)
   is a_<row>_<col>, named by the real-time system's states it couples (rt
   order, as the comment on its declaration says); q<a>_<k> = 1 / A_kk. */
static const char *lu_entry(Emit *em, const RtBlock *b, const char *a, int i, int j)
{
    return arena_printf(em->a, "%s_%d_%d", a, b->member[i], b->member[j]);
}

static const char *lu_inv(Emit *em, const RtBlock *b, const char *a, int k)
{
    return arena_printf(em->a, "q%s_%d", a, b->member[k]);
}

/* One declaration per stored entry, in the nmat matrices mats ("a", "e"),
   with init (" = 0" or ""), and the states it couples. */
static void emit_lu_decls(Emit *em, FILE *f, const RtBlock *b, const char *const *mats, int nmat, const char *init)
{
    const Schedule *rt = em->rt;
    const FlatSystem *fs = em->fs;
    int n = b->n, i, j, m;
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++) {
            if (!b->nz[(size_t)i * n + j] || (i == j && b->one[i]))
                continue;
            fputs("    double", f);
            for (m = 0; m < nmat; m++)
                fprintf(f, "%s %s%s", m ? "," : "", lu_entry(em, b, mats[m], i, j), init);
            fprintf(f, ";  /* d der(%s) / d %s */\n", fs->vars[rt->states[b->member[i]]].name,
                    fs->vars[rt->states[b->member[j]]].name);
        }
}

/* Straight-line LU of block b in place over its stored entries, the plan's
   factor program printed (rtplan.c's lu_program has the rule). No loops, no
   branches on data (a zero pivot is replaced by 1e-300, as in the Newton
   blocks); stiff_pivot_check runs the same program at the sampled points. */
static void emit_lu_factor(Emit *em, FILE *f, const RtBlock *b, const char *a)
{
    int o;
    for (o = 0; o < b->nfactor; o++) {
        const RtLuOp *op = &b->factor[o];
        switch (op->kind) {
        case RT_UNIT:                             /* A_kk is exactly 1 */
            break;
        case RT_PIVOT: {
            const char *akk = lu_entry(em, b, a, op->k, op->k);
            fprintf(f, "    const double %s = 1.0 / (%s != 0 ? %s : 1e-300);\n", lu_inv(em, b, a, op->k), akk, akk);
            count_fixed(em, 0, 0, 1, 1);
            break;
        }
        case RT_SCALE:
            fprintf(f, "    %s *= %s;\n", lu_entry(em, b, a, op->i, op->k), lu_inv(em, b, a, op->k));
            count_fixed(em, 0, 1, 0, 0);
            break;
        case RT_UPDATE:
            fprintf(f, "    %s -= %s * %s;\n", lu_entry(em, b, a, op->i, op->j), lu_entry(em, b, a, op->i, op->k),
                    lu_entry(em, b, a, op->k, op->j));
            count_fixed(em, 1, 1, 0, 0);
            break;
        default:
            INTERNAL("emit_lu_factor: op %d", op->kind);
        }
    }
}

/* Solve A z = r in place in the array v (v[i] for member i) with the
   factors of emit_lu_factor: the plan's solve program, forward over L (unit
   diagonal), back over U. */
static void emit_lu_solve(Emit *em, FILE *f, const RtBlock *b, const char *a, const char *v)
{
    int o;
    for (o = 0; o < b->nsolve; o++) {
        const RtLuOp *op = &b->solve[o];
        switch (op->kind) {
        case RT_FORWARD:
        case RT_BACK:
            fprintf(f, "    %s[%d] -= %s * %s[%d];\n", v, op->kind == RT_FORWARD ? op->i : op->k,
                    lu_entry(em, b, a, op->kind == RT_FORWARD ? op->i : op->k, op->kind == RT_FORWARD ? op->k : op->j), v,
                    op->kind == RT_FORWARD ? op->k : op->j);
            count_fixed(em, 1, 1, 0, 0);
            break;
        case RT_DIAG:
            fprintf(f, "    %s[%d] *= %s;\n", v, op->k, lu_inv(em, b, a, op->k));
            count_fixed(em, 0, 1, 0, 0);
            break;
        default:
            INTERNAL("emit_lu_solve: op %d", op->kind);
        }
    }
}

/* NAME_step: one step of h. Explicit states by explicit Euler; implicit ones
   by the linearly implicit Euler method (I - h*J_ii) dx_i = h*f_i, which is
   L-stable and first order, with J_ii their block of the real-time system's
   Jacobian (forward sensitivities through the schedule, reduced states
   included); reduced states by their quasi-steady equations. J_ii splits
   into the independent diagonal blocks of the plan (four valves on one
   supply: four small blocks, not one large one), each with its own
   sensitivities and LU over only the steps that depend on it. Every loop has
   a compile-time trip count. */
static void emit_step_symbolic(Emit *em, FILE *f);

/* The sum of the fields of the given roles (x->, u->, d->), added as a
   balanced tree (its latency is log2 of the count, not the count), for a
   finiteness test that is one comparison: s - s is 0 for a finite s and NaN
   otherwise, and a sum beyond DBL_MAX of finite terms is infinite too.
   NULL when no variable has one of the roles; *nterm gets the count. */
static const char *finite_sum(Emit *em, int with_x, int with_u, int with_d, int *nterm)
{
    const FlatSystem *fs = em->fs;
    const char **term = arena_alloc(em->a, sizeof(char *) * (size_t)(fs->nvars + 1));
    int n = 0, i, w;
    for (i = 0; i < fs->nvars; i++)
        if ((with_x && em->role[i] == ROLE_X) || (with_u && em->role[i] == ROLE_U) || (with_d && em->role[i] == ROLE_D))
            term[n++] = arena_printf(em->a, "%s->%s", em->role[i] == ROLE_X ? "x" : em->role[i] == ROLE_U ? "u" : "d",
                                     em->field[i]);
    *nterm = n;
    if (n == 0)
        return NULL;
    for (w = 1; w < n; w *= 2)                    /* pairwise: (a + b) + (c + d) ... */
        for (i = 0; i + w < n; i += 2 * w)
            term[i] = arena_printf(em->a, "(%s + %s)", term[i], term[i + w]);
    return term[0];
}

/* The reduced set's validity indicator (numerics.md §8): J_RR of the
   reduced states (the full system's symbolic Jacobian, at the point the
   refresh left in x), in a static function of its own, NAME_rr_invalid,
   printed before NAME_step: 1 when (-1)^m det J_RR is below
   EmitOptions.rr_bound (stiff_rr_bound: half its smallest value along the
   reference run), NaN included. Its own function, not a block inside the
   step: its temporaries read x after the step, and the step's own
   temporaries of the same expressions (the same hash names) hold the
   values before it. rr_members gives the reduced states, 0 without an
   indicator. */
static int rr_members(const Emit *em, int *R)
{
    const Schedule *s = em->s;
    int m = 0, i;
    if (!(em->o->rr_bound > 0) || !em->o->group || !s->jac)
        return 0;
    for (i = 0; i < s->nstates; i++)
        if (em->o->group[i] == GROUP_REDUCED) {
            if (m == RR_MAX)
                return 0;
            R[m++] = i;
        }
    return m;
}

/* det J_RR of m > 3 reduced states, J_RR in jrr_<i>_<j>: Gaussian
   elimination with partial pivoting as straight-line code (the pivot row a
   data-dependent index, every statement run on every call, as in
   emit_dense_factor_line), det = sign of the row exchanges times the
   product of the pivots. A zero column leaves a zero pivot, whose quotients
   make the later pivots NaN: the indicator's comparison is then false, the
   step invalid, as for a singular J_RR. Its declarations and the name of
   the determinant. */
static const char *emit_rr_det_lu(Emit *em, FILE *f, int m)
{
    int c, i, k;
    fprintf(f, "    double rr_a[%d], rr_tmp, rr_l, rr_sgn = 1.0;\n    int rr_piv;\n", m * m);
    for (i = 0; i < m; i++)
        for (k = 0; k < m; k++)
            fprintf(f, "    rr_a[%d] = jrr_%d_%d;\n", i * m + k, i, k);
    for (c = 0; c < m - 1; c++) {
        fprintf(f, "    rr_piv = %d;\n", c);
        for (i = c + 1; i < m; i++)
            fprintf(f, "    rr_piv = fabs(rr_a[%d]) > fabs(rr_a[rr_piv * %d + %d]) ? %d : rr_piv;\n", i * m + c, m, c, i);
        fprintf(f, "    rr_sgn = rr_piv != %d ? -rr_sgn : rr_sgn;\n", c);
        for (k = c; k < m; k++)
            fprintf(f, "    rr_tmp = rr_a[%d]; rr_a[%d] = rr_a[rr_piv * %d + %d]; rr_a[rr_piv * %d + %d] = rr_tmp;\n",
                    c * m + k, c * m + k, m, k, m, k);
        for (i = c + 1; i < m; i++) {
            fprintf(f, "    rr_l = rr_a[%d] / rr_a[%d];\n", i * m + c, c * m + c);
            for (k = c + 1; k < m; k++)
                fprintf(f, "    rr_a[%d] -= rr_l * rr_a[%d];\n", i * m + k, c * m + k);
        }
        count_fixed(em, (long)(m - c - 1) * (m - c - 1), (long)(m - c - 1) * (m - c - 1), m - c - 1, m - c);
    }
    fprintf(f, "    const double rr_lu = rr_sgn");
    for (c = 0; c < m; c++)
        fprintf(f, " * rr_a[%d]", c * m + c);
    fprintf(f, ";\n");
    count_fixed(em, 0, m, 0, 0);
    return "rr_lu";
}

static void emit_rr_fn(Emit *em, FILE *f)
{
    const Schedule *s = em->s;
    const int n = s->nstates;
    int R[RR_MAX], m = rr_members(em, R), i, j;
    const char *det;
    if (m == 0)
        return;
    fprintf(f, "/* validity of the reduction: (-1)^%d det J_RR of the reduced states at the point x holds\n"
               "   against its bound, half its smallest value along the reference run (a fold, or a mode\n"
               "   slowing down); 1 outside it */\n", m);
    fprintf(f, "static int %s_rr_invalid(double t, %s)\n{\n", em->M, model_args(em, 0, 0));
    fprintf(f, "    (void)t; (void)x; (void)d; (void)wk; (void)u; (void)p; (void)q;\n");
    scope_reset(em);
    for (i = 0; i < m; i++)
        for (j = 0; j < m; j++)
            emit_assign(em, f, "    ", arena_printf(em->a, "const double jrr_%d_%d", i, j), s->jac[(size_t)R[i] * n + R[j]], NO_SPAN);
    if (m == 1)
        det = "jrr_0_0";
    else if (m == 2) {
        det = "jrr_0_0 * jrr_1_1 - jrr_0_1 * jrr_1_0";
        count_fixed(em, 1, 2, 0, 0);
    } else if (m == 3) {
        det = "jrr_0_0 * (jrr_1_1 * jrr_2_2 - jrr_1_2 * jrr_2_1) - jrr_0_1 * (jrr_1_0 * jrr_2_2 - jrr_1_2 * jrr_2_0)"
              " + jrr_0_2 * (jrr_1_0 * jrr_2_1 - jrr_1_1 * jrr_2_0)";
        count_fixed(em, 5, 9, 0, 0);
    } else
        det = emit_rr_det_lu(em, f, m);
    fprintf(f, "    const double rr_det = %s%s%s;\n    return !(rr_det >= %.17g);\n}\n\n",
            m % 2 ? "-(" : "", det, m % 2 ? ")" : "", em->o->rr_bound);
    count_fixed(em, 0, 0, 0, 1);
}

/* The status NAME_step returns (issue 10 item 3): bit 0 (1) when a state
   after the step or an input it read is NaN or infinite; bit 1 (2) when the
   step left the region where it is valid: the reduced set's indicator
   (emit_rr_indicator) and, with pivots (the ROS2 step, its LU in scope),
   a block whose det(I - gamma h J) is not positive (a growing mode with
   gamma h lambda > 1, which the L-stable step damps instead of growing:
   VDPOL's jump, numerics.md §9). The discrete memory is not in it: the step
   takes d const and cannot change it; NAME_event, which writes it, tests it
   (emit_event). A fixed cost (n - 1 additions, the products, the
   comparisons), no branch. */
static void emit_step_status(Emit *em, FILE *f, int pivots)
{
    int n, b, o;
    const char *sum = finite_sum(em, 1, 1, 0, &n);
    const char *grow = NULL;
    const RtPlan *p = em->plan;
    int rr, R[RR_MAX];
    for (b = 0; pivots && p && b < p->nb; b++) {
        const RtBlock *bl = &p->b[b];
        const char *prod = NULL;
        for (o = 0; o < bl->nfactor; o++)
            if (bl->factor[o].kind == RT_PIVOT) {
                const char *q = lu_inv(em, bl, "a", bl->factor[o].k);
                prod = prod ? arena_printf(em->a, "%s * %s", prod, q) : q;
                if (prod != q)
                    count_fixed(em, 0, 1, 0, 0);
            }
        if (prod) {                               /* the inverse pivots' product: 1/det */
            const char *t = arena_printf(em->a, "!(%s > 0)", prod);
            grow = grow ? arena_printf(em->a, "%s | %s", grow, t) : t;
            count_fixed(em, grow == t ? 0 : 1, 0, 0, 1);
        }
    }
    if (grow || rr_members(em, R) > 0)
        fprintf(f, "    int invalid = 0;  /* status bit 1: the step left its valid region */\n");
    rr = rr_members(em, R) > 0;
    if (rr)
        fprintf(f, "    invalid = %s_rr_invalid(t + %s_STEP, x, d, wk, u, p, q);  /* the reduction's validity */\n",
                em->M, em->M);
    if (grow) {
        fprintf(f, "    invalid |= %s;  /* det(I - gamma h J) of a block not positive */\n", grow);
        count_fixed(em, rr, 0, 0, 0);
    }
    if (!sum) {
        fprintf(f, "    return %s;  /* no state or input */\n", rr || grow ? "invalid << 1" : "0");
        return;
    }
    fprintf(f, "    {   /* status: the states and inputs all finite (one sum, one test) */\n"
               "        const double sum = %s;\n        return %s;\n    }\n", sum,
            rr || grow ? "(sum - sum != 0) | invalid << 1" : "sum - sum != 0");
    count_fixed(em, n - 1, 0, 0, 1);
}


static void emit_step_sens(Emit *em, FILE *f);

static void emit_step(Emit *em, FILE *f)
{
    if (em->plan->symbolic)
        emit_step_symbolic(em, f);
    else
        emit_step_sens(em, f);
}

/* ------------------------------------- the one-stage step's sparse sensitivities */

/* The one-stage step of a real-time system with Newton blocks (no symbolic
   Jacobian) gets J_ii by forward sensitivities through the schedule. They
   are sparse: a variable depends on a few implicit states (one clutch's
   valve and piston, not the other three), so each variable carries only the
   columns it depends on, each one straight-line statement into sw[] (no
   loop over every column), and the values and the partials are printed in
   one function, one CSE scope, so a partial reuses what its value computed
   (exp(u) once for u and for d/du). Columns: the implicit states in plan
   order (p->imp), every block at once; blocks never share a column. */
enum { SENS_NONE = -1, SENS_ONE = -2 };           /* idx: no sensitivity; the seed (exactly 1) */

typedef struct SensPart {
    int res;                                      /* the residual (Newton step), 0 for an assignment */
    int var;                                      /* the operand */
    Expr *part;                                   /* d value / d var, or d resid / d var */
} SensPart;

typedef struct StepSens {
    int nc;                                       /* columns: the implicit states */
    int *idx;                                     /* per var * nc + col: sw slot, SENS_ONE or SENS_NONE */
    int nsw;
    SensPart **part;                              /* per rt step: its partials */
    int *npart;
    int **cols;                                   /* per Newton step: its unknowns' columns */
    int *ncols;
} StepSens;

static int sens_any(const StepSens *ss, int v)
{
    int k;
    for (k = 0; k < ss->nc; k++)
        if (ss->idx[v * ss->nc + k] != SENS_NONE)
            return 1;
    return 0;
}

static void sens_part_add(Emit *em, StepSens *ss, int i, int *cap, int res, int var, Expr *part)
{
    ss->part[i] = arena_grow(em->a, ss->part[i], cap, ss->npart[i] + 1, sizeof **ss->part);
    ss->part[i][ss->npart[i]].res = res;
    ss->part[i][ss->npart[i]].var = var;
    ss->part[i][ss->npart[i]].part = part;
    ss->npart[i]++;
}

/* The partials of expression e (step i, residual res) by every operand that
   carries a column, the structural zeros left out; skip: a Newton block's
   own unknowns (solved for, not propagated). */
static void sens_parts_of(Emit *em, StepSens *ss, int i, int *cap, int res, Expr *e, const SchedStep *skip)
{
    VarList vl;
    int k, q;
    memset(&vl, 0, sizeof vl);
    vl.a = em->a;
    expr_each_var(e, varlist_add, &vl);
    for (k = 0; k < vl.n; k++) {
        int inblock = 0;
        Expr *part;
        for (q = 0; skip && q < skip->n; q++)
            inblock |= skip->vars[q] == vl.v[k];
        if (inblock || !sens_any(ss, vl.v[k]))
            continue;
        part = expr_diff(em->fs->pool, e, vl.v[k]);
        if (!expr_is_num(part, 0))
            sens_part_add(em, ss, i, cap, res, vl.v[k], part);
    }
}

typedef struct FeedCtx {
    char *feeds;
} FeedCtx;

static void feed_mark(void *ctx, int var)
{
    ((FeedCtx *)ctx)->feeds[var] = 1;
}

/* Which (var, column) pairs are nonzero, in schedule order, and the sw slot
   of each; the partials of every step in mask that feeds an implicit
   state's derivative (what only the explicit states' derivatives read needs
   no sensitivity: the line pressure's flows). */
static void sens_plan(Emit *em, StepSens *ss, const char *mask)
{
    const Schedule *rt = em->rt;
    const RtPlan *p = em->plan;
    int nc = p->ni, nv = em->fs->nvars, i, j, k, q;
    FeedCtx fc;
    fc.feeds = arena_alloc(em->a, (size_t)nv + 1);
    for (i = 0; i < rt->nstates; i++)
        if (p->imp[i] >= 0)
            fc.feeds[em->fs->vars[rt->states[i]].partner] = 1;
    for (i = rt->nsteps - 1; i >= 0; i--) {      /* backwards: what the marked steps read */
        const SchedStep *st = &rt->steps[i];
        int any = 0;
        for (j = 0; j < st->n; j++)
            any |= fc.feeds[st->vars[j]];
        if (!mask[i] || !any)
            continue;
        for (j = 0; j < st->n; j++) {
            fc.feeds[st->vars[j]] = 1;
            expr_each_var(st->kind == SK_ASSIGN ? st->value[j] : st->resid[j], feed_mark, &fc);
        }
    }
    ss->nc = nc;
    ss->idx = arena_alloc(em->a, sizeof(int) * ((size_t)nv * (size_t)nc + 1));
    for (i = 0; i < nv * nc; i++)
        ss->idx[i] = SENS_NONE;
    for (i = 0; i < rt->nstates; i++)
        if (p->imp[i] >= 0)
            ss->idx[rt->states[i] * nc + p->imp[i]] = SENS_ONE;
    ss->part = arena_alloc(em->a, sizeof(SensPart *) * (size_t)(rt->nsteps + 1));
    ss->npart = arena_alloc(em->a, sizeof(int) * (size_t)(rt->nsteps + 1));
    ss->cols = arena_alloc(em->a, sizeof(int *) * (size_t)(rt->nsteps + 1));
    ss->ncols = arena_alloc(em->a, sizeof(int) * (size_t)(rt->nsteps + 1));
    for (i = 0; i < rt->nsteps; i++) {
        const SchedStep *st = &rt->steps[i];
        int cap = 0;
        if (!mask[i] || !fc.feeds[st->vars[0]])
            continue;
        if (st->kind == SK_ASSIGN) {
            int v = st->vars[0];
            sens_parts_of(em, ss, i, &cap, 0, st->value[0], NULL);
            for (k = 0; k < nc; k++)
                for (q = 0; q < ss->npart[i]; q++)
                    if (ss->idx[ss->part[i][q].var * nc + k] != SENS_NONE) {
                        ss->idx[v * nc + k] = ss->nsw++;
                        break;
                    }
        } else {
            char *in = arena_alloc(em->a, (size_t)nc + 1);
            for (j = 0; j < st->n; j++)
                sens_parts_of(em, ss, i, &cap, j, st->resid[j], st);
            for (q = 0; q < ss->npart[i]; q++)
                for (k = 0; k < nc; k++)
                    in[k] |= ss->idx[ss->part[i][q].var * nc + k] != SENS_NONE;
            ss->cols[i] = arena_alloc(em->a, sizeof(int) * (size_t)(nc + 1));
            for (k = 0; k < nc; k++)
                if (in[k])
                    ss->cols[i][ss->ncols[i]++] = k;
            for (j = 0; j < st->n; j++)           /* a block's unknowns share its columns */
                for (q = 0; q < ss->ncols[i]; q++)
                    ss->idx[st->vars[j] * nc + ss->cols[i][q]] = ss->nsw++;
        }
    }
}

/* "const double NAME = e;" with the temporaries it needs, and a comment */
static void emit_named(Emit *em, FILE *f, const char *indent, const char *name, const Expr *e, const char *note)
{
    if (em->count)
        count_expr(em, e);
    print_expr(em, f, e, indent);
    fprintf(f, "%sconst double %s = ", indent, name);
    cse_print_c(em->cse, f, e, namer, em, "double");
    fprintf(f, ";  /* %s */\n", note);
}

/* The sum over the partials q (names pn[q]) of step i (residual res) of
   part * s(operand, col), as C text with its operation count; NULL when no
   term is nonzero. neg: the negated sum. */
static const char *sens_sum(Emit *em, const StepSens *ss, int i, int res, int col, const char *const *pn, int neg)
{
    const char *s = NULL;
    int q, nterm = 0, nmul = 0;
    for (q = 0; q < ss->npart[i]; q++) {
        const SensPart *sp = &ss->part[i][q];
        int at = ss->idx[sp->var * ss->nc + col];
        const char *term;
        if (sp->res != res || at == SENS_NONE)
            continue;
        if (at == SENS_ONE)
            term = pn[q];
        else {
            term = arena_printf(em->a, "%s*sw[%d]", pn[q], at);
            nmul++;
        }
        s = s ? arena_printf(em->a, "%s %c %s", s, neg ? '-' : '+', term)
              : arena_printf(em->a, "%s%s", neg ? "-" : "", term);
        nterm++;
    }
    count_fixed(em, nterm - (nterm > 0) + (neg && nterm > 0), nmul, 0, 0);
    return s;
}

/* The partials of step i as named constants ds_<step>_<k>; names in pn. */
static const char **sens_emit_parts(Emit *em, FILE *f, const StepSens *ss, int i, const char *indent)
{
    const FlatSystem *fs = em->fs;
    const SchedStep *st = &em->rt->steps[i];
    const char **pn = arena_alloc(em->a, sizeof(char *) * (size_t)(ss->npart[i] + 1));
    int q;
    for (q = 0; q < ss->npart[i]; q++) {
        const SensPart *sp = &ss->part[i][q];
        pn[q] = arena_printf(em->a, "ds_%d_%d", i, q);
        emit_named(em, f, indent, pn[q], sp->part,
                   st->kind == SK_ASSIGN
                       ? arena_printf(em->a, "d %s / d %s", fs->vars[st->vars[0]].name, fs->vars[sp->var].name)
                       : arena_printf(em->a, "d r%d / d %s", sp->res, fs->vars[sp->var].name));
    }
    return pn;
}

/* A Newton block of the step with the sensitivities of its unknowns: J s_z =
   -(d r / d u) s_u over the block's columns. Linear (newton_linear): one
   solve of J [z0 | s_z] = [r(0) | -(d r / d u) s_u] from z = 0, the solution
   and the sensitivities from one elimination; otherwise the iterations of
   emit_newton first, then J at the solution and the sensitivities. */
static void emit_newton_sens(Emit *em, FILE *f, const StepSens *ss, int i)
{
    const FlatSystem *fs = em->fs;
    const SchedStep *st = &em->rt->steps[i];
    int n = st->n, lin = newton_linear(em, st), nc = ss->ncols[i], R = nc + lin, j, k, q, saved, gen_outer;
    const char **pn;
    if (!lin)
        emit_newton(em, f, st);
    if (R == 0)
        return;
    if (lin)
        hoist_block_free(em, f, st);              /* before the block: the code after it may read them */
    fprintf(f, "    {   /* %s:", lin ? "linear block (residuals affine in its unknowns), solved once from 0 with its sensitivities"
                                     : "sensitivities of the Newton block");
    for (j = 0; j < n; j++)
        fprintf(f, " %s", fs->vars[st->vars[j]].name);
    fprintf(f, " */\n        double r[%d], J[%d], dz[%d];\n", n * R, n * n, n * R);
    if (!lin)
        fprintf(f, "        int i, c, m;\n");
    if (lin)
        for (j = 0; j < n; j++)
            fprintf(f, "        %s = 0.0;\n", wref(em, st->vars[j]));
    saved = block_enter(em, &gen_outer);
    for (j = 0; lin && j < n; j++)
        cse_add_root(em->cse, st->resid[j]);
    for (j = 0; j < n * n; j++)
        cse_add_root(em->cse, st->jac[j]);
    for (q = 0; q < ss->npart[i]; q++)
        cse_add_root(em->cse, ss->part[i][q].part);
    for (j = 0; lin && j < n; j++)
        emit_assign_rooted(em, f, "        ", arena_printf(em->a, "r[%d]", j * R), st->resid[j], fs->eqs[st->eqs[j]].span);
    pn = sens_emit_parts(em, f, ss, i, "        ");
    for (j = 0; j < n; j++)
        for (k = 0; k < nc; k++) {
            const char *s = sens_sum(em, ss, i, j, ss->cols[i][k], pn, 1);
            fprintf(f, "        r[%d] = %s;\n", j * R + lin + k, s ? s : "0.0");
        }
    for (j = 0; j < n * n; j++)
        emit_assign_rooted(em, f, "        ", arena_printf(em->a, "J[%d]", j), st->jac[j], NO_SPAN);
    scope_reset(em);
    if (lin && R > 1)
        emit_dense_solve_cols(em, f, n, R);
    else if (lin)
        emit_dense_solve_line(em, f, n);          /* R = 1: the solution alone */
    else
        emit_dense_solve(em, f, n, R);
    for (j = 0; lin && j < n; j++) {
        fprintf(f, "        %s = -dz[%d];\n", wref(em, st->vars[j]), j * R);
        count_fixed(em, 1, 0, 0, 0);
    }
    for (j = 0; j < n; j++)
        for (k = 0; k < nc; k++)
            fprintf(f, "        sw[%d] = dz[%d];  /* d %s / d %s */\n", ss->idx[st->vars[j] * ss->nc + ss->cols[i][k]],
                    j * R + lin + k, fs->vars[st->vars[j]].name, fs->vars[em->plan->impl[ss->cols[i][k]]].name);
    block_leave(em, saved, gen_outer);
    for (j = 0; lin && j < n; j++)
        fprintf(f, "        if (%s - %s == 0)  /* the other functions' warm start: finite solutions only */\n"
                   "            wk->nw_%s = %s;\n", wref(em, st->vars[j]), wref(em, st->vars[j]), em->field[st->vars[j]],
                wref(em, st->vars[j]));
    fprintf(f, "    }\n");
}


/* NAME_step of the one-stage formula with sensitivities (see StepSens):
   the real-time system's steps, each followed by the sensitivities of what
   it solved; then per block of the plan I - h*J_bb over its stored entries,
   its straight-line LU and solve; the increments applied after every block
   is solved at x(t). */
static void emit_step_sens(Emit *em, FILE *f)
{
    const Schedule *rt = em->rt;
    const FlatSystem *fs = em->fs;
    const RtPlan *p = em->plan;
    const char *M = em->M;
    static const char *const mat_a[1] = {"a"};
    StepSens ss;
    int ni = p->ni, i, j, q, bi;
    memset(&ss, 0, sizeof ss);
    sens_plan(em, &ss, em->rt_core);
    if (em->nrefresh)
        emit_rt_solve(em, f, "rt_refresh", em->rt_refresh);
    emit_rr_fn(em, f);
    fprintf(f, "int %s_step(double t, %s)\n{\n", M, model_args(em, 1, 0));
    fprintf(f, "    %s_vars wv, *w = &wv;\n", M);
    fprintf(f, "    double sw[%d];  /* the nonzero sensitivities d var / d x_implicit */\n", ss.nsw ? ss.nsw : 1);
    if (ni)
        fprintf(f, "    double dx[%d];  /* implicit increments: applied after every block is solved at x(t) */\n", ni);
    fprintf(f, "    (void)t; (void)x; (void)d; (void)wk; (void)u; (void)p; (void)q; (void)sw;\n");
    /* one scope: every root counted before any is printed, so values and
       partials share their temporaries */
    scope_reset(em);
    for (i = 0; i < rt->nsteps; i++) {
        if (!em->rt_core[i] || rt->steps[i].kind != SK_ASSIGN)
            continue;
        cse_add_root(em->cse, rt->steps[i].value[0]);
        for (q = 0; q < ss.npart[i]; q++)
            cse_add_root(em->cse, ss.part[i][q].part);
    }
    for (i = 0; i < rt->nsteps; i++) {
        const SchedStep *st = &rt->steps[i];
        if (!em->rt_core[i])
            continue;
        if (st->kind == SK_ASSIGN) {
            const char **pn;
            int k;
            emit_assign_rooted(em, f, "    ", wref(em, st->vars[0]), st->value[0], fs->eqs[st->eqs[0]].span);
            pn = sens_emit_parts(em, f, &ss, i, "    ");
            for (k = 0; k < ss.nc; k++) {
                int at = ss.idx[st->vars[0] * ss.nc + k];
                if (at >= 0)
                    fprintf(f, "    sw[%d] = %s;\n", at, sens_sum(em, &ss, i, 0, k, pn, 0));
            }
        } else
            emit_newton_sens(em, f, &ss, i);
    }
    emit_reduced_aliases(em, f);
    for (bi = 0; bi < p->nb; bi++) {
        const RtBlock *b = &p->b[bi];
        int nc = b->n;
        fprintf(f, "    {   /* linearly implicit Euler, block %d:", bi);
        for (i = 0; i < nc; i++)
            fprintf(f, " %s", fs->vars[rt->states[b->member[i]]].name);
        fprintf(f, " */\n    double r[%d];\n", nc);
        /* I - h*J over the block's stored entries (what its derivatives
           depend on through the schedule, with the fill of the plan's pivot
           order), factorised as straight-line code as in emit_step_symbolic */
        emit_lu_decls(em, f, b, mat_a, 1, "");
        for (i = 0; i < nc; i++) {
            int ri = b->member[i], di = fs->vars[rt->states[ri]].partner;
            for (j = 0; j < nc; j++) {
                int at = ss.idx[di * ss.nc + p->imp[b->member[j]]];
                if (!b->nz[(size_t)i * nc + j] || (i == j && b->one[i]))
                    continue;
                if (at >= 0) {
                    fprintf(f, "    %s = %s - %s_STEP * sw[%d];\n", lu_entry(em, b, "a", i, j), i == j ? "1.0" : "0.0",
                            M, at);
                    count_fixed(em, 1, 1, 0, 0);
                } else
                    fprintf(f, "    %s = %s;\n", lu_entry(em, b, "a", i, j), i == j ? "1.0" : "0.0");
            }
            fprintf(f, "    r[%d] = %s_STEP * w->%s;", i, M, em->field[di]);
            line_comment(f, p->span[ri]);
            fputc('\n', f);
            count_fixed(em, 1, 1, 0, 0);                  /* h*f, x += dz */
        }
        emit_lu_factor(em, f, b, "a");
        emit_lu_solve(em, f, b, "a", "r");
        for (i = 0; i < nc; i++)
            fprintf(f, "    dx[%d] = r[%d];\n", p->imp[b->member[i]], i);
        fprintf(f, "    }\n");
    }
    for (i = 0; i < ni; i++)
        fprintf(f, "    x->%s += dx[%d];\n", em->field[p->impl[i]], i);
    for (i = 0; i < rt->nstates; i++)
        if (p->imp[i] < 0) {
            fprintf(f, "    x->%s += %s_STEP * w->%s;  /* explicit Euler */\n", em->field[rt->states[i]], M,
                    em->field[fs->vars[rt->states[i]].partner]);
            count_fixed(em, 1, 1, 0, 0);
        }
    if (em->nrefresh)
        fprintf(f, "    %s_rt_refresh(t + %s_STEP, x, d, wk, u, p, q, w);  /* reduced states at the new point */\n", M, M);
    emit_step_status(em, f, 0);
    fprintf(f, "}\n\n");
}

/* ---------------------------------------------- NAME_step from the symbolic Jacobian */

int emit_step_scheme(const EmitOptions *o)
{
    const RtPlan *p = rtplan_of(o);
    if (p)
        return p->scheme;
    return o->rt && o->rt->jac ? o->scheme : SCHEME_EULER;
}

/* target.x += h*k1 for the implicit states (the plan's block and index)
   and h*f0 for the explicit ones, explicit ones commented with note: the
   one-stage step's update, or ROS2's stage point x1. */
static void emit_first_stage_point(Emit *em, FILE *f, const char *target, const char *note)
{
    const Schedule *rt = em->rt;
    const RtPlan *p = em->plan;
    int i;
    for (i = 0; i < rt->nstates; i++) {
        if (p->blk[i] >= 0)
            fprintf(f, "    %s%s += %s_STEP * k%d[%d];\n", target, em->field[rt->states[i]], em->M, p->blk[i], p->mem[i]);
        else
            fprintf(f, "    %s%s += %s_STEP * f0[%d];%s\n", target, em->field[rt->states[i]], em->M, i, note);
        count_fixed(em, 1, 1, 0, 0);
    }
}

/* NAME_step for a real-time system without Newton blocks, from its symbolic
   derivatives and Jacobian. ROS2 (Verwer, Spee, Blom and Hundsdorfer, SIAM
   J. Sci. Comput. 20, 1999) with gamma = 1 + 1/sqrt(2):
       (I - gamma*h*J) k1 = f(t, x)
       (I - gamma*h*J) k2 = f(t + h, x + h*k1) - 2*k1
       x(t + h) = x + h*(3/2*k1 + 1/2*k2)
   It is second order for any matrix in place of J (a W-method), so J may be
   the block diagonal of the implicit states and zero elsewhere: the explicit
   states then follow Heun's method, x + h/2*(f(x) + f(x + h*f(x))). It is
   L-stable. (gamma = 1 - 1/sqrt(2) damps oscillations less, but on the
   clutch rig its second stage, taken inside an end stop or across stick/slip,
   threw the piston into a period-2 cycle; this gamma did not.) A step whose
   second stage is out of proportion to the first (f changed its form inside
   the step) takes the linearly implicit Euler step (I - h*J) d = f, x + h*d
   instead: both are computed every step, so the cost does not vary.
   SCHEME_EULER: that one-stage formula alone (explicit Euler on the explicit
   states). J and its LU are straight-line code over the structural nonzeros
   of each diagonal block, pivots on the diagonal in a minimum-degree order
   chosen at compile time (the plan, rtplan.c); inputs and discrete values are
   held over the step. The step and gamma are the named constants NAME_STEP
   and NAME_GAMMA; each derivative and Jacobian entry carries the source line
   of the equation of its derivative. */
static void emit_step_symbolic(Emit *em, FILE *f)
{
    const Schedule *rt = em->rt;
    const FlatSystem *fs = em->fs;
    const RtPlan *p = em->plan;
    const char *M = em->M;
    int ros2 = p->scheme == SCHEME_ROS2;
    static const char *const mats[2] = {"a", "e"};
    int n = rt->nstates, nn = n > 0 ? n : 1;
    int nb = p->nb, i, j, k;

    if (em->nrefresh)
        emit_rt_solve(em, f, "rt_refresh", em->rt_refresh);
    emit_rr_fn(em, f);
    if (ros2) {                                   /* the derivatives alone, for the second stage */
        fprintf(f, "static void %s_rt_der(double t, %s, double *f)\n{\n", M, model_args(em, 0, 0));
        fprintf(f, "    (void)t; (void)x; (void)d; (void)wk; (void)u; (void)p; (void)q;\n");
        scope_reset(em);
        for (i = 0; i < n; i++)
            cse_add_root(em->cse, rt->der[i]);
        for (i = 0; i < n; i++)
            emit_assign_rooted(em, f, "    ", arena_printf(em->a, "f[%d]", i), rt->der[i], p->span[i]);
        fprintf(f, "}\n\n");
        fprintf(f, "#define %s_GAMMA %.17g  /* ROS2's gamma, 1 + 1/sqrt(2) */\n\n", M, p->gamma);
    }

    fprintf(f, "int %s_step(double t, %s)\n{\n", M, model_args(em, 1, 0));
    fprintf(f, "    double f0[%d];\n", nn);
    for (k = 0; k < nb; k++) {
        int m = p->b[k].n;
        fprintf(f, "    double k%d[%d];  /* block %d:", k, m, k);
        for (i = 0; i < m; i++)
            fprintf(f, " %s", fs->vars[rt->states[p->b[k].member[i]]].name);
        fprintf(f, " */\n");
        emit_lu_decls(em, f, &p->b[k], mats, 1 + ros2, " = 0");
        if (ros2)
            fprintf(f, "    double d%d[%d];  /* the one-stage increment, for a step across a switch */\n", k, m);
    }
    fprintf(f, "    (void)d;\n");
    /* f(t, x) and J in one scope: they share their subexpressions (all
       roots are counted first, so a node of f that J needs again is named).
       ROS2 needs I - gamma*h*J and, for a step across a switch, I - h*J. */
    scope_reset(em);
    {
        /* the roots: n derivatives and the entries of the blocks, m*m each
           at most (in size_t: n + n*n overflowed an int at 46 341 states) */
        size_t nroot = (size_t)n + 1, nr = 0, r;
        Expr **root;
        const char **tgt;
        Span *span;
        char *diag;
        for (k = 0; k < nb; k++)
            nroot += (size_t)p->b[k].n * (size_t)p->b[k].n;
        root = arena_alloc(em->a, sizeof(Expr *) * nroot);
        tgt = arena_alloc(em->a, sizeof(char *) * nroot);
        span = arena_alloc(em->a, sizeof(Span) * nroot);
        diag = arena_alloc(em->a, nroot);
        for (i = 0; i < n; i++) {
            root[nr] = rt->der[i];
            span[nr] = p->span[i];
            tgt[nr++] = arena_printf(em->a, "f0[%d]", i);
        }
        for (k = 0; k < nb; k++) {
            const RtBlock *b = &p->b[k];
            int m = b->n;
            for (i = 0; i < m; i++)
                for (j = 0; j < m; j++) {
                    Expr *jac = rt->jac[(size_t)b->member[i] * n + b->member[j]];
                    if (!b->nz[(size_t)i * m + j] || expr_is_num(jac, 0)) {
                        if (i == j && !b->one[i]) {
                            fprintf(f, "    %s = 1;\n", lu_entry(em, b, "a", i, j));
                            if (ros2)
                                fprintf(f, "    %s = 1;\n", lu_entry(em, b, "e", i, j));
                        }
                        continue;                 /* fill entries start at 0 */
                    }
                    span[nr] = p->span[b->member[i]];
                    root[nr] = jac;
                    diag[nr] = i == j;
                    tgt[nr++] = arena_printf(em->a, "_%d_%d", b->member[i], b->member[j]);
                }
        }
        for (r = 0; r < nr; r++)
            cse_add_root(em->cse, root[r]);
        for (r = 0; r < nr; r++) {
            if (r < (size_t)n) {
                emit_assign_rooted(em, f, "    ", tgt[r], root[r], span[r]);
                continue;
            }
            if (!ros2) {                          /* a = J_ij, then I - h*J in place */
                emit_assign_rooted(em, f, "    ", arena_printf(em->a, "a%s", tgt[r]), root[r], span[r]);
                fprintf(f, "    a%s = %s%s_STEP * a%s;\n", tgt[r], diag[r] ? "1 - " : "-", M, tgt[r]);
                if (root[r]->kind != EX_NUM)      /* a constant J_ij: the C compiler folds it */
                    count_fixed(em, diag[r], 1, 0, 0);
                continue;
            }
            /* e = J_ij, then a = I - gamma*h*J and e = I - h*J in place */
            emit_assign_rooted(em, f, "    ", arena_printf(em->a, "e%s", tgt[r]), root[r], span[r]);
            fprintf(f, "    a%s = %s%s_GAMMA * %s_STEP * e%s;\n", tgt[r], diag[r] ? "1 - " : "-", M, M, tgt[r]);
            fprintf(f, "    e%s = %s%s_STEP * e%s;\n", tgt[r], diag[r] ? "1 - " : "-", M, tgt[r]);
            count_fixed(em, 2 * diag[r], 2, 0, 0);
        }
    }
    for (k = 0; k < nb; k++) {
        const RtBlock *b = &p->b[k];
        fprintf(f, "    /* block %d: LU, then (I - %s*h*J) k1 = f0 */\n", k, ros2 ? "gamma" : "");
        emit_lu_factor(em, f, b, "a");
        for (i = 0; i < b->n; i++)
            fprintf(f, "    k%d[%d] = f0[%d];\n", k, i, b->member[i]);
        emit_lu_solve(em, f, b, "a", arena_printf(em->a, "k%d", k));
        if (ros2) {
            fprintf(f, "    /* and (I - h*J) d = f0 */\n");
            emit_lu_factor(em, f, b, "e");
            for (i = 0; i < b->n; i++)
                fprintf(f, "    d%d[%d] = f0[%d];\n", k, i, b->member[i]);
            emit_lu_solve(em, f, b, "e", arena_printf(em->a, "d%d", k));
        }
    }
    if (!ros2)
        emit_first_stage_point(em, f, "x->", "  /* explicit Euler */");
    else {
        fprintf(f, "    {\n    %s_state x1 = *x;\n    double f1[%d];\n", M, nn);
        emit_first_stage_point(em, f, "x1.", "");
        fprintf(f, "    %s_rt_der(t + %s_STEP, &x1, d, wk, u, p, q, f1);\n", M, M);
        for (k = 0; k < nb; k++) {
            const RtBlock *b = &p->b[k];
            fprintf(f, "    /* block %d: (I - gamma*h*J) k2 = f1 - 2*k1 */\n    double k2_%d[%d];\n", k, k, b->n);
            for (i = 0; i < b->n; i++)
                fprintf(f, "    k2_%d[%d] = f1[%d] - 2 * k%d[%d];\n", k, i, b->member[i], k, i);
            count_fixed(em, b->n, b->n, 0, 0);
            emit_lu_solve(em, f, b, "a", arena_printf(em->a, "k2_%d", k));
        }
        /* On a linear system, mode by mode, |k1 + k2| <= 1.42 |k1| for every
           h*lambda in the left half-plane. A state whose second stage is out
           of that proportion, |k1 + k2| > 2 |k1|, saw f change its form
           inside the step (an end stop, the seat, stick/slip); its block
           then takes the one-stage formula for that step, L-stable and first
           order. (Explicit states: k1 = f0, k1 + k2 = f1 - f0; Heun or Euler
           state by state; one test on a norm over all states let the rig's
           seat contact through.) The test is per component, not per mode, so
           it also fires on smooth steps: 16 of 500 on a damped mass-spring,
           1099 of 2000 on the clutch rig, mostly from the spool's L and v
           (docs/numerics.md §9 has the figures). */
        for (k = 0; k < nb; k++) {
            fprintf(f, "    const int two%d = 1", k);
            for (i = 0; i < p->b[k].n; i++)
                fprintf(f, "\n        && fabs(k%d[%d] + k2_%d[%d]) <= 2 * fabs(k%d[%d])", k, i, k, i, k, i);
            fprintf(f, ";\n");
            count_fixed(em, 2L * p->b[k].n, 1L * p->b[k].n, 0, 3L * p->b[k].n);
        }
        for (i = 0; i < n; i++) {
            int bk = p->blk[i], mi = p->mem[i];
            if (bk >= 0)
                fprintf(f, "    x->%s += %s_STEP * (two%d ? 1.5 * k%d[%d] + 0.5 * k2_%d[%d] : d%d[%d]);\n",
                        em->field[rt->states[i]], M, bk, bk, mi, bk, mi, bk, mi);
            else
                fprintf(f, "    x->%s += fabs(f1[%d] - f0[%d]) <= 2 * fabs(f0[%d])  /* Heun, or Euler */\n"
                           "        ? 0.5 * %s_STEP * (f0[%d] + f1[%d]) : %s_STEP * f0[%d];\n",
                        em->field[rt->states[i]], i, i, i, M, i, i, M, i);
            count_fixed(em, 3, 4, 0, 4);
        }
        fprintf(f, "    }\n");
    }
    if (em->nrefresh)
        fprintf(f, "    {\n    %s_vars wv;\n    %s_rt_refresh(t + %s_STEP, x, d, wk, u, p, q, &wv);  /* reduced states at the new point */\n    }\n",
                M, M, M);
    emit_step_status(em, f, 1);
    fprintf(f, "}\n\n");
}

/* A Jacobian of more than EMIT_JAC_SPARSE_MIN states is emitted over its
   structural nonzeros (NAME_jac zeroes the dense matrix and sets them;
   NAME_jac_csc fills their values in CSC order, NAME_jac_pattern their
   positions), so the C grows with the nonzeros, not with nstates^2. */
#define EMIT_JAC_SPARSE_MIN 16

static int emit_jac_is_sparse(const Schedule *s)
{
    return s->jac_colptr && s->nstates > EMIT_JAC_SPARSE_MIN;
}

/* Rule: the nonzeros are emitted in parts of EMIT_JAC_PART of them (CSC
   order), each a static function with its own CSE scope writing val[0..]:
   gcc's time grows faster than linearly with a function's size, so one
   function holding every nonzero of a 1000-state chain takes minutes at -O2.
   NAME_jac_csc calls each part on its slice of val; NAME_jac calls it on a
   local buffer and scatters into the dense matrix, so the expressions are
   emitted once. */
#define EMIT_JAC_PART 128

static void emit_jac_parts(Emit *em, FILE *f)
{
    const Schedule *s = em->s;
    size_t k, k0;
    int j = 0, part;
    for (k0 = 0, part = 0; k0 < s->jac_nnz; k0 += EMIT_JAC_PART, part++) {
        size_t k1 = k0 + EMIT_JAC_PART < s->jac_nnz ? k0 + EMIT_JAC_PART : s->jac_nnz;
        fprintf(f, "static ");
        fn_head(em, f, "void", arena_printf(em->a, "jac_part%d", part), ", double *val");
        fprintf(f, "    (void)t; (void)x; (void)d; (void)wk; (void)u; (void)p; (void)q;\n");
        scope_reset(em);
        for (k = k0; k < k1; k++)
            cse_add_root(em->cse, s->jac_val[k]);
        for (k = k0; k < k1; k++) {
            const Expr *e = s->jac_val[k];
            int i = s->jac_row[k];
            while (s->jac_colptr[j + 1] <= k)
                j++;
            print_expr(em, f, e, "    ");
            fprintf(f, "    val[%zu] = ", k - k0);
            cse_print_c(em->cse, f, e, namer, em, "double");
            fprintf(f, ";  /* d der(%s) / d %s */\n", em->fs->vars[s->states[i]].name,
                    em->fs->vars[s->states[j]].name);
        }
        fprintf(f, "}\n\n");
    }
}

static void emit_jac_scatter(Emit *em, FILE *f)
{
    const Schedule *s = em->s;
    size_t n = (size_t)s->nstates, k, k0;
    int j = 0, part;
    fprintf(f, "    /* dense position i + j*%zu of each nonzero, in CSC order */\n", n);
    fprintf(f, "    static const long at[%zu] = {", s->jac_nnz ? s->jac_nnz : 1);
    for (k = 0; k < s->jac_nnz; k++) {
        while (s->jac_colptr[j + 1] <= k)
            j++;
        fprintf(f, "%s%zu", k ? (k % 12 ? ", " : ",\n        ") : "", (size_t)s->jac_row[k] + (size_t)j * n);
    }
    fprintf(f, "%s};\n    double val[%d];\n    long r, c, k;\n", s->jac_nnz ? "" : "0", EMIT_JAC_PART);
    fprintf(f, "    for (c = 0; c < %zu; c++)\n        for (r = 0; r < %zu; r++)\n            jac[r + c * %zuL] = 0.0;\n", n,
            n, n);
    for (k0 = 0, part = 0; k0 < s->jac_nnz; k0 += EMIT_JAC_PART, part++) {
        size_t k1 = k0 + EMIT_JAC_PART < s->jac_nnz ? k0 + EMIT_JAC_PART : s->jac_nnz;
        fprintf(f, "    %s_jac_part%d(t, x, d, wk, u, p, q, val);\n", em->M, part);
        fprintf(f, "    for (k = 0; k < %zu; k++)\n        jac[at[%zu + k]] = val[k];\n", k1 - k0, k0);
    }
    fprintf(f, "    (void)k; (void)val;\n    return 1;\n}\n\n");
}

/* NAME_jac_pattern and NAME_jac_csc: the sparse form, for SUNDIALS' CSC matrices */
static void emit_jac_csc(Emit *em, FILE *f)
{
    const Schedule *s = em->s;
    size_t k;
    int j;
    if (!emit_jac_is_sparse(s))
        return;
    fprintf(f, "void %s_jac_pattern(long *colptr, long *rowval)\n{\n", em->M);
    fprintf(f, "    static const long cp[%d] = {", s->nstates + 1);
    for (j = 0; j <= s->nstates; j++)
        fprintf(f, "%s%zu", j ? (j % 16 ? ", " : ",\n        ") : "", s->jac_colptr[j]);
    fprintf(f, "};\n    static const long rv[%zu] = {", s->jac_nnz ? s->jac_nnz : 1);
    for (k = 0; k < s->jac_nnz; k++)
        fprintf(f, "%s%d", k ? (k % 16 ? ", " : ",\n        ") : "", s->jac_row[k]);
    if (!s->jac_nnz)
        fprintf(f, "0");
    fprintf(f, "};\n    long k;\n    for (k = 0; k < %d; k++)\n        colptr[k] = cp[k];\n", s->nstates + 1);
    fprintf(f, "    for (k = 0; k < %zu; k++)\n        rowval[k] = rv[k];\n}\n\n", s->jac_nnz);
    fn_head(em, f, "int", "jac_csc", ", double *val");
    for (k = 0, j = 0; k < s->jac_nnz; k += EMIT_JAC_PART, j++)
        fprintf(f, "    %s_jac_part%d(t, x, d, wk, u, p, q, val + %zu);\n", em->M, j, k);
    fprintf(f, "    (void)t; (void)x; (void)d; (void)wk; (void)u; (void)p; (void)q; (void)val;\n");
    fprintf(f, "    return 1;\n}\n\n");
}

static void emit_jac(Emit *em, FILE *f)
{
    const Schedule *s = em->s;
    int i, j, n = s->nstates;
    if (emit_jac_is_sparse(s))
        emit_jac_parts(em, f);
    fn_head(em, f, "int", "jac", ", double *jac");
    fprintf(f, "    (void)t; (void)x; (void)d; (void)wk; (void)u; (void)p; (void)q;\n");
    if (emit_jac_is_sparse(s)) {
        emit_jac_scatter(em, f);
        return;
    }
    if (!s->jac) {
        emit_jac_forward(em, f);
        return;
    }
    scope_reset(em);
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++)
            cse_add_root(em->cse, s->jac[(size_t)i * n + j]);
    for (j = 0; j < n; j++)
        for (i = 0; i < n; i++) {
            const Expr *e = s->jac[(size_t)i * n + j];
            const char *tg = arena_printf(em->a, "jac[%zu]", (size_t)i + (size_t)j * n);
            char *cm = arena_printf(em->a, "d der(%s) / d %s", em->fs->vars[s->states[i]].name,
                                    em->fs->vars[s->states[j]].name);
            print_expr(em, f, e, "    ");
            fprintf(f, "    %s = ", tg);
            cse_print_c(em->cse, f, e, namer, em, "double");
            fprintf(f, ";  /* %s */\n", cm);
        }
    fprintf(f, "    return 1;\n}\n\n");
}

static void emit_roots(Emit *em, FILE *f)
{
    const Schedule *s = em->s;
    int i;
    fn_head(em, f, "void", "roots", ", double *g");
    if (s->nroots && em->roots_by_event) {
        fprintf(f, "    %s_vars wv, *w = &wv;  /* the event's solves: the functions as the event sees them */\n", em->M);
        if (em->nheldsteps)
            fprintf(f, "    %s_solve_held(t, x, d, wk, u, p, q, w);\n", em->M);
        if (em->nreststeps)
            fprintf(f, "    %s_solve_event(t, x, d, wk, u, p, q, w);\n", em->M);
        if (!em->nheldsteps && !em->nreststeps)
            fputs("    (void)w; (void)t; (void)x; (void)d; (void)wk; (void)u; (void)p; (void)q;\n", f);
    } else if (s->nroots)
        fprintf(f, "    %s_vars wv, *w = &wv;\n    %s_%s(t, x, d, wk, u, p, q, w);\n", em->M, em->M, core_fn(em));
    else
        fputs("    (void)t; (void)x; (void)d; (void)wk; (void)u; (void)p; (void)q;\n", f);
    scope_reset(em);
    em->event_code = 1;                           /* as the event computes them (event_fast) */
    for (i = 0; i < s->nroots; i++) {
        const Expr *r = s->roots[i];
        Expr *diff = expr_sub(em->fs->pool, r->a[0], r->a[1]);
        emit_assign(em, f, "    ", arena_printf(em->a, "g[%d]", i), diff, NO_SPAN);
    }
    em->event_code = 0;
    if (!s->nroots)
        fputs("    (void)g;\n", f);
    fprintf(f, "}\n\n");
}

/* static NAME_solve_held: the steps the held relations read; static
   NAME_solve_event: the other steps the when conditions and bodies read.
   An event pass runs the first, then the rest only if no held relation
   changed (emit_event): a pass that switches relations needs nothing more. */
static void emit_masked_solve(Emit *em, FILE *f, const char *name, const char *mask)
{
    fputs("static ", f);
    fn_head(em, f, "void", name, arena_printf(em->a, ", %s_vars *w", em->M));
    fprintf(f, "    (void)t; (void)x; (void)d; (void)wk; (void)u; (void)p; (void)q; (void)w;\n");
    emit_steps(em, f, em->s, mask);
    fprintf(f, "}\n\n");
}

static void emit_solve_event(Emit *em, FILE *f)
{
    const Schedule *s = em->s;
    char *rest;
    int i;
    if (!event_solves(em))
        return;
    em->event_code = 1;
    if (em->nheldsteps)
        emit_masked_solve(em, f, "solve_held", em->heldmask);
    if (em->nreststeps) {
        rest = arena_alloc(em->a, (size_t)s->nsteps + 1);
        for (i = 0; i < s->nsteps; i++)
            rest[i] = em->evmask[i] && !em->heldmask[i];
        emit_masked_solve(em, f, "solve_event", rest);
    }
    em->event_code = 0;
}

/* static NAME_held_update: every held relation computed from w (solved with
   the held values); 1 if one changed, flip[NWHEN + k] set for it. */
static void emit_held_update(Emit *em, FILE *f)
{
    const char *M = em->M;
    int k;
    if (!em->nheld)
        return;
    fprintf(f, "static int %s_held_update(double t, %s, const %s_vars *w, int *flip)\n{\n"
               "    int changed = 0;\n    double c;\n", M, model_args(em, 0, 1), M);
    fprintf(f, "    (void)t; (void)x; (void)wk; (void)u; (void)p; (void)q; (void)w;\n");
    em->live = 1;
    em->event_code = 1;
    scope_reset(em);
    for (k = 0; k < em->nheld; k++) {
        emit_assign(em, f, "    ", "c", em->held[k], NO_SPAN);
        fprintf(f, "    if (d->rel_%d != c) {\n        d->rel_%d = c;\n        changed = 1;\n"
                   "        if (flip)\n            flip[%d] = 1;\n    }\n", k, k, em->fs->nwhens + k);
    }
    em->live = 0;
    em->event_code = 0;
    fprintf(f, "    return changed;\n}\n\n");
}

/* NAME_event's copy of what pre() reads, the values before the instant:
   those variables only, not the whole discrete memory (AT4: 24 of 204
   doubles at every 1 ms boundary); "pre.f = d->f;" for each, into f. */
static void emit_pre_copy(Emit *em, FILE *f)
{
    int v, n = 0;
    fprintf(f, "    %s_pre pre;  /* pre(): the values before this instant */\n", em->M);
    for (v = 0; v < em->fs->nvars; v++)
        if (em->pre_used[v]) {
            fprintf(f, "    pre.%s = d->%s;\n", em->field[v], em->field[v]);
            n++;
        }
    if (!n)
        fputs("    pre.unused_ = 0;\n", f);
}

static void emit_event_body(Emit *em, FILE *f);

/* What fn prints, in memory (free it), for what must be printed above it */
static char *emit_to_memory(Emit *em, void (*fn)(Emit *, FILE *), size_t *len)
{
    char *text = NULL;
    FILE *mem = open_memstream(&text, len);
    if (!mem)
        INTERNAL("out of memory");
    fn(em, mem);
    if (fclose(mem) != 0)
        INTERNAL("out of memory");
    return text;
}

/* NAME_event_once into memory first: the NAME_pre struct above it holds
   the variables its pre() reads, known once it is printed. */
static void emit_event(Emit *em, FILE *f)
{
    char *text;
    size_t len = 0;
    int v, n = 0;
    em->pre_used = arena_alloc(em->a, (size_t)em->fs->nvars + 1);
    memset(em->pre_used, 0, (size_t)em->fs->nvars + 1);
    text = emit_to_memory(em, emit_event_body, &len);
    fprintf(f, "/* pre() of the when conditions and bodies: the values before the instant */\ntypedef struct %s_pre {\n",
            em->M);
    for (v = 0; v < em->fs->nvars; v++)
        if (em->pre_used[v]) {
            fprintf(f, "    double %s;  /* pre(%s) */\n", em->field[v], em->fs->vars[v].name);
            n++;
        }
    if (!n)
        fputs("    double unused_;  /* C forbids empty structs */\n", f);
    fprintf(f, "} %s_pre;\n\n", em->M);
    fwrite(text, 1, len, f);
    free(text);
}

/* One pass of the event iteration (numerics.md §6): solve with the held
   relations, update them; if none changed, the when conditions (edges
   against when_pre) and the every blocks due. Returns 1 if a held relation,
   a discrete variable or a state changed, plus 2 if that may change a held
   relation or a condition (the caller iterates); an assignment to what no
   relation or condition reads (the PID's command) needs no further pass.
   NAME_event iterates it and returns -1 (no fixed point), else bit 0 (1)
   for a change and bit 1 (2) when a discrete variable is not finite after
   the instant: the check NAME_step's status leaves to it (the step cannot
   change d). */
static void emit_event_body(Emit *em, FILE *f)
{
    const FlatSystem *fs = em->fs;
    const char *M = em->M;
    int i, j;
    fprintf(f, "static int %s_event_once(double t, %s,\n    const %s_pre *pre, int *flip)\n{\n", M,
            model_args(em, 1, 1), M);
    fprintf(f, "    int changed = 0;\n    %s_vars wv, *w = &wv;\n", M);
    fprintf(f, "    (void)w; (void)t; (void)x; (void)d; (void)wk; (void)u; (void)p; (void)q; (void)pre; (void)flip;\n");
    if (em->nevent && em->nheldsteps)
        fprintf(f, "    %s_solve_held(t, x, d, wk, u, p, q, w);\n", M);
    if (em->nheld)
        fprintf(f, "    if (%s_held_update(t, x, d, wk, u, p, q, w, flip))\n"
                   "        return 3;  /* the conditions read the new branches after the next solve */\n", M);
    if (em->nevent && em->nreststeps)
        fprintf(f, "    %s_solve_event(t, x, d, wk, u, p, q, w);\n", M);
    em->use_pre_copy = 1;
    em->live = 1;
    em->event_code = 1;
    /* every condition from the same solve, before any body runs: a body
       that makes another condition true fires it in the next pass */
    scope_reset(em);
    for (i = 0; i < fs->nwhens; i++)
        if (fs->whens[i].period <= 0)
            emit_assign(em, f, "    ", arena_printf(em->a, "const double c%d", i), fs->whens[i].cond, fs->whens[i].span);
    for (i = 0; i < fs->nwhens; i++) {
        const FlatWhen *wh = &fs->whens[i];
        scope_reset(em);
        fputs("    {\n", f);                        /* own scope for temporaries */
        if (wh->period > 0 && wh->period_var >= 0) {   /* every Ts: the parameter's value */
            const char *P = arena_printf(em->a, "%s->%s", em->role[wh->period_var] == ROLE_Q ? "q" : "p", em->field[wh->period_var]);
            fprintf(f, "    if (t >= d->next_sample_%d - 1e-9 * %s) {  /* every %s */", i, P, fs->vars[wh->period_var].name);
        } else if (wh->period > 0) {
            fprintf(f, "    if (t >= d->next_sample_%d - %.17g) {  /* every %g s */", i, wh->period * 1e-9, wh->period);
        } else {
            fprintf(f, "    if (c%d != 0 && d->when_pre_%d == 0) {  /* when */", i, i);
        }
        line_comment(f, wh->span);
        fputc('\n', f);
        for (j = 0; j < wh->nacts; j++)
            emit_assign(em, f, "        ", arena_printf(em->a, "double v%d", j), wh->acts[j].value, wh->acts[j].span);
        for (j = 0; j < wh->nacts; j++) {
            const FlatAction *act = &wh->acts[j];
            const char *tgt = arena_printf(em->a, "%s->%s", act->is_reinit ? "x" : "d", em->field[act->var]);
            fprintf(f, "        if (%s != v%d) {\n            %s = v%d;\n            changed |= %d;\n"
                       "            if (flip)\n                flip[%d] = 1;\n        }\n", tgt, j, tgt, j,
                    em->feeds[act->var] ? 3 : 1, i);
        }
        if (wh->period > 0 && wh->period_var >= 0) {
            const char *P = arena_printf(em->a, "%s->%s", em->role[wh->period_var] == ROLE_Q ? "q" : "p", em->field[wh->period_var]);
            fprintf(f, "        d->next_sample_%d = %s > 0 ? (floor(t / %s + 0.5) + 1) * %s : HUGE_VAL;\n", i, P, P, P);
        } else if (wh->period > 0)
            fprintf(f, "        d->next_sample_%d = (floor(t / %.17g + 0.5) + 1) * %.17g;\n", i, wh->period, wh->period);
        fprintf(f, "    }\n");
        if (wh->period <= 0)
            fprintf(f, "    d->when_pre_%d = c%d != 0;\n", i, i);
        fputs("    }\n", f);
    }
    em->live = 0;
    em->use_pre_copy = 0;
    em->event_code = 0;
    fprintf(f, "    return changed;\n}\n\n");

    fprintf(f, "int %s_event(double t, %s)\n{\n", M, model_args(em, 1, 1));
    fprintf(f, "    int it, again = 1, changed = 0;\n");
    emit_pre_copy(em, f);
    fprintf(f, "    for (it = 0; it < %d; it++)  /* until nothing changes; a fixed bound */\n"
               "        if (again) {\n            const int r = %s_event_once(t, x, d, wk, u, p, q, &pre, (int *)0);\n"
               "            changed |= r & 1;\n            again = r >> 1;\n        }\n", EVENT_ITERS, M);
    {   /* bit 1 of the result: a discrete variable not finite after the instant (emit_step_status) */
        int nd;
        const char *sum = finite_sum(em, 0, 0, 1, &nd);
        if (sum)
            fprintf(f, "    if (!again) {   /* the discrete variables all finite (one sum, one test) */\n"
                       "        const double sum = %s;\n        changed |= (sum - sum != 0) << 1;\n    }\n", sum);
    }
    fprintf(f, "    return again ? -1 : changed;\n}\n\n");
    fprintf(f, "void %s_event_flips(double t, %s,\n    int *flip)\n{\n    int it;\n", M, model_args(em, 1, 1));
    emit_pre_copy(em, f);
    fprintf(f, "    for (it = 0; it < 4; it++)\n        (void)%s_event_once(t, x, d, wk, u, p, q, &pre, flip);\n}\n\n", M);

    fprintf(f, "double %s_next_sample(double t, const %s_discrete *d)\n{\n    double next = HUGE_VAL;\n", M, M);
    fprintf(f, "    (void)t; (void)d;\n");
    for (i = 0; i < fs->nwhens; i++)
        if (fs->whens[i].period > 0)
            fprintf(f, "    next = d->next_sample_%d < next ? d->next_sample_%d : next;\n", i, i);
    fprintf(f, "    return next;\n}\n\n");
}

/* derived parameters in dependency order (cycles were rejected by flatten) */
typedef struct TopoCtx {
    Emit *em;
    int *mark;
} TopoCtx;

static void topo_visit(TopoCtx *c, int v);

static void topo_edge(void *ctx, int var)
{
    TopoCtx *c = ctx;
    if (c->em->fs->vars[var].kind == VK_DPARAM)
        topo_visit(c, var);
}

static void topo_visit(TopoCtx *c, int v)
{
    if (c->mark[v])
        return;
    c->mark[v] = 1;
    expr_each_var(c->em->fs->vars[v].start, topo_edge, c);
    c->em->dparam_order[c->em->ndparam++] = v;
}

/* ctx lists vars; the k-th's value into its field of p or q */
static void param_item(Emit *em, FILE *f, int k, void *ctx)
{
    int v = ((int *)ctx)[k];
    emit_assign(em, f, "    ", arena_printf(em->a, "%s->%s", em->role[v] == ROLE_Q ? "q" : "p", em->field[v]),
                em->fs->vars[v].start, em->fs->vars[v].span);
}

static void emit_params(Emit *em, FILE *f)
{
    const FlatSystem *fs = em->fs;
    const char *M = em->M;
    TopoCtx tc;
    Parted pt;
    int i, n = 0, nparts;
    int *pv = arena_alloc(em->a, sizeof(int) * (size_t)(fs->nvars + 1));
    for (i = 0; i < fs->nvars; i++)
        if (fs->vars[i].kind == VK_PARAM)
            pv[n++] = i;
    pt.name = "params_default";
    pt.params = arena_printf(em->a, "%s_params *p", M);
    pt.args = "p";
    pt.unused = "(void)p;";
    nparts = emit_parts(em, f, &pt, n, param_item, pv);
    fprintf(f, "void %s_params_default(%s_params *p)\n{\n    (void)p;\n", M, M);
    emit_body(em, f, &pt, nparts, n, param_item, pv);
    fprintf(f, "}\n\n");

    em->dparam_order = arena_alloc(em->a, sizeof(int) * (size_t)(fs->nvars + 1));
    tc.em = em;
    tc.mark = arena_alloc(em->a, sizeof(int) * (size_t)(fs->nvars + 1));
    for (i = 0; i < fs->nvars; i++)
        if (fs->vars[i].kind == VK_DPARAM)
            topo_visit(&tc, i);
    pt.name = "params_derive";
    pt.params = arena_printf(em->a, "const %s_params *p, %s_derived *q", M, M);
    pt.args = "p, q";
    pt.unused = "(void)p; (void)q;";
    nparts = emit_parts(em, f, &pt, em->ndparam, param_item, em->dparam_order);
    fprintf(f, "void %s_params_derive(const %s_params *p, %s_derived *q)\n{\n    (void)p; (void)q;\n", M, M, M);
    emit_body(em, f, &pt, nparts, em->ndparam, param_item, em->dparam_order);
    fprintf(f, "}\n\n");

    fprintf(f, "void %s_inputs_default(double t, const %s_params *p, const %s_derived *q, %s_inputs *u)\n{\n", M, M, M, M);
    fprintf(f, "    (void)t; (void)p; (void)q; (void)u;\n");
    scope_reset(em);
    for (i = 0; i < fs->nvars; i++)
        if (fs->vars[i].kind == VK_INPUT)
            emit_assign(em, f, "    ", arena_printf(em->a, "u->%s", em->field[i]),
                        fs->vars[i].start ? fs->vars[i].start : expr_num(fs->pool, 0), fs->vars[i].span);
    fprintf(f, "}\n\n");
}

enum { INIT_ITERS = 20 };                          /* NAME_init's Newton iterations on the initial equations */

/* static NAME_init_newton: the residuals of the initial equations at x and
   the Newton correction dz (x - dz is the next iterate): the symbolic
   Jacobian of the residuals in terms of the states, or, with a Newton block
   in the model, forward differences of NAME_solve's results (step 1e-7
   times max(|x_j|, 1)). */
static void emit_init_newton(Emit *em, FILE *f)
{
    const Schedule *s = em->s;
    const FlatSystem *fs = em->fs;
    const char *M = em->M;
    int n = s->ninit, i, j;
    fprintf(f, "static void %s_init_newton(double t, const %s_inputs *u, const %s_params *p, const %s_derived *q,\n"
               "    %s_state *x, %s_discrete *d, %s_work *wk, double *res, double *dz)\n{\n", M, M, M, M, M, M, M);
    fprintf(f, "    double r[%d], J[%d];\n    int i, c, m;\n", n, n * n);
    fprintf(f, "    (void)t; (void)u; (void)p; (void)q; (void)x; (void)d; (void)wk;\n");
    scope_reset(em);
    if (s->init_jac) {
        for (i = 0; i < n; i++)
            cse_add_root(em->cse, s->init_resid[i]);
        for (i = 0; i < n * n; i++)
            cse_add_root(em->cse, s->init_jac[i]);
        for (i = 0; i < n; i++)
            emit_assign_rooted(em, f, "    ", arena_printf(em->a, "r[%d]", i), s->init_resid[i], fs->ieqs[s->init_eq[i]].span);
        for (i = 0; i < n * n; i++)
            emit_assign_rooted(em, f, "    ", arena_printf(em->a, "J[%d]", i), s->init_jac[i], NO_SPAN);
    } else {
        fprintf(f, "    %s_vars wv, *w = &wv;\n    %s_solve(t, x, d, wk, u, p, q, w);\n", M, M);
        for (i = 0; i < n; i++)
            emit_assign(em, f, "    ", arena_printf(em->a, "r[%d]", i), s->init_resid[i], fs->ieqs[s->init_eq[i]].span);
        for (j = 0; j < n; j++) {
            const char *xf = em->field[s->init_state[j]];
            fprintf(f, "    {   /* column %d: d r / d %s */\n", j, fs->vars[s->init_state[j]].name);
            fprintf(f, "        double xj = x->%s, h = 1e-7 * (fabs(xj) > 1 ? fabs(xj) : 1);\n", xf);
            fprintf(f, "        x->%s = xj + h;\n        %s_solve(t, x, d, wk, u, p, q, w);\n", xf, M);
            scope_reset(em);
            for (i = 0; i < n; i++) {
                emit_assign(em, f, "        ", arena_printf(em->a, "double rp%d", i), s->init_resid[i], NO_SPAN);
                fprintf(f, "        J[%d] = (rp%d - r[%d]) / h;\n", i * n + j, i, i);
            }
            fprintf(f, "        x->%s = xj;\n    }\n", xf);
            scope_reset(em);
        }
    }
    fprintf(f, "    for (i = 0; i < %d; i++)\n        res[i] = r[i];\n", n);
    em->mult = 1;
    emit_dense_solve(em, f, n, 1);
    fprintf(f, "}\n\n");
}

/* ctx lists states and discrete vars; the k-th's start value */
static void start_item(Emit *em, FILE *f, int k, void *ctx)
{
    int v = ((int *)ctx)[k];
    emit_assign(em, f, "    ", arena_printf(em->a, "%s->%s", em->role[v] == ROLE_X ? "x" : "d", em->field[v]),
                em->fs->vars[v].start, em->fs->vars[v].span);
}

static void emit_init(Emit *em, FILE *f)
{
    const FlatSystem *fs = em->fs;
    const char *M = em->M;
    int i, n = 0, nparts;
    int *sv = arena_alloc(em->a, sizeof(int) * (size_t)(fs->nvars + 1));
    Parted pt;
    for (i = 0; i < fs->nvars; i++)
        if (fs->vars[i].kind == VK_STATE || fs->vars[i].kind == VK_DISCRETE)
            sv[n++] = i;
    pt.name = "init";
    pt.params = arena_printf(em->a, "double t, const %s_inputs *u, const %s_params *p, const %s_derived *q, %s_state *x,\n"
                                    "    %s_discrete *d, %s_work *wk", M, M, M, M, M, M);
    pt.args = "t, u, p, q, x, d, wk";
    pt.unused = "(void)t; (void)u; (void)p; (void)q; (void)x; (void)d; (void)wk;";
    nparts = emit_parts(em, f, &pt, n, start_item, sv);
    fprintf(f, "void %s_init(double t0, const %s_inputs *u, const %s_params *p, const %s_derived *q, %s_state *x,\n"
               "    %s_discrete *d, %s_work *wk)\n{\n", M, M, M, M, M, M, M);
    fprintf(f, "    const double t = t0;\n    (void)u; (void)p; (void)q; (void)t; (void)d; (void)wk;\n");
    emit_body(em, f, &pt, nparts, n, start_item, sv);
    for (i = 0; i < fs->nwhens; i++)
        if (fs->whens[i].period > 0 && fs->whens[i].period_var >= 0) {  /* a period --set to <= 0: never */
            const char *P = arena_printf(em->a, "%s->%s", em->role[fs->whens[i].period_var] == ROLE_Q ? "q" : "p",
                                         em->field[fs->whens[i].period_var]);
            fprintf(f, "    d->next_sample_%d = %s > 0 ? t0 + %s : HUGE_VAL;\n", i, P, P);
        } else if (fs->whens[i].period > 0)
            fprintf(f, "    d->next_sample_%d = t0 + %.17g;\n", i, fs->whens[i].period);
    for (i = 0; i < em->nheld; i++)
        fprintf(f, "    d->rel_%d = 0;\n", i);
    if (em->nnewton) {
        int k;
        (void)k;
        for (i = 0; i < fs->nvars; i++)
            if (em->nwvar[i])
                fprintf(f, "    wk->nw_%s = 0;\n", em->field[i]);
        fprintf(f, "    {   /* converge the Newton blocks from a cold start: %d warm-started solves */\n"
                   "        %s_vars wv;\n        int k;\n        for (k = 0; k < %d; k++)\n"
                   "            %s_solve(t0, x, d, wk, u, p, q, &wv);\n    }\n", 8, M, 8, M);
    }
    /* held relations: from 0, settled as an event iteration settles them */
    if (em->nheld) {
        fprintf(f, "    {\n    %s_vars wv;\n    int k, again = 1;\n    for (k = 0; k < %d; k++)\n        if (again) {\n"
                   "            %s_solve(t0, x, d, wk, u, p, q, &wv);\n            again = %s_held_update(t0, x, d, wk, u, p, q, &wv, (int *)0);\n"
                   "        }\n    }\n", M, EVENT_ITERS, M, M);
    }
    if (em->s->ninit) {
        const Schedule *s = em->s;
        int n = s->ninit;
        fprintf(f, "    {   /* initial equations: %d Newton iterations from the start values (%s_init_check tells) */\n"
                   "        double r[%d], dz[%d];\n        int it, live = 1;\n        for (it = 0; it < %d; it++) {\n"
                   "            %s_init_newton(t0, u, p, q, x, d, wk, r, dz);\n", INIT_ITERS, M, n, n, INIT_ITERS, M);
        fprintf(f, "            live = live && ");
        for (i = 0; i < n; i++)
            fprintf(f, "%sdz[%d] - dz[%d] == 0", i ? " && " : "", i, i);
        fprintf(f, ";  /* keep the last finite iterate for %s_init_check to report */\n", M);
        for (i = 0; i < n; i++)
            fprintf(f, "            x->%s -= live ? dz[%d] : 0;\n", em->field[s->init_state[i]], i);
        if (em->nheld)                            /* the branches follow the iterate: a held relation is live here */
            fprintf(f, "            {\n                %s_vars wv;\n                %s_solve(t0, x, d, wk, u, p, q, &wv);\n"
                       "                (void)%s_held_update(t0, x, d, wk, u, p, q, &wv, (int *)0);\n            }\n", M, M, M);
        fprintf(f, "        }\n    }\n");
    }
    if (em->nheld && em->s->ninit) {
        fprintf(f, "    {\n    %s_vars wv;\n    int k, again = 1;\n    for (k = 0; k < %d; k++)\n        if (again) {\n"
                   "            %s_solve(t0, x, d, wk, u, p, q, &wv);\n            again = %s_held_update(t0, x, d, wk, u, p, q, &wv, (int *)0);\n"
                   "        }\n    }\n", M, EVENT_ITERS, M, M);
    }
    /* conditions already true at the start do not fire */
    for (i = 0; i < fs->nwhens && fs->whens[i].period > 0; i++)
        ;
    if (i < fs->nwhens)
        fprintf(f, "    {\n    %s_vars wv, *w = &wv;\n    %s_solve(t0, x, d, wk, u, p, q, w);\n", M, M);
    em->live = 1;
    scope_reset(em);
    for (i = 0; i < fs->nwhens; i++)
        if (fs->whens[i].period <= 0) {
            Expr *c = fs->whens[i].cond;
            emit_assign(em, f, "    ", arena_printf(em->a, "d->when_pre_%d", i),
                        expr_if(fs->pool, c, expr_num(fs->pool, 1), expr_num(fs->pool, 0)), fs->whens[i].span);
        }
    em->live = 0;
    for (i = 0; i < fs->nwhens && fs->whens[i].period > 0; i++)
        ;
    if (i < fs->nwhens)
        fputs("    }\n", f);
    fprintf(f, "}\n\n");
}

/* NAME_init_check: converged when the Newton correction from NAME_init's
   result is below 1e-6 of (|x_j| + the state's atol) for every released state */
static void emit_init_check(Emit *em, FILE *f)
{
    const Schedule *s = em->s;
    const char *M = em->M;
    int n = s->ninit, j;
    if (!n)
        return;
    fprintf(f, "int %s_init_check(double t0, const %s_inputs *u, const %s_params *p, const %s_derived *q, %s_state *x,\n"
               "    %s_discrete *d, %s_work *wk, double *res)\n{\n    double dz[%d], ratio, worst = 0;\n    int k = 0;\n"
               "    %s_init_newton(t0, u, p, q, x, d, wk, res, dz);\n", M, M, M, M, M, M, M, n, M);
    for (j = 0; j < n; j++) {
        const FlatVar *v = &em->fs->vars[s->init_state[j]];
        fprintf(f, "    res[%d] = dz[%d];\n", n + j, j);
        fprintf(f, "    ratio = fabs(dz[%d]) / (1e-6 * (fabs(x->%s) + %.17g));\n", j, em->field[s->init_state[j]],
                v->atol > 0 ? v->atol : 1e-8);
        fprintf(f, "    if (!(ratio <= 1) && (k == 0 || ratio > worst)) { k = %d; worst = ratio; }  /* the first NaN stays */\n", j + 1);
    }
    fprintf(f, "    return k;\n}\n\n");
}

/* value of var v given w and x: follows aliases */
static void print_var_value(Emit *em, FILE *f, int v)
{
    const FlatVar *fv = &em->fs->vars[v];
    if (fv->alias_of >= 0) {
        fprintf(f, "%sw->%s", fv->alias_sign < 0 ? "-" : "", em->field[fv->alias_of]);
        return;
    }
    {
        Expr e;
        memset(&e, 0, sizeof e);
        e.kind = EX_VAR;
        e.var = v;
        namer(em, f, &e);
    }
}

static void emit_outputs(Emit *em, FILE *f)
{
    const FlatSystem *fs = em->fs;
    const char *M = em->M;
    int i;
    fprintf(f, "void %s_outputs_eval(double t, %s,\n    %s_outputs *y, %s_vars *wout)\n{\n", M, model_args(em, 0, 0), M, M);
    if (em->noutsteps < em->s->nsteps)             /* without the vars only what the outputs read */
        fprintf(f, "    %s_vars wv, *w = wout ? wout : &wv;\n    if (wout)\n        %s_solve(t, x, d, wk, u, p, q, w);\n"
                   "    else\n        %s_solve_outputs(t, x, d, wk, u, p, q, w);\n", M, M, M);
    else
        fprintf(f, "    %s_vars wv, *w = wout ? wout : &wv;\n    %s_solve(t, x, d, wk, u, p, q, w);\n", M, M);
    for (i = 0; i < fs->noutputs; i++) {
        fprintf(f, "    y->%s = ", sanitize(em->a, fs->outputs[i].name));
        print_var_value(em, f, fs->outputs[i].var);
        fputs(";\n", f);
    }
    if (!fs->noutputs)
        fputs("    (void)y;\n", f);
    fprintf(f, "}\n\n");
}

/* Does some parameter declare bounds (@min, @max, @positive)? */
static int param_bounds_used(const FlatSystem *fs, const Emit *em)
{
    int i;
    for (i = 0; i < fs->nvars; i++)
        if ((em->role[i] == ROLE_P || em->role[i] == ROLE_Q) && fs->vars[i].has_bounds)
            return 1;
    return 0;
}

/* p_lo, p_hi: the bounds of every parameter in sig_params order (tunable, then derived), for the
   runtime's check after --set and derive; -DBL_MAX/DBL_MAX (as literals) for none. */
static void emit_param_bounds(Emit *em, FILE *f)
{
    const FlatSystem *fs = em->fs;
    int i, k, n, v;
    if (!param_bounds_used(fs, em))
        return;
    fputs("#define NO_BOUND 1.7976931348623157e308       /* DBL_MAX: no bound */\n", f);
    for (k = 0; k < 2; k++) {
        fprintf(f, "static const double p_%s[] = {", k ? "hi" : "lo");
        for (i = 0, n = 0; i < 2 * fs->nvars; i++)   /* the tunable ones, then the derived ones */
            if (em->role[v = i % fs->nvars] == (i < fs->nvars ? ROLE_P : ROLE_Q)) {
                double b = k ? fs->vars[v].hi : fs->vars[v].lo;
                fputs(n++ % 6 ? " " : "\n    ", f);
                if (!fs->vars[v].has_bounds || isinf(b))
                    fputs(k ? "NO_BOUND," : "-NO_BOUND,", f);
                else
                    fprintf(f, "%.17g,", b);
            }
        fputs("\n    0\n};\n", f);
    }
    fputs("#undef NO_BOUND\n", f);
}

static void name_table(Emit *em, FILE *f, const char *what, Role r)
{
    const FlatSystem *fs = em->fs;
    int i, n = 0;
    fprintf(f, "const char *const %s_%s_names[] = {", em->M, what);
    for (i = 0; i < fs->nvars; i++)
        if (em->role[i] == r && fs->vars[i].kind != VK_DER) {
            fputs(n++ ? ", " : "", f);
            c_string(f, fs->vars[i].name);
        }
    fprintf(f, "%s};\n", n ? "" : "\"\"");
    n = 0;
    fprintf(f, "const char *const %s_%s_units[] = {", em->M, what);
    for (i = 0; i < fs->nvars; i++)
        if (em->role[i] == r && fs->vars[i].kind != VK_DER) {
            fputs(n++ ? ", " : "", f);
            c_string(f, unit_text(em->a, &fs->vars[i]));
        }
    fprintf(f, "%s};\n", n ? "" : "\"\"");
}

static void emit_source_body(Emit *em, FILE *f);

static void emit_source(Emit *em, FILE *f)
{
    const FlatSystem *fs = em->fs;
    int i;
    char *text;
    size_t len = 0;
    fprintf(f, "/*\n** %s.c: generated by spool %s from %s; do not edit.\n"
               "** C99, <math.h> only; no allocation, no globals, fixed work per call.\n*/\n",
            em->M, SPOOL_VERSION, fs->file);
    fprintf(f, "#include <math.h>\n\n#include \"%s.h\"\n\n", em->M);
    /* the model's functions first, into memory: the interpolation helpers
       printed above them are the ones they call (all static, none unused) */
    text = emit_to_memory(em, emit_source_body, &len);
    emit_tables(em, f);
    name_table(em, f, "state", ROLE_X);
    name_table(em, f, "input", ROLE_U);
    name_table(em, f, "param", ROLE_P);
    fprintf(f, "const char *const %s_output_names[] = {", em->M);
    for (i = 0; i < fs->noutputs; i++) {
        fputs(i ? ", " : "", f);
        c_string(f, fs->outputs[i].name);
    }
    fprintf(f, "%s};\n", fs->noutputs ? "" : "\"\"");
    fprintf(f, "const char *const %s_output_units[] = {", em->M);
    for (i = 0; i < fs->noutputs; i++) {
        fputs(i ? ", " : "", f);
        c_string(f, unit_text(em->a, &fs->vars[fs->outputs[i].var]));
    }
    fprintf(f, "%s};\n\n", fs->noutputs ? "" : "\"\"");
    fwrite(text, 1, len, f);
    free(text);
}

static void emit_source_body(Emit *em, FILE *f)
{
    emit_params(em, f);
    if (em->ncore < em->s->nsteps)
        emit_solve(em, f, 1);
    emit_solve(em, f, 0);
    emit_solve_outputs(em, f);
    if (em->s->ninit)
        emit_init_newton(em, f);
    emit_held_update(em, f);
    emit_init(em, f);
    emit_init_check(em, f);
    emit_rhs(em, f);
    emit_jac(em, f);
    emit_jac_csc(em, f);
    emit_solve_event(em, f);                      /* NAME_roots may call its solves */
    emit_roots(em, f);
    emit_event(em, f);
    emit_outputs(em, f);
    if (em->rt)
        emit_step(em, f);
}

/* ------------------------------------------------------------ runtime glue */

/* g_outputs' copy of the k-th of the vars --all writes, from the vars struct
   (w: "w." or in a part "w->") or the states */
typedef struct WoutCtx {
    int *var;
    const char *w;
} WoutCtx;

static void wout_item(Emit *em, FILE *f, int k, void *ctx)
{
    const WoutCtx *wc = ctx;
    const FlatVar *v = &em->fs->vars[wc->var[k]];
    if (v->kind == VK_STATE)
        fprintf(f, "    wout[%d] = x[%d];\n", k, em->order[wc->var[k]]);
    else if (v->alias_of >= 0)
        fprintf(f, "    wout[%d] = %s%s%s;\n", k, v->alias_sign < 0 ? "-" : "", wc->w, em->field[v->alias_of]);
    else
        fprintf(f, "    wout[%d] = %s%s;\n", k, wc->w, em->field[wc->var[k]]);
}

/* d_shown: per slot of the discrete memory (not the work area), 1 if the
   outputs read it (through the solve's steps; a held relation where one of
   those steps contains it), 0 for the previous conditions, the next sample
   instants and the discrete variables and relations no output reads. The runtime writes a row at an event
   instant off the output grid only where the event changed what a row
   shows (spool_sim_row_changed): a 1 ms PID's memory changes at every step
   and is no reason to evaluate the outputs twice per step. */
typedef struct HeldRead {
    char *rel;                                    /* per held relation: read */
    char *seen;                                   /* per node id */
    int cap;
} HeldRead;

/* mark the held relations e reads (any node of it, operands included) */
static void held_read(Emit *em, HeldRead *h, const Expr *e)
{
    int i;
    if (!e || e->nargs == 0)
        return;
    if (e->id >= h->cap) {
        int old = h->cap;
        h->seen = arena_grow(em->a, h->seen, &h->cap, e->id + 1, 1);
        memset(h->seen + old, 0, (size_t)(h->cap - old));
    }
    if (h->seen[e->id])
        return;
    h->seen[e->id] = 1;
    if (e->id < em->capslot && em->held_slot[e->id] > 0)
        h->rel[em->held_slot[e->id] - 1] = 1;
    for (i = 0; i < e->nargs; i++)
        held_read(em, h, e->a[i]);
}

static void emit_d_shown(Emit *em, FILE *f)
{
    const FlatSystem *fs = em->fs;
    const Schedule *s = em->s;
    const int nslot = em->nd + fs->nwhens + em->nheld;
    const char *need = em->outneed, *mask = em->outmask;   /* compute_core's */
    HeldRead h = {NULL, NULL, 0};
    int i, j, n = 0;
    if (!nslot)
        return;
    /* the held relations in the steps the outputs need, their Newton Jacobians too */
    h.rel = arena_alloc(em->a, (size_t)em->nheld + 1);
    for (i = 0; i < s->nsteps; i++) {
        const SchedStep *st = &s->steps[i];
        for (j = 0; mask[i] && j < st->n; j++)
            held_read(em, &h, st->kind == SK_ASSIGN ? st->value[j] : st->resid[j]);
        for (j = 0; mask[i] && st->kind == SK_NEWTON && j < st->n * st->n; j++)
            held_read(em, &h, st->jac[j]);
    }
    fputs("/* the discrete memory the outputs read (spool.h) */\nstatic const unsigned char d_shown[] = {", f);
    for (i = 0; i < fs->nvars; i++)
        if (em->role[i] == ROLE_D)
            fprintf(f, "%s%d", n++ % 32 ? ", " : n > 1 ? ",\n    " : "\n    ", need[i] != 0);
    for (i = 0; i < fs->nwhens + em->nheld; i++)
        fprintf(f, "%s%d", n++ % 32 ? ", " : n > 1 ? ",\n    " : "\n    ", i >= fs->nwhens && h.rel[i - fs->nwhens]);
    fprintf(f, "\n};\n\n");
}

static void emit_glue(Emit *em, FILE *f)
{
    const FlatSystem *fs = em->fs;
    const char *M = em->M;
    int i, nw = 0, nwhen = fs->nwhens, has_atol = 0;
    em->part_macro = 0;                           /* a file of its own */
    fprintf(f, "/*\n** %s_spool.c: generated by spool %s; do not edit.\n"
               "** Describes model %s to the Spool runtime (spool.h).\n*/\n",
            M, SPOOL_VERSION, M);
    fprintf(f, "#include <stddef.h>\n\n#include \"spool.h\"\n#include \"%s.h\"\n\n", M);
    fprintf(f, "/* the runtime passes plain double arrays: the structs must be exactly that */\n");
    if (em->nx)
        fprintf(f, "typedef char %s_check_x[sizeof(%s_state) == %d * sizeof(double) ? 1 : -1];\n", M, M, em->nx);
    if (em->np)
        fprintf(f, "typedef char %s_check_p[sizeof(%s_params) == %d * sizeof(double) ? 1 : -1];\n", M, M, em->np);
    if (em->nu)
        fprintf(f, "typedef char %s_check_u[sizeof(%s_inputs) == %d * sizeof(double) ? 1 : -1];\n", M, M, em->nu);
    if (fs->noutputs)
        fprintf(f, "typedef char %s_check_y[sizeof(%s_outputs) == %d * sizeof(double) ? 1 : -1];\n", M, M, fs->noutputs);
    if (em->nq)
        fprintf(f, "typedef char %s_check_q[sizeof(%s_derived) == %d * sizeof(double) ? 1 : -1];\n", M, M, em->nq);
    if (em->nd + nwhen + em->nheld)
        fprintf(f, "typedef char %s_check_d[sizeof(%s_discrete) == %d * sizeof(double) ? 1 : -1];\n", M, M,
                em->nd + nwhen + em->nheld);
    if (em->nnewton)
        fprintf(f, "typedef char %s_check_k[sizeof(%s_work) == %d * sizeof(double) ? 1 : -1];\n", M, M, em->nnewton);
    fputc('\n', f);

#define SIGS(title, role, kindcond)                                                      \
    fprintf(f, "static const SpoolSignal sig_%s[] = {\n", title);                        \
    SIG_ROWS(kindcond)                                                                   \
    fputs("    {NULL, NULL, NULL}\n};\n", f);
#define SIG_ROWS(kindcond)                                                               \
    for (i = 0; i < fs->nvars; i++)                                                      \
        if (kindcond) {                                                                  \
            fputs("    {", f);                                                           \
            c_string(f, fs->vars[i].name);                                               \
            fputs(", ", f);                                                              \
            c_string(f, unit_text(em->a, &fs->vars[i]));                                 \
            fputs(", ", f);                                                              \
            if (fs->vars[i].start) {                                                     \
                fputc('"', f);                                                           \
                expr_print(f, fs->vars[i].start, flat_name_var, (void *)fs);             \
                fputc('"', f);                                                           \
            } else                                                                       \
                fputs("\"\"", f);                                                        \
            fputs("},\n", f);                                                            \
        }
    SIGS("states", ROLE_X, em->role[i] == ROLE_X)
    SIGS("inputs", ROLE_U, em->role[i] == ROLE_U)
    /* p: the tunable parameters, then the derived values (spool.h's n_derived) */
    fprintf(f, "static const SpoolSignal sig_params[] = {\n");
    SIG_ROWS(em->role[i] == ROLE_P)
    SIG_ROWS(em->role[i] == ROLE_Q)
    fputs("    {NULL, NULL, NULL}\n};\n", f);
    SIGS("vars", ROLE_W, fs->vars[i].kind == VK_STATE || fs->vars[i].kind == VK_ALG)
#undef SIGS
#undef SIG_ROWS
    emit_param_bounds(em, f);
    for (i = 0; i < fs->nvars; i++)
        if (fs->vars[i].kind == VK_STATE || fs->vars[i].kind == VK_ALG)
            nw++;
    fprintf(f, "static const SpoolSignal sig_outputs[] = {\n");
    for (i = 0; i < fs->noutputs; i++) {
        fputs("    {", f);
        c_string(f, fs->outputs[i].name);
        fputs(", ", f);
        c_string(f, unit_text(em->a, &fs->vars[fs->outputs[i].var]));
        fputs(", \"\"},\n", f);
    }
    fputs("    {NULL, NULL, NULL}\n};\n", f);
    /* the conditions the event iteration names when it does not settle */
    fprintf(f, "static const SpoolSignal sig_conds[] = {\n");
    for (i = 0; i < fs->nwhens; i++) {
        const FlatWhen *wh = &fs->whens[i];
        int line, col;
        diag_line_col(wh->span, &line, &col);
        if (wh->period > 0)
            fprintf(f, "    {\"every %g s\", \"\", ", wh->period);
        else {
            char *txt;
            size_t len;
            FILE *mem = open_memstream(&txt, &len);
            if (mem) {
                expr_print(mem, wh->cond, flat_name_var, (void *)fs);
                fclose(mem);
                fputs("    {", f);
                c_string(f, arena_printf(em->a, "when %s", txt));
                fputs(", \"\", ", f);
                free(txt);
            }
        }
        c_string(f, wh->span.file >= 0 ? arena_printf(em->a, "%s:%d", diag_file(wh->span.file)->path, line) : "");
        fputs("},\n", f);
    }
    for (i = 0; i < em->nheld; i++) {
        char *txt;
        size_t len;
        FILE *mem = open_memstream(&txt, &len);
        if (!mem)
            continue;
        expr_print(mem, em->held[i], flat_name_var, (void *)fs);
        fclose(mem);
        fputs("    {", f);
        c_string(f, arena_printf(em->a, "relation %s", txt));
        fputs(", \"\", \"\"},\n", f);
        free(txt);
    }
    fputs("    {NULL, NULL, NULL}\n};\n\n", f);
    for (i = 0; i < fs->nvars; i++)
        has_atol |= fs->vars[i].kind == VK_STATE && fs->vars[i].atol > 0;
    if (has_atol) {
        fprintf(f, "static const double atol[] = {");
        for (i = 0; i < fs->nvars; i++)
            if (fs->vars[i].kind == VK_STATE)
                fprintf(f, "%s%.17g", em->order[i] ? ", " : "", fs->vars[i].atol > 0 ? fs->vars[i].atol : 1e-8);
        fprintf(f, "};\n\n");
    }

    /* p is n_p = NP + NQ doubles: the tunable parameters, then the derived values; d is
       n_d = ND + NK doubles: the discrete memory, then the work area (spool.h) */
#define X "(const %s_state *)(const void *)x"
#define DC "(const %s_discrete *)(const void *)d"
#define K "(%s_work *)(void *)(d + %s_ND)"
#define U "(const %s_inputs *)(const void *)u"
#define PQ "(const %s_params *)(const void *)p, (const %s_derived *)(const void *)(p + %s_NP)"
    fprintf(f, "static void g_derive(double *p)\n{\n    %s_params_derive((const %s_params *)(const void *)p, "
               "(%s_derived *)(void *)(p + %s_NP));\n}\n", M, M, M, M);
    fprintf(f, "static void g_defaults(double *p)\n{\n    %s_params_default((%s_params *)(void *)p);\n    g_derive(p);\n}\n",
            M, M);
    fprintf(f, "static void g_input_defaults(double t, const double *p, double *u)\n"
               "{\n    %s_inputs_default(t, " PQ ", (%s_inputs *)(void *)u);\n}\n", M, M, M, M, M);
    fprintf(f, "static void g_init(double t0, const double *u, const double *p, double *x, double *d)\n"
               "{\n    %s_init(t0, " U ", " PQ ",\n        (%s_state *)(void *)x, (%s_discrete *)(void *)d, " K ");\n}\n",
            M, M, M, M, M, M, M, M, M);
#define ARGS X ", " DC ", " K ", " U ",\n        " PQ
#define ARGM M, M, M, M, M, M, M, M
    fprintf(f, "static void g_rhs(double t, const double *x, double *d, const double *u, const double *p, double *dx)\n"
               "{\n    %s_rhs(t, " ARGS ", (%s_state *)(void *)dx);\n}\n", M, ARGM, M);
    fprintf(f, "static void g_jac(double t, const double *x, double *d, const double *u, const double *p, double *J)\n"
               "{\n    (void)%s_jac(t, " ARGS ", J);\n}\n", M, ARGM);
    if (emit_jac_is_sparse(em->s))
        fprintf(f, "static void g_jac_csc(double t, const double *x, double *d, const double *u, const double *p,\n"
                   "    double *val)\n{\n    (void)%s_jac_csc(t, " ARGS ", val);\n}\n", M, ARGM);
    fprintf(f, "static void g_roots(double t, const double *x, double *d, const double *u, const double *p, double *g)\n"
               "{\n    %s_roots(t, " ARGS ", g);\n}\n", M, ARGM);
#undef ARGS
#define ARGS "(%s_state *)(void *)x, (%s_discrete *)(void *)d, " K ", " U ",\n        " PQ
    fprintf(f, "static int g_event(double t, double *x, double *d, const double *u, const double *p)\n"
               "{\n    return %s_event(t, " ARGS ");\n}\n", M, ARGM);
    fprintf(f, "static void g_event_flips(double t, double *x, double *d, const double *u, const double *p, int *flip)\n"
               "{\n    %s_event_flips(t, " ARGS ", flip);\n}\n", M, ARGM);
#undef ARGS
    fprintf(f, "static double g_next_sample(double t, const double *d)\n"
               "{\n    return %s_next_sample(t, " DC ");\n}\n", M, M);
    {
        WoutCtx wc;
        Parted pt;
        int nparts;
        wc.var = arena_alloc(em->a, sizeof(int) * (size_t)(nw + 1));
        for (i = 0, nw = 0; i < fs->nvars; i++)
            if (fs->vars[i].kind == VK_STATE || fs->vars[i].kind == VK_ALG)
                wc.var[nw++] = i;
        pt.name = "wout";
        pt.params = arena_printf(em->a, "const %s_vars *w, const double *x, double *wout", M);
        pt.args = "&w, x, wout";
        pt.unused = "(void)w; (void)x; (void)wout;";
        wc.w = "w->";
        nparts = emit_parts(em, f, &pt, nw, wout_item, &wc);
        fprintf(f, "static void g_outputs(double t, const double *x, double *d, const double *u, const double *p,\n"
                   "    double *y, double *wout)\n{\n    %s_vars w;\n", M);
        fprintf(f, "    %s_outputs_eval(t, " X ", " DC ", " K ", " U ",\n        " PQ ", (%s_outputs *)(void *)y, wout ? &w : NULL);\n",
                M, ARGM, M);
        fprintf(f, "    if (!wout)\n        return;\n");
        wc.w = "w.";
        emit_body(em, f, &pt, nparts, nw, wout_item, &wc);
        fprintf(f, "}\n\n");
    }
    if (em->rt)
        fprintf(f, "static int g_step(double t, double *x, double *d, const double *u, const double *p)\n"
                   "{\n    return %s_step(t, (%s_state *)(void *)x, " DC ", " K ", " U ",\n        " PQ ");\n}\n\n",
                M, ARGM);
    if (em->s->ninit) {
        const Schedule *s = em->s;
        fprintf(f, "static const SpoolSignal sig_ieqs[] = {\n");
        for (i = 0; i < s->ninit; i++) {
            const FlatEq *q = &fs->ieqs[s->init_eq[i]];
            int line, col;
            char *txt;
            size_t len;
            FILE *mem = open_memstream(&txt, &len);
            if (!mem)
                INTERNAL("out of memory");
            expr_print(mem, q->lhs, flat_name_var, (void *)fs);
            fputs(" = ", mem);
            expr_print(mem, q->rhs, flat_name_var, (void *)fs);
            fclose(mem);
            diag_line_col(q->span, &line, &col);
            fputs("    {", f);
            c_string(f, txt);
            free(txt);
            fputs(", \"\", ", f);
            c_string(f, arena_printf(em->a, "%s:%d", q->span.file >= 0 ? diag_file(q->span.file)->path : "?", line));
            fputs("},\n", f);
        }
        fprintf(f, "    {NULL, NULL, NULL}\n};\nstatic const int ieq_state[] = {");
        for (i = 0; i < s->ninit; i++)
            fprintf(f, "%s%d", i ? ", " : "", em->order[s->init_state[i]]);
        fprintf(f, "};\n");
        fprintf(f, "static int g_init_check(double t0, const double *u, const double *p, double *x, double *d, double *res)\n"
                   "{\n    return %s_init_check(t0, " U ", " PQ ",\n        (%s_state *)(void *)x, (%s_discrete *)(void *)d, "
                   K ", res);\n}\n\n", M, M, M, M, M, M, M, M, M);
    }
    emit_d_shown(em, f);
    fprintf(f, "const SpoolModel %s_model = {\n", M);
    fprintf(f, "    \"%s\", %d, %d, %d, %d, %d, %d, %d,\n", M, em->nx, em->nu, fs->noutputs, em->np + em->nq,
            em->nd + nwhen + em->nheld + em->nnewton, em->nz, nw);
    fprintf(f, "    sig_states, sig_inputs, sig_outputs, sig_params, sig_vars,\n");
    fprintf(f, "    %.17g, %s,\n", em->o->step, has_atol ? "atol" : "NULL");
    fprintf(f, "    g_defaults, g_derive, g_input_defaults, g_init, g_rhs, %s, g_roots, g_event, g_next_sample,\n",
            "g_jac");
    fprintf(f, "    g_outputs, %s,\n", em->rt ? "g_step" : "NULL");
    if (em->s->ninit)
        fprintf(f, "    %d, sig_ieqs, ieq_state, g_init_check,\n", em->s->ninit);
    else
        fprintf(f, "    0, NULL, NULL, NULL,\n");
    fprintf(f, "    %d, sig_conds, g_event_flips,\n", fs->nwhens + em->nheld);
    fprintf(f, "    %s,\n", param_bounds_used(fs, em) ? "p_lo, p_hi" : "NULL, NULL");
    if (emit_jac_is_sparse(em->s))
        fprintf(f, "    %zu, %s_jac_pattern, g_jac_csc,\n", em->s->jac_nnz, M);
    else
        fprintf(f, "    0, NULL, NULL,\n");
    fprintf(f, "    %d, %d,  /* n_derived (of n_p), n_work (of n_d) */\n", em->nq, em->nnewton);
    fprintf(f, "    %s\n};\n", em->nd + nwhen + em->nheld ? "d_shown" : "NULL");
#undef X
#undef DC
#undef K
#undef U
#undef PQ
#undef ARGM
}

/* Everything the emitter derives before writing: fields, Newton warm
   starts, the steps each entry point needs. */
static void emit_setup(Emit *em, const Schedule *s, const EmitOptions *o)
{
    memset(em, 0, sizeof *em);
    em->s = s;
    em->fs = s->fs;
    em->o = o;
    em->a = s->fs->arena;
    em->M = s->fs->model;
    em->ny = s->fs->noutputs;
    em->nz = s->nroots;
    em->cse = cse_new(em->a);
    /* every temporary named by what it computes (t_<hex>), not by its node
       number: an edit elsewhere in the model, or what the compiler built
       before emitting (the verification's schedules), does not rename it */
    cse_set_stable(em->cse, 1);
    em->mult = 1;
    assign_fields(em);
    em->rt = o->group ? o->rt : NULL;
    em->plan = rtplan_of(o);
    em->nwvar = arena_alloc(em->a, (size_t)em->fs->nvars + 1);
    em->tab_used = arena_alloc(em->a, (size_t)em->fs->ntables + 1);
    memset(em->tab_used, 0, (size_t)em->fs->ntables + 1);
    mark_newton(em, s);
    if (em->rt)
        mark_newton(em, em->rt);
    collect_held_schedule(em, s);
    if (em->rt)
        collect_held_schedule(em, em->rt);
    cse_set_held(em->cse, held_of, em);
    cse_set_recip(em->cse, recip_of, em);         /* inactive outside the event code (event_fast) */
    compute_core(em);
    if (em->rt)
        compute_rt_masks(em);
    em->col_of = arena_alloc(em->a, sizeof(int) * (size_t)(em->fs->nvars + 1));
    em->slot = arena_alloc(em->a, sizeof(int) * (size_t)(em->fs->nvars + 1));
}

/* The static operation count of NAME_step: the budget a HIL engineer plans
   against. Counts what the emitter writes, with CSE sharing and loop trip
   counts, so it is exactly the emitted step's work (calls of the real-time
   solve included; event handling and outputs are not part of the step). */
int emit_step_opcount(const Schedule *s, const EmitOptions *o, OpCount *out)
{
    Emit em;
    FILE *sink = tmpfile();
    memset(out, 0, sizeof *out);
    if (!sink || !o->group || !o->rt) {
        if (sink)
            fclose(sink);
        return 1;
    }
    emit_setup(&em, s, o);
    em.count = out;
    emit_step(&em, sink);                         /* rt_solve and rt_refresh are each called once per step */
    fclose(sink);
    return 0;
}

/* ------------------------------------------------------------ files */

typedef struct OutFile {
    char *final, *tmp;
    FILE *f;
} OutFile;

static int open_out(Arena *a, OutFile *o, const char *dir, const char *name)
{
    int fd;
    o->final = arena_printf(a, "%s/%s", dir, name);
    o->tmp = arena_printf(a, "%s/.%s.XXXXXX", dir, name);
    fd = mkstemp(o->tmp);
    if (fd >= 0)
        (void)fchmod(fd, 0644);                   /* mkstemp makes 0600; these are ordinary sources */
    if (fd < 0) {
        diag_plain_error("cannot write '%s': %s", o->final, strerror(errno));
        o->f = NULL;
        return 0;
    }
    o->f = fdopen(fd, "w");
    if (!o->f) {
        close(fd);
        unlink(o->tmp);
        diag_plain_error("cannot write '%s': %s", o->final, strerror(errno));
        return 0;
    }
    return 1;
}

/*
** NEWTON_MAX: the largest Newton block (and initial system) the generated
** code solves. Its Jacobian is dense, n*n doubles on the stack of the
** function that solves it (DESIGN.md §4: no malloc, no globals), with r and
** dz beside it: 64 unknowns are 32 KB of J, what a HIL target's task stack
** can be asked for; 1000 would be 8 MB, past a default thread stack. A
** larger block is an error at its first equation: tearing (schedule.c)
** left it that large, and the model is to be split (an unknown made a
** state, or the loop broken). 0, or 1 after the errors. Below the bound
** the Newton blocks' index arithmetic (n*n, j*n + k) stays in int.
*/
enum { NEWTON_MAX = 64 };

static int check_newton_sizes(const Emit *em, const Schedule *sch)
{
    const FlatSystem *fs = sch->fs;
    int i, bad = 0;
    for (i = 0; i < sch->nsteps; i++) {
        const SchedStep *st = &sch->steps[i];
        if (st->kind != SK_NEWTON || st->n <= NEWTON_MAX)
            continue;
        diag_error(fs->eqs[st->eqs[0]].span, "an algebraic loop of %d unknowns (%s, %s, ...) left by tearing, more "
                   "than the %d a Newton block of the generated code solves: its dense Jacobian of %zu bytes would "
                   "be on the stack of %s_solve; split the loop (make one of its unknowns a state, or break a "
                   "coupling)", st->n, fs->vars[st->vars[0]].name, fs->vars[st->vars[1]].name, NEWTON_MAX,
                   (size_t)st->n * (size_t)st->n * sizeof(double), em->M);
        bad = 1;
    }
    if (sch->ninit > NEWTON_MAX) {
        diag_error(fs->ieqs[sch->init_eq[0]].span, "%d initial equations, more than the %d the generated code "
                   "solves in one Newton iteration: its dense Jacobian of %zu bytes would be on the stack of "
                   "%s_init_newton; give some of the states start values instead", sch->ninit, NEWTON_MAX,
                   (size_t)sch->ninit * (size_t)sch->ninit * sizeof(double), em->M);
        bad = 1;
    }
    return bad;
}

int emit_model(const Schedule *s, const EmitOptions *o)
{
    Emit em;
    OutFile out[3];
    const char *names[3];
    int i, ok = 1;
    memset(out, 0, sizeof out);
    emit_setup(&em, s, o);
    if (check_newton_sizes(&em, s) || (em.rt && check_newton_sizes(&em, em.rt)))
        return 1;                                 /* nothing written */
    names[0] = arena_printf(em.a, "%s.h", em.M);
    names[1] = arena_printf(em.a, "%s.c", em.M);
    names[2] = arena_printf(em.a, "%s_spool.c", em.M);
    for (i = 0; i < 3 && ok; i++)
        ok = open_out(em.a, &out[i], o->outdir, names[i]);
    if (ok) {
        emit_header(&em, out[0].f);
        emit_source(&em, out[1].f);
        emit_glue(&em, out[2].f);
    }
    for (i = 0; i < 3; i++) {
        if (!out[i].f)
            continue;
        if (ferror(out[i].f) || fclose(out[i].f) != 0) {
            if (ok)
                diag_plain_error("cannot write '%s': %s", out[i].final, strerror(errno));
            ok = 0;
        }
    }
    for (i = 0; i < 3; i++) {
        if (!out[i].tmp || !out[i].f)
            continue;
        if (ok && rename(out[i].tmp, out[i].final) != 0) {
            diag_plain_error("cannot write '%s': %s", out[i].final, strerror(errno));
            ok = 0;
        }
        if (!ok)
            unlink(out[i].tmp);
    }
    return ok ? 0 : 1;
}
