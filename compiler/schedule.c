/*
** schedule.c: from the flat system (after alias elimination and index
** reduction) to ordered computations: balance check, BLT sort, symbolic solve
** of scalar blocks, Newton blocks.
*/
#define _POSIX_C_SOURCE 200809L
#include "spoolc.h"

#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct IncCtx {
    const FlatSystem *fs;
    const int *unk;                               /* var -> unknown index or -1 */
    int *row;
    int n, cap;
    Arena *a;
} IncCtx;

static void inc_add(void *ctx, int var)
{
    IncCtx *c = ctx;
    if (c->unk[var] < 0)
        return;
    c->row = arena_grow(c->a, c->row, &c->cap, c->n + 1, sizeof *c->row);
    c->row[c->n++] = c->unk[var];
}

static const char *var_what(const FlatVar *v)
{
    return v->kind == VK_DER ? "derivative" : "variable";
}

/* Name what is left over when equations and unknowns do not pair up. */
static void report_unbalanced(const FlatSystem *fs, const BltGraph *g, const BltResult *r, const int *unk_var,
                              const int *eq_of, Span model_span, int neq, int nunk)
{
    BltDiagnosis d;
    int i, shown = 0;
    blt_diagnose(fs->arena, g, r, &d);
    if (neq != nunk)
        diag_error(model_span, "model '%s' has %d equation%s for %d unknown%s: %s", fs->model, neq, neq == 1 ? "" : "s",
                   nunk, nunk == 1 ? "" : "s", neq > nunk ? "too many equations" : "too few equations");
    else
        diag_error(model_span, "model '%s' is structurally singular: %d equations for %d unknowns, but they do not pair up",
                   fs->model, neq, nunk);
    /* Dulmage-Mendelsohn: the under-determined part has more unknowns than
       equations, the over-determined part more equations than unknowns */
    for (i = 0; i < d.nunder_vars && shown < 12; i++, shown++) {
        const FlatVar *v = &fs->vars[unk_var[d.under_vars[i]]];
        if (d.nunder_vars == 1 && d.nunder_eqs == 0)
            diag_note(v->span, "%s '%s' is in no equation that could determine it", var_what(v), v->name);
        else
            diag_note(v->span, "%s '%s' is one of %d unknown%s that share only %d equation%s", var_what(v), v->name,
                      d.nunder_vars, d.nunder_vars == 1 ? "" : "s", d.nunder_eqs, d.nunder_eqs == 1 ? "" : "s");
    }
    for (i = 0; i < d.nover_eqs && shown < 12; i++, shown++)
        diag_note(fs->eqs[eq_of[d.over_eqs[i]]].span, "this is one of %d equations that determine only %d unknown%s",
                  d.nover_eqs, d.nover_vars, d.nover_vars == 1 ? "" : "s");
    if (d.nunder_vars + d.nover_eqs > shown)
        diag_note(model_span, "and %d more", d.nunder_vars + d.nover_eqs - shown);
}

/* Residual lhs - rhs of an equation. */
static Expr *residual(ExprPool *p, const FlatEq *q)
{
    return expr_sub(p, q->lhs, q->rhs);
}

/* Can c be zero in some mode: a zero, or an if with a zero branch, as a
   factor? (tau = if locked then s else f is affine in s with the
   coefficient if locked then 1 else 0: solving it for s divides by zero
   while slipping.) Sums are not examined. */
static int coef_may_vanish(const Expr *c)
{
    switch (c->kind) {
    case EX_NUM: return c->num == 0;
    case EX_IF: return coef_may_vanish(c->a[1]) || coef_may_vanish(c->a[2]);
    case EX_MUL: return coef_may_vanish(c->a[0]) || coef_may_vanish(c->a[1]);
    case EX_NEG: case EX_DIV: return coef_may_vanish(c->a[0]);
    default: return 0;
    }
}

/* coef*var + rest = 0  ->  var = -rest / coef, when r is affine in var
   with a coefficient that no mode makes zero */
static Expr *solve_affine(ExprPool *p, Expr *r, int var)
{
    Expr *coef, *rest;
    double c;
    /* n/d = 0 with d free of var: solve n = 0 (so (1 - y)/T = 0 gives y = 1, not (1/T)/(1/T)) */
    while ((r->kind == EX_DIV && !expr_depends(r->a[1], var)) || r->kind == EX_NEG)
        r = r->a[0];                              /* -r = 0 likewise: r = 0 */
    if (!expr_linear(p, r, var, &coef, &rest))
        return NULL;
    if ((expr_const_value(coef, &c) && c == 0) || coef_may_vanish(coef))
        return NULL;
    if (coef->kind == EX_NEG)                     /* -rest / -c = rest / c */
        return expr_div(p, rest, coef->a[0]);
    return expr_div(p, expr_neg(p, rest), coef);
}

enum { MAX_PIECE_CONDS = 3 };

/* Conditions of if-expressions in e that depend on var (distinct, at most
   MAX_PIECE_CONDS + 1 so the caller can tell there were too many). */
static void piece_conds(Expr *e, int var, Expr **conds, int *n)
{
    int i;
    if (*n > MAX_PIECE_CONDS || !expr_depends(e, var))
        return;
    if (e->kind == EX_IF && expr_depends(e->a[0], var)) {
        for (i = 0; i < *n && conds[i] != e->a[0]; i++)
            ;
        if (i == *n)
            conds[(*n)++] = e->a[0];
    }
    for (i = 0; i < e->nargs; i++)
        piece_conds(e->a[i], var, conds, n);
}

/* A residual affine in var on each region its if-conditions cut out (end
   stops, saturations, dead zones): solve every piece, keep the one whose
   conditions hold at its own solution. The piece with every condition false
   (the unconstrained one) is tried first and is the fallback. */
static Expr *solve_piecewise(ExprPool *p, Expr *r, int var)
{
    Expr *conds[MAX_PIECE_CONDS + 1], *cand[1 << MAX_PIECE_CONDS], *ok[1 << MAX_PIECE_CONDS], *result;
    int n = 0, mask, k;
    piece_conds(r, var, conds, &n);
    if (n == 0 || n > MAX_PIECE_CONDS)
        return NULL;
    for (mask = 0; mask < (1 << n); mask++) {
        Expr *piece = r, *check = NULL;
        for (k = 0; k < n; k++)
            piece = expr_replace(p, piece, conds[k], expr_num(p, (mask >> k) & 1));
        if (!(cand[mask] = solve_affine(p, piece, var)))
            return NULL;
        for (k = 0; k < n; k++) {
            Expr *c = expr_subst(p, conds[k], var, cand[mask]);
            if (!((mask >> k) & 1))
                c = expr_unary(p, EX_NOT, c);
            check = check ? expr_binary(p, EX_AND, check, c) : c;
        }
        ok[mask] = check;
    }
    result = cand[0];
    for (mask = (1 << n) - 1; mask >= 1; mask--)
        result = expr_if(p, ok[mask], cand[mask], result);
    return expr_if(p, ok[0], cand[0], result);
}

