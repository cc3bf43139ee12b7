/*
** index.c: index reduction. Ideal gears, planetary sets and locked clutches tie
** states together, so equations and unknowns no longer pair up; Pantelides's
** algorithm finds the equations to differentiate, dummy derivatives
** (Mattsson and Soderlind 1993) choose the states that become algebraic.
*/
#include "spoolc.h"

#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

enum { MAX_LEVEL = 4 };                           /* differentiations of one equation, at most */
enum { TIME_VAR = INT_MAX - 1 };                  /* stands for time while differentiating: no real var */

/* The working state of Pantelides's algorithm. Variables are the flat
   system's (new derivatives are added to it as VK_ALG); equations are the
   flat system's, then the differentiated ones, kept here until committed. */
typedef struct Pan {
    FlatSystem *fs;
    ExprPool *p;
    int nvar0, neq0;                              /* sizes before: a failure drops what was added */
    int capv, cape;
    int *elig;                                    /* per var: an unknown of the DAE (alg, state, der) */
    int *dvar;                                    /* per var: its time derivative, -1: none yet */
    int *lower;                                   /* per var: the var it is the derivative of, -1 */
    int *order;                                   /* per var: derivative order over its base */
    int *base;                                    /* per var: the undifferentiated var of its chain */
    int *assign;                                  /* per var: matched equation, -1 */
    int *cvar;                                    /* per var: colour stamp */
    int *dummy;                                   /* per var: chosen as a dummy derivative */
    FlatEq *eqs;                                  /* all equations, flat ones first */
    int neq;
    int *deq, *src, *level, **inc, *ninc;
    int stamp;
    int *lv, nlv, *le, nle;                       /* the coloured vars and equations */
    int err;
} Pan;

static int highest(const Pan *P, int v)
{
    return P->elig[v] && P->dvar[v] < 0;
}

typedef struct IncBuild {
    Pan *P;
    int *row, n, cap;
} IncBuild;

static void inc_var(void *ctx, int v)
{
    IncBuild *b = ctx;
    if (v >= b->P->capv || !b->P->elig[v])
        return;
    b->row = arena_grow(b->P->fs->arena, b->row, &b->cap, b->n + 1, sizeof *b->row);
    b->row[b->n++] = v;
}

static void set_incidence(Pan *P, int e)
{
    IncBuild b;
    memset(&b, 0, sizeof b);
    b.P = P;
    expr_each_var(P->eqs[e].lhs, inc_var, &b);
    expr_each_var(P->eqs[e].rhs, inc_var, &b);
    P->inc[e] = b.row;
    P->ninc[e] = b.n;
}

/* The derivative variable of v, created on first use: der(x) of a state is
   its partner; d/dt of an algebraic y or of der(x) is a new unknown der(y). */
static int dt_var(Pan *P, int v)
{
    FlatSystem *fs = P->fs;
    int d;
    if (P->dvar[v] >= 0)
        return P->dvar[v];
    if (fs->nvars + 1 >= P->capv)
        INTERNAL("index reduction: variable table full");
    d = flat_add_var(fs, arena_printf(fs->arena, "der(%s)", fs->vars[v].name), VK_ALG, fs->vars[v].span);
    if (fs->vars[v].has_unit) {
        Unit per_s = unit_one();
        per_s.dim.e[DIM_S] = -1;
        fs->vars[d].unit = unit_mul(fs->vars[v].unit, per_s);
        fs->vars[d].has_unit = 1;
    }
    P->elig[d] = 1;
    P->dvar[d] = P->assign[d] = -1;
    P->cvar[d] = 0;
    P->lower[d] = v;
    P->order[d] = P->order[v] + 1;
    P->base[d] = P->base[v];
    P->dvar[v] = d;
    return d;
}

typedef struct VarList {
    int *v, n, cap;
    Arena *a;
} VarList;

static void list_var(void *ctx, int v)
{
    VarList *l = ctx;
    l->v = arena_grow(l->a, l->v, &l->cap, l->n + 1, sizeof *l->v);
    l->v[l->n++] = v;
}

/* d/dt e = sum over the unknowns v of e of (de/dv)*der(v) + de/dtime;
   parameters and discrete variables are constant between events, an input
   has no derivative (an error). */
