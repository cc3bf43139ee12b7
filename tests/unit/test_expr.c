/*
** test_expr.c: unit tests of the expression DAG (compiler/expr.c).
** Hash-consing, simplification, derivatives against finite differences, linearity, printers, CSE.
*/
#include "spoolc.h"
#include "check.h"

#include <stdlib.h>

enum { X, Y, Z, W, NV };                          /* test variables */

static Arena *arena;
static ExprPool *P;

/* ------------------------------------------------------------- helpers */

static Expr *num(double v) { return expr_num(P, v); }
static Expr *var(int v) { return expr_var(P, v); }
static Expr *add(Expr *a, Expr *b) { return expr_add(P, a, b); }
static Expr *sub(Expr *a, Expr *b) { return expr_sub(P, a, b); }
static Expr *mul(Expr *a, Expr *b) { return expr_mul(P, a, b); }
static Expr *dvd(Expr *a, Expr *b) { return expr_div(P, a, b); }
static Expr *neg(Expr *a) { return expr_neg(P, a); }
static Expr *pw(Expr *a, Expr *b) { return expr_binary(P, EX_POW, a, b); }
static Expr *bin(ExprKind k, Expr *a, Expr *b) { return expr_binary(P, k, a, b); }
static Expr *not_(Expr *a) { return expr_unary(P, EX_NOT, a); }
static Expr *ife(Expr *c, Expr *t, Expr *e) { return expr_if(P, c, t, e); }
static Expr *fn1(BuiltinFn f, Expr *a) { return expr_call(P, f, 1, &a); }
static Expr *fn2(BuiltinFn f, Expr *a, Expr *b)
{
    Expr *v[2];
    v[0] = a;
    v[1] = b;
    return expr_call(P, f, 2, v);
}

/* ctx: NULL for readable text, a CseSet for C with temporaries, or
   &plain_c for C without. Tables print their whole call, data first as the
   emitter does: tab3(x), or tab3_d(T3, x) in C. */
static int plain_c;

static void namer(void *ctx, FILE *f, const Expr *e)
{
    static const char *const names[NV] = {"x", "y", "z", "w"};
    static const char *const suffix[] = {"", "_d", "", "_dx", "_dy"};   /* from EX_TABLE1 on */
    int i;
    switch (e->kind) {
    case EX_VAR: fputs(names[e->var], f); return;
    case EX_PRE: fprintf(f, "pre(%s)", names[e->var]); return;
    case EX_TIME: fputs(ctx ? "t" : "time", f); return;
    default: break;
    }
    fprintf(f, "tab%d%s(", e->table, suffix[e->kind - EX_TABLE1]);
    if (ctx)
        fprintf(f, "T%d, ", e->table);
    for (i = 0; i < e->nargs; i++) {
        if (i)
            fputs(", ", f);
        if (!ctx)
            expr_print(f, e->a[i], namer, NULL);
        else if (ctx == &plain_c)
            expr_print_c(f, e->a[i], namer, ctx, "double");
        else
            cse_print_c(ctx, f, e->a[i], namer, ctx, "double");
    }
    fputc(')', f);
}

/* Text written to a FILE, in one of a few rotating buffers. */
static char bufs[8][4096];
static int nbuf;

static const char *slurp(FILE *f)
{
    char *b = bufs[nbuf++ % 8];
    size_t n;
    rewind(f);
    n = fread(b, 1, sizeof bufs[0] - 1, f);
    b[n] = '\0';
    fclose(f);
    return b;
}

static const char *str(const Expr *e)
{
    FILE *f = tmpfile();
    expr_print(f, e, namer, NULL);
    return slurp(f);
}

static const char *cstr(const Expr *e, const char *real)
{
    FILE *f = tmpfile();
    expr_print_c(f, e, namer, &plain_c, real);
    return slurp(f);
}

/* ------------------------------------------------------------ tables */

/* 1-D table: breakpoints and values; 2-D: z = tz[i][j] over tx x ty. */
static const double t1x[] = {0, 1, 2, 4}, t1z[] = {0, 2, 3, 1};
static const double t2x[] = {0, 1, 3}, t2y[] = {0, 2}, t2z[3][2] = {{0, 1}, {2, 5}, {-1, 3}};

static int seg(const double *bp, int n, double x, double *u)
{
    int i = 0;
    if (x <= bp[0]) {
        *u = 0;
        return 0;
    }
    if (x >= bp[n - 1]) {
        *u = 1;
        return n - 2;
    }
    while (x > bp[i + 1])
        i++;
    *u = (x - bp[i]) / (bp[i + 1] - bp[i]);
    return i;
}

static double table_eval(void *ctx, const Expr *e, double x, double y)
{
    double u, v, h, k;
    int i, j, clampx, clampy;
    (void)ctx;
    if (e->kind == EX_TABLE1 || e->kind == EX_TABLE1D) {
        i = seg(t1x, 4, x, &u);
        h = t1x[i + 1] - t1x[i];
        if (e->kind == EX_TABLE1D)
            return x <= t1x[0] || x >= t1x[3] ? 0 : (t1z[i + 1] - t1z[i]) / h;
        return t1z[i] + u * (t1z[i + 1] - t1z[i]);
    }
    clampx = x <= t2x[0] || x >= t2x[2];
    clampy = y <= t2y[0] || y >= t2y[1];
    i = seg(t2x, 3, x, &u);
    j = seg(t2y, 2, y, &v);
    h = t2x[i + 1] - t2x[i];
    k = t2y[j + 1] - t2y[j];
    switch (e->kind) {
    case EX_TABLE2:
        return (1 - u) * (1 - v) * t2z[i][j] + u * (1 - v) * t2z[i + 1][j] +
               (1 - u) * v * t2z[i][j + 1] + u * v * t2z[i + 1][j + 1];
    case EX_TABLE2DX:
        return clampx ? 0 : ((1 - v) * (t2z[i + 1][j] - t2z[i][j]) + v * (t2z[i + 1][j + 1] - t2z[i][j + 1])) / h;
    case EX_TABLE2DY:
        return clampy ? 0 : ((1 - u) * (t2z[i][j + 1] - t2z[i][j]) + u * (t2z[i + 1][j + 1] - t2z[i + 1][j])) / k;
    default:
        return NAN;
    }
}

