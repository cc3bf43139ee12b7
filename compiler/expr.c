/*
** expr.c: the expression DAG of the flat system.
** Hash-consed nodes simplified on construction; substitution, linearity, derivatives, printers, CSE.
*/
#define _POSIX_C_SOURCE 200809L                   /* open_memstream: the text of a leaf, for stable names */
#include "spoolc.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/*
** Simplification policy. Constructors apply only identities that hold
** exactly in IEEE double arithmetic, plus three standard symbolic ones that
** are wrong only when an operand is infinite, NaN or (for 0/x) zero:
** x*0 = 0, 0/x = 0, x - x = 0. Pure-number subtrees are folded when the
** result is finite; 1/0 or log(-1) stay as written so the generated code
** computes them and no literal "inf" or "nan" is invented. Nothing is
** distributed, expanded or reassociated.
*/

/* ------------------------------------------------------------ per-call maps */

/* An open-addressing map keyed by node address (or var index + 1); each
   traversal that must visit a shared node once uses one. */
typedef struct MemoSlot {
    uintptr_t key;                                /* 0: empty slot */
    Expr *e1, *e2;                                /* results of the traversal */
    double d;                                     /* expr_eval value */
    int i, j;                                     /* flags, counts */
} MemoSlot;

typedef struct Memo {
    Arena *arena;                                 /* storage owner, NULL: malloc'd, memo_free frees */
    MemoSlot *slot;
    size_t cap, n;                                /* cap: power of two or 0 */
} Memo;

static uintptr_t node_key(const Expr *e)
{
    return (uintptr_t)e;
}

static size_t memo_index(uintptr_t key, size_t cap)
{
    uint64_t h = (uint64_t)key * 0x9E3779B97F4A7C15ull;
    return (size_t)(h ^ (h >> 29)) & (cap - 1);
}

static void memo_init(Memo *m, Arena *a)
{
    m->arena = a;
    m->slot = NULL;
    m->cap = m->n = 0;
}

static void memo_free(Memo *m)
{
    if (!m->arena)
        free(m->slot);
    m->slot = NULL;
    m->cap = m->n = 0;
}

static MemoSlot *memo_find(const Memo *m, uintptr_t key)
{
    size_t i;
    if (!m->cap)
        return NULL;
    for (i = memo_index(key, m->cap); m->slot[i].key; i = (i + 1) & (m->cap - 1))
        if (m->slot[i].key == key)
            return &m->slot[i];
    return NULL;
}

static void memo_grow(Memo *m)
{
    size_t ncap = m->cap ? m->cap * 2 : 64, k, i;
    size_t bytes = ncap * sizeof(MemoSlot);
    MemoSlot *old = m->slot, *nslot;
    if (m->arena) {
        nslot = arena_alloc(m->arena, bytes);
    } else {
        nslot = xmalloc(bytes);
        memset(nslot, 0, bytes);
    }
    for (k = 0; k < m->cap; k++) {
        if (!old[k].key)
            continue;
        for (i = memo_index(old[k].key, ncap); nslot[i].key; i = (i + 1) & (ncap - 1))
            ;
        nslot[i] = old[k];
    }
    if (!m->arena)
        free(old);
    m->slot = nslot;
    m->cap = ncap;
}

/* The slot of key, created zeroed if absent. The pointer is valid until the
   next memo_put. */
static MemoSlot *memo_put(Memo *m, uintptr_t key)
{
    MemoSlot *s = memo_find(m, key);
    size_t i;
    if (s)
        return s;
    if ((m->n + 1) * 2 > m->cap)
        memo_grow(m);
    for (i = memo_index(key, m->cap); m->slot[i].key; i = (i + 1) & (m->cap - 1))
        ;
    memset(&m->slot[i], 0, sizeof m->slot[i]);
    m->slot[i].key = key;
    m->n++;
    return &m->slot[i];
}

/* Adds key; returns 1 if it was not there yet (a visited set). */
static int memo_add(Memo *m, uintptr_t key)
{
    size_t n = m->n;
    memo_put(m, key);
    return m->n != n;
}

/* --------------------------------------------------------------- the pool */

struct ExprPool {
    Arena *arena;
    Expr **bucket;
    unsigned nbucket;                             /* power of two */
    int n;                                        /* nodes created: the next id */
};

ExprPool *expr_pool_new(Arena *a)
{
    ExprPool *p = arena_alloc(a, sizeof *p);
    p->arena = a;
    p->nbucket = 1024;
    p->bucket = arena_alloc(a, p->nbucket * sizeof *p->bucket);
    return p;
}

static uint64_t hash_word(uint64_t h, uint64_t w)
{
    return (h ^ w) * 1099511628211ull;            /* FNV-1a over 64-bit words */
}

/* the hash reads a double's bits as one 64-bit word */
typedef char expr_double_is_64_bits[sizeof(double) == sizeof(uint64_t) ? 1 : -1];

static unsigned expr_hash(const Expr *t)
{
    uint64_t h = 1469598103934665603ull, bits;
    int i;
    mem_copy(&bits, &t->num, sizeof bits);
    h = hash_word(h, (uint64_t)t->kind);
    h = hash_word(h, (uint64_t)(unsigned)t->fn);
    h = hash_word(h, (uint64_t)(unsigned)t->nargs);
    h = hash_word(h, (uint64_t)(unsigned)t->var);
    h = hash_word(h, (uint64_t)(unsigned)t->table);
    h = hash_word(h, bits);
    for (i = 0; i < 3; i++)
        h = hash_word(h, t->a[i] ? (uint64_t)t->a[i]->id + 1 : 0);
    return (unsigned)(h ^ (h >> 32));
}

static int expr_same(const Expr *x, const Expr *t)
{
    return x->kind == t->kind && x->fn == t->fn && x->nargs == t->nargs && x->var == t->var &&
           x->table == t->table && memcmp(&x->num, &t->num, sizeof x->num) == 0 &&
           x->a[0] == t->a[0] && x->a[1] == t->a[1] && x->a[2] == t->a[2];
}

static void pool_rehash(ExprPool *p)
{
    unsigned nb = p->nbucket * 2, k;
    Expr **b = arena_alloc(p->arena, nb * sizeof *b), *e, *next;
    for (k = 0; k < p->nbucket; k++) {
        for (e = p->bucket[k]; e; e = next) {
            next = e->next_in_bucket;
            e->next_in_bucket = b[e->hash & (nb - 1)];
            b[e->hash & (nb - 1)] = e;
        }
    }
    p->bucket = b;                                /* the old array is abandoned in the arena */
    p->nbucket = nb;
}

/* The unique node structurally equal to the template t. */
static Expr *intern(ExprPool *p, const Expr *t)
{
    unsigned h = expr_hash(t);
    Expr *e;
    for (e = p->bucket[h & (p->nbucket - 1)]; e; e = e->next_in_bucket)
        if (e->hash == h && expr_same(e, t))
            return e;
    if ((unsigned)p->n >= p->nbucket)
        pool_rehash(p);
    e = arena_alloc(p->arena, sizeof *e);
    *e = *t;
    e->hash = h;
    e->id = p->n++;
    e->next_in_bucket = p->bucket[h & (p->nbucket - 1)];
    p->bucket[h & (p->nbucket - 1)] = e;
    return e;
}

static Expr *mk(ExprPool *p, ExprKind k, int nargs, Expr *a0, Expr *a1, Expr *a2)
{
    Expr t;
    memset(&t, 0, sizeof t);
    t.kind = k;
    t.nargs = nargs;
    t.a[0] = a0;
    t.a[1] = a1;
    t.a[2] = a2;
    return intern(p, &t);
}

/* ------------------------------------------------------ numeric semantics */

/* One place for the arithmetic of every operator, shared by constant folding
   and expr_eval so both agree with the emitted C (ORDER EX). */
static double apply_binary(ExprKind k, double x, double y)
{
    switch (k) {
    case EX_ADD: return x + y;
    case EX_SUB: return x - y;
    case EX_MUL: return x * y;
    case EX_DIV: return x / y;
    case EX_POW: return pow(x, y);
    case EX_LT: return x < y;
    case EX_LE: return x <= y;
    case EX_GT: return x > y;
    case EX_GE: return x >= y;
    case EX_EQ: return x == y;
    case EX_NE: return x != y;
    case EX_AND: return x != 0 && y != 0;
    case EX_OR: return x != 0 || y != 0;
    default: INTERNAL("apply_binary: kind %d", (int)k);
    }
}

static double apply_fn(BuiltinFn fn, const double *v)
{
    switch (fn) {                                 /* ORDER FN */
    case FN_SQRT: return sqrt(v[0]);
    case FN_EXP: return exp(v[0]);
    case FN_LOG: return log(v[0]);
    case FN_SIN: return sin(v[0]);
    case FN_COS: return cos(v[0]);
    case FN_TAN: return tan(v[0]);
    case FN_TANH: return tanh(v[0]);
    case FN_ATAN: return atan(v[0]);
    case FN_ATAN2: return atan2(v[0], v[1]);
    case FN_ABS: return fabs(v[0]);
    case FN_SIGN: return (double)((v[0] > 0) - (v[0] < 0));
    case FN_MIN: return fmin(v[0], v[1]);
    case FN_MAX: return fmax(v[0], v[1]);
    default: INTERNAL("apply_fn: fn %d", (int)fn);
    }
}