static Expr *dt_expr(Pan *P, Expr *e, Span where)
{
    FlatSystem *fs = P->fs;
    ExprPool *p = P->p;
    VarList l;
    Expr *r = expr_num(p, 0), *tv = expr_var(p, TIME_VAR), *et;
    int i;
    memset(&l, 0, sizeof l);
    l.a = fs->arena;
    expr_each_var(e, list_var, &l);
    for (i = 0; i < l.n; i++) {
        int v = l.v[i];
        if (v < P->capv && P->elig[v])
            r = expr_add(p, r, expr_mul(p, expr_diff(p, e, v), expr_var(p, dt_var(P, v))));
        else if (fs->vars[v].kind == VK_INPUT) {
            diag_error(where, "index reduction must differentiate this equation, but it reads the input '%s', "
                              "which has no derivative", fs->vars[v].name);
            P->err = 1;
        }
    }
    et = expr_replace(p, e, expr_time(p), tv);
    if (et != e)                                  /* d/dtime, time held as a variable */
        r = expr_add(p, r, expr_subst(p, expr_diff(p, et, TIME_VAR), TIME_VAR, expr_time(p)));
    return r;
}

/* Equation e differentiated once: a new equation. */
static int dt_equation(Pan *P, int e)
{
    int d;
    if (P->deq[e] >= 0)
        return P->deq[e];
    if (P->neq + 1 >= P->cape)
        INTERNAL("index reduction: equation table full");
    d = P->neq++;
    P->eqs[d] = P->eqs[e];
    P->eqs[d].lhs = dt_expr(P, P->eqs[e].lhs, P->eqs[e].span);
    P->eqs[d].rhs = dt_expr(P, P->eqs[e].rhs, P->eqs[e].span);
    P->deq[d] = -1;
    P->src[d] = e;
    P->level[d] = P->level[e] + 1;
    P->deq[e] = d;
    set_incidence(P, d);
    return d;
}

/* augmentpath(i): an unmatched highest-derivative unknown of equation i, or
   one whose equation can take another. Colours what it visits. Recursive:
   the depth is the length of one alternating path. */
static int augment(Pan *P, int e)
{
    int k;
    P->le[P->nle++] = e;                        /* each equation once: only its var leads here */
    for (k = 0; k < P->ninc[e]; k++) {
        int v = P->inc[e][k];
        if (highest(P, v) && P->assign[v] < 0) {
            P->assign[v] = e;
            return 1;
        }
    }
    for (k = 0; k < P->ninc[e]; k++) {
        int v = P->inc[e][k];
        if (!highest(P, v) || P->cvar[v] == P->stamp)
            continue;
        P->cvar[v] = P->stamp;
        P->lv[P->nlv++] = v;
        if (augment(P, P->assign[v])) {
            P->assign[v] = e;
            return 1;
        }
    }
    return 0;
}

/* Pantelides (1988): for each equation, while no augmenting path reaches
   an unmatched highest derivative, differentiate every equation the search
   coloured, give every coloured unknown its derivative, move the matching up
   one derivative and search again from the differentiated equation.
   0 after too many differentiations (singular for another reason). */
static int pantelides(Pan *P)
{
    int k;
    for (k = 0; k < P->neq0; k++) {
        int i = k;
        if (P->eqs[k].removed)
            continue;
        for (;;) {
            int j;
            P->stamp++;
            P->nlv = P->nle = 0;
            if (augment(P, i))
                break;
            for (j = 0; j < P->nle; j++)
                if (P->level[P->le[j]] >= MAX_LEVEL)
                    return 0;
            for (j = 0; j < P->nlv; j++)
                dt_var(P, P->lv[j]);
            for (j = 0; j < P->nle; j++)
                dt_equation(P, P->le[j]);
            if (P->err)
                return 0;
            for (j = 0; j < P->nlv; j++)
                P->assign[P->dvar[P->lv[j]]] = P->deq[P->assign[P->lv[j]]];
            i = P->deq[i];
        }
    }
    return 1;
}

/* A point to evaluate the Jacobians at: parameters at their values, states
   at their start values, inputs at their defaults at t = 0, the rest 0. */