static double ev(const Expr *e, const double *v)
{
    return expr_eval_tab(e, v, 0.5, table_eval, NULL);
}

/* d e / d var by expr_diff against a central difference at point pt. */
static void check_diff_at(const char *what, int line, Expr *e, int v, const double *pt)
{
    Expr *d = expr_diff(P, e, v);
    double lo[NV], hi[NV], h, fd, sym, tol;
    memcpy(lo, pt, sizeof lo);
    memcpy(hi, pt, sizeof hi);
    h = 1e-6 * (fabs(pt[v]) > 1 ? fabs(pt[v]) : 1);
    lo[v] -= h;
    hi[v] += h;
    fd = (ev(e, hi) - ev(e, lo)) / (2 * h);
    sym = ev(d, pt);
    tol = 1e-6 * (fabs(fd) > 1 ? fabs(fd) : 1);
    check_count++;
    if (!(fabs(fd - sym) <= tol)) {
        check_failures++;
        fprintf(stderr, "%s:%d: d(%s)/d%c at (%g, %g, %g): symbolic %.12g, finite difference %.12g\n",
                __FILE__, line, what, "xyzw"[v], pt[0], pt[1], pt[2], sym, fd);
        fprintf(stderr, "    derivative: %s\n", str(d));
    }
}

/* At several points away from kinks and breakpoints, for x and y. */
static const double points[][NV] = {
    {0.7, 1.3, 0.4, 2.0}, {1.9, 0.35, -0.8, 1.0}, {2.6, 1.75, 1.2, -0.5}, {0.3, 0.6, 2.2, 0.25},
};

static void check_diff(const char *what, int line, Expr *e)
{
    size_t i;
    for (i = 0; i < sizeof points / sizeof points[0]; i++) {
        check_diff_at(what, line, e, X, points[i]);
        check_diff_at(what, line, e, Y, points[i]);
    }
}
#define DIFF_OK(e) check_diff(#e, __LINE__, (e))

/* ------------------------------------------------------------ tests */

static void test_hash_consing(void)
{
    Expr *x = var(X), *y = var(Y);
    ASSERT(1, var(X) == x);
    ASSERT(1, num(2.5) == num(2.5));
    ASSERT(0, num(0.0) == num(-0.0));
    ASSERT(1, add(x, y) == add(x, y));
    ASSERT(1, add(x, y) == add(y, x));
    ASSERT(1, mul(x, y) == mul(y, x));
    ASSERT(1, bin(EX_EQ, x, y) == bin(EX_EQ, y, x));
    ASSERT(0, sub(x, y) == sub(y, x));
    ASSERT(0, bin(EX_LT, x, y) == bin(EX_LT, y, x));
    ASSERT(1, fn1(FN_SIN, x) == fn1(FN_SIN, x));
    ASSERT(0, fn1(FN_SIN, x) == fn1(FN_COS, x));
    ASSERT(1, expr_table(P, EX_TABLE1, 3, x, NULL) == expr_table(P, EX_TABLE1, 3, x, NULL));
    ASSERT(0, expr_table(P, EX_TABLE1, 3, x, NULL) == expr_table(P, EX_TABLE1, 4, x, NULL));
    ASSERT(1, expr_pre(P, X) == expr_pre(P, X));
    ASSERT(0, expr_pre(P, X) == x);
    ASSERT(1, expr_time(P) == expr_time(P));
    /* ids in creation order, numbers first in commutative operands */
    ASSERT(1, x->id < y->id);
    ASSERT(1, add(y, num(3))->a[0] == num(3));
    ASSERT(1, add(y, x)->a[0] == x);
    ASSERT(2, add(x, y)->nargs);
    ASSERT(0, x->nargs);
}

static void test_hash_growth(void)
{
    Expr *v[5000];
    int i, same = 1;
    for (i = 0; i < 5000; i++)
        v[i] = add(var(X), num(i + 1));
    for (i = 0; i < 5000; i++)
        same &= add(num(i + 1), var(X)) == v[i];
    ASSERT(1, same);
}