static const struct {
    const char *name;
    int nargs;
} fn_table[FN__COUNT] = {                         /* ORDER FN */
    {"sqrt", 1}, {"exp", 1}, {"log", 1}, {"sin", 1}, {"cos", 1}, {"tan", 1}, {"tanh", 1},
    {"atan", 1}, {"atan2", 2}, {"abs", 1}, {"sign", 1}, {"min", 2}, {"max", 2},
};

const char *expr_fn_name(BuiltinFn fn)
{
    if ((int)fn < 0 || fn >= FN__COUNT)
        INTERNAL("expr_fn_name: fn %d", (int)fn);
    return fn_table[fn].name;
}

int expr_fn_lookup(const char *name, int *nargs)
{
    int i;
    for (i = 0; i < FN__COUNT; i++) {
        if (strcmp(fn_table[i].name, name) == 0) {
            if (nargs)
                *nargs = fn_table[i].nargs;
            return i;
        }
    }
    return -1;
}

/* ------------------------------------------------- simplifying constructors */

Expr *expr_num(ExprPool *p, double v)
{
    Expr t;
    memset(&t, 0, sizeof t);
    t.kind = EX_NUM;
    t.num = v;
    return intern(p, &t);
}

Expr *expr_var(ExprPool *p, int var)
{
    Expr t;
    memset(&t, 0, sizeof t);
    t.kind = EX_VAR;
    t.var = var;
    return intern(p, &t);
}

Expr *expr_pre(ExprPool *p, int var)
{
    Expr t;
    memset(&t, 0, sizeof t);
    t.kind = EX_PRE;
    t.var = var;
    return intern(p, &t);
}

Expr *expr_time(ExprPool *p)
{
    return mk(p, EX_TIME, 0, NULL, NULL, NULL);
}

int expr_is_num(const Expr *e, double v)
{
    return e->kind == EX_NUM && e->num == v;
}

static int is_neg_num(const Expr *e)
{
    return e->kind == EX_NUM && e->num < 0;
}

/* Nodes whose value is always 0 or 1. */
static int is_boolean(const Expr *e)
{
    switch (e->kind) {
    case EX_LT: case EX_LE: case EX_GT: case EX_GE: case EX_EQ: case EX_NE:
    case EX_AND: case EX_OR: case EX_NOT:
        return 1;
    case EX_NUM:
        return e->num == 0 || e->num == 1;
    default:
        return 0;
    }
}

static int is_commutative(ExprKind k)
{
    return k == EX_ADD || k == EX_MUL || k == EX_EQ || k == EX_NE || k == EX_AND || k == EX_OR;
}

/* Canonical operand order of commutative operators: numbers first, then
   by id, so a+b and b+a are one node. */
static int expr_before(const Expr *x, const Expr *y)
{
    int nx = x->kind != EX_NUM, ny = y->kind != EX_NUM;
    if (nx != ny)
        return nx < ny;
    return x->id < y->id;
}

/* For e of the form -u, -n, (-n)*u or (-n)/u (n > 0): the exactly negated
   u, n, n*u or n/u. NULL otherwise. IEEE negation is exact and products
   and quotients round symmetrically, so (-n)*u = -(n*u) bit for bit. */
static Expr *negated(ExprPool *p, Expr *e)
{
    if (e->kind == EX_NEG)
        return e->a[0];
    if (is_neg_num(e))
        return expr_num(p, -e->num);
    if ((e->kind == EX_MUL || e->kind == EX_DIV) && is_neg_num(e->a[0]))
        return expr_binary(p, e->kind, expr_num(p, -e->a[0]->num), e->a[1]);
    return NULL;
}

Expr *expr_unary(ExprPool *p, ExprKind k, Expr *a)
{
    if (k == EX_NEG) {
        Expr *t;
        /* -(n) = the negated number */
        if (a->kind == EX_NUM)
            return expr_num(p, -a->num);
        /* -(-x) = x, -((-n)*u) = n*u, -((-n)/u) = n/u */
        if ((t = negated(p, a)) != NULL)
            return t;
        return mk(p, EX_NEG, 1, a, NULL, NULL);
    }
    if (k == EX_NOT) {
        /* !n = 1 if n == 0, else 0 */
        if (a->kind == EX_NUM)
            return expr_num(p, a->num == 0 ? 1 : 0);
        /* !(!c) = c when c is already 0 or 1 (otherwise !!c normalises c) */
        if (a->kind == EX_NOT && is_boolean(a->a[0]))
            return a->a[0];
        return mk(p, EX_NOT, 1, a, NULL, NULL);
    }
    INTERNAL("expr_unary: kind %d", (int)k);
}

static Expr *simp_add(ExprPool *p, Expr *a, Expr *b)
{
    Expr *t;
    /* x + 0 = x, 0 + x = x */
    if (expr_is_num(b, 0))
        return a;
    if (expr_is_num(a, 0))
        return b;
    /* a + (-b) = a - b, and likewise for -n, (-n)*b, (-n)/b */
    if ((t = negated(p, b)) != NULL)
        return expr_sub(p, a, t);
    /* (-a) + b = b - a */
    if ((t = negated(p, a)) != NULL)
        return expr_sub(p, b, t);
    return mk(p, EX_ADD, 2, a, b, NULL);
}

static Expr *simp_sub(ExprPool *p, Expr *a, Expr *b)
{
    Expr *t;
    /* x - 0 = x */
    if (expr_is_num(b, 0))
        return a;
    /* 0 - x = -x */
    if (expr_is_num(a, 0))
        return expr_neg(p, b);
    /* x - x = 0 (symbolic: wrong only for x infinite or NaN) */
    if (a == b)
        return expr_num(p, 0);
    /* a - (-b) = a + b, and likewise for -n, (-n)*b, (-n)/b */
    if ((t = negated(p, b)) != NULL)
        return expr_add(p, a, t);
    return mk(p, EX_SUB, 2, a, b, NULL);
}

static Expr *simp_mul(ExprPool *p, Expr *a, Expr *b)
{
    /* 1*x = x, x*1 = x */
    if (expr_is_num(a, 1))
        return b;
    if (expr_is_num(b, 1))
        return a;
    /* x*0 = 0 (symbolic: wrong only for x infinite or NaN) */
    if (expr_is_num(a, 0) || expr_is_num(b, 0))
        return expr_num(p, 0);
    /* (-1)*x = -x, x*(-1) = -x */
    if (expr_is_num(a, -1))
        return expr_neg(p, b);
    if (expr_is_num(b, -1))
        return expr_neg(p, a);
    /* (-a)*(-b) = a*b */
    if (a->kind == EX_NEG && b->kind == EX_NEG)
        return expr_mul(p, a->a[0], b->a[0]);
    /* n*(-b) = (-n)*b for a number n (operands are ordered: numbers first) */
    if (a->kind == EX_NUM && b->kind == EX_NEG)
        return expr_mul(p, expr_num(p, -a->num), b->a[0]);
    return mk(p, EX_MUL, 2, a, b, NULL);
}

static Expr *simp_div(ExprPool *p, Expr *a, Expr *b)
{
    /* x/1 = x */
    if (expr_is_num(b, 1))
        return a;
    /* x/(-1) = -x */
    if (expr_is_num(b, -1))
        return expr_neg(p, a);
    /* 0/x = 0 (symbolic: wrong only for x zero, infinite or NaN) */
    if (expr_is_num(a, 0))
        return expr_num(p, 0);
    /* (-a)/(-b) = a/b */
    if (a->kind == EX_NEG && b->kind == EX_NEG)
        return expr_div(p, a->a[0], b->a[0]);
    return mk(p, EX_DIV, 2, a, b, NULL);
}

static Expr *simp_pow(ExprPool *p, Expr *a, Expr *b)
{
    /* x^1 = x */
    if (expr_is_num(b, 1))
        return a;
    /* x^0 = 1, 1^x = 1 (exact in C's pow, even for NaN) */
    if (expr_is_num(b, 0) || expr_is_num(a, 1))
        return expr_num(p, 1);
    return mk(p, EX_POW, 2, a, b, NULL);
}

static Expr *simp_logic(ExprPool *p, ExprKind k, Expr *a, Expr *b)
{
    /* operands are ordered, so a number comes first */
    if (a->kind == EX_NUM) {
        int truth = a->num != 0;
        /* 0 && x = 0, n || x = 1 for n != 0 */
        if (k == EX_AND && !truth)
            return expr_num(p, 0);
        if (k == EX_OR && truth)
            return expr_num(p, 1);
        /* n && c = c for n != 0, 0 || c = c, when c is 0 or 1 */
        if (is_boolean(b))
            return b;
    }
    return mk(p, k, 2, a, b, NULL);
}