/* A scalar block: var = value when the equation is explicit, affine in var,
   or affine piece by piece. */
static Expr *solve_scalar(ExprPool *p, const FlatEq *q, int var)
{
    Expr *v;
    if (q->lhs->kind == EX_VAR && q->lhs->var == var && !expr_depends(q->rhs, var))
        return q->rhs;
    if (q->rhs->kind == EX_VAR && q->rhs->var == var && !expr_depends(q->lhs, var))
        return q->lhs;
    if ((v = solve_affine(p, residual(p, q), var)) != NULL)
        return v;
    return solve_piecewise(p, residual(p, q), var);
}

typedef struct RootCtx {
    Schedule *s;
    Arena *a;
    int cap;
    unsigned char *seen;                          /* per node id: visited */
    int capseen;
} RootCtx;

/* Does e change between events: does it read a state, an unknown, an
   input, time or a table of those? Relations over parameters and discrete
   variables only change at events and need no zero crossing. */
int sched_continuous(const FlatSystem *fs, const Expr *e)
{
    int i;
    switch (e->kind) {
    case EX_NUM: case EX_PRE: return 0;
    case EX_TIME: return 1;
    case EX_VAR: {
        VarKind k = fs->vars[e->var].kind;
        return k != VK_PARAM && k != VK_DPARAM && k != VK_DISCRETE;
    }
    default:
        for (i = 0; i < e->nargs; i++)
            if (sched_continuous(fs, e->a[i]))
                return 1;
        return 0;
    }
}

/* Collect relations (zero-crossing candidates) below e, those inside a
   relation's operands too (each is held on its own); DAG-aware. */
static void collect_roots(RootCtx *rc, Expr *e)
{
    int i;
    if (!e || e->kind == EX_NUM || e->kind == EX_VAR || e->kind == EX_TIME || e->kind == EX_PRE)
        return;
    /* visited nodes marked by id (arena memory is zeroed): linear in the DAG */
    if (e->id >= rc->capseen)
        rc->seen = arena_grow(rc->a, rc->seen, &rc->capseen, e->id + 1, sizeof *rc->seen);
    if (rc->seen[e->id])
        return;
    rc->seen[e->id] = 1;
    if (e->kind >= EX_LT && e->kind <= EX_NE && sched_continuous(rc->s->fs, e)) {
        Schedule *s = rc->s;
        s->roots = arena_grow(rc->a, s->roots, &rc->cap, s->nroots + 1, sizeof *s->roots);
        s->roots[s->nroots++] = e;
    }
    for (i = 0; i < e->nargs; i++)
        collect_roots(rc, e->a[i]);
}

typedef struct Unswitch {
    FlatSystem *fs;
    Expr **done;                                  /* per node id: its rewrite, or NULL */
    int cap;
} Unswitch;

/* abs, sign, min and max of a continuous argument as if-expressions over
   relations, so every switch is a held relation with a zero crossing
   (numerics.md §6):
     abs(u) = if u < 0 then -u else u
     sign(u) = if u > 0 then 1 else if u < 0 then -1 else 0
     min(a, b) = if a < b then a else b,  max(a, b) = if a > b then a else b
   (the derivatives of expr_diff select with the same relations). */
static Expr *unswitch(Unswitch *us, Expr *e)
{
    ExprPool *p = us->fs->pool;
    Expr *kids[3] = { NULL, NULL, NULL }, *r;
    int i;
    if (e->nargs == 0)
        return e;
    if (e->id < us->cap && us->done[e->id])
        return us->done[e->id];
    for (i = 0; i < e->nargs; i++)
        kids[i] = unswitch(us, e->a[i]);
    r = expr_rebuild(p, e, kids);
    if (r->kind == EX_CALL && sched_continuous(us->fs, r)) {
        Expr *u = r->a[0], *zero = expr_num(p, 0);
        switch (r->fn) {
        case FN_ABS: r = expr_if(p, expr_binary(p, EX_LT, u, zero), expr_neg(p, u), u); break;
        case FN_SIGN:
            r = expr_if(p, expr_binary(p, EX_GT, u, zero), expr_num(p, 1),
                        expr_if(p, expr_binary(p, EX_LT, u, zero), expr_num(p, -1), zero));
            break;
        case FN_MIN: r = expr_if(p, expr_binary(p, EX_LT, u, r->a[1]), u, r->a[1]); break;
        case FN_MAX: r = expr_if(p, expr_binary(p, EX_GT, u, r->a[1]), u, r->a[1]); break;
        default: break;
        }
    }
    if (e->id >= us->cap) {
        int old = us->cap;
        us->done = arena_grow(us->fs->arena, us->done, &us->cap, e->id + 1, sizeof *us->done);
        memset(us->done + old, 0, sizeof *us->done * (size_t)(us->cap - old));
    }
    us->done[e->id] = r;
    return r;
}

/* Append one step: var = value. */
static void add_assign(Schedule *s, int var, int eq, Expr *v, Expr **map, Expr **cmap)
{
    FlatSystem *fs = s->fs;
    Arena *a = fs->arena;
    SchedStep *st = &s->steps[s->nsteps++];
    double c;
    st->kind = SK_ASSIGN;
    st->n = 1;
    st->vars = arena_alloc(a, sizeof(int));
    st->eqs = arena_alloc(a, sizeof(int));
    st->value = arena_alloc(a, sizeof(Expr *));
    st->vars[0] = var;
    st->eqs[0] = eq;
    st->value[0] = v;
    map[var] = expr_subst_map(fs->pool, v, map, fs->nvars);
    if (expr_const_value(v, &c))
        cmap[var] = expr_num(fs->pool, c);
}

/* Equation be[j] gives no affine value for its matched unknown bv[j]: find
   another unknown bv[k] of the block that it does give, whose own equation
   be[k] mentions bv[j], and swap the two unknowns (the block's matching
   stays perfect). Returns k, or -1. */
static int retear(ExprPool *p, FlatSystem *fs, int *bv, const int *be, int n, int j)
{
    Expr *r = residual(p, &fs->eqs[be[j]]);
    int k;
    for (k = 0; k < n; k++) {
        const FlatEq *o = &fs->eqs[be[k]];
        int t;
        if (k == j || !expr_depends(r, bv[k]) || !(expr_depends(o->lhs, bv[j]) || expr_depends(o->rhs, bv[j])))
            continue;
        if (!solve_affine(p, r, bv[k]))
            continue;
        t = bv[j];
        bv[j] = bv[k];
        bv[k] = t;
        return k;
    }
    return -1;
}

/* Nodes of e written out as a tree (shared subexpressions counted at each
   use, as emitted), counting stops past cap. */
static long tree_size(const Expr *e, long cap)
{
    long n = 1;
    int i;
    for (i = 0; i < e->nargs && n <= cap; i++)
        n += tree_size(e->a[i], cap - n);
    return n;
}