static void test_folding(void)
{
    Expr *x = var(X);
    ASSERT(1, add(num(2), num(3)) == num(5));
    ASSERT(1, sub(num(2), num(3)) == num(-1));
    ASSERT(1, mul(num(2), num(3)) == num(6));
    ASSERT(1, dvd(num(1), num(4)) == num(0.25));
    ASSERT(1, pw(num(2), num(10)) == num(1024));
    ASSERT(1, neg(num(2)) == num(-2));
    ASSERT(1, fn1(FN_SQRT, num(4)) == num(2));
    ASSERT(1, fn1(FN_EXP, num(0)) == num(1));
    ASSERT(1, fn1(FN_LOG, num(1)) == num(0));
    ASSERT(1, fn1(FN_SIN, num(0)) == num(0));
    ASSERT(1, fn1(FN_COS, num(0)) == num(1));
    ASSERT(1, fn1(FN_TAN, num(0)) == num(0));
    ASSERT(1, fn1(FN_TANH, num(0)) == num(0));
    ASSERT(1, fn1(FN_ATAN, num(1)) == num(atan(1.0)));
    ASSERT(1, fn2(FN_ATAN2, num(1), num(-1)) == num(atan2(1.0, -1.0)));
    ASSERT(1, fn1(FN_ABS, num(-3)) == num(3));
    ASSERT(1, fn1(FN_SIGN, num(-3)) == num(-1));
    ASSERT(1, fn1(FN_SIGN, num(0)) == num(0));
    ASSERT(1, fn2(FN_MIN, num(2), num(-3)) == num(-3));
    ASSERT(1, fn2(FN_MAX, num(2), num(-3)) == num(2));
    ASSERT(1, bin(EX_LT, num(1), num(2)) == num(1));
    ASSERT(1, bin(EX_LE, num(2), num(2)) == num(1));
    ASSERT(1, bin(EX_GT, num(1), num(2)) == num(0));
    ASSERT(1, bin(EX_GE, num(1), num(2)) == num(0));
    ASSERT(1, bin(EX_EQ, num(2), num(2)) == num(1));
    ASSERT(1, bin(EX_NE, num(2), num(2)) == num(0));
    ASSERT(1, bin(EX_AND, num(2), num(0)) == num(0));
    ASSERT(1, bin(EX_OR, num(2), num(0)) == num(1));
    ASSERT(1, not_(num(0)) == num(1));
    ASSERT(1, not_(num(3)) == num(0));
    ASSERT(1, ife(num(1), x, var(Y)) == x);
    ASSERT(1, ife(num(0), x, var(Y)) == var(Y));
    /* non-finite results stay as written */
    ASSERT(EX_DIV, dvd(num(1), num(0))->kind);
    ASSERT(EX_CALL, fn1(FN_LOG, num(-1))->kind);
    ASSERT(EX_CALL, fn1(FN_SQRT, num(-1))->kind);
    /* the symbolic x - x = 0 holds even for x = 1/0 (documented choice) */
    ASSERT(1, sub(dvd(num(1), num(0)), dvd(num(1), num(0))) == num(0));
    /* pure-number subtrees only: no reassociation */
    ASSERT_STR("2 + (3 + x)", str(add(num(2), add(num(3), x))));
}

static void test_identities(void)
{
    Expr *x = var(X), *y = var(Y), *z = var(Z), *zero = num(0), *one = num(1);
    Expr *c = bin(EX_LT, x, y);
    /* x + 0 = x, 0 + x = x, x - 0 = x, 0 - x = -x, x - x = 0 */
    ASSERT(1, add(x, zero) == x);
    ASSERT(1, add(zero, x) == x);
    ASSERT(1, sub(x, zero) == x);
    ASSERT(1, sub(zero, x) == neg(x));
    ASSERT(1, sub(x, x) == zero);
    ASSERT(1, sub(add(x, y), add(y, x)) == zero);
    /* x*1, 1*x, x*0, 0*x, x/1, 0/x */
    ASSERT(1, mul(x, one) == x);
    ASSERT(1, mul(one, x) == x);
    ASSERT(1, mul(x, zero) == zero);
    ASSERT(1, mul(zero, x) == zero);
    ASSERT(1, dvd(x, one) == x);
    ASSERT(1, dvd(zero, x) == zero);
    /* x^1, x^0, 1^x */
    ASSERT(1, pw(x, one) == x);
    ASSERT(1, pw(x, zero) == one);
    ASSERT(1, pw(one, x) == one);
    /* signs */
    ASSERT(1, neg(neg(x)) == x);
    ASSERT(EX_NEG, neg(x)->kind);
    ASSERT(1, mul(x, num(-1)) == neg(x));
    ASSERT(1, mul(num(-1), x) == neg(x));
    ASSERT(1, dvd(x, num(-1)) == neg(x));
    ASSERT(1, mul(neg(x), neg(y)) == mul(x, y));
    ASSERT(1, dvd(neg(x), neg(y)) == dvd(x, y));
    ASSERT(1, mul(num(2), neg(x)) == mul(num(-2), x));
    ASSERT(1, add(x, neg(y)) == sub(x, y));
    ASSERT(1, add(neg(y), x) == sub(x, y));
    ASSERT(1, sub(x, neg(y)) == add(x, y));
    ASSERT(1, add(x, num(-2)) == sub(x, num(2)));
    ASSERT(1, sub(x, num(-2)) == add(x, num(2)));
    ASSERT(1, sub(neg(x), neg(y)) == sub(y, x));
    ASSERT(1, add(x, neg(x)) == zero);
    /* if and logic */
    ASSERT(1, ife(c, z, z) == z);
    ASSERT(1, not_(not_(c)) == c);
    ASSERT(EX_NOT, not_(not_(x))->kind);        /* !!x is 0 or 1, not x */
    ASSERT(1, bin(EX_AND, zero, x) == zero);
    ASSERT(1, bin(EX_AND, x, zero) == zero);
    ASSERT(1, bin(EX_OR, one, x) == one);
    ASSERT(1, bin(EX_AND, one, c) == c);
    ASSERT(1, bin(EX_OR, zero, c) == c);
    ASSERT(EX_AND, bin(EX_AND, one, x)->kind);
    /* nothing distributed or expanded */
    ASSERT(EX_MUL, mul(x, add(y, z))->kind);
    ASSERT(EX_POW, pw(add(x, y), num(2))->kind);
}

static void test_fn_table(void)
{
    int n = 0;
    ASSERT(FN_ATAN2, expr_fn_lookup("atan2", &n));
    ASSERT(2, n);
    ASSERT(FN_SQRT, expr_fn_lookup("sqrt", &n));
    ASSERT(1, n);
    ASSERT(FN_MAX, expr_fn_lookup("max", &n));
    ASSERT(2, n);
    ASSERT(FN_SIGN, expr_fn_lookup("sign", &n));
    ASSERT(-1, expr_fn_lookup("pow", &n));
    ASSERT(-1, expr_fn_lookup("if", NULL));
    ASSERT_STR("abs", expr_fn_name(FN_ABS));
    ASSERT_STR("tanh", expr_fn_name(FN_TANH));
}