Expr *expr_binary(ExprPool *p, ExprKind k, Expr *a, Expr *b)
{
    if (k < EX_ADD || k > EX_OR)
        INTERNAL("expr_binary: kind %d", (int)k);
    /* canonical order of commutative operands */
    if (is_commutative(k) && expr_before(b, a)) {
        Expr *t = a;
        a = b;
        b = t;
    }
    /* n1 op n2 = the folded number, if finite; else the node as written */
    if (a->kind == EX_NUM && b->kind == EX_NUM) {
        double r = apply_binary(k, a->num, b->num);
        if (isfinite(r))
            return expr_num(p, r);
        return mk(p, k, 2, a, b, NULL);
    }
    switch (k) {
    case EX_ADD: return simp_add(p, a, b);
    case EX_SUB: return simp_sub(p, a, b);
    case EX_MUL: return simp_mul(p, a, b);
    case EX_DIV: return simp_div(p, a, b);
    case EX_POW: return simp_pow(p, a, b);
    case EX_AND: case EX_OR: return simp_logic(p, k, a, b);
    default: return mk(p, k, 2, a, b, NULL);     /* relations */
    }
}

Expr *expr_if(ExprPool *p, Expr *c, Expr *t, Expr *e)
{
    /* if n then a else b = a if n != 0 (NaN counts as true, as in C), else b */
    if (c->kind == EX_NUM)
        return c->num != 0 ? t : e;
    /* if c then x else x = x; if c then 0 else -0 = 0 (a derivative of
       "if c then -u else u" by what u does not read: the sign of a zero) */
    if (t == e)
        return t;
    if (expr_is_num(t, 0) && expr_is_num(e, 0))
        return expr_num(p, 0);
    return mk(p, EX_IF, 3, c, t, e);
}

Expr *expr_call(ExprPool *p, BuiltinFn fn, int nargs, Expr **args)
{
    Expr t;
    double v[3];
    int i, allnum = 1;
    if ((int)fn < 0 || fn >= FN__COUNT || nargs != fn_table[fn].nargs)
        INTERNAL("expr_call: fn %d with %d arguments", (int)fn, nargs);
    memset(&t, 0, sizeof t);
    t.kind = EX_CALL;
    t.fn = fn;
    t.nargs = nargs;
    for (i = 0; i < nargs; i++) {
        t.a[i] = args[i];
        if (args[i]->kind == EX_NUM)
            v[i] = args[i]->num;
        else
            allnum = 0;
    }
    /* f(n...) = the folded number, if finite */
    if (allnum) {
        double r = apply_fn(fn, v);
        if (isfinite(r))
            return expr_num(p, r);
    }
    return intern(p, &t);
}

Expr *expr_table(ExprPool *p, ExprKind k, int table, Expr *x, Expr *y)
{
    Expr t;
    int two = k == EX_TABLE2 || k == EX_TABLE2DX || k == EX_TABLE2DY;
    if (!(two || k == EX_TABLE1 || k == EX_TABLE1D) || !x || (two != (y != NULL)))
        INTERNAL("expr_table: kind %d", (int)k);
    memset(&t, 0, sizeof t);
    t.kind = k;
    t.table = table;
    t.nargs = two ? 2 : 1;
    t.a[0] = x;
    t.a[1] = y;
    return intern(p, &t);
}

Expr *expr_add(ExprPool *p, Expr *a, Expr *b) { return expr_binary(p, EX_ADD, a, b); }
Expr *expr_sub(ExprPool *p, Expr *a, Expr *b) { return expr_binary(p, EX_SUB, a, b); }
Expr *expr_mul(ExprPool *p, Expr *a, Expr *b) { return expr_binary(p, EX_MUL, a, b); }
Expr *expr_div(ExprPool *p, Expr *a, Expr *b) { return expr_binary(p, EX_DIV, a, b); }
Expr *expr_neg(ExprPool *p, Expr *a) { return expr_unary(p, EX_NEG, a); }

static Expr *expr_pow(ExprPool *p, Expr *a, Expr *b) { return expr_binary(p, EX_POW, a, b); }

static Expr *expr_call1(ExprPool *p, BuiltinFn fn, Expr *a)
{
    return expr_call(p, fn, 1, &a);
}

/* e with its children replaced by kids[0..nargs-1], through the simplifying
   constructors; e itself where no child changed. */
Expr *expr_rebuild(ExprPool *p, Expr *e, Expr **kids)
{
    int i, changed = 0;
    for (i = 0; i < e->nargs; i++)
        changed |= kids[i] != e->a[i];
    if (!changed)
        return e;
    switch (e->kind) {
    case EX_NUM: case EX_VAR: case EX_TIME: case EX_PRE:
        return e;
    case EX_NEG: case EX_NOT:
        return expr_unary(p, e->kind, kids[0]);
    case EX_IF:
        return expr_if(p, kids[0], kids[1], kids[2]);
    case EX_CALL:
        return expr_call(p, (BuiltinFn)e->fn, e->nargs, kids);
    case EX_TABLE1: case EX_TABLE1D:
        return expr_table(p, e->kind, e->table, kids[0], NULL);
    case EX_TABLE2: case EX_TABLE2DX: case EX_TABLE2DY:
        return expr_table(p, e->kind, e->table, kids[0], kids[1]);
    default:
        return expr_binary(p, e->kind, kids[0], kids[1]);
    }
}

/* ------------------------------------------------------------- traversals */

static int depends_rec(Memo *seen, const Expr *e, int var)
{
    int i;
    if (e->nargs == 0)
        return e->kind == EX_VAR && e->var == var;
    /* a node seen before was found free of var: a hit returns at once */
    if (!memo_add(seen, node_key(e)))
        return 0;
    for (i = 0; i < e->nargs; i++)
        if (depends_rec(seen, e->a[i], var))
            return 1;
    return 0;
}

int expr_depends(const Expr *e, int var)
{
    Memo seen;
    int r;
    if (e->nargs == 0)
        return e->kind == EX_VAR && e->var == var;
    memo_init(&seen, NULL);
    r = depends_rec(&seen, e, var);
    memo_free(&seen);
    return r;
}

typedef struct EachVar {
    Memo nodes;                                   /* composite nodes visited */
    Memo vars;                                    /* var indices reported, key var+1 */
    void (*fn)(void *ctx, int var);
    void *ctx;
} EachVar;

static void each_var_rec(EachVar *w, const Expr *e)
{
    int i;
    if (e->kind == EX_VAR) {
        if (memo_add(&w->vars, (uintptr_t)e->var + 1))
            w->fn(w->ctx, e->var);
        return;
    }
    if (e->nargs == 0 || !memo_add(&w->nodes, node_key(e)))
        return;
    for (i = 0; i < e->nargs; i++)
        each_var_rec(w, e->a[i]);
}

void expr_each_var(const Expr *e, void (*fn)(void *ctx, int var), void *ctx)
{
    EachVar w;
    memo_init(&w.nodes, NULL);
    memo_init(&w.vars, NULL);
    w.fn = fn;
    w.ctx = ctx;
    each_var_rec(&w, e);
    memo_free(&w.nodes);
    memo_free(&w.vars);
}

typedef struct Subst {
    ExprPool *p;
    const Expr *target;                           /* expr_replace: the one node */
    Expr *with;
    Expr **map;                                   /* expr_subst_map: per var or NULL */
    int nvars;
    Memo memo;                                    /* node -> result (e1) */
} Subst;

static Expr *subst_rec(Subst *S, Expr *e)
{
    Expr *kids[3];
    Expr *r;
    MemoSlot *m;
    int i;
    if (!S->map && e == S->target)
        return S->with;
    if (e->kind == EX_VAR && S->map)
        return e->var >= 0 && e->var < S->nvars && S->map[e->var] ? S->map[e->var] : e;
    if (e->nargs == 0)
        return e;
    if ((m = memo_find(&S->memo, node_key(e))) != NULL)
        return m->e1;
    for (i = 0; i < e->nargs; i++)
        kids[i] = subst_rec(S, e->a[i]);
    r = expr_rebuild(S->p, e, kids);
    memo_put(&S->memo, node_key(e))->e1 = r;
    return r;
}

Expr *expr_subst(ExprPool *p, Expr *e, int var, Expr *with)
{
    return expr_replace(p, e, expr_var(p, var), with);   /* hash-consed: the var's one node */
}

Expr *expr_replace(ExprPool *p, Expr *e, const Expr *target, Expr *with)
{
    Subst S;
    Expr *r;
    memset(&S, 0, sizeof S);
    S.p = p;
    S.target = target;
    S.with = with;
    memo_init(&S.memo, NULL);
    r = subst_rec(&S, e);
    memo_free(&S.memo);
    return r;
}