enum { MAX_TORN_SIZE = 300 };

/* One BLT block -> steps. An algebraic loop is first torn: an equation that
   gives its unknown explicitly (or affinely) is substituted into the others
   and computed after them, until one equation is left (solved like any
   scalar block, piecewise-affine included) or no equation gives way (a
   Newton block of what remains). Tearing rewrites eqs, the schedule's own
   copy of the flat system's equations. */
static void schedule_block(Schedule *s, FlatEq *eqs, int *bv, int *be, int n, Expr **map, Expr **cmap)
{
    FlatSystem *fs = s->fs;
    ExprPool *p = fs->pool;
    Arena *a = fs->arena;
    int *tv = arena_alloc(a, sizeof(int) * (size_t)n), *te = arena_alloc(a, sizeof(int) * (size_t)n);
    Expr **tval = arena_alloc(a, sizeof(Expr *) * (size_t)n);
    int nt = 0, j, k, pass;
    SchedStep *st;
    for (pass = 0; pass < 2 && n > 1; pass++) {   /* 0: direct "x = ..." forms first; 1: affine */
        int progress = 1;
        while (progress && n > 1) {
            progress = 0;
            for (j = 0; j < n && n > 1; j++) {
                FlatEq *q = &eqs[be[j]];
                int var = bv[j];
                Expr *v = NULL;
                if (q->lhs->kind == EX_VAR && q->lhs->var == var && !expr_depends(q->rhs, var))
                    v = q->rhs;
                else if (q->rhs->kind == EX_VAR && q->rhs->var == var && !expr_depends(q->lhs, var))
                    v = q->lhs;
                else if (pass == 1 && !(v = solve_affine(p, residual(p, q), var)) && (k = retear(p, fs, bv, be, n, j)) >= 0) {
                    var = bv[j];                  /* q now gives another unknown of the block */
                    v = solve_affine(p, residual(p, q), var);
                }
                /* a value that substitution has grown past MAX_TORN_SIZE nodes stays
                   in the block: torn further, the loop of a gear train's accelerations
                   and torques grows exponentially (models/at4.spool: 975 MB of
                   --dump-blt before the limit) */
                if (!v || tree_size(v, MAX_TORN_SIZE) > MAX_TORN_SIZE)
                    continue;
                tv[nt] = var;
                te[nt] = be[j];
                tval[nt++] = v;
                for (k = j; k + 1 < n; k++) {     /* drop it from the block */
                    bv[k] = bv[k + 1];
                    be[k] = be[k + 1];
                }
                n--;
                for (k = 0; k < n; k++) {         /* and substitute it into the rest */
                    FlatEq *o = &eqs[be[k]];
                    o->lhs = expr_subst(p, o->lhs, var, v);
                    o->rhs = expr_subst(p, o->rhs, var, v);
                }
                progress = 1;
                j--;
            }
        }
    }
    if (n == 1) {
        Expr *v = solve_scalar(p, &eqs[be[0]], bv[0]);
        if (v)
            add_assign(s, bv[0], be[0], v, map, cmap);
    }
    if (n > 1 || s->nsteps == 0 || s->steps[s->nsteps - 1].vars[0] != bv[0] || s->steps[s->nsteps - 1].kind != SK_ASSIGN) {
        st = &s->steps[s->nsteps++];
        st->kind = SK_NEWTON;
        st->n = n;
        st->vars = bv;
        st->eqs = be;
        st->resid = arena_alloc(a, sizeof(Expr *) * (size_t)n);
        st->jac = arena_alloc(a, sizeof(Expr *) * (size_t)n * (size_t)n);
        for (j = 0; j < n; j++) {
            st->resid[j] = residual(p, &eqs[be[j]]);
            for (k = 0; k < n; k++)
                st->jac[j * n + k] = expr_diff(p, st->resid[j], bv[k]);
        }
        s->has_newton = 1;
    }
    for (j = nt - 1; j >= 0; j--)                 /* torn unknowns: later ones first */
        add_assign(s, tv[j], te[j], tval[j], map, cmap);
}

typedef struct JacRow {
    const int *state_of;                          /* per var: state index, or -1 */
    int *cols, ncols, capcols;                    /* the states one derivative reads */
    Arena *a;
} JacRow;

static void jac_row_var(void *ctx, int var)
{
    JacRow *r = ctx;
    int j = r->state_of[var];
    if (j < 0)
        return;
    r->cols = arena_grow(r->a, r->cols, &r->capcols, r->ncols + 1, sizeof *r->cols);
    r->cols[r->ncols++] = j;
}

static int cmp_int(const void *x, const void *y)
{
    int a = *(const int *)x, b = *(const int *)y;
    return (a > b) - (a < b);
}

/* Rule: the Jacobian d der_i / d x_j is differentiated only where der_i
   reads x_j (its structural nonzeros, found by one walk of each derivative),
   so the work is the size of the derivatives, not nstates^2 symbolic
   derivatives; an entry that differentiates to the number 0 is dropped.
   Stored in CSC (s->jac_*), and dense (s->jac, zeros the number 0) up to
   SCHED_JAC_DENSE_MAX states. */
static void sparse_jacobian(Schedule *s, Expr *(*diff)(ExprPool *, Expr *, int))
{
    FlatSystem *fs = s->fs;
    Arena *a = fs->arena;
    ExprPool *p = fs->pool;
    size_t n = (size_t)s->nstates, k, nnz = 0;
    int *state_of = arena_alloc(a, sizeof(int) * (size_t)(fs->nvars + 1));
    int *trow = NULL, *tcol = NULL, cap = 0, cap2 = 0, cap3 = 0, i, c;
    Expr **tval = NULL, *zero = expr_num(p, 0);
    size_t *next;
    JacRow r;
    for (i = 0; i < fs->nvars; i++)
        state_of[i] = -1;
    for (i = 0; i < s->nstates; i++)
        state_of[s->states[i]] = i;
    memset(&r, 0, sizeof r);
    r.state_of = state_of;
    r.a = a;
    for (i = 0; i < s->nstates; i++) {
        r.ncols = 0;
        expr_each_var(s->der[i], jac_row_var, &r);
        if (r.ncols > 1)                          /* r.cols is NULL before the first column */
            sort_n(r.cols, (size_t)r.ncols, sizeof *r.cols, cmp_int);
        for (c = 0; c < r.ncols; c++) {
            Expr *d = diff(p, s->der[i], s->states[r.cols[c]]);
            if (expr_is_num(d, 0))
                continue;
            if (nnz >= (size_t)INT_MAX)
                INTERNAL("the Jacobian has more than %d structural nonzeros", INT_MAX);
            trow = arena_grow(a, trow, &cap, (int)nnz + 1, sizeof *trow);
            tcol = arena_grow(a, tcol, &cap2, (int)nnz + 1, sizeof *tcol);
            tval = arena_grow(a, tval, &cap3, (int)nnz + 1, sizeof *tval);
            trow[nnz] = i;
            tcol[nnz] = r.cols[c];
            tval[nnz] = d;
            nnz++;
        }
    }
    /* rows were visited in order: a counting sort by column keeps them ascending */
    s->jac_nnz = nnz;
    s->jac_colptr = arena_alloc(a, sizeof(size_t) * (n + 1));
    s->jac_row = arena_alloc(a, sizeof(int) * (nnz + 1));
    s->jac_val = arena_alloc(a, sizeof(Expr *) * (nnz + 1));
    next = arena_alloc(a, sizeof(size_t) * (n + 1));
    for (k = 0; k < nnz; k++)
        s->jac_colptr[tcol[k] + 1]++;
    for (k = 0; k < n; k++)
        s->jac_colptr[k + 1] += s->jac_colptr[k];
    mem_copy(next, s->jac_colptr, sizeof(size_t) * n);
    for (k = 0; k < nnz; k++) {
        size_t at = next[tcol[k]]++;
        s->jac_row[at] = trow[k];
        s->jac_val[at] = tval[k];
    }
    if (n > SCHED_JAC_DENSE_MAX)
        return;
    s->jac = arena_alloc(a, sizeof(Expr *) * (n * n + 1));
    for (k = 0; k < n * n; k++)
        s->jac[k] = zero;
    for (k = 0; k < nnz; k++)
        s->jac[(size_t)trow[k] * n + (size_t)tcol[k]] = tval[k];
}