static void test_diff_rules(void)
{
    Expr *x = var(X), *y = var(Y), *z = var(Z);
    DIFF_OK(add(x, y));
    DIFF_OK(sub(x, mul(y, y)));
    DIFF_OK(neg(mul(x, y)));
    DIFF_OK(mul(x, y));
    DIFF_OK(mul(mul(x, y), x));
    DIFF_OK(dvd(x, y));
    DIFF_OK(dvd(num(3), add(x, y)));
    DIFF_OK(pw(x, num(3)));
    DIFF_OK(pw(x, num(2.5)));
    DIFF_OK(pw(x, num(-2)));
    DIFF_OK(pw(x, z));
    DIFF_OK(pw(x, y));
    DIFF_OK(pw(num(2), y));
    DIFF_OK(pw(add(x, num(1)), mul(x, y)));
    DIFF_OK(fn1(FN_SQRT, mul(x, y)));
    DIFF_OK(fn1(FN_EXP, mul(x, y)));
    DIFF_OK(fn1(FN_LOG, mul(x, y)));
    DIFF_OK(fn1(FN_SIN, mul(x, y)));
    DIFF_OK(fn1(FN_COS, mul(x, y)));
    DIFF_OK(fn1(FN_TAN, mul(x, y)));
    DIFF_OK(fn1(FN_TANH, mul(x, y)));
    DIFF_OK(fn1(FN_ATAN, mul(x, y)));
    DIFF_OK(fn2(FN_ATAN2, y, x));
    DIFF_OK(fn2(FN_ATAN2, mul(x, y), sub(x, num(2))));
    DIFF_OK(fn1(FN_ABS, sub(x, y)));
    DIFF_OK(fn1(FN_SIGN, sub(x, y)));
    DIFF_OK(mul(fn1(FN_SIGN, sub(x, y)), x));
    DIFF_OK(fn2(FN_MIN, mul(x, x), mul(num(3), y)));
    DIFF_OK(fn2(FN_MAX, mul(x, x), mul(num(3), y)));
    DIFF_OK(ife(bin(EX_LT, x, y), mul(x, x), mul(y, num(3))));
    DIFF_OK(add(bin(EX_GT, x, y), x));
    DIFF_OK(mul(bin(EX_AND, bin(EX_GT, x, num(0)), bin(EX_LT, y, num(5))), x));
    DIFF_OK(expr_table(P, EX_TABLE1, 0, mul(x, y), NULL));
    DIFF_OK(mul(expr_table(P, EX_TABLE1D, 0, x, NULL), y));
    DIFF_OK(expr_table(P, EX_TABLE2, 1, x, mul(y, num(0.5))));
    DIFF_OK(expr_table(P, EX_TABLE2, 1, mul(x, y), sub(y, num(0.3))));
    DIFF_OK(add(mul(expr_pre(P, Z), x), expr_time(P)));
}

/* The bulk modulus function of DESIGN.md, at the pressure x. */
static void test_diff_bulk_modulus(void)
{
    Expr *p = var(X), *beta0 = num(17000e5), *R = num(0.06), *pa = num(101325), *g = num(1.4);
    Expr *one = num(1), *ig = dvd(one, g);
    Expr *e = dvd(mul(beta0, add(one, mul(R, pw(dvd(pa, add(pa, p)), ig)))),
                  add(one, mul(dvd(mul(R, pw(pa, ig)), mul(g, pw(add(pa, p), dvd(add(g, one), g)))), beta0)));
    static const double pts[][NV] = {{1e5, 0, 0, 0}, {5e5, 0, 0, 0}, {3e6, 0, 0, 0}};
    size_t i;
    for (i = 0; i < sizeof pts / sizeof pts[0]; i++)
        check_diff_at("bulk_modulus", __LINE__, e, X, pts[i]);
}

static void test_diff_shapes(void)
{
    Expr *x = var(X), *y = var(Y), *c = bin(EX_LT, x, y);
    ASSERT_STR("x + x", str(expr_diff(P, mul(x, x), X)));
    ASSERT_STR("cos(x)", str(expr_diff(P, fn1(FN_SIN, x), X)));
    ASSERT_STR("-sin(x)", str(expr_diff(P, fn1(FN_COS, x), X)));
    ASSERT_STR("3*x^2", str(expr_diff(P, pw(x, num(3)), X)));
    ASSERT_STR("y*x^(y - 1)", str(expr_diff(P, pw(x, y), X)));
    ASSERT_STR("x^y*log(x)", str(expr_diff(P, pw(x, y), Y)));
    ASSERT_STR("sign(x)", str(expr_diff(P, fn1(FN_ABS, x), X)));
    ASSERT_STR("if x < y then 1 else 0", str(expr_diff(P, fn2(FN_MIN, x, y), X)));
    ASSERT_STR("if x > y then 0 else 1", str(expr_diff(P, fn2(FN_MAX, x, y), Y)));
    ASSERT_STR("if x < y then 2 else 3", str(expr_diff(P, ife(c, mul(num(2), x), mul(num(3), x)), X)));
    ASSERT_STR("tab2_d(x)", str(expr_diff(P, expr_table(P, EX_TABLE1, 2, x, NULL), X)));
    ASSERT_STR("tab2_dx(x, y)", str(expr_diff(P, expr_table(P, EX_TABLE2, 2, x, y), X)));
    ASSERT_STR("tab2_dy(x, y)", str(expr_diff(P, expr_table(P, EX_TABLE2, 2, x, y), Y)));
    ASSERT(1, expr_diff(P, fn1(FN_SIGN, x), X) == num(0));
    ASSERT(1, expr_diff(P, c, X) == num(0));
    ASSERT(1, expr_diff(P, expr_table(P, EX_TABLE1D, 2, x, NULL), X) == num(0));
    ASSERT(1, expr_diff(P, expr_pre(P, X), X) == num(0));
    ASSERT(1, expr_diff(P, expr_time(P), X) == num(0));
    ASSERT(1, expr_diff(P, num(4), X) == num(0));
    ASSERT(1, expr_diff(P, y, X) == num(0));
    ASSERT(1, expr_diff(P, x, X) == num(1));
    ASSERT(1, expr_diff(P, fn1(FN_SIN, y), X) == num(0));
}

