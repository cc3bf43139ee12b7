/*
** tube.c: a run against its reference inside a tolerance tube, on the union of both files'
** instants, with two rows at one instant read as before and after an event; and the NRMSE.
*/
#include "compare.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* without a call into libm in the inner loops; no NaN reaches them */
#define MIN(a, b) ((a) < (b) ? (a) : (b))
#define MAX(a, b) ((a) > (b) ? (a) : (b))

/* Rows within eps of each other are one instant: the files print 10
   significant digits, so the same instant computed two ways may differ by
   one unit in the last digit (1e-6 s at 1877 s), far below any step. */
static double tube_eps(const Table *ref, const Table *run)
{
    const double *a = ref->col[ref->tcol], *b = run->col[run->tcol];
    double m = 1;
    m = fmax(m, fmax(fabs(a[0]), fabs(a[ref->nrow - 1])));
    m = fmax(m, fmax(fabs(b[0]), fabs(b[run->nrow - 1])));
    return 1e-9 * m;
}

/* The last row of the instant that starts at row i. */
static long tube_group(const double *t, long n, long i, double eps)
{
    long j = i;
    while (j + 1 < n && t[j + 1] - t[i] <= eps)
        j++;
    return j;
}

int tube_align(const Table *ref, const Table *run, Align *al)
{
    const double *tr = ref->col[ref->tcol], *tn = run->col[run->tcol];
    long nr = ref->nrow, nn = run->nrow, i = 0, k = 0, u = 0, cap = nr + nn;
    double eps = tube_eps(ref, run);

    memset(al, 0, sizeof *al);
    al->t = table_big((size_t)cap * sizeof *al->t);
    al->ref_a = table_big((size_t)cap * sizeof *al->ref_a);
    al->ref_b = table_big((size_t)cap * sizeof *al->ref_b);
    al->run_a = table_big((size_t)cap * sizeof *al->run_a);
    al->run_b = table_big((size_t)cap * sizeof *al->run_b);
    al->run_w = table_big((size_t)cap * sizeof *al->run_w);
    al->t0 = fmax(tr[0], tn[0]);
    al->t1 = fmin(tr[nr - 1], tn[nn - 1]);
    while (i < nr || k < nn) {
        double ti = i < nr ? tr[i] : INFINITY, tk = k < nn ? tn[k] : INFINITY;
        al->ref_a[u] = al->ref_b[u] = al->run_a[u] = al->run_b[u] = -1;
        al->run_w[u] = 0;
        if (fabs(ti - tk) <= eps) {               /* both files: an instant in common */
            al->t[u] = ti;
            al->ref_a[u] = i;
            al->ref_b[u] = i = tube_group(tr, nr, i, eps);
            al->run_a[u] = k;
            al->run_b[u] = k = tube_group(tn, nn, k, eps);
            i++, k++;
            al->ncommon++;
        } else if (ti < tk) {                     /* REF only: RUN interpolated, if inside its span */
            al->t[u] = ti;
            al->ref_a[u] = i;
            al->ref_b[u] = i = tube_group(tr, nr, i, eps);
            i++;
            if (k > 0 && k < nn) {
                al->run_a[u] = k - 1;             /* the segment from RUN's row k-1 (after its event) to k */
                al->run_w[u] = (ti - tn[k - 1]) / (tn[k] - tn[k - 1]);
            }
        } else {                                  /* RUN only */
            al->t[u] = tk;
            al->run_a[u] = k;
            al->run_b[u] = k = tube_group(tn, nn, k, eps);
            k++;
        }
        u++;
    }
    al->n = u;
    if (al->t0 > al->t1 + eps) {
        fprintf(stderr, "spool: error: %s (%.10g to %.10g s) and %s (%.10g to %.10g s) have no time in common\n",
                ref->path, tr[0], tr[nr - 1], run->path, tn[0], tn[nn - 1]);
        tube_align_free(al);
        return CMP_BAD_INPUT;
    }
    return 0;
}

void tube_align_free(Align *al)
{
    free(al->t);
    free(al->ref_a);
    free(al->ref_b);
    free(al->run_a);
    free(al->run_b);
    free(al->run_w);
    memset(al, 0, sizeof *al);
}