/* sched_build, with diff for the Jacobian's entries */
static Schedule *build(FlatSystem *fs, Expr *(*diff)(ExprPool *, Expr *, int))
{
    Arena *a = fs->arena;
    ExprPool *p = fs->pool;
    Schedule *s = arena_alloc(a, sizeof *s);
    int *unk = arena_alloc(a, sizeof(int) * (size_t)(fs->nvars + 1));
    int *unk_var = arena_alloc(a, sizeof(int) * (size_t)(fs->nvars + 1));
    int *eq_of = arena_alloc(a, sizeof(int) * (size_t)(fs->neqs + 1));
    int nunk = 0, neq = 0, i, j;
    BltGraph g;
    BltResult r;
    Span model_span;
    Expr **map, **cmap;
    RootCtx rc;
    FlatEq *eqs = arena_alloc(a, sizeof *eqs * (size_t)(fs->neqs + 1));   /* torn here, fs->eqs left as given */

    s->fs = fs;
    if (fs->neqs)                                 /* memcpy from NULL is undefined even for 0 bytes */
        mem_copy(eqs, fs->eqs, sizeof *eqs * (size_t)fs->neqs);
    {   /* abs, sign, min, max of continuous arguments as ifs over relations (held between events) */
        Unswitch us;
        memset(&us, 0, sizeof us);
        us.fs = fs;
        for (i = 0; i < fs->neqs; i++)
            if (!eqs[i].removed) {
                eqs[i].lhs = unswitch(&us, eqs[i].lhs);
                eqs[i].rhs = unswitch(&us, eqs[i].rhs);
            }
    }
    for (i = 0; i < fs->nvars; i++) {
        FlatVar *v = &fs->vars[i];
        unk[i] = -1;
        if ((v->kind == VK_ALG && v->alias_of < 0) || v->kind == VK_DER) {
            unk[i] = nunk;
            unk_var[nunk++] = i;
        }
    }
    /* states in declaration order */
    s->states = arena_alloc(a, sizeof(int) * (size_t)(fs->nvars + 1));
    s->nstates = 0;
    for (i = 0; i < fs->nvars; i++)
        if (fs->vars[i].kind == VK_STATE)
            s->states[s->nstates++] = i;

    g.nvar = nunk;
    g.adj = arena_alloc(a, sizeof(int *) * (size_t)(fs->neqs + 1));
    g.deg = arena_alloc(a, sizeof(int) * (size_t)(fs->neqs + 1));
    for (i = 0; i < fs->neqs; i++) {
        IncCtx c;
        if (fs->eqs[i].removed)
            continue;
        memset(&c, 0, sizeof c);
        c.fs = fs;
        c.unk = unk;
        c.a = a;
        expr_each_var(fs->eqs[i].lhs, inc_add, &c);
        expr_each_var(fs->eqs[i].rhs, inc_add, &c);
        g.adj[neq] = c.row;
        g.deg[neq] = c.n;
        eq_of[neq++] = i;
    }
    g.neq = neq;
    model_span = fs->span;
    if (blt_sort(a, &g, &r) != 0 || neq != nunk) {
        report_unbalanced(fs, &g, &r, unk_var, eq_of, model_span, neq, nunk);
        return NULL;
    }

    /* blocks -> steps; map[var] = the var's value in terms of knowns (for the Jacobian) */
    map = arena_alloc(a, sizeof *map * (size_t)(fs->nvars + 1));
    cmap = arena_alloc(a, sizeof *cmap * (size_t)(fs->nvars + 1));
    s->steps = arena_alloc(a, sizeof *s->steps * (size_t)(nunk + 1));
    for (i = 0; i < r.nblocks; i++) {
        BltBlock *b = &r.blocks[i];
        int *bv = arena_alloc(a, sizeof(int) * (size_t)b->n), *be = arena_alloc(a, sizeof(int) * (size_t)b->n);
        for (j = 0; j < b->n; j++) {
            FlatEq *q;
            bv[j] = unk_var[b->vars[j]];
            be[j] = eq_of[b->eqs[j]];
            /* variables already known to be numbers are folded into later equations */
            q = &eqs[be[j]];
            q->lhs = expr_subst_map(p, q->lhs, cmap, fs->nvars);
            q->rhs = expr_subst_map(p, q->rhs, cmap, fs->nvars);
        }
        schedule_block(s, eqs, bv, be, b->n, map, cmap);
    }

    /* derivatives and their Jacobian, when every block was solved explicitly */
    s->der = arena_alloc(a, sizeof(Expr *) * (size_t)(s->nstates + 1));
    for (i = 0; i < s->nstates; i++) {
        int dv = fs->vars[s->states[i]].partner;
        s->der[i] = map[dv] ? map[dv] : expr_var(p, dv);
    }
    if (!s->has_newton)
        sparse_jacobian(s, diff);
    s->value_of = map;

    /* zero crossings: every relation in the equations and when conditions */
    memset(&rc, 0, sizeof rc);
    rc.s = s;
    rc.a = a;
    for (i = 0; i < s->nsteps; i++)
        for (j = 0; j < s->steps[i].n; j++)
            collect_roots(&rc, s->steps[i].kind == SK_ASSIGN ? s->steps[i].value[j] : s->steps[i].resid[j]);
    for (i = 0; i < fs->nwhens; i++)
        if (fs->whens[i].cond)
            collect_roots(&rc, fs->whens[i].cond);
    return s;
}