Expr *expr_subst_map(ExprPool *p, Expr *e, Expr **map, int nvars)
{
    Subst S;
    Expr *r;
    memset(&S, 0, sizeof S);
    S.p = p;
    S.map = map;
    S.nvars = nvars;
    memo_init(&S.memo, NULL);
    r = subst_rec(&S, e);
    memo_free(&S.memo);
    return r;
}

/* ------------------------------------------------------------- evaluation */

typedef struct Eval {
    const double *vars;
    double t;
    ExprTableEval tab;
    void *ctx;
    Memo memo;                                    /* node -> value (d) */
} Eval;

static double eval_rec(Eval *E, const Expr *e)
{
    double v[3], r;
    MemoSlot *m;
    int i;
    switch (e->kind) {
    case EX_NUM: return e->num;
    case EX_VAR: case EX_PRE: return E->vars[e->var];
    case EX_TIME: return E->t;
    default: break;
    }
    if ((m = memo_find(&E->memo, node_key(e))) != NULL)
        return m->d;
    /* the branches of an if are evaluated only when taken, as in C */
    if (e->kind == EX_IF) {
        r = eval_rec(E, e->a[0]) != 0 ? eval_rec(E, e->a[1]) : eval_rec(E, e->a[2]);
        memo_put(&E->memo, node_key(e))->d = r;
        return r;
    }
    for (i = 0; i < e->nargs; i++)
        v[i] = eval_rec(E, e->a[i]);
    switch (e->kind) {
    case EX_NEG: r = -v[0]; break;
    case EX_NOT: r = v[0] == 0; break;
    case EX_CALL: r = apply_fn((BuiltinFn)e->fn, v); break;
    case EX_TABLE1: case EX_TABLE1D:
    case EX_TABLE2: case EX_TABLE2DX: case EX_TABLE2DY:
        r = E->tab ? E->tab(E->ctx, e, v[0], e->nargs > 1 ? v[1] : 0) : NAN;
        break;
    default: r = apply_binary(e->kind, v[0], v[1]); break;
    }
    memo_put(&E->memo, node_key(e))->d = r;
    return r;
}

double expr_eval_tab(const Expr *e, const double *vars, double t, ExprTableEval tab, void *ctx)
{
    Eval E;
    double r;
    E.vars = vars;
    E.t = t;
    E.tab = tab;
    E.ctx = ctx;
    memo_init(&E.memo, NULL);
    r = eval_rec(&E, e);
    memo_free(&E.memo);
    return r;
}

double expr_eval(const Expr *e, const double *vars, double t)
{
    return expr_eval_tab(e, vars, t, NULL, NULL);
}

static int is_closed_rec(Memo *seen, const Expr *e)
{
    int i;
    switch (e->kind) {
    case EX_NUM: return 1;
    case EX_VAR: case EX_PRE: case EX_TIME:
    case EX_TABLE1: case EX_TABLE1D: case EX_TABLE2: case EX_TABLE2DX: case EX_TABLE2DY:
        return 0;
    default: break;
    }
    if (!memo_add(seen, node_key(e)))
        return 1;
    for (i = 0; i < e->nargs; i++)
        if (!is_closed_rec(seen, e->a[i]))
            return 0;
    return 1;
}

int expr_const_value(const Expr *e, double *out)
{
    Memo seen;
    int closed;
    if (e->kind == EX_NUM) {
        *out = e->num;
        return 1;
    }
    /* folding left only non-finite number subtrees; evaluate them */
    memo_init(&seen, NULL);
    closed = is_closed_rec(&seen, e);
    memo_free(&seen);
    if (closed)
        *out = expr_eval(e, NULL, 0);
    return closed;
}

/* ---------------------------------------------------------------- linearity */

typedef struct Lin {
    int ok;                                       /* e = c*var + r with c, r free of var */
    int dep;                                      /* e mentions var at all */
    Expr *c, *r;
} Lin;

typedef struct LinCtx {
    ExprPool *p;
    int var;
    Memo memo;                                    /* node -> i: ok | dep<<1, e1: c, e2: r */
} LinCtx;

/* A factor that does not vary with var: free of it, or affine with a zero
   coefficient (such as (x + 1) - x); its var-free value is .r. */
static int lin_free(Lin x)
{
    return x.ok && (!x.dep || expr_is_num(x.c, 0));
}

static Lin lin_rec(LinCtx *L, Expr *e)
{
    ExprPool *p = L->p;
    Lin r, k[3];
    Expr *kr[3];
    MemoSlot *m;
    int i, dep = 0, ok = 1, allfree = 1;
    r.ok = 1;
    r.dep = 0;
    r.c = expr_num(p, 0);
    r.r = e;
    if (e->kind == EX_VAR && e->var == L->var) {
        r.dep = 1;
        r.c = expr_num(p, 1);
        r.r = expr_num(p, 0);
        return r;
    }
    if (e->nargs == 0)
        return r;
    if ((m = memo_find(&L->memo, node_key(e))) != NULL) {
        r.ok = m->i & 1;
        r.dep = (m->i >> 1) & 1;
        r.c = m->e1;
        r.r = m->e2;
        return r;
    }
    for (i = 0; i < e->nargs; i++) {
        k[i] = lin_rec(L, e->a[i]);
        kr[i] = k[i].r;
        dep |= k[i].dep;
        ok &= k[i].ok;
        allfree &= lin_free(k[i]);
    }
    if (!dep) {
        /* free of var: e = 0*var + e */
    } else if (!ok) {
        r.ok = 0;
        r.dep = 1;
    } else if (allfree) {
        /* no child varies with var: e = 0*var + e(children's free values) */
        r.dep = 1;
        r.r = expr_rebuild(p, e, kr);
    } else {
        r.dep = 1;
        switch (e->kind) {
        case EX_NEG:
            /* -(c*v + r) = (-c)*v + (-r) */
            r.c = expr_neg(p, k[0].c);
            r.r = expr_neg(p, k[0].r);
            break;
        case EX_ADD:
            /* (c1*v + r1) + (c2*v + r2) = (c1 + c2)*v + (r1 + r2) */
            r.c = expr_add(p, k[0].c, k[1].c);
            r.r = expr_add(p, k[0].r, k[1].r);
            break;
        case EX_SUB:
            /* (c1*v + r1) - (c2*v + r2) = (c1 - c2)*v + (r1 - r2) */
            r.c = expr_sub(p, k[0].c, k[1].c);
            r.r = expr_sub(p, k[0].r, k[1].r);
            break;
        case EX_MUL:
            /* a*(c*v + r) = (a*c)*v + a*r, one factor free of var */
            if (lin_free(k[0])) {
                r.c = expr_mul(p, k[0].r, k[1].c);
                r.r = expr_mul(p, k[0].r, k[1].r);
            } else if (lin_free(k[1])) {
                r.c = expr_mul(p, k[0].c, k[1].r);
                r.r = expr_mul(p, k[0].r, k[1].r);
            } else {
                r.ok = 0;
            }
            break;
        case EX_DIV:
            /* (c*v + r)/b = (c/b)*v + r/b, b free of var */
            if (lin_free(k[1])) {
                r.c = expr_div(p, k[0].c, k[1].r);
                r.r = expr_div(p, k[0].r, k[1].r);
            } else {
                r.ok = 0;
            }
            break;
        case EX_IF:
            /* if q then c1*v + r1 else c2*v + r2
               = (if q then c1 else c2)*v + (if q then r1 else r2), q free of var */
            if (lin_free(k[0])) {
                r.c = expr_if(p, k[0].r, k[1].c, k[2].c);
                r.r = expr_if(p, k[0].r, k[1].r, k[2].r);
            } else {
                r.ok = 0;
            }
            break;
        default:
            /* var inside a power, function, table, relation or logic */
            r.ok = 0;
            break;
        }
    }
    m = memo_put(&L->memo, node_key(e));
    m->i = r.ok | (r.dep << 1);
    m->e1 = r.c;
    m->e2 = r.r;
    return r;
}

int expr_linear(ExprPool *p, Expr *e, int var, Expr **coef, Expr **rest)
{
    LinCtx L;
    Lin r;
    L.p = p;
    L.var = var;
    memo_init(&L.memo, NULL);
    r = lin_rec(&L, e);
    memo_free(&L.memo);
    /* verify: the split must leave var out of both parts */
    if (!r.ok || expr_depends(r.c, var) || expr_depends(r.r, var))
        return 0;
    *coef = r.c;
    *rest = r.r;
    return 1;
}

/* ---------------------------------------------------------- differentiation */

typedef struct Diff {
    ExprPool *p;
    int var;
    int secant;                                   /* tanh by its secant through 0 (expr_diff_secant) */
    Memo memo;                                    /* node -> derivative (e1) */
} Diff;

static Expr *diff_rec(Diff *D, Expr *e);