void tube_trace_free(TubeTrace *tr)
{
    free(tr->lo);
    free(tr->hi);
    free(tr->ref);
    free(tr->run);
    free(tr->dev);
    free(tr->tol);
    memset(tr, 0, sizeof *tr);
}

/* REF at time s by linear interpolation from the last row at or before s
   (after its event, if it has one) to the next; *seg moves forward only. */
static inline int tube_ref_at(const double *t, const double *y, long n, double s, long *seg, double *v)
{
    if (s < t[0] || s > t[n - 1])
        return 0;
    while (*seg + 1 < n && t[*seg + 1] <= s)
        (*seg)++;
    if (*seg + 1 >= n || t[*seg + 1] == t[*seg])
        *v = y[*seg];
    else
        *v = y[*seg] + (y[*seg + 1] - y[*seg]) * (s - t[*seg]) / (t[*seg + 1] - t[*seg]);
    return 1;
}

/* RUN's values at instant u: rows a..b, or the interpolated one. 0: none. */
static int tube_run_values(const Align *al, const double *y, long u, double *one, const double **v)
{
    long a = al->run_a[u], b = al->run_b[u];
    if (a < 0)
        return 0;
    if (b >= a) {
        *v = y + a;
        return (int)(b - a + 1);
    }
    *one = y[a] + (y[a + 1] - y[a]) * al->run_w[u];
    *v = one;
    return 1;
}

/* The band at instant t: min and max of REF over [t - dt, t + dt] (its rows
   there and its interpolated values at both ends), so that RUN may lag or
   lead REF by up to dt: at a step of REF the band holds both sides for dt
   either side of it, at a kink both slopes, and on a smooth stretch it
   widens by |slope|*dt, what a shift in time by dt changes. The tube is
   the band widened by abs + rel*max|ref| over the window.
   Sliding-window minimum and maximum with two monotone queues of REF rows:
   each row enters and leaves each queue once, O(rows + instants). */
