/*
** plot.c: SVG plots of results: a panel per signal with the reference, its tolerance tube and
** the run, decimated to a minimum and a maximum per pixel column so a million rows stay small.
*/
#include "compare.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

enum { PLOT_LEFT = 78, PLOT_RIGHT = 16, PLOT_TOP = 30, PLOT_BOTTOM = 34 };

static const char *const plot_ref_color = "#1f5fa8";    /* reference: blue */
static const char *const plot_run_color = "#d1495b";    /* run: red */
static const char *const plot_tube_color = "#7fa7d9";   /* tube: light blue, translucent */

/* Text for XML: &, <, >, " escaped. */
void plot_xml_text(FILE *f, const char *z)
{
    for (; *z; z++)
        switch (*z) {
        case '&': fputs("&amp;", f); break;
        case '<': fputs("&lt;", f); break;
        case '>': fputs("&gt;", f); break;
        case '"': fputs("&quot;", f); break;
        default: fputc(*z, f);
        }
}

/* A tick spacing of 1, 2 or 5 times a power of ten giving about n ticks. */
static double plot_step(double span, int n)
{
    double raw = span / n, p = pow(10, floor(log10(raw))), m = raw / p;
    return (m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10) * p;
}

typedef struct Frame {
    double x0, y0, w, h;                          /* the plot area in pixels */
    double t0, t1, v0, v1;                        /* the data range shown */
} Frame;

static double fx(const Frame *fr, double t) { return fr->x0 + (t - fr->t0) / (fr->t1 - fr->t0) * fr->w; }
static double fy(const Frame *fr, double v) { return fr->y0 + fr->h - (v - fr->v0) / (fr->v1 - fr->v0) * fr->h; }

/* The first index with t[i] >= s (t non-decreasing). */
static long plot_lower(const double *t, long n, double s)
{
    long lo = 0, hi = n;
    while (lo < hi) {
        long mid = lo + (hi - lo) / 2;
        if (t[mid] < s) lo = mid + 1; else hi = mid;
    }
    return lo;
}

/* The points of one pixel column in time order: its first, lowest,
   highest and last, which keeps every spike and step. */
static void plot_flush(FILE *f, const Frame *fr, const double *t, const double *v, long *idx, int *pen)
{
    long a = idx[1] < idx[2] ? idx[1] : idx[2], b = idx[1] < idx[2] ? idx[2] : idx[1];
    long pts[4];
    int k, np = 0;
    pts[np++] = idx[0];
    if (a != pts[np - 1]) pts[np++] = a;
    if (b != pts[np - 1]) pts[np++] = b;
    if (idx[3] != pts[np - 1]) pts[np++] = idx[3];
    for (k = 0; k < np; k++) {
        fprintf(f, "%s%.1f %.1f", *pen ? " L" : (k || *pen ? " M" : "M"), fx(fr, t[pts[k]]), fy(fr, v[pts[k]]));
        *pen = 1;
    }
}

/* A curve as a path, decimated per pixel column (plot_flush); a gap (NaN)
   starts a new subpath. */
static void plot_curve(FILE *f, const Frame *fr, const double *t, const double *v, long n,
                       const char *color, double width, const char *dash)
{
    long i = plot_lower(t, n, fr->t0), end = plot_lower(t, n, fr->t1), col = 0;
    long idx[4] = {0, 0, 0, 0};                   /* first, lowest, highest, last */
    int pen = 0, have = 0, any = 0;

    if (i > 0) i--;                               /* one point either side: lines reach the edges */
    if (end < n) end++;
    fprintf(f, "<path fill=\"none\" stroke=\"%s\" stroke-width=\"%g\"%s%s%s d=\"", color, width,
            dash ? " stroke-dasharray=\"" : "", dash ? dash : "", dash ? "\"" : "");
    for (; i < end; i++) {
        long c;
        if (!isfinite(v[i])) {
            if (have) {
                if (any && !pen) fputc(' ', f);
                plot_flush(f, fr, t, v, idx, &pen);
                any = 1;
            }
            have = 0;
            pen = 0;
            continue;
        }
        c = (long)floor(fx(fr, t[i]));
        if (have && c != col) {
            if (any && !pen) fputc(' ', f);
            plot_flush(f, fr, t, v, idx, &pen);
            any = 1;
            have = 0;
        }
        if (!have) {
            col = c;
            idx[0] = idx[1] = idx[2] = idx[3] = i;
            have = 1;
        } else {
            if (v[i] < v[idx[1]]) idx[1] = i;
            if (v[i] > v[idx[2]]) idx[2] = i;
            idx[3] = i;
        }
    }
    if (have) {
        if (any && !pen) fputc(' ', f);
        plot_flush(f, fr, t, v, idx, &pen);
        any = 1;
    }
    if (!any)
        fputs("M0 0", f);                         /* an empty path is not valid SVG */
    fputs("\"/>\n", f);
}