static double *eval_point(const FlatSystem *fs, int n)
{
    double *x = xmalloc(sizeof *x * (size_t)(n + 1));
    int pass, i;
    memset(x, 0, sizeof *x * (size_t)(n + 1));
    for (pass = 0; pass < 64; pass++) {           /* parameters computed from parameters: in any order */
        int changed = 0;
        for (i = 0; i < fs->nvars; i++) {
            const FlatVar *v = &fs->vars[i];
            double y;
            if (!v->start || v->kind == VK_ALG || v->kind == VK_DER)
                continue;
            y = expr_eval(v->start, x, 0);
            if (y != x[i] && !(isnan(y) && isnan(x[i]))) {
                x[i] = y;
                changed = 1;
            }
        }
        if (!changed)
            break;
    }
    return x;
}

/* Dummy-derivative preference, smallest first: derivatives of order two and
   more (Spool integrates first-order states only), derivatives of
   algebraic unknowns, of states whose start value is a component's
   default, of states whose start value the user gave; among equals the one
   declared last. The states left are those declared first. */
static int pref_cmp(const Pan *P, int a, int b)
{
    const FlatSystem *fs = P->fs;
    int ka, kb, ba = P->base[a], bb = P->base[b];
    ka = P->order[a] >= 2 ? 0 : fs->vars[ba].kind != VK_STATE ? 1 : !fs->vars[ba].start_given ? 2 : 3;
    kb = P->order[b] >= 2 ? 0 : fs->vars[bb].kind != VK_STATE ? 1 : !fs->vars[bb].start_given ? 2 : 3;
    if (ka != kb)
        return ka - kb;
    if (ba != bb)
        return bb - ba;
    return P->order[b] - P->order[a];
}

/* Insertion sort: the lists are a few columns long. */
static void sort_pref(const Pan *P, int *v, int n)
{
    int i, j;
    for (i = 1; i < n; i++) {
        int x = v[i];
        for (j = i; j > 0 && pref_cmp(P, v[j - 1], x) > 0; j--)
            v[j] = v[j - 1];
        v[j] = x;
    }
}

/* Of the columns cols (in preference order), the first set that makes the
   m x ncol Jacobian J (row-major, m rows) square and non-singular: greedy
   over a basis kept in echelon form, each column reduced by the pivots
   before it. Marks them in P->dummy. 0 if the rank stays below m. */
static int select_columns(Pan *P, const double *J, int m, const int *cols, int ncol)
{
    double *basis = xmalloc(sizeof *basis * (size_t)(m * m + 1)), *w = xmalloc(sizeof *w * (size_t)(m + 1));
    int *piv = xmalloc(sizeof *piv * (size_t)(m + 1)), nb = 0, c, i, k;
    double scale = 0;
    for (i = 0; i < m * ncol; i++)
        if (fabs(J[i]) > scale)
            scale = fabs(J[i]);
    for (c = 0; c < ncol && nb < m; c++) {
        int best = -1;
        for (i = 0; i < m; i++)
            w[i] = J[i * ncol + c];
        for (k = 0; k < nb; k++) {
            double f = w[piv[k]] / basis[k * m + piv[k]];
            for (i = 0; i < m; i++)
                w[i] -= f * basis[k * m + i];
        }
        for (i = 0; i < m; i++)
            if (best < 0 || fabs(w[i]) > fabs(w[best]))
                best = i;
        if (best < 0 || !(fabs(w[best]) > 1e-10 * scale))
            continue;                             /* dependent on the columns chosen */
        mem_copy(basis + nb * m, w, sizeof *w * (size_t)m);
        piv[nb++] = best;
        P->dummy[cols[c]] = 1;
    }
    free(basis);
    free(w);
    free(piv);
    return nb == m;
}

/* Mattsson-Soderlind: g = the differentiated equations at the top of their
   chains, h = the highest derivatives; choose |g| columns of dg/dh that are
   non-singular as dummy derivatives; then go one differentiation down, to
   the equations below g that are themselves differentiated and the
   derivatives one order below those chosen, until no equation is left. The
   selection is static: the Jacobian is evaluated once, at eval_point. */