void tube_signal(const Table *ref, const Table *run, const Align *al, SigResult *r, TubeTrace *tr)
{
    const double *tt = ref->col[ref->tcol], *y = ref->col[r->jref];
    const double *yn = run->col[r->jrun];
    long nr = ref->nrow, u, next = 0, seg_lo = 0, seg_hi = 0, seg_mid = 0, i;
    long *qmax = xmalloc((size_t)nr * sizeof *qmax), *qmin = xmalloc((size_t)nr * sizeof *qmin);
    long hmax = 0, tmax = 0, hmin = 0, tmin = 0;  /* heads and tails of the queues */
    double dt = r->tol.time_tol, eps = tube_eps(ref, run);
    double sum2 = 0, sumr = 0, rlo = INFINITY, rhi = -INFINITY;
    long nsum = 0;
    int use_common = al->ncommon > 0;

    r->pass = 0;
    r->worst_ratio = 0;
    r->worst_t = NAN;
    r->worst_dev = 0;
    r->worst_tol = 0;
    r->outside = r->checked = 0;
    if (tr) {
        size_t sz = (size_t)al->n * sizeof(double);
        tr->lo = xmalloc(sz);
        tr->hi = xmalloc(sz);
        tr->ref = xmalloc(sz);
        tr->run = xmalloc(sz);
        tr->dev = xmalloc(sz);
        tr->tol = xmalloc(sz);
    }
    for (i = 0; i < nr; i++)
        if (!isfinite(y[i])) {
            r->nan_ref = 1;
            r->worst_t = tt[i];
            r->worst_ratio = INFINITY;
            break;
        }

    for (u = 0; u < al->n && !r->nan_ref; u++) {
        double t = al->t[u], lo = INFINITY, hi = -INFINITY, v, tol, one, worst_here = 0, dev_here = 0;
        const double *vals;
        int nv, j;

        if (tr) {
            tr->lo[u] = tr->hi[u] = tr->ref[u] = tr->run[u] = tr->dev[u] = tr->tol[u] = NAN;
        }
        /* the window's rows */
        while (next < nr && tt[next] <= t + dt + eps) {
            while (tmax > hmax && y[qmax[tmax - 1]] <= y[next])
                tmax--;
            qmax[tmax++] = next;
            while (tmin > hmin && y[qmin[tmin - 1]] >= y[next])
                tmin--;
            qmin[tmin++] = next;
            next++;
        }
        while (hmax < tmax && tt[qmax[hmax]] < t - dt - eps)
            hmax++;
        while (hmin < tmin && tt[qmin[hmin]] < t - dt - eps)
            hmin++;
        if (hmax < tmax)
            hi = y[qmax[hmax]];
        if (hmin < tmin)
            lo = y[qmin[hmin]];
        /* and its ends */
        if (tube_ref_at(tt, y, nr, t - dt, &seg_lo, &v))
            lo = MIN(lo, v), hi = MAX(hi, v);
        if (tube_ref_at(tt, y, nr, t + dt, &seg_hi, &v))
            lo = MIN(lo, v), hi = MAX(hi, v);
        if (lo > hi)
            continue;                             /* outside REF's span */
        tol = r->tol.abs + r->tol.rel * MAX(fabs(lo), fabs(hi));
        if (tr) {
            tr->lo[u] = lo - tol;
            tr->hi[u] = hi + tol;
            tr->tol[u] = tol;
            if (al->ref_b[u] >= 0)
                tr->ref[u] = y[al->ref_b[u]];
            else if (tube_ref_at(tt, y, nr, t, &seg_mid, &v))
                tr->ref[u] = v;                   /* a RUN-only instant */
        }
        if (t < al->t0 - eps || t > al->t1 + eps)
            continue;                             /* outside RUN's span: reported by the caller */
        nv = tube_run_values(al, yn, u, &one, &vals);
        if (nv == 0)
            continue;
        r->checked++;
        for (j = 0; j < nv; j++) {
            double x = vals[j], dev, ratio;
            if (!isfinite(x)) {
                if (!r->nan_run) {
                    r->nan_run = 1;
                    r->worst_t = t;
                    r->worst_ratio = INFINITY;
                    r->worst_dev = x;
                    r->worst_tol = tol;
                }
                ratio = INFINITY;
                dev = x;
            } else {
                dev = x > hi ? x - hi : x < lo ? x - lo : 0;
                ratio = tol > 0 ? fabs(dev) / tol : dev != 0 ? INFINITY : 0;
            }
            if (ratio > worst_here || j == 0)
                worst_here = ratio, dev_here = dev;
            if (ratio > r->worst_ratio || (isnan(r->worst_t) && !r->nan_run)) {
                if (!r->nan_run) {
                    r->worst_ratio = ratio;
                    r->worst_t = t;
                    r->worst_dev = dev;
                    r->worst_tol = tol;
                }
            }
        }
        if (worst_here > 1)
            r->outside++;
        if (tr) {
            tr->run[u] = vals[nv - 1];
            tr->dev[u] = dev_here;
        }
        /* the NRMSE: at instants in both files, the values after the event */
        if (use_common ? (al->ref_b[u] >= 0 && al->run_b[u] >= 0) : al->ref_b[u] >= 0) {
            double rv = y[al->ref_b[u]], d = vals[nv - 1] - rv;
            sum2 += d * d;
            sumr += rv;
            rlo = MIN(rlo, rv);
            rhi = MAX(rhi, rv);
            nsum++;
        }
    }
    free(qmax);
    free(qmin);

    r->nrmse_n = nsum;
    r->rmse = nsum ? sqrt(sum2 / (double)nsum) : NAN;
    if (nsum == 0)
        r->nrmse = r->rmse_mean = NAN;
    else {
        double range = rhi - rlo, mean = fabs(sumr / (double)nsum);
        r->nrmse = range > 0 ? r->rmse / range : r->rmse == 0 ? 0 : INFINITY;
        r->rmse_mean = mean > 0 ? r->rmse / mean : r->rmse == 0 ? 0 : INFINITY;
    }
    {
        double m = r->tol.nrmse_mean ? r->rmse_mean : r->nrmse;
        r->nrmse_ok = r->tol.nrmse < 0 || (isfinite(m) && m <= r->tol.nrmse);
    }
    r->pass = !r->nan_ref && !r->nan_run && r->outside == 0 && r->nrmse_ok && r->checked > 0;
}