static Expr *diff_call(Diff *D, Expr *e)
{
    ExprPool *p = D->p;
    Expr *u = e->a[0], *du = diff_rec(D, u), *one = expr_num(p, 1);
    Expr *v, *dv;
    switch ((BuiltinFn)e->fn) {
    case FN_SQRT:
        /* d sqrt(u) = du/(2*sqrt(u)) */
        return expr_div(p, du, expr_mul(p, expr_num(p, 2), e));
    case FN_EXP:
        /* d exp(u) = exp(u)*du */
        return expr_mul(p, e, du);
    case FN_LOG:
        /* d log(u) = du/u */
        return expr_div(p, du, u);
    case FN_SIN:
        /* d sin(u) = cos(u)*du */
        return expr_mul(p, expr_call1(p, FN_COS, u), du);
    case FN_COS:
        /* d cos(u) = -sin(u)*du */
        return expr_mul(p, expr_neg(p, expr_call1(p, FN_SIN, u)), du);
    case FN_TAN:
        /* d tan(u) = (1 + tan(u)^2)*du */
        return expr_mul(p, expr_add(p, one, expr_pow(p, e, expr_num(p, 2))), du);
    case FN_TANH:
        if (D->secant)
            /* tanh(u)/u, 1 at u = 0 */
            return expr_mul(p, expr_if(p, expr_binary(p, EX_EQ, u, expr_num(p, 0)), one, expr_div(p, e, u)), du);
        /* d tanh(u) = (1 - tanh(u)^2)*du */
        return expr_mul(p, expr_sub(p, one, expr_pow(p, e, expr_num(p, 2))), du);
    case FN_ATAN:
        /* d atan(u) = du/(1 + u^2) */
        return expr_div(p, du, expr_add(p, one, expr_pow(p, u, expr_num(p, 2))));
    case FN_ATAN2:
        /* d atan2(y, x) = (x*dy - y*dx)/(x^2 + y^2) */
        v = e->a[1];
        dv = diff_rec(D, v);
        return expr_div(p, expr_sub(p, expr_mul(p, v, du), expr_mul(p, u, dv)),
                        expr_add(p, expr_pow(p, v, expr_num(p, 2)), expr_pow(p, u, expr_num(p, 2))));
    case FN_ABS:
        /* d abs(u) = sign(u)*du */
        return expr_mul(p, expr_call1(p, FN_SIGN, u), du);
    case FN_SIGN:
        /* d sign(u) = 0 (piecewise constant) */
        return expr_num(p, 0);
    case FN_MIN:
        /* d min(a, b) = if a < b then da else db */
        v = e->a[1];
        return expr_if(p, expr_binary(p, EX_LT, u, v), du, diff_rec(D, v));
    case FN_MAX:
        /* d max(a, b) = if a > b then da else db */
        v = e->a[1];
        return expr_if(p, expr_binary(p, EX_GT, u, v), du, diff_rec(D, v));
    default:
        INTERNAL("diff_call: fn %d", e->fn);
    }
}

static Expr *diff_node(Diff *D, Expr *e)
{
    ExprPool *p = D->p;
    Expr *a = e->a[0], *b = e->a[1];
    Expr *da, *db;
    switch (e->kind) {
    case EX_NEG:
        /* d(-u) = -du */
        return expr_neg(p, diff_rec(D, a));
    case EX_ADD:
        /* d(u + v) = du + dv */
        return expr_add(p, diff_rec(D, a), diff_rec(D, b));
    case EX_SUB:
        /* d(u - v) = du - dv */
        return expr_sub(p, diff_rec(D, a), diff_rec(D, b));
    case EX_MUL:
        /* d(u*v) = du*v + u*dv */
        return expr_add(p, expr_mul(p, diff_rec(D, a), b), expr_mul(p, a, diff_rec(D, b)));
    case EX_DIV:
        /* d(u/v) = du/v - u*dv/v^2 */
        da = diff_rec(D, a);
        db = diff_rec(D, b);
        return expr_sub(p, expr_div(p, da, b),
                        expr_div(p, expr_mul(p, a, db), expr_pow(p, b, expr_num(p, 2))));
    case EX_POW:
        da = diff_rec(D, a);
        db = diff_rec(D, b);
        if (expr_is_num(db, 0)) {
            if (a->kind == EX_DIV && expr_is_num(diff_rec(D, a->a[0]), 0)) {
                /* u = k/w: d(u^n) = n*u^n*(-dw/w), which reuses u^n instead of
                   a second power (the bulk modulus of eq. 2.22), and is
                   finite wherever u is */
                Expr *w = a->a[1];
                return expr_neg(p, expr_mul(p, expr_mul(p, b, e), expr_div(p, diff_rec(D, w), w)));
            }
            /* d(u^n) = n*u^(n - 1)*du, n constant in var */
            return expr_mul(p, expr_mul(p, b, expr_pow(p, a, expr_sub(p, b, expr_num(p, 1)))), da);
        }
        /* d(u^v) = u^v*(dv*log(u) + v*du/u) */
        return expr_mul(p, e, expr_add(p, expr_mul(p, db, expr_call1(p, FN_LOG, a)),
                                       expr_div(p, expr_mul(p, b, da), a)));
    case EX_LT: case EX_LE: case EX_GT: case EX_GE: case EX_EQ: case EX_NE:
    case EX_AND: case EX_OR: case EX_NOT:
        /* d(relation) = d(logic) = 0 (piecewise constant) */
        return expr_num(p, 0);
    case EX_IF:
        /* d(if c then u else v) = if c then du else dv, c held constant */
        return expr_if(p, a, diff_rec(D, b), diff_rec(D, e->a[2]));
    case EX_CALL:
        return diff_call(D, e);
    case EX_TABLE1:
        /* d table(u) = table'(u)*du */
        return expr_mul(p, expr_table(p, EX_TABLE1D, e->table, a, NULL), diff_rec(D, a));
    case EX_TABLE2:
        /* d table(u, v) = table_x(u, v)*du + table_y(u, v)*dv */
        return expr_add(p, expr_mul(p, expr_table(p, EX_TABLE2DX, e->table, a, b), diff_rec(D, a)),
                        expr_mul(p, expr_table(p, EX_TABLE2DY, e->table, a, b), diff_rec(D, b)));
    case EX_TABLE1D: case EX_TABLE2DX: case EX_TABLE2DY:
        /* d(slope of a piecewise-linear table) = 0 */
        return expr_num(p, 0);
    default:
        INTERNAL("diff_node: kind %d", (int)e->kind);
    }
}

static Expr *diff_rec(Diff *D, Expr *e)
{
    MemoSlot *m;
    Expr *r;
    if (e->nargs == 0) {
        /* dv/dv = 1, dw/dv = 0; d(number) = d(time) = d(pre(w)) = 0 */
        return expr_num(D->p, e->kind == EX_VAR && e->var == D->var ? 1 : 0);
    }
    if ((m = memo_find(&D->memo, node_key(e))) != NULL)
        return m->e1;
    r = diff_node(D, e);
    memo_put(&D->memo, node_key(e))->e1 = r;
    return r;
}

static Expr *diff_with(ExprPool *p, Expr *e, int var, int secant)
{
    Diff D;
    Expr *r;
    D.p = p;
    D.var = var;
    D.secant = secant;
    memo_init(&D.memo, NULL);
    r = diff_rec(&D, e);
    memo_free(&D.memo);
    return r;
}

Expr *expr_diff(ExprPool *p, Expr *e, int var)
{
    return diff_with(p, e, var, 0);
}

Expr *expr_diff_secant(ExprPool *p, Expr *e, int var)
{
    return diff_with(p, e, var, 1);
}

/* ----------------------------------------------------------------- printing */

typedef struct Printer {
    FILE *f;
    ExprNamer name;                               /* or NULL: default names */
    void *ctx;
    const char *real;                             /* C: "double" or "float" */
    int single;                                   /* C: real is float */
    CseSet *cse;                                  /* C: temporaries to refer to, or NULL */
    const Expr *skip;                             /* C: node being defined, printed in full */
} Printer;

/* Default names when no namer is given: v3, pre(v3), time; tables as
   table3(..), table3_d(..), table3_dx(..), table3_dy(..) with the arguments
   in the printer's own dialect. */
static void default_name(FILE *f, const Expr *e)
{
    switch (e->kind) {
    case EX_VAR: fprintf(f, "v%d", e->var); break;
    case EX_PRE: fprintf(f, "pre(v%d)", e->var); break;
    case EX_TIME: fputs("time", f); break;
    case EX_TABLE1: case EX_TABLE2: fprintf(f, "table%d", e->table); break;
    case EX_TABLE1D: fprintf(f, "table%d_d", e->table); break;
    case EX_TABLE2DX: fprintf(f, "table%d_dx", e->table); break;
    case EX_TABLE2DY: fprintf(f, "table%d_dy", e->table); break;
    default: INTERNAL("default_name: kind %d", (int)e->kind);
    }
}

/* A leaf, or a whole table call, through the namer. Returns 0 when there is
   no namer and a table's arguments are still to be printed by the caller. */