/* the initial system: released states, residuals, Jacobian */
static void sched_dump_init(FILE *f, const Schedule *s)
{
    const FlatSystem *fs = s->fs;
    int i, j;
    if (!s->ninit)
        return;
    fprintf(f, "initial: newton");
    for (i = 0; i < s->ninit; i++)
        fprintf(f, "%s%s", i ? ", " : " ", fs->vars[s->init_state[i]].name);
    fprintf(f, "%s\n", s->init_jac ? "" : " (finite-difference Jacobian)");
    for (i = 0; i < s->ninit; i++) {
        const FlatEq *q = &fs->ieqs[s->init_eq[i]];
        int line, col;
        diag_line_col(q->span, &line, &col);
        fputs("    0 = ", f);
        expr_print(f, s->init_resid[i], flat_name_var, (void *)fs);
        fprintf(f, "    // %s:%d\n", q->span.file >= 0 ? diag_file(q->span.file)->path : "?", line);
    }
    for (i = 0; s->init_jac && i < s->ninit; i++)
        for (j = 0; j < s->ninit; j++) {
            fprintf(f, "    d r%d / d %s = ", i + 1, fs->vars[s->init_state[j]].name);
            expr_print(f, s->init_jac[i * s->ninit + j], flat_name_var, (void *)fs);
            fputc('\n', f);
        }
}

void sched_dump_blt(FILE *f, const Schedule *s)
{
    const FlatSystem *fs = s->fs;
    int i, j, k;
    fprintf(f, "model %s: %d state%s, %d block%s, %d zero crossing%s\n", fs->model, s->nstates, s->nstates == 1 ? "" : "s",
            s->nsteps, s->nsteps == 1 ? "" : "s", s->nroots, s->nroots == 1 ? "" : "s");
    index_summary(f, fs);
    for (i = 0; i < s->nsteps; i++) {
        const SchedStep *st = &s->steps[i];
        fprintf(f, "block %d: %s", i + 1, st->kind == SK_ASSIGN ? "solve" : "newton");
        for (j = 0; j < st->n; j++)
            fprintf(f, "%s%s", j ? ", " : " ", fs->vars[st->vars[j]].name);
        fputc('\n', f);
        for (j = 0; j < st->n; j++) {
            int line, col;
            diag_line_col(fs->eqs[st->eqs[j]].span, &line, &col);
            if (st->kind == SK_ASSIGN) {
                fprintf(f, "    %s := ", fs->vars[st->vars[j]].name);
                expr_print(f, st->value[j], flat_name_var, (void *)fs);
            } else {
                fputs("    0 = ", f);
                expr_print(f, st->resid[j], flat_name_var, (void *)fs);
            }
            fprintf(f, "    // %s:%d\n", fs->eqs[st->eqs[j]].span.file >= 0 ? diag_file(fs->eqs[st->eqs[j]].span.file)->path : "?", line);
        }
        if (st->kind == SK_NEWTON)
            for (j = 0; j < st->n; j++)
                for (k = 0; k < st->n; k++) {
                    fprintf(f, "    d r%d / d %s = ", j + 1, fs->vars[st->vars[k]].name);
                    expr_print(f, st->jac[j * st->n + k], flat_name_var, (void *)fs);
                    fputc('\n', f);
                }
    }
    for (i = 0; i < s->nroots; i++) {
        fprintf(f, "root %d: ", i + 1);
        expr_print(f, s->roots[i], flat_name_var, (void *)fs);
        fputc('\n', f);
    }
    sched_dump_init(f, s);
}

/* ------------------------------------------------------- the initial system */

/* Matching of the system at t0: model equations then initial equations
   against derivatives and variables then states (unknowns at t0 too). */
typedef struct InitMatch {
    int **adj, *deg;                              /* equation -> unknowns */
    int *meq;                                     /* per unknown: its equation or -1 */
    int *mun;                                     /* per equation: its unknown or -1 */
    int *seen, stamp;                             /* per unknown (augment) or equation (steal) */
    const char *want;                             /* per unknown: a free one may end a path */
    int **tadj, *tdeg;                            /* unknown -> equations */
    const char *fixable;                          /* per unknown: a state a start value may fix */
    int nun;                                      /* unknowns; seen[nun + e] marks equation e */
} InitMatch;

/* An augmenting path from equation e to a free unknown that want allows. */
static int init_augment(InitMatch *m, int e)
{
    int k;
    for (k = 0; k < m->deg[e]; k++) {
        int u = m->adj[e][k];
        if (m->seen[u] == m->stamp || (m->meq[u] < 0 && !m->want[u]))
            continue;
        m->seen[u] = m->stamp;
        if (m->meq[u] < 0 || init_augment(m, m->meq[u])) {
            m->meq[u] = e;
            m->mun[e] = u;
            return 1;
        }
    }
    return 0;
}

/* Give the free unknown u an equation by taking it from another unknown,
   which takes one in turn, until a state with a start value lets go. */
static int init_steal(InitMatch *m, int u)
{
    int k;
    for (k = 0; k < m->tdeg[u]; k++) {
        int e = m->tadj[u][k], v = m->mun[e];
        if (m->seen[m->nun + e] == m->stamp)
            continue;
        m->seen[m->nun + e] = m->stamp;
        if (v >= 0 && (m->fixable[v] || init_steal(m, v))) {
            if (m->fixable[v] && m->meq[v] == e)
                m->meq[v] = -1;
            m->mun[e] = u;
            m->meq[u] = e;
            return 1;
        }
    }
    return 0;
}

static void init_inc(void *ctx, int var)
{
    IncCtx *c = ctx;
    if (c->unk[var] < 0)
        return;
    c->row = arena_grow(c->a, c->row, &c->cap, c->n + 1, sizeof *c->row);
    c->row[c->n++] = c->unk[var];
}

/* Initial equations: at t0 the states are unknowns too. Each state is fixed
   by its start value unless an initial equation releases it; the model's
   equations keep determining the derivatives and variables, so the initial
   equations must pair up with distinct states through the model's equations
   (a maximum matching: the model's equations to the derivatives and
   variables, then each initial equation by an augmenting path to a free
   state, a state without a start value preferred; a state without one left
   free takes another's equation by an alternating path). An initial
   equation without a path is one too many; a state without a start value
   left over has one too few. The residuals are the initial equations with
   every unknown replaced by its value in terms of the states (symbolic
   Jacobian for NAME_init's Newton iteration), or, with a Newton block in the
   model, as they read after NAME_solve (finite-difference Jacobian). */