static int dummy_derivatives(Pan *P)
{
    FlatSystem *fs = P->fs;
    int *g = xmalloc(sizeof *g * (size_t)(P->neq + 1)), *h = xmalloc(sizeof *h * (size_t)(P->capv + 1));
    int ng = 0, nh = 0, i, j, ok = 1;
    double *x = eval_point(fs, P->capv);
    for (i = 0; i < P->neq; i++)
        if (P->level[i] >= 1 && P->deq[i] < 0)
            g[ng++] = i;
    for (i = 0; i < fs->nvars; i++)
        if (highest(P, i) && P->order[i] >= 1)
            h[nh++] = i;
    while (ng > 0 && ok) {
        double *J = xmalloc(sizeof *J * (size_t)(ng * nh + 1));
        int ng2 = 0, nh2 = 0;
        sort_pref(P, h, nh);
        for (i = 0; i < ng; i++) {
            Expr *r = expr_sub(P->p, P->eqs[g[i]].lhs, P->eqs[g[i]].rhs);
            for (j = 0; j < nh; j++)
                J[i * nh + j] = expr_depends(r, h[j]) ? expr_eval(expr_diff(P->p, r, h[j]), x, 0) : 0;
        }
        ok = select_columns(P, J, ng, h, nh);
        free(J);
        for (i = 0; i < ng; i++)               /* one level down */
            if (P->level[P->src[g[i]]] >= 1)
                g[ng2++] = P->src[g[i]];
        for (j = 0; j < nh; j++)
            if (P->dummy[h[j]] && P->order[h[j]] >= 2)
                h[nh2++] = P->lower[h[j]];
        ng = ng2;
        nh = nh2;
    }
    free(g);
    free(h);
    free(x);
    return ok;
}

/* Union-find over chain bases: which states one group of constraints ties. */
static int uf_find(int *up, int v)
{
    while (up[v] != v)
        v = up[v] = up[up[v]];
    return v;
}

/* Every group of tied states keeps one: where the constraints fix all the
   states they mention (a = 2*x, a + x = 3), the model is far more often
   wrong than meant, and it is reported as singular, as without index
   reduction. */
static int groups_keep_a_state(Pan *P)
{
    FlatSystem *fs = P->fs;
    int *up = xmalloc(sizeof *up * (size_t)(P->capv + 1)), *has = xmalloc(sizeof *has * (size_t)(P->capv + 1));
    int i, k, ok = 1;
    for (i = 0; i < P->capv; i++) {
        up[i] = i;
        has[i] = 0;
    }
    for (i = 0; i < P->neq; i++) {
        int first = -1;
        if (P->level[i] != 1)
            continue;
        for (k = 0; k < P->ninc[i]; k++) {
            int b = uf_find(up, P->base[P->inc[i][k]]);
            if (first < 0)
                first = b;
            else
                up[b] = first;
        }
    }
    /* has: 1 a state of the group is tied, 2 one of them stays a state */
    for (i = 0; i < P->neq; i++)
        for (k = 0; P->level[i] == 1 && k < P->ninc[i]; k++) {
            int v = P->inc[i][k], b = P->base[v];
            if (fs->vars[b].kind == VK_STATE && P->order[v] >= 1)
                has[uf_find(up, b)] |= P->dummy[P->dvar[b]] ? 1 : 3;
        }
    for (i = 0; i < P->capv; i++)
        if (has[i] == 1)
            ok = 0;
    free(up);
    free(has);
    return ok;
}

/* The chains as Spool states: x^(k) is a state with derivative x^(k+1)
   where x^(k+1) is no dummy; a dummy derivative and what lies below it is
   algebraic. 0 after an error (a chain Spool cannot integrate). */