static int print_name(Printer *pr, const Expr *e)
{
    if (pr->name) {
        pr->name(pr->ctx, pr->f, e);
        return 1;
    }
    default_name(pr->f, e);
    return e->nargs == 0;
}

/* Shortest text that reads back as v (as float when single): integers
   below 1e15 without exponent, others with 15, 16 or 17 significant digits. */
static void num_text(char *buf, size_t n, double v, int single)
{
    int prec, last = single ? 9 : 17;
    if (v == floor(v) && fabs(v) < 1e15) {
        snprintf(buf, n, "%.0f", v);
        return;
    }
    for (prec = single ? 6 : 15; prec <= last; prec++) {
        double back;
        snprintf(buf, n, "%.*g", prec, v);
        back = strtod(buf, NULL);
        if (single ? (float)back == (float)v : back == v)
            return;
    }
}

/* Precedence levels, shared by both printers (C uses only some). */
enum { P_IF, P_OR, P_AND, P_REL, P_ADD, P_MUL, P_UNARY, P_POW, P_ATOM };

static int num_is_negative(double v)
{
    return v < 0 || (v == 0 && signbit(v));
}

static int infix_prec(const Expr *e)
{
    switch (e->kind) {
    case EX_NUM: return !isnan(e->num) && num_is_negative(e->num) ? P_UNARY : P_ATOM;
    case EX_IF: return P_IF;
    case EX_OR: return P_OR;
    case EX_AND: return P_AND;
    case EX_LT: case EX_LE: case EX_GT: case EX_GE: case EX_EQ: case EX_NE: return P_REL;
    case EX_ADD: case EX_SUB: return P_ADD;
    case EX_MUL: case EX_DIV: return P_MUL;
    case EX_NEG: case EX_NOT: return P_UNARY;
    case EX_POW: return P_POW;
    default: return P_ATOM;
    }
}

static const char *binary_op_text(ExprKind k)
{
    switch (k) {
    case EX_ADD: return " + ";
    case EX_SUB: return " - ";
    case EX_MUL: return "*";
    case EX_DIV: return "/";
    case EX_POW: return "^";
    case EX_LT: return " < ";
    case EX_LE: return " <= ";
    case EX_GT: return " > ";
    case EX_GE: return " >= ";
    case EX_EQ: return " == ";
    case EX_NE: return " != ";
    case EX_AND: return " && ";
    case EX_OR: return " || ";
    default: INTERNAL("binary_op_text: kind %d", (int)k);
    }
}

static void infix(Printer *pr, const Expr *e);

/* The bracket need of the left operand of a binary e of precedence prec:
   left-associative, except that ^ and relations do not chain. */
static int left_need(int prec)
{
    return prec == P_POW || prec == P_REL ? prec + 1 : prec;
}

/* Does the infix text of e begin with - or ! (so "a + -b*c" needs brackets)? */
static int infix_leads_with_sign(const Expr *e)
{
    int prec = infix_prec(e);
    if (prec == P_UNARY)
        return 1;
    if (e->kind >= EX_ADD && e->kind <= EX_OR && infix_prec(e->a[0]) >= left_need(prec))
        return infix_leads_with_sign(e->a[0]);
    return 0;
}

/* An operand that must bind at least as tightly as need. A right operand
   whose text starts with a sign is bracketed too: a - (-b), x*(-2), x^(-1),
   a + (-2*b). */
static void infix_operand(Printer *pr, const Expr *e, int need, int right)
{
    if (infix_prec(e) < need || (right && infix_leads_with_sign(e))) {
        fputc('(', pr->f);
        infix(pr, e);
        fputc(')', pr->f);
    } else {
        infix(pr, e);
    }
}

static void infix_args(Printer *pr, const Expr *e)
{
    int i;
    fputc('(', pr->f);
    for (i = 0; i < e->nargs; i++) {
        if (i)
            fputs(", ", pr->f);
        infix(pr, e->a[i]);
    }
    fputc(')', pr->f);
}

static void infix(Printer *pr, const Expr *e)
{
    char buf[64];
    int prec = infix_prec(e);
    switch (e->kind) {
    case EX_NUM:
        if (isnan(e->num))
            fputs("nan", pr->f);
        else if (isinf(e->num))
            fputs(e->num < 0 ? "-inf" : "inf", pr->f);
        else {
            num_text(buf, sizeof buf, e->num, 0);
            fputs(buf, pr->f);
        }
        break;
    case EX_VAR: case EX_PRE: case EX_TIME:
        print_name(pr, e);
        break;
    case EX_NEG: case EX_NOT:
        fputc(e->kind == EX_NEG ? '-' : '!', pr->f);
        infix_operand(pr, e->a[0], P_UNARY, 1);
        break;
    case EX_IF:
        fputs("if ", pr->f);
        infix_operand(pr, e->a[0], P_OR, 0);
        fputs(" then ", pr->f);
        infix_operand(pr, e->a[1], P_OR, 0);
        fputs(" else ", pr->f);
        infix_operand(pr, e->a[2], P_IF, 0);
        break;
    case EX_CALL:
        fputs(expr_fn_name((BuiltinFn)e->fn), pr->f);
        infix_args(pr, e);
        break;
    case EX_TABLE1: case EX_TABLE1D: case EX_TABLE2: case EX_TABLE2DX: case EX_TABLE2DY:
        if (!print_name(pr, e))
            infix_args(pr, e);
        break;
    default:
        /* binary: left-associative, except ^ which is always bracketed on
           both sides when nested; relations do not chain */
        infix_operand(pr, e->a[0], left_need(prec), 0);
        fputs(binary_op_text(e->kind), pr->f);
        infix_operand(pr, e->a[1], prec + 1, 1);
        break;
    }
}

/* Readable infix for dumps; the callback contract is in spoolc.h. */
void expr_print(FILE *f, const Expr *e, ExprNamer name, void *ctx)
{
    Printer pr;
    memset(&pr, 0, sizeof pr);
    pr.f = f;
    pr.name = name;
    pr.ctx = ctx;
    infix(&pr, e);
}

/* ------------------------------------------------------------------ C text */

/*
** C99 text for real = "double" or "float", warning-free under
** -std=c99 -Wall -Wextra -Werror -pedantic (and -Wfloat-conversion,
** -Wdouble-promotion for float):
** - numbers: shortest literal that reads back ("2.0", "0.1", "1e+20"; for
**   float the shortest that reads back as the same float, "0.1f");
**   non-finite ones as INFINITY, (-INFINITY), NAN from <math.h>;
** - math functions from <math.h>, f-suffixed for float (sqrtf); abs, min,
**   max as fabs, fmin, fmax; sign(x) as ((real)((x > 0.0) - (x < 0.0)));
** - x^2 (x*x), x^3 (x*x*x), x^-1 (1.0/x), x^-2 (1.0/(x*x)), x^0.5 sqrt(x),
**   other powers pow(x, y);
** - if as (c ? a : b); relations and logic as (a < b), (a && b), !a where a
**   truth value is wanted (if conditions, operands of && || !) and as
**   ((real)(a < b)) where a number is, so int arithmetic never happens;
** - brackets by C precedence, a sign-led right operand always bracketed;
** - variables, time and whole table calls through the ExprNamer.
*/

struct CseSet {
    Memo uses;                                    /* node -> i: parent edges, j: scope when emitted */
    int scope;                                    /* current scope number, from 1 */
    int outer;                                    /* the enclosing scope (cse_enter), or 0 */
    int last;                                     /* the largest scope number given out */
    ExprHeld held;                                /* relations read from memory, or NULL */
    void *held_ctx;
    ExprRecip recip;                              /* divisions printed as products, or NULL */
    void *recip_ctx;
    int stable;                                   /* name temporaries by content (cse_set_stable) */
    Memo names;                                   /* node -> i: its stable name, j: 1 if it has one */
    Memo taken;                                   /* stable names given out (key: name + 1) */
    Memo hashes;                                  /* node -> i: content hash, j: 1 once computed */
};

void cse_set_stable(CseSet *s, int on)
{
    s->stable = on;
}

void cse_set_held(CseSet *s, ExprHeld held, void *ctx)
{
    s->held = held;
    s->held_ctx = ctx;
}

void cse_set_recip(CseSet *s, ExprRecip recip, void *ctx)
{
    s->recip = recip;
    s->recip_ctx = ctx;
}

/* The slot of a relation the C code reads instead of computing, or -1. */
static int held_slot(const CseSet *s, const Expr *e)
{
    if (!s || !s->held || e->kind < EX_LT || e->kind > EX_NE)
        return -1;
    return s->held(s->held_ctx, e);
}

static int cse_emitted(const CseSet *s, const Expr *e)
{
    MemoSlot *m = memo_find(&s->uses, node_key(e));
    return m && (m->j == s->scope || (s->outer && m->j == s->outer));
}