static int sched_init_system(Schedule *s)
{
    FlatSystem *fs = s->fs;
    Arena *a = fs->arena;
    ExprPool *p = fs->pool;
    int nv = fs->nvars, i, j, k, nun = 0, nmod = 0, ne, bad = 0;
    int *unk = arena_alloc(a, sizeof(int) * (size_t)(nv + 1));
    int *var_of = arena_alloc(a, sizeof(int) * (size_t)(nv + 1));
    char *want, *fixable;
    Expr **amap = arena_alloc(a, sizeof(Expr *) * (size_t)(nv + 1));
    InitMatch m;
    int any_alias = 0, no_start = 0;

    for (i = 0; i < nv; i++) {                    /* aliases removed since flatten */
        const FlatVar *v = &fs->vars[i];
        if (v->alias_of >= 0) {
            amap[i] = v->alias_sign < 0 ? expr_neg(p, expr_var(p, v->alias_of)) : expr_var(p, v->alias_of);
            any_alias = 1;
        }
        no_start |= v->kind == VK_STATE && v->no_start;
    }
    if (fs->nieqs == 0 && !no_start)
        return 1;
    for (i = 0; any_alias && i < fs->nieqs; i++) {
        fs->ieqs[i].lhs = expr_subst_map(p, fs->ieqs[i].lhs, amap, nv);
        fs->ieqs[i].rhs = expr_subst_map(p, fs->ieqs[i].rhs, amap, nv);
    }
    for (i = 0; i < nv; i++) {                    /* derivatives and variables, then states */
        const FlatVar *v = &fs->vars[i];
        unk[i] = -1;
        if ((v->kind == VK_ALG && v->alias_of < 0) || v->kind == VK_DER)
            var_of[unk[i] = nun++] = i;
    }
    for (i = 0; i < nv; i++)
        if (fs->vars[i].kind == VK_STATE)
            var_of[unk[i] = nun++] = i;
    for (i = 0; i < fs->neqs; i++)
        nmod += !fs->eqs[i].removed;
    ne = nmod + fs->nieqs;
    memset(&m, 0, sizeof m);
    m.adj = arena_alloc(a, sizeof(int *) * (size_t)(ne + 1));
    m.deg = arena_alloc(a, sizeof(int) * (size_t)(ne + 1));
    m.mun = arena_alloc(a, sizeof(int) * (size_t)(ne + 1));
    m.meq = arena_alloc(a, sizeof(int) * (size_t)(nun + 1));
    m.seen = arena_alloc(a, sizeof(int) * (size_t)(nun + ne + 1));
    m.tdeg = arena_alloc(a, sizeof(int) * (size_t)(nun + 1));
    m.tadj = arena_alloc(a, sizeof(int *) * (size_t)(nun + 1));
    want = arena_alloc(a, (size_t)nun + 1);
    fixable = arena_alloc(a, (size_t)nun + 1);
    m.want = want;
    m.fixable = fixable;
    m.nun = nun;
    for (i = 0, k = 0; i < fs->neqs + fs->nieqs; i++) {
        const FlatEq *q = i < fs->neqs ? &fs->eqs[i] : &fs->ieqs[i - fs->neqs];
        IncCtx c;
        if (i < fs->neqs && q->removed)
            continue;
        memset(&c, 0, sizeof c);
        c.fs = fs;
        c.unk = unk;
        c.a = a;
        expr_each_var(q->lhs, init_inc, &c);
        expr_each_var(q->rhs, init_inc, &c);
        m.adj[k] = c.row;
        m.deg[k] = c.n;
        m.mun[k++] = -1;
    }
    for (i = 0; i < nun; i++)
        m.meq[i] = -1;
    for (i = 0; i < ne; i++)                      /* transposed incidence */
        for (j = 0; j < m.deg[i]; j++)
            m.tdeg[m.adj[i][j]]++;
    for (i = 0; i < nun; i++) {
        m.tadj[i] = arena_alloc(a, sizeof(int) * (size_t)(m.tdeg[i] + 1));
        m.tdeg[i] = 0;
    }
    for (i = 0; i < ne; i++)
        for (j = 0; j < m.deg[i]; j++) {
            int u = m.adj[i][j];
            m.tadj[u][m.tdeg[u]++] = i;
        }
    for (i = 0; i < nun; i++) {
        const FlatVar *v = &fs->vars[var_of[i]];
        want[i] = v->kind != VK_STATE;
        fixable[i] = v->kind == VK_STATE && !v->no_start;
    }
    for (i = 0; i < nmod; i++) {                  /* the model's own matching (balanced: sched_build) */
        m.stamp++;
        if (!init_augment(&m, i))
            INTERNAL("the model's equations do not match at t0");
    }
    for (i = nmod; i < ne; i++) {
        int found;
        for (j = 0; j < nun; j++)                 /* states without a start value first */
            want[j] = fs->vars[var_of[j]].kind == VK_STATE && fs->vars[var_of[j]].no_start;
        m.stamp++;
        found = init_augment(&m, i);
        for (j = 0; j < nun; j++)
            want[j] = fs->vars[var_of[j]].kind == VK_STATE;
        if (!found) {
            m.stamp++;
            found = init_augment(&m, i);
        }
        if (!found) {
            const FlatEq *q = &fs->ieqs[i - nmod];
            int shown = 0, reached = 0;
            for (j = 0; j < nun; j++)
                reached += fs->vars[var_of[j]].kind == VK_STATE && m.seen[j] == m.stamp;
            if (!reached)                         /* inconsistent: it constrains no state at all */
                diag_error(q->span, "this initial equation determines no state: nothing it mentions depends on a state "
                                    "through the model's equations");
            else
                diag_error(q->span, "too many initial equations: no state is left for this one to determine");
            for (j = 0; j < nun && shown < 4; j++)   /* the states it reached, each taken */
                if (fs->vars[var_of[j]].kind == VK_STATE && m.seen[j] == m.stamp) {
                    diag_note(fs->vars[var_of[j]].span, "state '%s', which it could determine, is determined at t0 by another initial equation",
                              fs->vars[var_of[j]].name);
                    shown++;
                }
            bad = 1;
        }
    }
    for (i = 0; i < nun; i++) {                   /* states without a start value left over */
        const FlatVar *v = &fs->vars[var_of[i]];
        if (v->kind != VK_STATE || !v->no_start || m.meq[i] >= 0)
            continue;
        m.stamp++;
        if (!init_steal(&m, i)) {
            diag_error(v->span, "too few initial equations: state '%s' has no start value and no initial equation determines it",
                       v->name);
            bad = 1;
        }
    }
    if (bad)
        return 0;

    s->ninit = fs->nieqs;
    s->init_state = arena_alloc(a, sizeof(int) * (size_t)(s->ninit + 1));
    s->init_eq = arena_alloc(a, sizeof(int) * (size_t)(s->ninit + 1));
    s->init_resid = arena_alloc(a, sizeof(Expr *) * (size_t)(s->ninit + 1));
    for (i = 0, k = 0; i < nun; i++)              /* the released states, in declaration order */
        if (fs->vars[var_of[i]].kind == VK_STATE && m.meq[i] >= 0)
            s->init_state[k++] = var_of[i];
    if (k != s->ninit)
        INTERNAL("%d states released by %d initial equations", k, s->ninit);
    for (i = 0; i < s->ninit; i++) {
        Expr *r = residual(p, &fs->ieqs[i]);
        s->init_eq[i] = i;
        s->init_resid[i] = s->has_newton ? r : expr_subst_map(p, r, s->value_of, nv);
    }
    if (!s->has_newton) {
        s->init_jac = arena_alloc(a, sizeof(Expr *) * (size_t)(s->ninit * s->ninit + 1));
        for (i = 0; i < s->ninit; i++)
            for (j = 0; j < s->ninit; j++)
                s->init_jac[i * s->ninit + j] = expr_diff(p, s->init_resid[i], s->init_state[j]);
    }
    return 1;
}