static int assign_kinds(Pan *P)
{
    FlatSystem *fs = P->fs;
    int b, ok = 1;
    for (b = 0; b < P->nvar0; b++) {
        int c = b, tied = 0;
        if (!P->elig[b] || P->order[b] != 0 || P->dvar[b] < 0)
            continue;
        if (fs->vars[b].kind == VK_STATE && P->dvar[P->dvar[b]] < 0 && !P->dummy[P->dvar[b]]) {
            /* untouched unless a differentiated equation mentions it */
            int e, k;
            for (e = P->neq0; e < P->neq && !tied; e++)
                for (k = 0; k < P->ninc[e]; k++)
                    tied |= P->base[P->inc[e][k]] == b;
            if (tied)
                fs->vars[b].index_role = IX_KEPT;
            continue;
        }
        for (; P->dvar[c] >= 0; c = P->dvar[c]) {
            int d = P->dvar[c];
            FlatVar *vc = &fs->vars[c], *vd = &fs->vars[d];
            if (P->dummy[d]) {
                if (vc->kind == VK_STATE) {
                    vc->index_role = IX_DROPPED;
                    vc->kind = VK_ALG;
                    vc->partner = -1;
                }
                vd->kind = VK_ALG;
                vd->partner = -1;
                vd->index_role = IX_DUMMY;
                continue;
            }
            if (P->order[c] >= 1 && !P->dummy[c]) {
                diag_error(vc->span, "index reduction would make '%s' a state of its own: "
                                     "Spool integrates first derivatives only", vc->name);
                ok = 0;
            } else if (vc->kind != VK_STATE) {
                diag_error(vc->span, "index reduction would make the algebraic unknown '%s' a state, "
                                     "which has no start value", vc->name);
                ok = 0;
            } else
                vc->index_role = IX_KEPT;
            vd->kind = VK_DER;
            vd->partner = c;
            vc->partner = d;
        }
    }
    return ok;
}

/* Does the system pair up with states as knowns, and with each state and
   its derivative as one unknown? Sets *plain, and *family when *plain is 0. */
static void pairing(FlatSystem *fs, int *plain, int *family)
{
    Arena *a = fs->arena;
    int pass;
    for (pass = 0; pass < 2; pass++) {
        int *unk = arena_alloc(a, sizeof(int) * (size_t)(fs->nvars + 1)), nunk = 0, neq = 0, i;
        BltGraph g;
        BltResult r;
        for (i = 0; i < fs->nvars; i++) {
            const FlatVar *v = &fs->vars[i];
            unk[i] = -1;
            if ((v->kind == VK_ALG && v->alias_of < 0) || (v->kind == VK_DER && pass == 0) ||
                (v->kind == VK_STATE && pass == 1))
                unk[i] = nunk++;
        }
        for (i = 0; i < fs->nvars; i++)           /* der(x) is x's unknown in the second pass */
            if (pass == 1 && fs->vars[i].kind == VK_DER && fs->vars[i].partner >= 0)
                unk[i] = unk[fs->vars[i].partner];
        g.nvar = nunk;
        g.adj = arena_alloc(a, sizeof(int *) * (size_t)(fs->neqs + 1));
        g.deg = arena_alloc(a, sizeof(int) * (size_t)(fs->neqs + 1));
        for (i = 0; i < fs->neqs; i++) {
            VarList l;
            int k, n = 0;
            if (fs->eqs[i].removed)
                continue;
            memset(&l, 0, sizeof l);
            l.a = a;
            expr_each_var(fs->eqs[i].lhs, list_var, &l);
            expr_each_var(fs->eqs[i].rhs, list_var, &l);
            g.adj[neq] = arena_alloc(a, sizeof(int) * (size_t)(l.n + 1));
            for (k = 0; k < l.n; k++)
                if (unk[l.v[k]] >= 0)
                    g.adj[neq][n++] = unk[l.v[k]];
            g.deg[neq++] = n;
        }
        g.neq = neq;
        i = blt_sort(a, &g, &r) == 0 && neq == nunk;
        if (pass == 1)
            *family = i;
        else if ((*plain = i) != 0)
            break;                                /* pairs up: the second test is not needed */
    }
}