/* The tube: per pixel column the highest upper and lowest lower edge, as
   one polygon per stretch without gaps. */
static void plot_band(FILE *f, const Frame *fr, const double *t, const double *lo, const double *hi, long n)
{
    long i = plot_lower(t, n, fr->t0), end = plot_lower(t, n, fr->t1), k, m = 0;
    double *xs, *ys_hi, *ys_lo;

    if (i > 0) i--;
    if (end < n) end++;
    xs = xmalloc((size_t)(end - i + 1) * sizeof *xs);
    ys_hi = xmalloc((size_t)(end - i + 1) * sizeof *ys_hi);
    ys_lo = xmalloc((size_t)(end - i + 1) * sizeof *ys_lo);
    for (;; i++) {
        int gap = i == end || !isfinite(lo[i]) || !isfinite(hi[i]);
        if (!gap) {
            double x = floor(fx(fr, t[i])) + 0.5;
            if (m > 0 && xs[m - 1] == x) {
                ys_hi[m - 1] = fmin(ys_hi[m - 1], fy(fr, hi[i]));
                ys_lo[m - 1] = fmax(ys_lo[m - 1], fy(fr, lo[i]));
            } else {
                xs[m] = x;
                ys_hi[m] = fy(fr, hi[i]);
                ys_lo[m] = fy(fr, lo[i]);
                m++;
            }
        }
        if ((gap || i == end) && m > 0) {
            fprintf(f, "<path fill=\"%s\" fill-opacity=\"0.45\" stroke=\"none\" d=\"M", plot_tube_color);
            for (k = 0; k < m; k++)
                fprintf(f, "%s%.1f %.1f", k ? " L" : "", xs[k], ys_hi[k]);
            for (k = m - 1; k >= 0; k--)
                fprintf(f, " L%.1f %.1f", xs[k], ys_lo[k]);
            fputs(" Z\"/>\n", f);
            m = 0;
        }
        if (i == end)
            break;
    }
    free(xs);
    free(ys_hi);
    free(ys_lo);
}

static void plot_range(const double *t, const double *v, long n, double t0, double t1, double *lo, double *hi)
{
    long i;
    if (!v)
        return;
    for (i = plot_lower(t, n, t0); i < n && t[i] <= t1; i++)
        if (isfinite(v[i])) {
            if (v[i] < *lo) *lo = v[i];
            if (v[i] > *hi) *hi = v[i];
        }
}

