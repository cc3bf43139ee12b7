/*
** rtplan.c: the real-time plan, built once per compile from the groups and the reduced system:
** which states NAME_step integrates implicitly, their diagonal blocks, the LU of each block
** (stored entries with fill, pivot order, unit pivots) as a list of operations, and the
** constants of the formula. emit.c prints it, stiff_pivot_check executes it, the count counts it.
*/
#include "spoolc.h"

#include <math.h>
#include <string.h>

/* Union-find over indices 0..n-1 (comp[i] = i at the start): the diagonal
   blocks of the implicit states; a root is the smallest index of its set. */
static int uf_find(const int *comp, int a)
{
    while (comp[a] != a)
        a = comp[a];
    return a;
}

static void uf_union(int *comp, int a, int b)
{
    a = uf_find(comp, a);
    b = uf_find(comp, b);
    comp[a > b ? a : b] = a < b ? a : b;
}

/* The group of the real-time system's state i (rt order), and its index in
   the full schedule's state list (-1: none). */
static int full_index(const Schedule *s, const Schedule *rt, int i)
{
    int k;
    for (k = 0; k < s->nstates; k++)
        if (s->states[k] == rt->states[i])
            return k;
    return -1;
}

typedef struct VarSet {
    int *v;
    int n, cap;
    Arena *a;
} VarSet;

static void varset_add(void *ctx, int var)
{
    VarSet *l = ctx;
    l->v = arena_grow(l->a, l->v, &l->cap, l->n + 1, sizeof *l->v);
    l->v[l->n++] = var;
}

/* Structure of the implicit block without a symbolic Jacobian: dep[v*ni + k]
   is 1 when var v depends (through the real-time schedule) on implicit state
   k. Every step is followed: a step the derivatives do not need computes
   nothing they read, so their dependencies are the same as over the needed
   steps alone (which is what the emitted sensitivities follow). */
static char *implicit_deps(Arena *a, const Schedule *rt, const int *impl, int ni)
{
    const FlatSystem *fs = rt->fs;
    char *dep = arena_alloc(a, (size_t)(fs->nvars + 1) * (size_t)(ni + 1));
    char *acc = arena_alloc(a, (size_t)ni + 1);
    int i, j, k, q;
    for (k = 0; k < ni; k++)
        dep[impl[k] * ni + k] = 1;
    for (i = 0; i < rt->nsteps; i++) {
        const SchedStep *st = &rt->steps[i];
        memset(acc, 0, (size_t)ni + 1);
        for (j = 0; j < st->n; j++) {
            VarSet vl;
            memset(&vl, 0, sizeof vl);
            vl.a = a;
            expr_each_var(st->kind == SK_ASSIGN ? st->value[j] : st->resid[j], varset_add, &vl);
            for (q = 0; q < vl.n; q++)
                for (k = 0; k < ni; k++)
                    acc[k] |= dep[vl.v[q] * ni + k];
        }
        for (j = 0; j < st->n; j++)               /* a Newton block's unknowns share everything */
            for (k = 0; k < ni; k++)
                dep[st->vars[j] * ni + k] = acc[k];
    }
    return dep;
}

/* Minimum-degree (Markowitz) order on the diagonal: at each step the pivot
   whose row and column have the fewest other nonzeros, so the least fill;
   the fill it makes is added to nz. */
static void lu_order(Arena *a, RtBlock *b)
{
    int n = b->n, s, i, j, k;
    char *done = arena_alloc(a, (size_t)n + 1);
    b->order = arena_alloc(a, sizeof(int) * (size_t)(n + 1));
    b->pos = arena_alloc(a, sizeof(int) * (size_t)(n + 1));
    for (s = 0; s < n; s++) {
        long best = -1;
        int pk = -1;
        for (k = 0; k < n; k++) {
            long r = 0, c = 0;
            if (done[k])
                continue;
            for (j = 0; j < n; j++)
                if (!done[j] && j != k) {
                    r += b->nz[(size_t)k * n + j];
                    c += b->nz[(size_t)j * n + k];
                }
            if (pk < 0 || r * c < best) {
                best = r * c;
                pk = k;
            }
        }
        done[pk] = 1;
        b->order[s] = pk;
        b->pos[pk] = s;
        for (i = 0; i < n; i++)
            if (!done[i] && b->nz[(size_t)i * n + pk])
                for (j = 0; j < n; j++)
                    if (!done[j] && b->nz[(size_t)pk * n + j])
                        b->nz[(size_t)i * n + j] = 1;
    }
}