static void pan_init(Pan *P, FlatSystem *fs)
{
    Arena *a = fs->arena;
    int i;
    memset(P, 0, sizeof *P);
    P->fs = fs;
    P->p = fs->pool;
    P->nvar0 = fs->nvars;
    P->neq0 = fs->neqs;
    P->capv = fs->nvars * (MAX_LEVEL + 1) + 8;
    P->cape = fs->neqs * (MAX_LEVEL + 1) + 8;
#define IARR(n) arena_alloc(a, sizeof(int) * (size_t)(n))
    P->elig = IARR(P->capv); P->dvar = IARR(P->capv); P->lower = IARR(P->capv); P->order = IARR(P->capv);
    P->base = IARR(P->capv); P->assign = IARR(P->capv); P->cvar = IARR(P->capv); P->dummy = IARR(P->capv);
    P->lv = IARR(P->capv);
    P->deq = IARR(P->cape); P->src = IARR(P->cape); P->level = IARR(P->cape);
    P->ninc = IARR(P->cape); P->le = IARR(P->cape);
#undef IARR
    P->inc = arena_alloc(a, sizeof(int *) * (size_t)P->cape);
    P->eqs = arena_alloc(a, sizeof(FlatEq) * (size_t)P->cape);
    for (i = 0; i < P->capv; i++) {
        P->dvar[i] = P->lower[i] = P->assign[i] = -1;
        P->base[i] = i;
    }
    for (i = 0; i < fs->nvars; i++) {
        const FlatVar *v = &fs->vars[i];
        P->elig[i] = (v->kind == VK_ALG && v->alias_of < 0) || v->kind == VK_DER || v->kind == VK_STATE;
        if (v->kind == VK_STATE && v->partner >= 0) {
            P->dvar[i] = v->partner;
            P->lower[v->partner] = i;
            P->order[v->partner] = 1;
            P->base[v->partner] = i;
        }
    }
    mem_copy(P->eqs, fs->eqs, sizeof(FlatEq) * (size_t)fs->neqs);
    P->neq = fs->neqs;
    for (i = 0; i < fs->neqs; i++) {
        P->deq[i] = P->src[i] = -1;
        set_incidence(P, i);
    }
}

IndexResult *index_reduce(FlatSystem *fs)
{
    IndexResult *r = arena_alloc(fs->arena, sizeof *r);
    Pan P;
    int plain, family = 0, i, w;
    pairing(fs, &plain, &family);
    if (plain || !family)
        return r;                                 /* nothing to do, or sched_build explains it */
    pan_init(&P, fs);
    if (!pantelides(&P) || P.err || !dummy_derivatives(&P) || !groups_keep_a_state(&P)) {
        fs->nvars = P.nvar0;                      /* as it was: sched_build reports it singular */
        return r;
    }
    if (!assign_kinds(&P))
        return r;
    /* commit the differentiated equations */
    r->reduced = 1;
    r->neqs = P.neq - P.neq0;
    r->eqs = arena_alloc(fs->arena, sizeof(int) * (size_t)(r->neqs + 1));
    r->src = arena_alloc(fs->arena, sizeof(int) * (size_t)(r->neqs + 1));
    r->level = arena_alloc(fs->arena, sizeof(int) * (size_t)(r->neqs + 1));
    for (i = P.neq0; i < P.neq; i++) {
        int k = i - P.neq0;
        fs->eqs = arena_grow(fs->arena, fs->eqs, &fs->capeqs, fs->neqs + 1, sizeof *fs->eqs);
        fs->eqs[fs->neqs] = P.eqs[i];
        r->eqs[k] = fs->neqs++;
        r->src[k] = P.src[i];
        r->level[k] = P.level[i];
    }
    r->nvars = fs->nvars - P.nvar0;
    r->vars = arena_alloc(fs->arena, sizeof(int) * (size_t)(r->nvars + 1));
    for (i = 0; i < r->nvars; i++)
        r->vars[i] = P.nvar0 + i;
    /* a state made algebraic cannot be reinitialised */
    for (w = 0; w < fs->nwhens; w++)
        for (i = 0; i < fs->whens[w].nacts; i++) {
            const FlatAction *act = &fs->whens[w].acts[i];
            if (act->is_reinit && fs->vars[act->var].index_role == IX_DROPPED)
                diag_error(act->span, "cannot reinit '%s': index reduction made it algebraic "
                                      "(a constraint ties it to other states)", fs->vars[act->var].name);
        }
    return r;
}

static void print_roles(FILE *f, const FlatSystem *fs, int role, const char *what)
{
    int i, n = 0;
    for (i = 0; i < fs->nvars; i++)
        n += fs->vars[i].index_role == role;
    fprintf(f, "%s %d:", what, n);
    for (i = 0; i < fs->nvars; i++)
        if (fs->vars[i].index_role == role)
            fprintf(f, " %s", fs->vars[i].name);
    fputc('\n', f);
}

