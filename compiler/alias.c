/*
** alias.c: remove equations a = b and a = -b between algebraic unknowns.
** Connection sets make many of them; each removal saves a BLT block and a store.
*/
#include "spoolc.h"

#include <string.h>

typedef struct Alias {
    int a, b;
    double sign;                                  /* a = sign * b */
} Alias;

static int is_alg(const FlatSystem *fs, const Expr *e)
{
    return e->kind == EX_VAR && fs->vars[e->var].kind == VK_ALG;
}

/* Signed variable: x or -x; returns var or -1. */
static int signed_var(const FlatSystem *fs, const Expr *e, double *sign)
{
    *sign = 1;
    if (e->kind == EX_NEG) {
        *sign = -1;
        e = e->a[0];
    }
    return is_alg(fs, e) ? e->var : -1;
}

/* a = b | a = -b | a + b = 0 | a - b = 0 | 0 = a + b ... */
static int match_alias(const FlatSystem *fs, const FlatEq *q, Alias *al)
{
    const Expr *l = q->lhs, *r = q->rhs;
    double sa, sb;
    int a, b;
    if (expr_is_num(l, 0)) {
        const Expr *t = l;
        l = r;
        r = t;
    }
    if (expr_is_num(r, 0) && (l->kind == EX_ADD || l->kind == EX_SUB)) {
        a = signed_var(fs, l->a[0], &sa);
        b = signed_var(fs, l->a[1], &sb);
        if (a < 0 || b < 0 || a == b)
            return 0;
        if (l->kind == EX_SUB)
            sb = -sb;
        /* sa*a + sb*b = 0  ->  a = -(sb/sa) b */
        al->a = a;
        al->b = b;
        al->sign = -sb / sa;
        return 1;
    }
    a = signed_var(fs, l, &sa);
    b = signed_var(fs, r, &sb);
    if (a < 0 || b < 0 || a == b)
        return 0;
    al->a = a;
    al->b = b;
    al->sign = sb / sa;
    return 1;
}

/* Union-find with signs: find returns the root and the sign of v relative to it. */
static int find(FlatSystem *fs, int v, double *sign)
{
    double s = 1;
    while (fs->vars[v].alias_of >= 0) {
        s *= fs->vars[v].alias_sign;
        v = fs->vars[v].alias_of;
    }
    *sign = s;
    return v;
}

void alias_eliminate(FlatSystem *fs)
{
    Expr **map;
    int i, changed = 0;
    for (i = 0; i < fs->neqs; i++) {
        FlatEq *q = &fs->eqs[i];
        Alias al;
        double sa, sb;
        int ra, rb;
        if (q->removed || !match_alias(fs, q, &al))
            continue;
        ra = find(fs, al.a, &sa);
        rb = find(fs, al.b, &sb);
        if (ra == rb)
            continue;                             /* redundant: left for the balance check */
        /* keep the earlier-declared variable as the representative:
           a = s*b, a = sa*ra, b = sb*rb  ->  rb = (sa/(s*sb)) * ra */
        if (rb < ra) {
            int t = ra;
            double ts = sa;
            ra = rb;
            rb = t;
            sa = sb;
            sb = ts;
            al.sign = 1 / al.sign;
        }
        fs->vars[rb].alias_of = ra;
        fs->vars[rb].alias_sign = sa / (al.sign * sb);
        q->removed = 1;
        changed = 1;
    }
    if (!changed)
        return;
    map = arena_alloc(fs->arena, sizeof *map * (size_t)fs->nvars);
    for (i = 0; i < fs->nvars; i++) {
        double s;
        int r;
        if (fs->vars[i].alias_of < 0)
            continue;
        r = find(fs, i, &s);
        fs->vars[i].alias_of = r;                 /* flatten the chain */
        fs->vars[i].alias_sign = s;
        map[i] = s < 0 ? expr_neg(fs->pool, expr_var(fs->pool, r)) : expr_var(fs->pool, r);
    }
    for (i = 0; i < fs->neqs; i++) {
        FlatEq *q = &fs->eqs[i];
        if (q->removed)
            continue;
        q->lhs = expr_subst_map(fs->pool, q->lhs, map, fs->nvars);
        q->rhs = expr_subst_map(fs->pool, q->rhs, map, fs->nvars);
    }
    for (i = 0; i < fs->nwhens; i++) {
        FlatWhen *w = &fs->whens[i];
        int j;
        if (w->cond)
            w->cond = expr_subst_map(fs->pool, w->cond, map, fs->nvars);
        for (j = 0; j < w->nacts; j++)
            w->acts[j].value = expr_subst_map(fs->pool, w->acts[j].value, map, fs->nvars);
    }
    for (i = 0; i < fs->nvars; i++)
        if (fs->vars[i].start)
            fs->vars[i].start = expr_subst_map(fs->pool, fs->vars[i].start, map, fs->nvars);
}