Schedule *sched_build(FlatSystem *fs)
{
    Schedule *s = build(fs, expr_diff);
    return s && sched_init_system(s) ? s : NULL;
}

/* The real-time system: each reduced state becomes an algebraic unknown and
   its derivative is set to zero (singular perturbation, der(x) = 0), then the
   system is sorted again; an affine quasi-steady equation is solved
   symbolically by the same scalar-block rule as any other (eq. 2.23 comes out
   of eqs. 2.11-2.12 this way). The full system fs is left untouched. */
Schedule *sched_build_rt(FlatSystem *fs, const Schedule *full, const int *group)
{
    Arena *a = fs->arena;
    FlatSystem *rt = arena_alloc(a, sizeof *rt);
    Expr **map = arena_alloc(a, sizeof *map * (size_t)(fs->nvars + 1));
    int i, j, any = 0;
    *rt = *fs;
    rt->vars = arena_alloc(a, sizeof *rt->vars * (size_t)(fs->nvars + 1));
    mem_copy(rt->vars, fs->vars, sizeof *rt->vars * (size_t)fs->nvars);
    rt->capvars = fs->nvars;
    rt->eqs = arena_alloc(a, sizeof *rt->eqs * (size_t)(fs->neqs + 1));
    if (fs->neqs)
        mem_copy(rt->eqs, fs->eqs, sizeof *rt->eqs * (size_t)fs->neqs);
    rt->capeqs = fs->neqs;
    rt->whens = arena_alloc(a, sizeof *rt->whens * (size_t)(fs->nwhens + 1));
    for (i = 0; i < fs->nwhens; i++) {
        rt->whens[i] = fs->whens[i];
        rt->whens[i].acts = arena_alloc(a, sizeof(FlatAction) * (size_t)(fs->whens[i].nacts + 1));
        if (fs->whens[i].nacts)
            mem_copy(rt->whens[i].acts, fs->whens[i].acts, sizeof(FlatAction) * (size_t)fs->whens[i].nacts);
    }
    rt->capwhens = fs->nwhens;
    for (i = 0; i < full->nstates; i++) {
        int x = full->states[i], dx = fs->vars[x].partner;
        if (group[i] != GROUP_REDUCED)
            continue;
        rt->vars[x].kind = VK_ALG;                /* now an unknown of the quasi-steady equations */
        rt->vars[dx].kind = VK_PARAM;             /* substituted away below: never read */
        map[dx] = expr_num(fs->pool, 0);
        any = 1;
    }
    if (any)
        for (j = 0; j < rt->neqs; j++) {
            rt->eqs[j].lhs = expr_subst_map(fs->pool, rt->eqs[j].lhs, map, fs->nvars);
            rt->eqs[j].rhs = expr_subst_map(fs->pool, rt->eqs[j].rhs, map, fs->nvars);
        }
    /* The step's matrix need not be the exact Jacobian (ROS2 is a W-method):
       tanh enters it by its secant through 0, tanh(u)/u, not its tangent,
       which is ~0 outside a friction law's smoothing band and lets the step
       jump across stick/slip (docs/numerics.md §9). A reduced state may
       now equal another unknown: alias elimination again, on the copy. */
    alias_eliminate(rt);
    return build(rt, expr_diff_secant);
}

/* ------------------------------------------------ parameter-only subexpressions */

typedef struct Hoist {
    FlatSystem *fs;
    signed char *pure;                            /* per node id: 1 param-only, 0 not, -1 unknown */
    int cappure;
    Expr **key, **val;                            /* hoisted node -> its derived parameter */
    int n, cap;
    int *at, capat;                               /* per node id: its index in key + 1, or 0 */
    Expr **done;                                  /* per node id: hoist's result in this pass, or NULL */
    int capdone;
    int recip;                                    /* also x / param -> x * (1/param) (real-time code only) */
} Hoist;

static int param_only(Hoist *h, const Expr *e)
{
    int i, r;
    if (e->id >= h->cappure) {
        int old = h->cappure;
        h->pure = arena_grow(h->fs->arena, h->pure, &h->cappure, e->id + 1, sizeof *h->pure);
        memset(h->pure + old, -1, (size_t)(h->cappure - old));
    }
    if (h->pure[e->id] >= 0)
        return h->pure[e->id];
    switch (e->kind) {
    case EX_NUM: r = 1; break;
    case EX_VAR: r = h->fs->vars[e->var].kind == VK_PARAM || h->fs->vars[e->var].kind == VK_DPARAM; break;
    case EX_TIME: case EX_PRE: r = 0; break;
    default:
        r = 1;
        for (i = 0; i < e->nargs && r; i++)
            r = param_only(h, e->a[i]);
    }
    h->pure[e->id] = (signed char)r;
    return r;
}

/* e with every maximal parameter-only subexpression that costs an operation
   replaced by a derived parameter (computed once in NAME_params_derive). */
static Expr *hoist_node(Hoist *h, Expr *e);

/* hoist_node, once per node of the DAG (the Jacobian's entries share most
   of their subexpressions with the derivatives) */
static Expr *hoist(Hoist *h, Expr *e)
{
    if (e->id >= h->capdone) {
        int old = h->capdone;
        h->done = arena_grow(h->fs->arena, h->done, &h->capdone, e->id + 1, sizeof *h->done);
        memset(h->done + old, 0, sizeof *h->done * (size_t)(h->capdone - old));
    }
    if (!h->done[e->id]) {
        Expr *r = hoist_node(h, e);               /* which may grow h->done */
        h->done[e->id] = r;
    }
    return h->done[e->id];
}