static void plot_panel(FILE *f, const PlotPanel *p, double y, int width, int height, double t0, double t1)
{
    Frame fr;
    double lo = INFINITY, hi = -INFINITY, st, v, lx;
    int k;

    fr.x0 = PLOT_LEFT;
    fr.y0 = y + PLOT_TOP;
    fr.w = width - PLOT_LEFT - PLOT_RIGHT;
    fr.h = height - PLOT_TOP - PLOT_BOTTOM;
    fr.t0 = t0;
    fr.t1 = t1;
    plot_range(p->t, p->ref, p->n, t0, t1, &lo, &hi);
    plot_range(p->t, p->run, p->n, t0, t1, &lo, &hi);
    plot_range(p->t, p->lo, p->n, t0, t1, &lo, &hi);
    plot_range(p->t, p->hi, p->n, t0, t1, &lo, &hi);
    if (!(lo <= hi))
        lo = 0, hi = 1;
    if (hi - lo <= 1e-12 * fmax(fabs(lo), fabs(hi)) || hi == lo) {
        double d = lo != 0 ? fabs(lo) * 0.1 : 1;
        lo -= d, hi += d;
    }
    st = plot_step(hi - lo, 5);
    fr.v0 = floor(lo / st) * st;
    fr.v1 = ceil(hi / st) * st;

    /* the frame, the grid and the tick labels */
    fprintf(f, "<rect x=\"%g\" y=\"%g\" width=\"%g\" height=\"%g\" fill=\"#ffffff\" stroke=\"#888888\"/>\n",
            fr.x0, fr.y0, fr.w, fr.h);
    for (v = fr.v0; v <= fr.v1 + st * 0.5; v += st) {
        double yy = fy(&fr, v), vv = fabs(v) < st * 1e-9 ? 0 : v;
        fprintf(f, "<line x1=\"%g\" y1=\"%.1f\" x2=\"%g\" y2=\"%.1f\" stroke=\"#e3e3e3\"/>\n", fr.x0, yy, fr.x0 + fr.w, yy);
        fprintf(f, "<text x=\"%g\" y=\"%.1f\" text-anchor=\"end\">%.4g</text>\n", fr.x0 - 5, yy + 4, vv);
    }
    st = plot_step(t1 - t0, 8);
    for (v = ceil(t0 / st) * st; v <= t1 + st * 1e-9; v += st) {
        double xx = fx(&fr, v), vv = fabs(v) < st * 1e-9 ? 0 : v;
        fprintf(f, "<line x1=\"%.1f\" y1=\"%g\" x2=\"%.1f\" y2=\"%g\" stroke=\"#e3e3e3\"/>\n", xx, fr.y0, xx, fr.y0 + fr.h);
        fprintf(f, "<text x=\"%.1f\" y=\"%g\" text-anchor=\"middle\">%.6g</text>\n", xx, fr.y0 + fr.h + 15, vv);
    }
    fprintf(f, "<text x=\"%g\" y=\"%g\" text-anchor=\"end\" fill=\"#555555\">time (s)</text>\n",
            fr.x0 + fr.w, fr.y0 + fr.h + 29);
    fprintf(f, "<text x=\"%g\" y=\"%g\" font-weight=\"bold\" font-size=\"14\">", fr.x0, y + 19);
    plot_xml_text(f, p->title);
    fputs("</text>\n", f);

    /* the legend, right-aligned above the frame */
    lx = fr.x0 + fr.w;
    for (k = 2; k >= 0; k--) {
        const char *label = k == 0 ? (p->lo ? (p->tube_label ? p->tube_label : "tube") : NULL) : k == 1 ? (p->ref ? p->ref_label : NULL) : (p->run ? p->run_label : NULL);
        const char *color = k == 0 ? plot_tube_color : k == 1 ? plot_ref_color : plot_run_color;
        double wlab;
        if (!label)
            continue;
        wlab = 7.0 * (double)strlen(label) + 26;
        lx -= wlab;
        if (k == 0)
            fprintf(f, "<rect x=\"%.1f\" y=\"%g\" width=\"16\" height=\"9\" fill=\"%s\" fill-opacity=\"0.45\"/>\n", lx, y + 11, color);
        else
            fprintf(f, "<line x1=\"%.1f\" y1=\"%g\" x2=\"%.1f\" y2=\"%g\" stroke=\"%s\" stroke-width=\"2\"/>\n", lx, y + 15, lx + 16, y + 15, color);
        fprintf(f, "<text x=\"%.1f\" y=\"%g\">", lx + 20, y + 19);
        plot_xml_text(f, label);
        fputs("</text>\n", f);
    }

    fprintf(f, "<svg x=\"%g\" y=\"%g\" width=\"%g\" height=\"%g\" viewBox=\"%g %g %g %g\" overflow=\"hidden\">\n",
            fr.x0, fr.y0, fr.w, fr.h, fr.x0, fr.y0, fr.w, fr.h);
    if (p->lo && p->hi)
        plot_band(f, &fr, p->t, p->lo, p->hi, p->n);
    if (p->ref)
        plot_curve(f, &fr, p->t, p->ref, p->n, plot_ref_color, 1.6, NULL);
    if (p->run)
        plot_curve(f, &fr, p->t, p->run, p->n, plot_run_color, 1.2, p->ref ? "5 3" : NULL);
    if (isfinite(p->mark_t) && p->mark_t >= t0 && p->mark_t <= t1)
        fprintf(f, "<line x1=\"%.1f\" y1=\"%g\" x2=\"%.1f\" y2=\"%g\" stroke=\"#333333\" stroke-dasharray=\"2 3\"/>\n",
                fx(&fr, p->mark_t), fr.y0, fx(&fr, p->mark_t), fr.y0 + fr.h);
    fputs("</svg>\n", f);
}

void plot_svg(FILE *f, const PlotPanel *p, int npanel, int width, int height, double t0, double t1)
{
    int k;

    if (t0 >= t1) {                               /* the panels' span */
        t0 = INFINITY, t1 = -INFINITY;
        for (k = 0; k < npanel; k++)
            if (p[k].n > 0) {
                t0 = fmin(t0, p[k].t[0]);
                t1 = fmax(t1, p[k].t[p[k].n - 1]);
            }
        if (!(t0 < t1))
            t0 = t0 < INFINITY ? t0 : 0, t1 = t0 + 1;
    }
    fprintf(f, "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%d\" height=\"%d\" viewBox=\"0 0 %d %d\" "
               "font-family=\"DejaVu Sans, Helvetica, Arial, sans-serif\" font-size=\"12\">\n",
            width, height * npanel, width, height * npanel);
    fprintf(f, "<rect width=\"%d\" height=\"%d\" fill=\"#fafafa\"/>\n", width, height * npanel);
    for (k = 0; k < npanel; k++)
        plot_panel(f, &p[k], (double)k * height, width, height, t0, t1);
    fputs("</svg>\n", f);
}