/* In C, everything but + - * / and unary operators prints self-bracketed. */
static int c_prec(const Printer *pr, const Expr *e)
{
    if (pr->cse && e != pr->skip && cse_emitted(pr->cse, e))
        return P_ATOM;
    switch (e->kind) {
    case EX_NUM: return isfinite(e->num) && num_is_negative(e->num) ? P_UNARY : P_ATOM;
    case EX_ADD: case EX_SUB: return P_ADD;
    case EX_MUL: case EX_DIV: return P_MUL;
    case EX_NEG: case EX_NOT: return P_UNARY;
    default: return P_ATOM;                       /* x^2 prints as (x*x) or pow(x, 2) */
    }
}

static void cprint(Printer *pr, const Expr *e, int boolean);
static int c_swapped(Printer *pr, const Expr *e);
static void cse_print_name(const CseSet *s, FILE *f, const Expr *e);

/* Does the C text of e begin with - or !? Only + - * / print an operand
   first without brackets. */
static int c_leads_with_sign(const Printer *pr, const Expr *e)
{
    int prec = c_prec(pr, e);
    if (prec == P_UNARY)
        return 1;
    if ((prec == P_ADD || prec == P_MUL) && c_prec(pr, e->a[0]) >= prec)
        return c_leads_with_sign(pr, e->a[0]);
    return 0;
}

/* Same bracketing rule as infix_operand. A right operand starting with a
   sign is bracketed, which also keeps "- -x" from turning into "--x". */
static void c_operand(Printer *pr, const Expr *e, int need, int right, int boolean)
{
    if (c_prec(pr, e) < need || (right && c_leads_with_sign(pr, e))) {
        fputc('(', pr->f);
        cprint(pr, e, boolean);
        fputc(')', pr->f);
    } else {
        cprint(pr, e, boolean);
    }
}

static void c_fn(Printer *pr, const char *name)
{
    fputs(name, pr->f);
    if (pr->single)
        fputc('f', pr->f);
}

static void c_args(Printer *pr, const Expr *e)
{
    int i;
    fputc('(', pr->f);
    for (i = 0; i < e->nargs; i++) {
        if (i)
            fputs(", ", pr->f);
        cprint(pr, e->a[i], 0);
    }
    fputc(')', pr->f);
}

static void c_number(Printer *pr, double v)
{
    char buf[64];
    if (isnan(v)) {
        fputs("NAN", pr->f);
        return;
    }
    if (isinf(v)) {
        fputs(v < 0 ? "(-INFINITY)" : "INFINITY", pr->f);
        return;
    }
    num_text(buf, sizeof buf - 3, v, pr->single);
    if (!strpbrk(buf, ".eE"))
        strcat(buf, ".0");
    if (pr->single)
        strcat(buf, "f");
    fputs(buf, pr->f);
}

/* One factor of an expanded power: bracketed unless atomic. */
static void c_factor(Printer *pr, const Expr *x)
{
    c_operand(pr, x, P_ATOM, 1, 0);
}

/* x^2 = (x*x), x^3 = (x*x*x), x^-1 = (1.0/x), x^-2 = (1.0/(x*x)),
   x^0.5 = sqrt(x), otherwise pow(x, n) */
static void c_pow(Printer *pr, const Expr *e)
{
    const Expr *x = e->a[0], *n = e->a[1];
    double k = n->kind == EX_NUM ? n->num : 0;
    FILE *f = pr->f;
    if (n->kind != EX_NUM || !(k == 2 || k == 3 || k == -1 || k == -2 || k == 0.5)) {
        c_fn(pr, "pow");
        c_args(pr, e);
    } else if (k == 0.5) {
        c_fn(pr, "sqrt");
        fputc('(', f);
        cprint(pr, x, 0);
        fputc(')', f);
    } else if (k == 2 || k == 3) {
        fputc('(', f);
        c_factor(pr, x);
        fputc('*', f);
        c_factor(pr, x);
        if (k == 3) {
            fputc('*', f);
            c_factor(pr, x);
        }
        fputc(')', f);
    } else {
        fputc('(', f);
        c_number(pr, 1);
        fputc('/', f);
        if (k == -1) {
            c_factor(pr, x);
        } else {
            fputc('(', f);
            c_factor(pr, x);
            fputc('*', f);
            c_factor(pr, x);
            fputc(')', f);
        }
        fputc(')', f);
    }
}

/* A 0/1 int-valued C expression used as a number: ((double)(a < b)). */
static void c_cast_open(Printer *pr, int boolean)
{
    if (!boolean)
        fprintf(pr->f, "((%s)", pr->real);
}

static void c_cast_close(Printer *pr, int boolean)
{
    if (!boolean)
        fputc(')', pr->f);
}

static void c_call(Printer *pr, const Expr *e)
{
    FILE *f = pr->f;
    switch ((BuiltinFn)e->fn) {
    case FN_ABS: c_fn(pr, "fabs"); c_args(pr, e); break;
    case FN_MIN: c_fn(pr, "fmin"); c_args(pr, e); break;
    case FN_MAX: c_fn(pr, "fmax"); c_args(pr, e); break;
    case FN_SIGN:
        /* sign(x) = ((real)((x > 0) - (x < 0))) */
        fprintf(f, "((%s)((", pr->real);
        c_operand(pr, e->a[0], P_ADD, 0, 0);
        fputs(" > ", f);
        c_number(pr, 0);
        fputs(") - (", f);
        c_operand(pr, e->a[0], P_ADD, 0, 0);
        fputs(" < ", f);
        c_number(pr, 0);
        fputs(")))", f);
        break;
    default:
        c_fn(pr, expr_fn_name((BuiltinFn)e->fn));
        c_args(pr, e);
        break;
    }
}

/* boolean: the value is used as a truth value (if condition, && || ! operand),
   so relations need no conversion to real. */
static void cprint(Printer *pr, const Expr *e, int boolean)
{
    FILE *f = pr->f;
    int prec;
    if (pr->cse && e != pr->skip && cse_emitted(pr->cse, e)) {
        cse_print_name(pr->cse, f, e);
        return;
    }
    if (held_slot(pr->cse, e) >= 0) {             /* a held relation: its value in memory, 0 or 1 */
        fprintf(f, "d->rel_%d", held_slot(pr->cse, e));
        return;
    }
    prec = c_prec(pr, e);
    switch (e->kind) {
    case EX_NUM:
        c_number(pr, e->num);
        break;
    case EX_VAR: case EX_PRE: case EX_TIME:
        print_name(pr, e);
        break;
    case EX_NEG:
        fputc('-', f);
        c_operand(pr, e->a[0], P_UNARY, 1, 0);
        break;
    case EX_NOT:
        c_cast_open(pr, boolean);
        fputc('!', f);
        c_operand(pr, e->a[0], P_ATOM, 1, 1);
        c_cast_close(pr, boolean);
        break;
    case EX_ADD: case EX_SUB: case EX_MUL: case EX_DIV: {
        int sw = c_swapped(pr, e);
        const char *rc = e->kind == EX_DIV && pr->cse && pr->cse->recip ? pr->cse->recip(pr->cse->recip_ctx, e->a[1])
                                                                        : NULL;
        if (rc) {                                 /* a / c as a*(1/c): the same precedence, a product */
            c_operand(pr, e->a[0], prec, 0, 0);
            fprintf(f, "*%s", rc);
            break;
        }
        c_operand(pr, e->a[sw], prec, 0, 0);
        fputs(binary_op_text(e->kind), f);
        c_operand(pr, e->a[1 - sw], prec + 1, 1, 0);
        break;
    }
    case EX_POW:
        c_pow(pr, e);
        break;
    case EX_LT: case EX_LE: case EX_GT: case EX_GE: case EX_EQ: case EX_NE: {
        int sw = c_swapped(pr, e);
        c_cast_open(pr, boolean);
        fputc('(', f);
        c_operand(pr, e->a[sw], P_ADD, 0, 0);
        fputs(binary_op_text(e->kind), f);
        c_operand(pr, e->a[1 - sw], P_ADD, 0, 0);
        fputc(')', f);
        c_cast_close(pr, boolean);
        break;
    }
    case EX_AND: case EX_OR: {
        int sw = c_swapped(pr, e);
        c_cast_open(pr, boolean);
        fputc('(', f);
        c_operand(pr, e->a[sw], P_ATOM, 0, 1);
        fputs(binary_op_text(e->kind), f);
        c_operand(pr, e->a[1 - sw], P_ATOM, 0, 1);
        fputc(')', f);
        c_cast_close(pr, boolean);
        break;
    }
    case EX_IF:
        fputc('(', f);
        c_operand(pr, e->a[0], P_ATOM, 0, 1);
        fputs(" ? ", f);
        c_operand(pr, e->a[1], P_ADD, 0, 0);
        fputs(" : ", f);
        c_operand(pr, e->a[2], P_ADD, 0, 0);
        fputc(')', f);
        break;
    case EX_CALL:
        c_call(pr, e);
        break;
    case EX_TABLE1: case EX_TABLE1D: case EX_TABLE2: case EX_TABLE2DX: case EX_TABLE2DY:
        if (!print_name(pr, e))
            c_args(pr, e);
        break;
    default:
        INTERNAL("cprint: kind %d", (int)e->kind);
    }
}