/* one[i] set where J_ii is structurally 0 on entry: kept only where no
   earlier pivot p updates A_ii (A_ip and A_pi both stored), so the pivot
   is exactly 1 and is neither inverted nor stored. */
static void lu_units(RtBlock *b)
{
    int n = b->n, i, p;
    for (i = 0; i < n; i++)
        for (p = 0; p < n && b->one[i]; p++)
            if (b->pos[p] < b->pos[i] && b->nz[(size_t)i * n + p] && b->nz[(size_t)p * n + i])
                b->one[i] = 0;
}

static void op_add(Arena *a, RtLuOp **ops, int *n, int *cap, int kind, int i, int j, int k)
{
    *ops = arena_grow(a, *ops, cap, *n + 1, sizeof **ops);
    (*ops)[*n].kind = kind;
    (*ops)[*n].i = i;
    (*ops)[*n].j = j;
    (*ops)[*n].k = k;
    (*n)++;
}

/* The straight-line LU of A = I - c*J_bb in place over the stored entries,
   pivots on the diagonal in b->order, no pivoting:
       for each pivot k:  q_k = 1 / A_kk              (RT_PIVOT; RT_UNIT: A_kk = 1)
                          A_ik *= q_k                 (RT_SCALE, rows i after k)
                          A_ij -= A_ik * A_kj         (RT_UPDATE, columns j after k)
   and the solve of A z = v in place: forward over L (unit diagonal),
       v_i -= A_ik * v_k                              (RT_FORWARD)
   back over U,
       v_k -= A_kj * v_j,  v_k *= q_k                 (RT_BACK, RT_DIAG). */
static void lu_program(Arena *a, RtBlock *b)
{
    int n = b->n, s, i, j, capf = 0, caps = 0;
    for (s = 0; s < n; s++) {
        int k = b->order[s];
        op_add(a, &b->factor, &b->nfactor, &capf, b->one[k] ? RT_UNIT : RT_PIVOT, k, k, k);
        for (i = 0; i < n; i++) {
            if (b->pos[i] <= s || !b->nz[(size_t)i * n + k])
                continue;
            if (!b->one[k])
                op_add(a, &b->factor, &b->nfactor, &capf, RT_SCALE, i, k, k);
            for (j = 0; j < n; j++)
                if (b->pos[j] > s && b->nz[(size_t)k * n + j])
                    op_add(a, &b->factor, &b->nfactor, &capf, RT_UPDATE, i, j, k);
        }
    }
    for (s = 0; s < n; s++) {
        int k = b->order[s];
        for (i = 0; i < n; i++)
            if (b->pos[i] > s && b->nz[(size_t)i * n + k])
                op_add(a, &b->solve, &b->nsolve, &caps, RT_FORWARD, i, k, k);
    }
    for (s = n - 1; s >= 0; s--) {
        int k = b->order[s];
        for (j = 0; j < n; j++)
            if (b->pos[j] > s && b->nz[(size_t)k * n + j])
                op_add(a, &b->solve, &b->nsolve, &caps, RT_BACK, k, j, k);
        if (!b->one[k])
            op_add(a, &b->solve, &b->nsolve, &caps, RT_DIAG, k, k, k);
    }
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++)
            b->nstored += b->nz[(size_t)i * n + j] && !(i == j && b->one[i]);
}

/* The equation der(x) comes from: the step of the real-time schedule that
   assigns x's derivative (through an alias), or NO_SPAN. */
