/*
** schedule.c: from the flat system to ordered computations: alias removal,
** balance check, BLT sort, symbolic solve of scalar blocks, Newton blocks.
*/
#include "spoolc.h"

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

/* A scalar block: var = value when the equation is explicit or affine in var. */
static Expr *solve_scalar(ExprPool *p, const FlatEq *q, int var)
{
    Expr *coef, *rest;
    double c;
    if (q->lhs->kind == EX_VAR && q->lhs->var == var && !expr_depends(q->rhs, var))
        return q->rhs;
    if (q->rhs->kind == EX_VAR && q->rhs->var == var && !expr_depends(q->lhs, var))
        return q->lhs;
    if (!expr_linear(p, residual(p, q), var, &coef, &rest))
        return NULL;
    if (expr_const_value(coef, &c) && c == 0)
        return NULL;
    /* coef*var + rest = 0  ->  var = -rest / coef */
    return expr_div(p, expr_neg(p, rest), coef);
}

typedef struct RootCtx {
    Schedule *s;
    Arena *a;
    int cap;
    Expr **seen;
    int nseen, capseen;
} RootCtx;

/* Collect relations (zero-crossing candidates) below e; DAG-aware. */
static void collect_roots(RootCtx *rc, Expr *e)
{
    int i;
    if (!e || e->kind == EX_NUM || e->kind == EX_VAR || e->kind == EX_TIME || e->kind == EX_PRE)
        return;
    for (i = 0; i < rc->nseen; i++)
        if (rc->seen[i] == e)
            return;
    rc->seen = arena_grow(rc->a, rc->seen, &rc->capseen, rc->nseen + 1, sizeof *rc->seen);
    rc->seen[rc->nseen++] = e;
    if (e->kind >= EX_LT && e->kind <= EX_NE) {
        Schedule *s = rc->s;
        s->roots = arena_grow(rc->a, s->roots, &rc->cap, s->nroots + 1, sizeof *s->roots);
        s->roots[s->nroots++] = e;
        return;                                   /* the operands' own relations don't switch alone */
    }
    for (i = 0; i < e->nargs; i++)
        collect_roots(rc, e->a[i]);
}

Schedule *sched_build(FlatSystem *fs)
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
    Expr **map;
    RootCtx rc;

    s->fs = fs;
    alias_eliminate(fs);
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
    s->steps = arena_alloc(a, sizeof *s->steps * (size_t)(r.nblocks + 1));
    for (i = 0; i < r.nblocks; i++) {
        BltBlock *b = &r.blocks[i];
        SchedStep *st = &s->steps[s->nsteps++];
        st->n = b->n;
        st->vars = arena_alloc(a, sizeof(int) * (size_t)b->n);
        st->eqs = arena_alloc(a, sizeof(int) * (size_t)b->n);
        for (j = 0; j < b->n; j++) {
            st->vars[j] = unk_var[b->vars[j]];
            st->eqs[j] = eq_of[b->eqs[j]];
        }
        if (b->n == 1) {
            Expr *v = solve_scalar(p, &fs->eqs[st->eqs[0]], st->vars[0]);
            if (v) {
                st->kind = SK_ASSIGN;
                st->value = arena_alloc(a, sizeof(Expr *));
                st->value[0] = v;
                map[st->vars[0]] = expr_subst_map(p, v, map, fs->nvars);
                continue;
            }
        }
        st->kind = SK_NEWTON;
        st->resid = arena_alloc(a, sizeof(Expr *) * (size_t)b->n);
        st->jac = arena_alloc(a, sizeof(Expr *) * (size_t)(b->n * b->n));
        for (j = 0; j < b->n; j++) {
            int k;
            st->resid[j] = residual(p, &fs->eqs[st->eqs[j]]);
            for (k = 0; k < b->n; k++)
                st->jac[j * b->n + k] = expr_diff(p, st->resid[j], st->vars[k]);
        }
        s->has_newton = 1;
    }

    /* derivatives and their Jacobian, when every block was solved explicitly */
    s->der = arena_alloc(a, sizeof(Expr *) * (size_t)(s->nstates + 1));
    for (i = 0; i < s->nstates; i++) {
        int dv = fs->vars[s->states[i]].partner;
        s->der[i] = map[dv] ? map[dv] : expr_var(p, dv);
    }
    if (!s->has_newton) {
        s->jac = arena_alloc(a, sizeof(Expr *) * (size_t)(s->nstates * s->nstates + 1));
        for (i = 0; i < s->nstates; i++)
            for (j = 0; j < s->nstates; j++)
                s->jac[i * s->nstates + j] = expr_diff(p, s->der[i], s->states[j]);
    }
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

void sched_dump_blt(FILE *f, const Schedule *s)
{
    const FlatSystem *fs = s->fs;
    int i, j, k;
    fprintf(f, "model %s: %d states, %d blocks, %d zero crossings\n", fs->model, s->nstates, s->nsteps, s->nroots);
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
    memcpy(rt->vars, fs->vars, sizeof *rt->vars * (size_t)fs->nvars);
    rt->capvars = fs->nvars;
    rt->eqs = arena_alloc(a, sizeof *rt->eqs * (size_t)(fs->neqs + 1));
    memcpy(rt->eqs, fs->eqs, sizeof *rt->eqs * (size_t)fs->neqs);
    rt->capeqs = fs->neqs;
    rt->whens = arena_alloc(a, sizeof *rt->whens * (size_t)(fs->nwhens + 1));
    for (i = 0; i < fs->nwhens; i++) {
        rt->whens[i] = fs->whens[i];
        rt->whens[i].acts = arena_alloc(a, sizeof(FlatAction) * (size_t)(fs->whens[i].nacts + 1));
        memcpy(rt->whens[i].acts, fs->whens[i].acts, sizeof(FlatAction) * (size_t)fs->whens[i].nacts);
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
    return sched_build(rt);
}