/* e = coef*var + rest must hold numerically, with coef and rest free of var. */
static void check_linear(int line, Expr *e, int v, const char *coef_text, const char *rest_text)
{
    Expr *c = NULL, *r = NULL;
    size_t i;
    check_count++;
    if (!expr_linear(P, e, v, &c, &r)) {
        check_failures++;
        fprintf(stderr, "%s:%d: %s not found linear\n", __FILE__, line, str(e));
        return;
    }
    ASSERT(0, expr_depends(c, v));
    ASSERT(0, expr_depends(r, v));
    if (coef_text)
        ASSERT_STR(coef_text, str(c));
    if (rest_text)
        ASSERT_STR(rest_text, str(r));
    for (i = 0; i < sizeof points / sizeof points[0]; i++)
        ASSERT_NEAR(ev(e, points[i]), ev(c, points[i]) * points[i][v] + ev(r, points[i]), 1e-12);
}
#define LINEAR(e, v, c, r) check_linear(__LINE__, (e), (v), (c), (r))

static void test_linear(void)
{
    Expr *x = var(X), *y = var(Y), *z = var(Z), *c = NULL, *r = NULL;
    LINEAR(add(mul(num(3), x), y), X, "3", "y");
    LINEAR(x, X, "1", "0");
    LINEAR(y, X, "0", "y");
    LINEAR(neg(sub(x, num(2))), X, "-1", "2");
    LINEAR(dvd(x, y), X, "1/y", "0");
    LINEAR(mul(add(x, num(1)), add(y, num(2))), X, "2 + y", "2 + y");
    LINEAR(sub(add(num(1), x), x), X, "0", "1");
    LINEAR(mul(y, mul(x, num(2))), X, "2*y", "0");
    LINEAR(ife(bin(EX_GT, y, num(0)), mul(num(2), x), add(x, num(1))), X,
           "if y > 0 then 2 else 1", "if y > 0 then 0 else 1");
    LINEAR(add(fn1(FN_SIN, y), dvd(sub(z, x), fn1(FN_EXP, y))), X, "-1/exp(y)", "sin(y) + z/exp(y)");
    LINEAR(mul(fn1(FN_SIN, sub(add(x, num(1)), x)), x), X, "0.8414709848078965", "0");
    LINEAR(pw(num(2), y), X, "0", NULL);
    LINEAR(mul(expr_table(P, EX_TABLE1, 0, y, NULL), x), X, NULL, "0");
    /* the thesis' spool force balance, solved for the spool position L */
    LINEAR(sub(sub(sub(var(W), mul(num(1087.6), add(x, num(0.002)))), mul(num(3), y)), mul(num(1e-4), z)), X,
           "-1087.6", NULL);
    /* not affine */
    ASSERT(0, expr_linear(P, mul(x, x), X, &c, &r));
    ASSERT(0, expr_linear(P, mul(mul(x, y), x), X, &c, &r));
    ASSERT(0, expr_linear(P, fn1(FN_SIN, x), X, &c, &r));
    ASSERT(0, expr_linear(P, dvd(num(1), x), X, &c, &r));
    ASSERT(0, expr_linear(P, dvd(y, add(x, num(1))), X, &c, &r));
    ASSERT(0, expr_linear(P, pw(x, num(2)), X, &c, &r));
    ASSERT(0, expr_linear(P, pw(num(2), x), X, &c, &r));
    ASSERT(0, expr_linear(P, ife(bin(EX_GT, x, num(0)), num(1), num(2)), X, &c, &r));
    ASSERT(0, expr_linear(P, ife(bin(EX_GT, x, num(0)), x, y), X, &c, &r));
    ASSERT(0, expr_linear(P, ife(bin(EX_GT, y, num(0)), mul(x, x), y), X, &c, &r));
    ASSERT(0, expr_linear(P, fn1(FN_ABS, x), X, &c, &r));
    ASSERT(0, expr_linear(P, fn2(FN_MIN, x, y), X, &c, &r));
    ASSERT(0, expr_linear(P, expr_table(P, EX_TABLE1, 0, x, NULL), X, &c, &r));
    ASSERT(0, expr_linear(P, bin(EX_LT, x, y), X, &c, &r));
}

/* A chain where level k+1 = level k * level k + x: 2^60 paths, 120 nodes. */
static Expr *deep_dag(int levels)
{
    Expr *e = add(var(X), var(Y));
    int i;
    for (i = 0; i < levels; i++)
        e = add(mul(e, e), var(i % 2 ? Z : X));
    return e;
}

static int nseen, seen_mask;

static void count_var(void *ctx, int v)
{
    (void)ctx;
    nseen++;
    seen_mask |= 1 << v;
}