static Span der_span(const Schedule *rt, int x)
{
    const FlatSystem *fs = rt->fs;
    int d = fs->vars[x].partner, i, j;
    if (d >= 0 && fs->vars[d].alias_of >= 0)
        d = fs->vars[d].alias_of;
    for (i = 0; d >= 0 && i < rt->nsteps; i++)
        for (j = 0; j < rt->steps[i].n; j++)
            if (rt->steps[i].vars[j] == d)
                return fs->eqs[rt->steps[i].eqs[rt->steps[i].kind == SK_ASSIGN ? 0 : j]].span;
    return NO_SPAN;
}

/* The implicit states linked either way by a structural nonzero (link(i, j)
   of rt states) are one block; per block its members in rt order, its
   pattern with fill, pivot order, unit pivots (diag_zero) and program. */
static void plan_partition(Arena *a, RtPlan *p, const char *link, const char *diag_zero)
{
    int n = p->n, i, j, k;
    int *comp = arena_alloc(a, sizeof(int) * (size_t)(n + 1));
    for (i = 0; i < n; i++) {
        comp[i] = i;
        p->blk[i] = -1;
    }
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++)
            if (p->group[i] == GROUP_IMPLICIT && p->group[j] == GROUP_IMPLICIT && link[(size_t)i * n + j])
                uf_union(comp, i, j);
    p->b = arena_alloc(a, sizeof(RtBlock) * (size_t)(n + 1));
    for (i = 0; i < n; i++) {
        int r = uf_find(comp, i);
        if (p->group[i] != GROUP_IMPLICIT)
            continue;
        if (r == i) {
            p->b[p->nb].member = arena_alloc(a, sizeof(int) * (size_t)(n + 1));
            p->blk[i] = p->nb++;
        } else
            p->blk[i] = p->blk[r];
        p->mem[i] = p->b[p->blk[i]].n;
        p->b[p->blk[i]].member[p->b[p->blk[i]].n++] = i;
    }
    for (k = 0; k < p->nb; k++) {
        RtBlock *b = &p->b[k];
        int m = b->n;
        b->nz = arena_alloc(a, (size_t)m * (size_t)m + 1);
        b->sym = arena_alloc(a, (size_t)m * (size_t)m + 1);
        b->one = arena_alloc(a, (size_t)m + 1);
        for (i = 0; i < m; i++) {
            for (j = 0; j < m; j++) {
                b->sym[(size_t)i * m + j] = link[(size_t)b->member[i] * n + b->member[j]];
                b->nz[(size_t)i * m + j] = i == j || b->sym[(size_t)i * m + j];
            }
            b->one[i] = diag_zero[b->member[i]];
        }
        lu_order(a, b);
        lu_units(b);
        lu_program(a, b);
    }
}