void index_dump(FILE *f, const FlatSystem *fs, const IndexResult *r)
{
    int i;
    if (!r->reduced) {
        fprintf(f, "model %s: no index reduction\n", fs->model);
        return;
    }
    fprintf(f, "model %s: index reduction, %d equation%s differentiated\n", fs->model, r->neqs, r->neqs == 1 ? "" : "s");
    for (i = 0; i < r->neqs; i++) {
        const FlatEq *q = &fs->eqs[r->eqs[i]];
        int line, col;
        diag_line_col(q->span, &line, &col);
        fputs("  ", f);
        expr_print(f, q->lhs, flat_name_var, (void *)fs);
        fputs(" = ", f);
        expr_print(f, q->rhs, flat_name_var, (void *)fs);
        fprintf(f, "    // %s:%d, d/dt", q->span.file >= 0 ? diag_file(q->span.file)->path : "?", line);
        if (r->level[i] > 1)
            fprintf(f, " (order %d)", r->level[i]);
        fputc('\n', f);
    }
    fprintf(f, "derivative unknowns added %d:", r->nvars);
    for (i = 0; i < r->nvars; i++)
        fprintf(f, " %s", fs->vars[r->vars[i]].name);
    fputc('\n', f);
    print_roles(f, fs, IX_DUMMY, "dummy derivatives (algebraic)");
    print_roles(f, fs, IX_KEPT, "states kept");
    print_roles(f, fs, IX_DROPPED, "states dropped (algebraic)");
}

void index_summary(FILE *f, const FlatSystem *fs)
{
    int i, any = 0;
    for (i = 0; i < fs->nvars; i++)
        any |= fs->vars[i].index_role != IX_NONE;
    if (!any)
        return;
    fputs("index reduction: states", f);
    for (i = 0; i < fs->nvars; i++)
        if (fs->vars[i].index_role == IX_KEPT)
            fprintf(f, " %s", fs->vars[i].name);
    fputs("; dropped (algebraic)", f);
    for (i = 0; i < fs->nvars; i++)
        if (fs->vars[i].index_role == IX_DROPPED)
            fprintf(f, " %s", fs->vars[i].name);
    fputc('\n', f);
}

/* A start value with its unit, for messages. */
static const char *with_unit(Arena *a, const FlatVar *v, double x)
{
    char buf[64];
    if (!v->has_unit || dim_is_one(v->unit.dim))
        return arena_printf(a, "%.10g", x);
    return arena_printf(a, "%.10g [%s]", x, dim_str(v->unit.dim, buf, sizeof buf));
}

/* A dropped state is computed from the kept ones; a start value the user
   gave it must agree with what the constraints make of theirs (relative
   1e-9: the constraints are evaluated once, in double). */
void index_check_starts(const Schedule *s)
{
    const FlatSystem *fs = s->fs;
    double *x;
    int i;
    for (i = 0; i < fs->nvars && fs->vars[i].index_role != IX_DROPPED; i++)
        ;
    if (i == fs->nvars)
        return;
    x = eval_point(fs, fs->nvars);
    for (i = 0; i < fs->nvars; i++) {
        const FlatVar *v = &fs->vars[i];
        double want, got;
        int k;
        if (v->index_role != IX_DROPPED || !v->start_given || !v->start || !s->value_of[i])
            continue;
        want = expr_eval(v->start, x, 0);
        got = expr_eval(s->value_of[i], x, 0);
        if (!isfinite(want) || !isfinite(got) || fabs(want - got) <= 1e-9 * fmax(fabs(want), fabs(got)) + 1e-300)
            continue;
        diag_error(v->start_span, "start value of '%s' is %s, but the constraints that made it algebraic give %s "
                                  "from the start values of the states kept", v->name,
                   with_unit(fs->arena, v, want), with_unit(fs->arena, v, got));
        for (k = 0; k < fs->nvars; k++)
            if (fs->vars[k].index_role == IX_KEPT && fs->vars[k].start_given && expr_depends(s->value_of[i], k))
                diag_note(fs->vars[k].start_span, "'%s' stays a state and starts at %s", fs->vars[k].name,
                          with_unit(fs->arena, &fs->vars[k], x[k]));
    }
    free(x);
}