static Expr *hoist_node(Hoist *h, Expr *e)
{
    Expr *a[3] = { NULL, NULL, NULL };
    int i;
    if (e->kind == EX_NUM || e->kind == EX_VAR || e->kind == EX_TIME || e->kind == EX_PRE)
        return e;
    if (param_only(h, e)) {
        char *name;
        size_t len;
        FILE *mem;
        int v;
        if (e->id < h->capat && h->at[e->id])
            return h->val[h->at[e->id] - 1];
        mem = open_memstream(&name, &len);
        if (!mem)
            return e;
        expr_print(mem, e, flat_name_var, h->fs);
        fclose(mem);
        v = flat_add_var(h->fs, arena_printf(h->fs->arena, "(%s)", name), VK_DPARAM, NO_SPAN);
        free(name);
        h->fs->vars[v].start = e;
        {
            int cap = h->cap;
            h->key = arena_grow(h->fs->arena, h->key, &h->cap, h->n + 1, sizeof *h->key);
            h->val = arena_grow(h->fs->arena, h->val, &cap, h->n + 1, sizeof *h->val);
        }
        if (e->id >= h->capat) {
            int old = h->capat;
            h->at = arena_grow(h->fs->arena, h->at, &h->capat, e->id + 1, sizeof *h->at);
            memset(h->at + old, 0, sizeof *h->at * (size_t)(h->capat - old));
        }
        h->at[e->id] = h->n + 1;
        h->key[h->n] = e;
        h->val[h->n] = expr_var(h->fs->pool, v);
        return h->val[h->n++];
    }
    if (h->recip && e->kind == EX_DIV && param_only(h, e->a[1]))
        /* a / c = a * (1/c): a multiplication costs a fraction of a division;
           the result may differ in the last bit, so CVODE's code keeps the division */
        return expr_mul(h->fs->pool, hoist(h, e->a[0]), hoist(h, expr_div(h->fs->pool, expr_num(h->fs->pool, 1), e->a[1])));
    for (i = 0; i < e->nargs; i++)
        a[i] = hoist(h, e->a[i]);
    return expr_rebuild(h->fs->pool, e, a);
}

static void hoist_schedule(Hoist *h, Schedule *s)
{
    int i, j;
    size_t k;
    for (i = 0; s && i < s->nsteps; i++) {
        SchedStep *st = &s->steps[i];
        for (j = 0; j < st->n; j++) {
            if (st->kind == SK_ASSIGN)
                st->value[j] = hoist(h, st->value[j]);
            else
                st->resid[j] = hoist(h, st->resid[j]);
        }
        for (j = 0; st->kind == SK_NEWTON && j < st->n * st->n; j++)
            st->jac[j] = hoist(h, st->jac[j]);
    }
    for (i = 0; s && i < s->nroots; i++) {       /* a relation of parameters alone stays whole: its g is a - b */
        Expr *r = hoist(h, s->roots[i]);
        if (r->kind >= EX_LT && r->kind <= EX_NE)
            s->roots[i] = r;
    }
    for (i = 0; s && s->jac && i < s->nstates * s->nstates; i++)
        s->jac[i] = hoist(h, s->jac[i]);
    for (k = 0; s && s->jac_val && k < s->jac_nnz; k++)
        s->jac_val[k] = hoist(h, s->jac_val[k]);
    for (i = 0; s && s->der && i < s->nstates; i++)
        s->der[i] = hoist(h, s->der[i]);
}

/* fs->recip[c] for every parameter or derived value c that e divides by
   (below e, each node once: seen by node id): the derived value 1/c, made
   by hoist as any parameter-only expression is. */
static void recip_walk(Hoist *h, const Expr *e, char **seen, int *capseen)
{
    FlatSystem *fs = h->fs;
    int i;
    if (e->id >= *capseen) {
        int old = *capseen;
        *seen = arena_grow(fs->arena, *seen, capseen, e->id + 1, 1);
        memset(*seen + old, 0, (size_t)(*capseen - old));
    }
    if ((*seen)[e->id])
        return;
    (*seen)[e->id] = 1;
    if (e->kind == EX_DIV && e->a[1]->kind == EX_VAR &&
        (fs->vars[e->a[1]->var].kind == VK_PARAM || fs->vars[e->a[1]->var].kind == VK_DPARAM)) {
        const int c = e->a[1]->var;
        if (c >= fs->nrecip || fs->recip[c] < 0) {
            Expr *r = hoist(h, expr_div(fs->pool, expr_num(fs->pool, 1), e->a[1]));
            if (r->kind == EX_VAR) {
                if (fs->nvars > fs->nrecip) {
                    int old = fs->nrecip, cap = fs->nrecip, k;
                    fs->recip = arena_grow(fs->arena, fs->recip, &cap, fs->nvars, sizeof *fs->recip);
                    fs->nrecip = fs->nvars;
                    for (k = old; k < fs->nrecip; k++)
                        fs->recip[k] = -1;
                }
                fs->recip[c] = r->var;
            }
        }
    }
    for (i = 0; i < e->nargs; i++)
        recip_walk(h, e->a[i], seen, capseen);
}

/* The reciprocals the event code multiplies by (emit.c: the event's solves,
   its conditions and bodies, NAME_roots; numerics.md §10): of every
   parameter a step, a zero-crossing function or a when statement divides by. */
static void recip_schedule(Hoist *h, const Schedule *s)
{
    FlatSystem *fs = h->fs;
    char *seen = NULL;
    int capseen = 0, i, j;
    for (i = 0; i < s->nsteps; i++) {
        const SchedStep *st = &s->steps[i];
        for (j = 0; j < st->n; j++)
            recip_walk(h, st->kind == SK_ASSIGN ? st->value[j] : st->resid[j], &seen, &capseen);
        for (j = 0; st->kind == SK_NEWTON && j < st->n * st->n; j++)
            recip_walk(h, st->jac[j], &seen, &capseen);
    }
    for (i = 0; i < s->nroots; i++)
        recip_walk(h, s->roots[i], &seen, &capseen);
    for (i = 0; i < fs->nwhens; i++) {
        if (fs->whens[i].cond)
            recip_walk(h, fs->whens[i].cond, &seen, &capseen);
        for (j = 0; j < fs->whens[i].nacts; j++)
            recip_walk(h, fs->whens[i].acts[j].value, &seen, &capseen);
    }
}

/* Move the work that depends on parameters only out of every call: sin of a
   spool angle, sqrt(2/rho) of an orifice, K/M of a spring become derived
   parameters. The emitted code reads them from the parameter struct. */
void sched_hoist_params(Schedule *full, Schedule *rt)
{
    Hoist h;
    memset(&h, 0, sizeof h);
    h.fs = full->fs;
    hoist_schedule(&h, full);
    if (rt) {
        h.recip = 1;                              /* other results: forget the full system's */
        if (h.capdone)
            memset(h.done, 0, sizeof *h.done * (size_t)h.capdone);
        hoist_schedule(&h, rt);
    }
    /* last: the derived values of both schedules keep the indices (and the
       step its code) they have without the event code's reciprocals */
    recip_schedule(&h, full);
    if (rt) {
        FlatSystem *rfs = rt->fs;
        /* the new parameters live in full->fs; rt's copy of the variable
           table gets them too, at the same indices */
        rfs->vars = arena_grow(rfs->arena, rfs->vars, &rfs->capvars, full->fs->nvars, sizeof *rfs->vars);
        if (full->fs->nvars > rfs->nvars)        /* both tables may be NULL in a model with no variables */
            mem_copy(rfs->vars + rfs->nvars, full->fs->vars + rfs->nvars,
                     sizeof *rfs->vars * (size_t)(full->fs->nvars - rfs->nvars));
        rfs->nvars = full->fs->nvars;
    }
}