static void c_printer(Printer *pr, FILE *f, ExprNamer name, void *ctx, const char *real, CseSet *cse)
{
    memset(pr, 0, sizeof *pr);
    pr->f = f;
    pr->name = name;
    pr->ctx = ctx;
    pr->real = real ? real : "double";
    pr->single = strcmp(pr->real, "float") == 0;
    pr->cse = cse;
}

void expr_print_c(FILE *f, const Expr *e, ExprNamer name, void *ctx, const char *real)
{
    Printer pr;
    c_printer(&pr, f, name, ctx, real, NULL);
    cprint(&pr, e, 0);
}

/* ---------------------------------------------------------------------- CSE */

CseSet *cse_new(Arena *a)
{
    CseSet *s = arena_alloc(a, sizeof *s);
    memo_init(&s->uses, a);
    memo_init(&s->names, a);
    memo_init(&s->taken, a);
    memo_init(&s->hashes, a);
    s->scope = s->last = 1;
    return s;
}

/* Numbers, variables, time, pre(v) and their negations are cheaper to
   repeat than to name. */
static int cse_trivial(const Expr *e)
{
    if (e->kind == EX_NEG)
        e = e->a[0];
    return e->nargs == 0;
}

/* How many times the C text of e prints child i: the base of x^2 and the
   argument of sign(x) appear more than once, so they deserve a temporary
   even with a single parent. */
static int cse_weight(const Expr *e, int i)
{
    if (e->kind == EX_POW && i == 0 && e->a[1]->kind == EX_NUM) {
        double k = e->a[1]->num;
        if (k == 2 || k == -2)
            return 2;
        if (k == 3)
            return 3;
    }
    if (e->kind == EX_CALL && e->fn == FN_SIGN)
        return 2;
    return 1;
}

static void cse_count(CseSet *s, const Expr *e, int w)
{
    MemoSlot *m;
    int i, fresh;
    if (cse_trivial(e))
        return;
    fresh = memo_find(&s->uses, node_key(e)) == NULL;
    m = memo_put(&s->uses, node_key(e));
    m->i += w;
    if (!fresh || held_slot(s, e) >= 0)           /* a held relation's operands are not computed */
        return;
    for (i = 0; i < e->nargs; i++)
        cse_count(s, e->a[i], cse_weight(e, i));
}

void cse_add_root(CseSet *s, Expr *e)
{
    cse_count(s, e, 1);
}

static unsigned fnv(unsigned h, const void *p, size_t n)
{
    const unsigned char *c = p;
    for (; n; n--, c++)
        h = (h ^ *c) * 16777619u;
    return h;
}

/* A hash of what e computes, from its C text rather than node ids: the
   kind, function, table and number of each node and the names the namer
   prints for variables, time and pre(). An edit elsewhere in the model
   renumbers nodes but leaves it alone. */
static unsigned cse_content_hash(CseSet *s, Printer *pr, const Expr *e)
{
    MemoSlot *m = memo_find(&s->hashes, node_key(e));
    unsigned h = 2166136261u;
    int i, k = (int)e->kind;
    if (m && m->j)
        return (unsigned)m->i;
    h = fnv(h, &k, sizeof k);
    if (e->kind == EX_NUM)
        h = fnv(h, &e->num, sizeof e->num);
    else if (e->kind == EX_CALL)
        h = fnv(h, &e->fn, sizeof e->fn);
    else if (e->kind >= EX_TABLE1 && e->kind <= EX_TABLE2DY)
        h = fnv(h, &e->table, sizeof e->table);
    else if (e->nargs == 0) {                     /* variable, pre(), time: as printed */
        char *text = NULL;
        size_t len = 0;
        FILE *mf = open_memstream(&text, &len), *saved = pr->f;
        if (!mf)
            INTERNAL("open_memstream failed");
        pr->f = mf;
        print_name(pr, e);
        pr->f = saved;
        if (fclose(mf) != 0)
            INTERNAL("open_memstream failed");
        h = fnv(h, text, len);
        free(text);
    }
    if (e->nargs == 2 && is_commutative(e->kind)) {
        /* the operands in the order the C is printed in (c_swapped) */
        unsigned c0 = cse_content_hash(s, pr, e->a[0]), c1 = cse_content_hash(s, pr, e->a[1]);
        unsigned lo = c0 < c1 ? c0 : c1, hi = c0 < c1 ? c1 : c0;
        h = fnv(h, &lo, sizeof lo);
        h = fnv(h, &hi, sizeof hi);
    } else
        for (i = 0; i < e->nargs; i++) {
            unsigned c = cse_content_hash(s, pr, e->a[i]);
            h = fnv(h, &c, sizeof c);
        }
    m = memo_put(&s->hashes, node_key(e));
    m->i = (int)h;
    m->j = 1;
    return h;
}

/* The name of a temporary: t<id>, or in stable mode t_<6 hex digits of its
   content hash> (rehashed while taken by another node). */
static void cse_name(CseSet *s, Printer *pr, const Expr *e)
{
    MemoSlot *m;
    unsigned h;
    if (!s->stable) {
        m = memo_find(&s->names, node_key(e));
        if (m)
            m->j = 0;
        return;
    }
    m = memo_find(&s->names, node_key(e));
    if (m && m->j == 1)
        return;
    h = cse_content_hash(s, pr, e) & 0xffffffu;
    while (memo_find(&s->taken, (uintptr_t)h + 1))
        h = (h * 16777619u + 1u) & 0xffffffu;
    memo_put(&s->taken, (uintptr_t)h + 1);
    m = memo_put(&s->names, node_key(e));
    m->i = (int)h;
    m->j = 1;
}

static void cse_print_name(const CseSet *s, FILE *f, const Expr *e)
{
    MemoSlot *m = memo_find(&s->names, node_key(e));
    if (m && m->j == 1)
        fprintf(f, "t_%06x", (unsigned)m->i);
    else
        fprintf(f, "t%d", e->id);
}

/* 1 when the two operands of commutative e are printed swapped: with
   stable names (cse_set_stable), in the order of their content hashes, not
   of their node ids (the canonical order of expr_binary), so the text does
   not depend on which node the compiler happened to build first (the
   verification's schedules before the emitter); numbers stay first. a+b
   and b+a, a*b and b*a are the same double, so only the text changes. */
static int c_swapped(Printer *pr, const Expr *e)
{
    if (!pr->cse || !pr->cse->stable || e->nargs != 2 || !is_commutative(e->kind) || e->a[0]->kind == EX_NUM ||
        e->a[1]->kind == EX_NUM)
        return 0;
    return cse_content_hash(pr->cse, pr, e->a[1]) < cse_content_hash(pr->cse, pr, e->a[0]);
}

static void cse_emit_rec(CseSet *s, Printer *pr, Memo *seen, const Expr *e, const char *indent)
{
    MemoSlot *m;
    int i;
    if (cse_trivial(e) || cse_emitted(s, e) || !memo_add(seen, node_key(e)) || held_slot(s, e) >= 0)
        return;
    /* operands first: a temporary is declared after those it uses; in the
       order they are printed in */
    for (i = 0; i < e->nargs; i++)
        cse_emit_rec(s, pr, seen, e->a[c_swapped(pr, e) && i < 2 ? 1 - i : i], indent);
    m = memo_find(&s->uses, node_key(e));
    if (m && m->i >= 2) {
        cse_name(s, pr, e);
        fprintf(pr->f, "%sconst %s ", indent, pr->real);
        cse_print_name(s, pr->f, e);
        fputs(" = ", pr->f);
        pr->skip = e;
        cprint(pr, e, 0);
        pr->skip = NULL;
        fputs(";\n", pr->f);
        m->j = s->scope;                          /* no memo_put since the find: m is valid */
    }
}

void cse_emit_needed(CseSet *s, FILE *f, const Expr *e, ExprNamer name, void *ctx,
                     const char *indent, const char *real)
{
    Printer pr;
    Memo seen;
    c_printer(&pr, f, name, ctx, real, s);
    memo_init(&seen, NULL);
    cse_emit_rec(s, &pr, &seen, e, indent ? indent : "");
    memo_free(&seen);
}

void cse_print_c(CseSet *s, FILE *f, const Expr *e, ExprNamer name, void *ctx, const char *real)
{
    Printer pr;
    c_printer(&pr, f, name, ctx, real, s);
    cprint(&pr, e, 0);
}

void cse_reset_scope(CseSet *s)
{
    s->scope = ++s->last;
}

int cse_enter(CseSet *s)
{
    int saved = s->outer;
    s->outer = s->scope;
    s->scope = ++s->last;
    return saved;
}

void cse_leave(CseSet *s, int saved)
{
    s->scope = s->outer;
    s->outer = saved;
}