static void test_subst_and_traversals(void)
{
    Expr *x = var(X), *y = var(Y), *z = var(Z), *e, *s, *map[NV];
    double val = 0, pt[NV] = {0.5, 0.25, 0.125, 0};
    e = add(mul(x, y), fn1(FN_SIN, x));
    ASSERT_STR("y*(1 + z) + sin(1 + z)", str(expr_subst(P, e, X, add(z, num(1)))));
    ASSERT(1, expr_subst(P, e, Z, num(7)) == e);
    ASSERT(1, expr_subst(P, e, X, num(0)) == num(0));
    /* substitution simplifies as it rebuilds */
    ASSERT(1, expr_subst(P, sub(x, y), Y, x) == num(0));
    memset(map, 0, sizeof map);
    map[X] = num(2);
    map[Y] = neg(z);
    ASSERT_STR("0.9092974268256817 - 2*z", str(expr_subst_map(P, e, map, NV)));
    ASSERT(1, expr_subst_map(P, var(W), map, NV) == var(W));
    ASSERT(1, expr_subst_map(P, expr_pre(P, X), map, NV) == expr_pre(P, X));
    /* DAG sharing survives substitution, which stays linear in nodes */
    e = deep_dag(60);
    s = expr_subst(P, e, Y, z);
    ASSERT(1, s->a[0]->a[0] == s->a[0]->a[1]);
    ASSERT(1, expr_depends(s, Z));
    ASSERT(0, expr_depends(s, Y));
    ASSERT(1, expr_depends(e, Y));
    ASSERT(0, expr_depends(e, W));
    ASSERT(1, expr_depends(expr_diff(P, deep_dag(40), Y), Y));
    nseen = seen_mask = 0;
    expr_each_var(e, count_var, NULL);
    ASSERT(3, nseen);
    ASSERT((1 << X) | (1 << Y) | (1 << Z), seen_mask);
    nseen = seen_mask = 0;
    expr_each_var(add(expr_pre(P, W), mul(x, x)), count_var, NULL);
    ASSERT(1, nseen);
    ASSERT(1 << X, seen_mask);
    ASSERT_NEAR(0.75, expr_eval(add(x, y), pt, 0), 0);
    ASSERT(1, isfinite(expr_eval(deep_dag(3), pt, 0)));
    /* constants */
    ASSERT(1, expr_const_value(num(2.5), &val));
    ASSERT_NEAR(2.5, val, 0);
    ASSERT(1, expr_const_value(dvd(num(1), num(0)), &val));
    ASSERT(1, isinf(val));
    ASSERT(0, expr_const_value(add(x, num(1)), &val));
    ASSERT(0, expr_const_value(expr_time(P), &val));
    ASSERT(0, expr_const_value(expr_pre(P, X), &val));
    ASSERT(0, expr_const_value(expr_table(P, EX_TABLE1, 0, num(1), NULL), &val));
    ASSERT_NEAR(2.0, ev(expr_table(P, EX_TABLE1, 0, x, NULL), (double[NV]){1, 0, 0, 0}), 1e-15);
    ASSERT(1, isnan(expr_eval(expr_table(P, EX_TABLE1, 0, x, NULL), pt, 0)));
    /* eval takes only the branch of an if that is selected */
    ASSERT_NEAR(3, expr_eval(ife(bin(EX_GT, x, num(0)), num(3), fn1(FN_LOG, neg(x))), pt, 0), 0);
}

static void test_print(void)
{
    Expr *x = var(X), *y = var(Y), *z = var(Z), *w = var(W);
    ASSERT_STR("x + y*z", str(add(x, mul(y, z))));
    ASSERT_STR("(x + y)*z", str(mul(add(x, y), z)));
    ASSERT_STR("x - (y - z)", str(sub(x, sub(y, z))));
    ASSERT_STR("x - y - z", str(sub(sub(x, y), z)));
    ASSERT_STR("x + (y + z)", str(add(x, add(y, z))));
    ASSERT_STR("x/(y*z)", str(dvd(x, mul(y, z))));
    ASSERT_STR("x*y/z", str(dvd(mul(x, y), z)));
    ASSERT_STR("x*(y/z)", str(mul(x, dvd(y, z))));
    ASSERT_STR("-x^2", str(neg(pw(x, num(2)))));
    ASSERT_STR("(-x)^2", str(pw(neg(x), num(2))));
    ASSERT_STR("x^(y^z)", str(pw(x, pw(y, z))));
    ASSERT_STR("(x^y)^z", str(pw(pw(x, y), z)));
    ASSERT_STR("x^(-2)", str(pw(x, num(-2))));
    ASSERT_STR("(-2)^x", str(pw(num(-2), x)));
    ASSERT_STR("(1 + x)^0.5", str(pw(add(x, num(1)), num(0.5))));
    ASSERT_STR("-(x + y)", str(neg(add(x, y))));
    ASSERT_STR("-(x*y)", str(neg(mul(x, y))));
    ASSERT_STR("y*(-x)", str(mul(neg(x), y)));
    ASSERT_STR("-x*w", str(mul(neg(x), var(W))));
    ASSERT_STR("x - 2*y", str(add(x, mul(num(-2), y))));
    ASSERT_STR("x + 2/y", str(sub(x, dvd(num(-2), y))));
    ASSERT_STR("x*(-2*y)", str(mul(x, mul(num(-2), y))));
    ASSERT_STR("x < (-y)", str(bin(EX_LT, x, neg(y))));
    ASSERT_STR("x^(-2*y)", str(pw(x, mul(num(-2), y))));
    ASSERT_STR("2*y", str(neg(mul(num(-2), y))));
    ASSERT_STR("2/y", str(neg(dvd(num(-2), y))));
    ASSERT_STR("x*(-y)", str(mul(x, neg(y))));
    ASSERT_STR("-2*x", str(mul(x, num(-2))));
    ASSERT_STR("x/(-2)", str(dvd(x, num(-2))));
    ASSERT_STR("x - 2", str(add(x, num(-2))));
    ASSERT_STR("1 + x", str(add(x, num(1))));
    /* numbers */
    ASSERT_STR("0.1", str(num(0.1)));
    ASSERT_STR("0.3333333333333333", str(num(1.0 / 3)));
    ASSERT_STR("2", str(num(2)));
    ASSERT_STR("-17", str(num(-17)));
    ASSERT_STR("1700000000", str(num(17000e5)));
    ASSERT_STR("1e+20", str(num(1e20)));
    ASSERT_STR("1.5e-07", str(num(1.5e-7)));
    ASSERT_STR("0.30000000000000004", str(num(0.1 + 0.2)));
    ASSERT_STR("3.141592653589793", str(num(3.14159265358979323846)));
    ASSERT_STR("1/0", str(dvd(num(1), num(0))));
    /* if, relations, logic */
    ASSERT_STR("if x < y then x else 1 + y", str(ife(bin(EX_LT, x, y), x, add(y, num(1)))));
    ASSERT_STR("if x then (if y then 1 else 2) else 3", str(ife(x, ife(y, num(1), num(2)), num(3))));
    ASSERT_STR("if x then 1 else if y then 2 else 3", str(ife(x, num(1), ife(y, num(2), num(3)))));
    ASSERT_STR("2*(if x then y else z)", str(mul(num(2), ife(x, y, z))));
    ASSERT_STR("x < y && y <= z", str(bin(EX_AND, bin(EX_LT, x, y), bin(EX_LE, y, z))));
    ASSERT_STR("x == y || z != w", str(bin(EX_OR, bin(EX_EQ, x, y), bin(EX_NE, z, w))));
    ASSERT_STR("!(x < y)", str(not_(bin(EX_LT, x, y))));
    ASSERT_STR("(x < y) < z", str(bin(EX_LT, bin(EX_LT, x, y), z)));
    ASSERT_STR("x >= 1 + y", str(bin(EX_GE, x, add(y, num(1)))));
    /* calls, tables, leaves */
    ASSERT_STR("atan2(y, x)", str(fn2(FN_ATAN2, y, x)));
    ASSERT_STR("min(x, 1 + y)", str(fn2(FN_MIN, x, add(y, num(1)))));
    ASSERT_STR("abs(x)", str(fn1(FN_ABS, x)));
    ASSERT_STR("tab3(x)", str(expr_table(P, EX_TABLE1, 3, x, NULL)));
    ASSERT_STR("tab3_d(2*x)", str(expr_table(P, EX_TABLE1D, 3, mul(x, num(2)), NULL)));
    ASSERT_STR("tab2_dx(x, y)", str(expr_table(P, EX_TABLE2DX, 2, x, y)));
    ASSERT_STR("pre(x) + time", str(add(expr_pre(P, X), expr_time(P))));
}

