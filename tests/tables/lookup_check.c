/*
** lookup_check.c: the reference the generated table lookups are checked against, bit for bit
** (tests/tables/tables.sh). Not compiled alone: the driver that tables.sh writes includes a
** generated NAME.c, then this file, then calls check_* on each table's NAME_tK_* lookups and
** the index expressions they use.
*/
#include <math.h>
#include <stdio.h>
#include <string.h>

/* The lookups as they were before each table got its own search: a bisection with a fixed
   trip count for every table (31 here, enough for any int n; the old code ran ceil(log2) of
   the model's largest table, and once hi = lo + 1 further halvings change nothing), and the
   interpolations after the clamps, with the same formulas. */
static int ref_find(const double *xs, int n, double x)
{
    int lo = 0, hi = n - 1, k;
    for (k = 0; k < 31; k++) {
        int mid = (lo + hi) / 2;
        int up = x >= xs[mid];
        lo = up ? mid : lo;
        hi = up ? hi : mid;
    }
    return lo;
}

static double ref_lin1(const double *xs, const double *zs, int n, double x)
{
    int i;
    if (x <= xs[0])
        return zs[0];
    if (x >= xs[n - 1])
        return zs[n - 1];
    i = ref_find(xs, n, x);
    return zs[i] + (zs[i + 1] - zs[i]) * (x - xs[i]) / (xs[i + 1] - xs[i]);
}

static double ref_slope1(const double *xs, const double *zs, int n, double x)
{
    int i;
    if (x <= xs[0] || x >= xs[n - 1])
        return 0;
    i = ref_find(xs, n, x);
    return (zs[i + 1] - zs[i]) / (xs[i + 1] - xs[i]);
}

static double ref_lin2(const double *xs, const double *ys, const double *zs, int nx, int ny, int what,
    double x, double y)
{
    int i, j;
    double fx, fy, z00, z01, z10, z11, inx = 1, iny = 1;
    if (x <= xs[0]) { x = xs[0]; inx = 0; }
    if (x >= xs[nx - 1]) { x = xs[nx - 1]; inx = 0; }
    if (y <= ys[0]) { y = ys[0]; iny = 0; }
    if (y >= ys[ny - 1]) { y = ys[ny - 1]; iny = 0; }
    i = ref_find(xs, nx, x);
    j = ref_find(ys, ny, y);
    fx = (x - xs[i]) / (xs[i + 1] - xs[i]);
    fy = (y - ys[j]) / (ys[j + 1] - ys[j]);
    z00 = zs[i * ny + j]; z01 = zs[i * ny + j + 1];
    z10 = zs[(i + 1) * ny + j]; z11 = zs[(i + 1) * ny + j + 1];
    if (what == 1)
        return inx * ((1 - fy) * (z10 - z00) + fy * (z11 - z01)) / (xs[i + 1] - xs[i]);
    if (what == 2)
        return iny * ((1 - fx) * (z01 - z00) + fx * (z11 - z10)) / (ys[j + 1] - ys[j]);
    return (1 - fx) * (1 - fy) * z00 + (1 - fx) * fy * z01 + fx * (1 - fy) * z10 + fx * fy * z11;
}

/* the same bits (a NaN only equals a NaN with the same payload and sign) */
static int same(double a, double b)
{
    return memcmp(&a, &b, sizeof a) == 0;
}

#define MAXPROBE 20000
static long nprobes, nbad;

/* Points on an axis: every breakpoint and the doubles just below and above it, points a quarter,
   half and three quarters into each interval, 400 pseudo-random points inside, and beyond the
   ends: one interval and 1 out, both infinities, the largest doubles, +-0 and a NaN of each
   sign. Returns their number (at most MAXPROBE). */