RtPlan *rtplan_build(Arena *a, const Schedule *s, const EmitOptions *o)
{
    const Schedule *rt = o->rt;
    RtPlan *p;
    int n, i, j, ni = 0;
    char *link, *diag_zero;
    if (!o->group || !rt)
        return NULL;
    n = rt->nstates;
    p = arena_alloc(a, sizeof *p);
    p->rt = rt;
    p->group_of = o->group;
    p->nfull = s->nstates;
    p->n = n;
    p->symbolic = rt->jac != NULL;
    p->scheme = p->symbolic ? o->scheme : SCHEME_EULER;
    p->h = o->step;
    p->gamma = p->scheme == SCHEME_ROS2 ? 1.0 + sqrt(0.5) : 1.0;
    p->nmat = 0;
    if (p->scheme == SCHEME_ROS2)
        p->c[p->nmat++] = p->gamma * p->h;        /* I - gamma*h*J: both stages */
    p->c[p->nmat++] = p->h;                       /* I - h*J: the one-stage formula */
    p->group = arena_alloc(a, sizeof(int) * (size_t)(n + 1));
    p->full = arena_alloc(a, sizeof(int) * (size_t)(n + 1));
    p->blk = arena_alloc(a, sizeof(int) * (size_t)(n + 1));
    p->mem = arena_alloc(a, sizeof(int) * (size_t)(n + 1));
    p->imp = arena_alloc(a, sizeof(int) * (size_t)(n + 1));
    p->impl = arena_alloc(a, sizeof(int) * (size_t)(n + 1));
    p->span = arena_alloc(a, sizeof(Span) * (size_t)(n + 1));
    for (i = 0; i < n; i++) {
        p->full[i] = full_index(s, rt, i);
        p->group[i] = p->full[i] >= 0 ? o->group[p->full[i]] : GROUP_EXPLICIT;
        p->imp[i] = -1;
        if (p->group[i] == GROUP_IMPLICIT) {
            p->imp[i] = ni;
            p->impl[ni++] = rt->states[i];
        }
        p->span[i] = der_span(rt, rt->states[i]);
    }
    p->ni = ni;
    link = arena_alloc(a, (size_t)n * (size_t)n + 1);
    diag_zero = arena_alloc(a, (size_t)n + 1);
    if (p->symbolic) {
        /* the structural nonzeros of the symbolic Jacobian */
        for (i = 0; i < n; i++) {
            for (j = 0; j < n; j++)
                link[(size_t)i * n + j] = !expr_is_num(rt->jac[(size_t)i * n + j], 0);
            diag_zero[i] = expr_is_num(rt->jac[(size_t)i * n + i], 0);
        }
    } else {
        /* what each implicit derivative depends on through the schedule */
        const FlatSystem *fs = rt->fs;
        p->dep = implicit_deps(a, rt, p->impl, ni);
        p->ndepvars = fs->nvars;
        for (i = 0; i < n; i++) {
            int di = fs->vars[rt->states[i]].partner;
            for (j = 0; j < n; j++)
                link[(size_t)i * n + j] = p->imp[i] >= 0 && p->imp[j] >= 0 && p->dep[(size_t)di * ni + p->imp[j]];
            diag_zero[i] = p->imp[i] >= 0 && !p->dep[(size_t)di * ni + p->imp[i]];
        }
    }
    plan_partition(a, p, link, diag_zero);
    return p;
}

int rtplan_dep(const RtPlan *p, int var, int k)
{
    return p->dep && var >= 0 && var < p->ndepvars && p->dep[var * p->ni + k];
}

const RtPlan *rtplan_of(const EmitOptions *o)
{
    if (!o->group || !o->rt)
        return NULL;
    if (!o->plan || o->plan->rt != o->rt || o->plan->group_of != o->group || o->plan->h != o->step)
        INTERNAL("the real-time plan was not built for these options (rtplan_build after sched_build_rt)");
    return o->plan;
}

/* Run the factor program of block b on A (row-major m*m, stored entries
   set): pivots checked as the step takes them; |pivot| folded into *lo and
   *hi. Returns the operations executed (a unit pivot is none: NAME_step
   prints nothing for it). */
int rtplan_factor(const RtBlock *b, double *A, double *q, double *lo, double *hi)
{
    int m = b->n, o, done = 0;
    for (o = 0; o < b->nfactor; o++) {
        const RtLuOp *op = &b->factor[o];
        done += op->kind != RT_UNIT;
        switch (op->kind) {
        case RT_UNIT:
            q[op->k] = 1;
            *lo = fmin(*lo, 1);
            *hi = fmax(*hi, 1);
            break;
        case RT_PIVOT: {
            double d = A[(size_t)op->k * m + op->k];
            *lo = fmin(*lo, fabs(d));
            *hi = fmax(*hi, fabs(d));
            q[op->k] = 1.0 / (d != 0 ? d : 1e-300);
            break;
        }
        case RT_SCALE:
            A[(size_t)op->i * m + op->k] *= q[op->k];
            break;
        case RT_UPDATE:
            A[(size_t)op->i * m + op->j] -= A[(size_t)op->i * m + op->k] * A[(size_t)op->k * m + op->j];
            break;
        default:
            INTERNAL("rtplan_factor: op %d", op->kind);
        }
    }
    return done;
}