static void test_print_default_names(void)
{
    FILE *f = tmpfile();
    expr_print(f, add(mul(var(X), expr_table(P, EX_TABLE2DY, 4, var(Y), var(Z))), expr_pre(P, W)), NULL, NULL);
    ASSERT_STR("pre(v3) + v0*table4_dy(v1, v2)", slurp(f));
}

static void test_print_c(void)
{
    Expr *x = var(X), *y = var(Y), *z = var(Z);
    ASSERT_STR("(x*x)", cstr(pw(x, num(2)), "double"));
    ASSERT_STR("((x + y)*(x + y))", cstr(pw(add(x, y), num(2)), "double"));
    ASSERT_STR("(x*x*x)", cstr(pw(x, num(3)), "double"));
    ASSERT_STR("(1.0/x)", cstr(pw(x, num(-1)), "double"));
    ASSERT_STR("(1.0/(x*x))", cstr(pw(x, num(-2)), "double"));
    ASSERT_STR("sqrt(1.0 + x)", cstr(pw(add(x, num(1)), num(0.5)), "double"));
    ASSERT_STR("pow(x, y)", cstr(pw(x, y), "double"));
    ASSERT_STR("pow(x, 2.5)", cstr(pw(x, num(2.5)), "double"));
    ASSERT_STR("2.0*x + y/3.0", cstr(add(mul(num(2), x), dvd(y, num(3))), "double"));
    ASSERT_STR("x - (y - z)", cstr(sub(x, sub(y, z)), "double"));
    ASSERT_STR("x*(-y)", cstr(mul(x, neg(y)), "double"));
    ASSERT_STR("-(x + y)", cstr(neg(add(x, y)), "double"));
    ASSERT_STR("x/(-2.0)", cstr(dvd(x, num(-2)), "double"));
    ASSERT_STR("0.1", cstr(num(0.1), "double"));
    ASSERT_STR("1e+20", cstr(num(1e20), "double"));
    ASSERT_STR("1.0/0.0", cstr(dvd(num(1), num(0)), "double"));
    ASSERT_STR("((x < y) ? x : y)", cstr(ife(bin(EX_LT, x, y), x, y), "double"));
    ASSERT_STR("(x ? 1.0 : 2.0)", cstr(ife(x, num(1), num(2)), "double"));
    ASSERT_STR("((double)(x < y))", cstr(bin(EX_LT, x, y), "double"));
    ASSERT_STR("1.0 + ((double)(x == y))", cstr(add(bin(EX_EQ, x, y), num(1)), "double"));
    ASSERT_STR("(((x < y) && (y <= z)) ? 1.0 : 2.0)",
               cstr(ife(bin(EX_AND, bin(EX_LT, x, y), bin(EX_LE, y, z)), num(1), num(2)), "double"));
    ASSERT_STR("((double)!(x < y))", cstr(not_(bin(EX_LT, x, y)), "double"));
    ASSERT_STR("((double)((x > 0.0) - (x < 0.0)))", cstr(fn1(FN_SIGN, x), "double"));
    ASSERT_STR("fmin(x, y)", cstr(fn2(FN_MIN, x, y), "double"));
    ASSERT_STR("fmax(x, y)", cstr(fn2(FN_MAX, x, y), "double"));
    ASSERT_STR("fabs(x)", cstr(fn1(FN_ABS, x), "double"));
    ASSERT_STR("atan2(y, x)", cstr(fn2(FN_ATAN2, y, x), "double"));
    ASSERT_STR("tab1_dx(T1, x, y)", cstr(expr_table(P, EX_TABLE2DX, 1, x, y), "double"));
    ASSERT_STR("tab0(T0, (x*x))", cstr(expr_table(P, EX_TABLE1, 0, pw(x, num(2)), NULL), "double"));
    ASSERT_STR("pre(x)*t", cstr(mul(expr_time(P), expr_pre(P, X)), "double"));
    ASSERT_STR("x - 2.0*y", cstr(add(x, mul(num(-2), y)), "double"));
    ASSERT_STR("x*(-2.0*y)", cstr(mul(x, mul(num(-2), y)), "double"));
    ASSERT_STR("x/(-2.0*y)", cstr(dvd(x, mul(num(-2), y)), "double"));
    ASSERT_STR("-(x*y)", cstr(neg(mul(x, y)), "double"));
    /* single precision */
    ASSERT_STR("sqrtf(x)", cstr(fn1(FN_SQRT, x), "float"));
    ASSERT_STR("sqrtf(x)", cstr(pw(x, num(0.5)), "float"));
    ASSERT_STR("2.0f*x", cstr(mul(num(2), x), "float"));
    ASSERT_STR("0.1f*powf(x, y)", cstr(mul(num(0.1), pw(x, y)), "float"));
    ASSERT_STR("fminf(x, 1e+20f)", cstr(fn2(FN_MIN, x, num(1e20)), "float"));
    ASSERT_STR("((float)((x > 0.0f) - (x < 0.0f)))", cstr(fn1(FN_SIGN, x), "float"));
    ASSERT_STR("(1.0f/x)", cstr(pw(x, num(-1)), "float"));
    ASSERT_STR("0.33333333f", cstr(num(1.0 / 3), "float"));
    ASSERT_STR("3.1415927f", cstr(num(3.14159265358979323846), "float"));
}