static int probes(const double *xs, int n, double *p)
{
    int k, m = 0;
    unsigned long r = 12345;
    for (k = 0; k < n && m + 6 <= MAXPROBE - 420; k++) {
        p[m++] = xs[k];
        p[m++] = nextafter(xs[k], -HUGE_VAL);
        p[m++] = nextafter(xs[k], HUGE_VAL);
        if (k < n - 1) {
            p[m++] = xs[k] + 0.25 * (xs[k + 1] - xs[k]);
            p[m++] = xs[k] + 0.5 * (xs[k + 1] - xs[k]);
            p[m++] = xs[k] + 0.75 * (xs[k + 1] - xs[k]);
        }
    }
    for (k = 0; k < 400; k++) {
        r = (r * 1103515245UL + 12345UL) & 0x7fffffffUL;
        p[m++] = xs[0] + (xs[n - 1] - xs[0]) * ((double)r / 2147483648.0);
    }
    p[m++] = xs[0] - (xs[1] - xs[0]);
    p[m++] = xs[0] - 1;
    p[m++] = xs[n - 1] + (xs[n - 1] - xs[n - 2]);
    p[m++] = xs[n - 1] + 1;
    p[m++] = HUGE_VAL;
    p[m++] = -HUGE_VAL;
    p[m++] = 1.7976931348623157e308;
    p[m++] = -1.7976931348623157e308;
    p[m++] = 0.0;
    p[m++] = -0.0;
    p[m++] = NAN;
    p[m++] = -NAN;
    return m;
}

static void bad(const char *what, double x, double y, double got, double want)
{
    if (nbad++ < 10)
        printf("FAIL %s at x = %.17g, y = %.17g: %.17g, the bisection's %.17g\n", what, x, y, got, want);
}

/* the index a table's lookups use, against the bisection's */
static void check_index(const char *what, const double *xs, int n, int (*idx)(double))
{
    static double p[MAXPROBE];
    int k, m = probes(xs, n, p);
    for (k = 0; k < m; k++, nprobes++) {
        int got = idx(p[k]), want = ref_find(xs, n, p[k]);
        if (got != want)
            bad(what, p[k], 0, got, want);
    }
}

static void check_lin1(const char *what, const double *xs, const double *zs, int n, double (*f)(double))
{
    static double p[MAXPROBE];
    int k, m = probes(xs, n, p);
    for (k = 0; k < m; k++, nprobes++)
        if (!same(f(p[k]), ref_lin1(xs, zs, n, p[k])))
            bad(what, p[k], 0, f(p[k]), ref_lin1(xs, zs, n, p[k]));
}

static void check_slope1(const char *what, const double *xs, const double *zs, int n, double (*f)(double))
{
    static double p[MAXPROBE];
    int k, m = probes(xs, n, p);
    for (k = 0; k < m; k++, nprobes++)
        if (!same(f(p[k]), ref_slope1(xs, zs, n, p[k])))
            bad(what, p[k], 0, f(p[k]), ref_slope1(xs, zs, n, p[k]));
}

/* value and both slopes on a grid of the two axes' points: every s-th (about 100 of each) and
   the 12 beyond the ends */
static void check_lin2(const char *what, const double *xs, const double *ys, const double *zs, int nx, int ny,
    double (*f)(int, double, double))
{
    static double p[MAXPROBE], q[MAXPROBE];
    int m = probes(xs, nx, p), l = probes(ys, ny, q), a, b, w;
    int sa = m / 100 + 1, sb = l / 100 + 1;
    for (a = 0; a < m; a++)
        for (b = 0; b < l; b++)
            for (w = 0; w < 3 && (a % sa == 0 || a >= m - 12) && (b % sb == 0 || b >= l - 12); w++, nprobes++)
                if (!same(f(w, p[a], q[b]), ref_lin2(xs, ys, zs, nx, ny, w, p[a], q[b])))
                    bad(what, p[a], q[b], f(w, p[a], q[b]), ref_lin2(xs, ys, zs, nx, ny, w, p[a], q[b]));
}