static const char *cse_text(CseSet *s, const Expr *e, const char *real)
{
    FILE *f = tmpfile();
    cse_emit_needed(s, f, e, namer, s, "    ", real);
    fputs("= ", f);
    cse_print_c(s, f, e, namer, s, real);
    return slurp(f);
}

static void test_cse(void)
{
    Expr *x = var(X), *y = var(Y), *z = var(Z);
    Expr *s = add(fn1(FN_SIN, x), y);             /* shared */
    Expr *r1 = add(mul(s, z), s), *r2 = dvd(s, num(2)), *r3 = mul(x, x);
    Expr *a, *b, *r4, *q;
    CseSet *cs = cse_new(arena);
    char want[512];
    cse_add_root(cs, r1);
    cse_add_root(cs, r2);
    cse_add_root(cs, r3);
    snprintf(want, sizeof want, "    const double t%d = y + sin(x);\n= t%d + z*t%d", s->id, s->id, s->id);
    ASSERT_STR(want, cse_text(cs, r1, "double"));
    snprintf(want, sizeof want, "= t%d/2.0", s->id);
    ASSERT_STR(want, cse_text(cs, r2, "double"));
    /* variables are never given temporaries */
    ASSERT_STR("= x*x", cse_text(cs, r3, "double"));
    /* a new scope declares again */
    cse_reset_scope(cs);
    snprintf(want, sizeof want, "    const float t%d = y + sinf(x);\n= t%d/2.0f", s->id, s->id);
    ASSERT_STR(want, cse_text(cs, r2, "float"));

    /* dependency order: a inside b, both shared */
    cs = cse_new(arena);
    a = add(x, y);
    b = mul(a, fn1(FN_EXP, z));
    r4 = add(b, mul(b, a));
    cse_add_root(cs, r4);
    snprintf(want, sizeof want,
             "    const double t%d = x + y;\n    const double t%d = t%d*exp(z);\n= t%d + t%d*t%d",
             a->id, b->id, a->id, b->id, a->id, b->id);
    ASSERT_STR(want, cse_text(cs, r4, "double"));

    /* the base of a square is printed twice, so it gets a temporary */
    cs = cse_new(arena);
    q = pw(sub(x, y), num(2));
    cse_add_root(cs, q);
    a = sub(x, y);
    snprintf(want, sizeof want, "    const double t%d = x - y;\n= (t%d*t%d)", a->id, a->id, a->id);
    ASSERT_STR(want, cse_text(cs, q, "double"));

    /* a shared table argument: declared first, referred to inside the call */
    cs = cse_new(arena);
    a = fn1(FN_EXP, x);
    q = add(expr_table(P, EX_TABLE1, 2, a, NULL), a);
    cse_add_root(cs, q);
    snprintf(want, sizeof want, "    const double t%d = exp(x);\n= t%d + tab2(T2, t%d)", a->id, a->id, a->id);
    ASSERT_STR(want, cse_text(cs, q, "double"));

    /* a shared root itself */
    cs = cse_new(arena);
    cse_add_root(cs, s);
    cse_add_root(cs, s);
    snprintf(want, sizeof want, "    const double t%d = y + sin(x);\n= t%d", s->id, s->id);
    ASSERT_STR(want, cse_text(cs, s, "double"));

    /* a deep DAG emits one temporary per level, not exponentially many lines */
    cs = cse_new(arena);
    q = deep_dag(30);
    cse_add_root(cs, q);
    {
        const char *t = cse_text(cs, q, "double");
        int lines = 0;
        for (; *t; t++)
            lines += *t == '\n';
        ASSERT(30, lines);
    }
}

int main(void)
{
    arena = arena_new();
    P = expr_pool_new(arena);
    test_hash_consing();
    test_hash_growth();
    test_folding();
    test_identities();
    test_fn_table();
    test_diff_rules();
    test_diff_bulk_modulus();
    test_diff_shapes();
    test_linear();
    test_subst_and_traversals();
    test_print();
    test_print_default_names();
    test_print_c();
    test_cse();
    arena_free(arena);
    return CHECK_DONE();
}
