/*
** html.c: the report of spool diff --report DIR: one self-contained page (styles inline, SVG
** inline, no script, no network) with a summary table and, per signal shown, its plots.
*/
#define _POSIX_C_SOURCE 200809L
#include "compare.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* A file name for a signal: letters, digits, '-', '_' and '.' kept, the rest '_'. */
static void html_file_name(char *out, size_t cap, const char *name)
{
    size_t i;
    for (i = 0; name[i] && i + 5 < cap; i++) {
        char c = name[i];
        out[i] = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' || c == '_' || c == '.'
                     ? c : '_';
    }
    strcpy(out + i, ".svg");
}

static void html_num(FILE *f, double x)
{
    if (isnan(x)) fputs("NaN", f);
    else if (isinf(x)) fputs(x > 0 ? "inf" : "-inf", f);
    else fprintf(f, "%.4g", x);
}

/* The plots of one signal: REF, tube and RUN over the whole span, the
   deviation outside the band against the tolerance, and for a failing
   signal the same around its worst instant. */
static void html_plots(FILE *f, const Table *ref, const Table *run, const Align *al, const SigResult *r,
                       const char *refpath, const char *runpath, int zoom)
{
    TubeTrace tr;
    SigResult again = *r;
    PlotPanel p[2];
    double *ntol;
    long u;

    memset(&tr, 0, sizeof tr);
    tube_signal(ref, run, al, &again, &tr);
    ntol = xmalloc((size_t)al->n * sizeof *ntol);
    for (u = 0; u < al->n; u++)
        ntol[u] = -tr.tol[u];
    memset(p, 0, sizeof p);
    p[0].title = r->name;
    p[0].n = al->n;
    p[0].t = al->t;
    p[0].ref = tr.ref;
    p[0].run = tr.run;
    p[0].lo = tr.lo;
    p[0].hi = tr.hi;
    p[0].ref_label = refpath;
    p[0].run_label = runpath;
    p[0].mark_t = r->pass ? NAN : r->worst_t;
    p[1] = p[0];
    p[1].title = "deviation outside the time-widened reference, and the tolerance";
    p[1].ref = NULL;
    p[1].run = tr.dev;
    p[1].lo = ntol;
    p[1].hi = tr.tol;
    p[1].run_label = "deviation";
    p[1].tube_label = "tolerance";
    if (!zoom) {
        plot_svg(f, p, 2, 900, 250, 0, 0);
    } else {
        /* about 40 of REF's instants either side of the worst, or 2 % of the span */
        double span = al->t[al->n - 1] - al->t[0], step = span / (double)(ref->nrow > 1 ? ref->nrow - 1 : 1);
        double w = fmax(fmax(40 * step, 4 * r->tol.time_tol), span * 0.02);
        double t0 = fmax(al->t[0], r->worst_t - w), t1 = fmin(al->t[al->n - 1], r->worst_t + w);
        if (t1 > t0)
            plot_svg(f, p, 2, 900, 250, t0, t1);
    }
    free(ntol);
    tube_trace_free(&tr);
}

int html_report(const char *dir, const char *refpath, const char *runpath, const Table *ref,
                const Table *run, const Align *al, SigResult *res, int nres, int all, int span_ok)
{
    char *path, *tmp, fname[300];
    FILE *f;
    int i, nfail = 0;

    if (mkdir(dir, 0777) != 0 && errno != EEXIST) {
        diag_plain_error("cannot create report directory '%s': %s", dir, strerror(errno));
        return 1;
    }
    path = xmalloc(strlen(dir) + 400);
    tmp = xmalloc(strlen(dir) + 400);
    for (i = 0; i < nres; i++)
        nfail += !res[i].pass;

    /* a plot file per signal shown, the same SVG the page holds */
    for (i = 0; i < nres; i++) {
        if ((res[i].pass && !all) || res[i].jrun < 0 || res[i].nan_ref)
            continue;
        html_file_name(fname, sizeof fname, res[i].name);
        sprintf(path, "%s/%s", dir, fname);
        sprintf(tmp, "%s/.%s.tmp", dir, fname);
        if (!(f = fopen(tmp, "w")))
            goto fail;
        fputs("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n", f);
        html_plots(f, ref, run, al, &res[i], refpath, runpath, 0);
        if (fclose(f) != 0 || rename(tmp, path) != 0)
            goto fail;
    }

    sprintf(path, "%s/index.html", dir);
    sprintf(tmp, "%s/.index.html.tmp", dir);
    if (!(f = fopen(tmp, "w")))
        goto fail;
    /* XHTML syntax, so that xmllint checks the page and its SVGs as XML */
    fputs("<!DOCTYPE html>\n<html xmlns=\"http://www.w3.org/1999/xhtml\" lang=\"en\">\n<head>\n"
          "<meta charset=\"utf-8\"/>\n<title>spool diff: ", f);
    plot_xml_text(f, runpath);
    fputs(" against ", f);
    plot_xml_text(f, refpath);
    fputs("</title>\n<style>\n"
          "body { font-family: 'DejaVu Sans', Helvetica, Arial, sans-serif; margin: 24px; color: #222; background: #fff; }\n"
          "h1 { font-size: 20px; margin-bottom: 4px; } h2 { font-size: 16px; margin: 28px 0 6px; }\n"
          ".files { color: #555; margin: 0 0 12px; }\n"
          ".verdict { font-size: 18px; font-weight: bold; padding: 8px 12px; display: inline-block; border-radius: 4px; }\n"
          ".ok { background: #dff3e3; color: #1d6b2f; } .bad { background: #fbe0e0; color: #a12222; }\n"
          "table { border-collapse: collapse; margin-top: 14px; font-size: 13px; }\n"
          "th, td { border-bottom: 1px solid #ddd; padding: 4px 10px; text-align: right; white-space: nowrap; }\n"
          "td.over { color: #a12222; font-weight: bold; background: #fdf0f0; }\n"
          "th { background: #f2f2f2; } td.name, th.name { text-align: left; font-family: monospace; }\n"
          "td.pass { color: #1d6b2f; font-weight: bold; text-align: center; } td.fail { color: #a12222; font-weight: bold; text-align: center; }\n"
          ".note { color: #555; font-size: 13px; max-width: 900px; }\n"
          "</style>\n</head>\n<body>\n<h1>spool diff</h1>\n<p class=\"files\">reference <b>", f);
    plot_xml_text(f, refpath);
    fprintf(f, "</b> (%ld rows), run <b>", ref->nrow);
    plot_xml_text(f, runpath);
    fprintf(f, "</b> (%ld rows): %ld instants, %ld in both files</p>\n", run->nrow, al->n, al->ncommon);
    if (nfail)
        fprintf(f, "<p class=\"verdict bad\">FAIL: %d of %d signals outside their tolerance</p>\n", nfail, nres);
    else if (span_ok)
        fprintf(f, "<p class=\"verdict ok\">PASS: all %d signals within their tolerance</p>\n", nres);
    if (!span_ok) {
        const double *tr = ref->col[ref->tcol], *tn = run->col[run->tcol];
        fprintf(f, "<p class=\"verdict bad\">FAIL: the run covers %.10g to %.10g s, the reference %.10g to %.10g s</p>\n",
                tn[0], tn[run->nrow - 1], tr[0], tr[ref->nrow - 1]);
    }

    fputs("<table>\n<tr><th class=\"name\">signal</th><th>verdict</th><th>worst deviation</th><th>at t (s)</th>"
          "<th>of tolerance</th><th>instants outside</th><th>NRMSE %</th><th>NRMSE limit %</th>"
          "<th>abs</th><th>rel</th><th>time-tol (s)</th></tr>\n", f);
    for (i = 0; i < nres; i++) {
        const SigResult *r = &res[i];
        int linked = !(r->pass && !all) && r->jrun >= 0 && !r->nan_ref;
        fputs("<tr><td class=\"name\">", f);
        if (linked) {
            fprintf(f, "<a href=\"#sig%d\">", i);
            plot_xml_text(f, r->name);
            fputs("</a>", f);
        } else {
            plot_xml_text(f, r->name);
        }
        fprintf(f, "</td><td class=\"%s\">%s</td>", r->pass ? "pass" : "fail", r->pass ? "pass" : "FAIL");
        if (r->jrun < 0) {
            fputs("<td colspan=\"6\">missing in the run</td>", f);
        } else if (r->nan_ref || r->nan_run) {
            fprintf(f, "<td colspan=\"6\">not a number in the %s at t = ", r->nan_ref ? "reference" : "run");
            html_num(f, r->worst_t);
            fputs(" s</td>", f);
        } else {
            const char *over = r->outside ? " class=\"over\"" : "";
            fprintf(f, "<td%s>", over); html_num(f, r->worst_dev);
            fputs("</td><td>", f); html_num(f, r->worst_t);
            fprintf(f, "</td><td%s>", over); html_num(f, r->worst_ratio);
            fprintf(f, "</td><td%s>%ld of %ld</td><td%s>", over, r->outside, r->checked, r->nrmse_ok ? "" : " class=\"over\"");
            html_num(f, 100 * r->nrmse);
            fputs("</td><td>", f);
            if (r->tol.nrmse >= 0) html_num(f, 100 * r->tol.nrmse); else fputs("-", f);
            fputs("</td>", f);
        }
        fputs("<td>", f); html_num(f, r->tol.abs);
        fputs("</td><td>", f); html_num(f, r->tol.rel);
        fputs("</td><td>", f); html_num(f, r->tol.time_tol);
        fputs("</td></tr>\n", f);
    }
    fputs("</table>\n<p class=\"note\">The tube (light blue) holds every value within the tolerance abs + rel&#183;|ref| "
          "of the reference anywhere within time-tol of the instant, so an event that moves by less than time-tol stays "
          "inside. Deviation: how far the run is outside the time-widened reference (0 inside it), against the tolerance "
          "either side. NRMSE: RMSE over the instants both files have (the values after an event), divided by the "
          "reference's range.</p>\n", f);

    for (i = 0; i < nres; i++) {
        const SigResult *r = &res[i];
        if ((r->pass && !all) || r->jrun < 0 || r->nan_ref)
            continue;
        fprintf(f, "<h2 id=\"sig%d\">", i);
        plot_xml_text(f, r->name);
        fprintf(f, ": %s</h2>\n<p class=\"note\">", r->pass ? "pass" : "FAIL");
        if (r->nan_run) {
            fputs("not a number in the run at t = ", f);
            html_num(f, r->worst_t);
            fputs(" s", f);
        } else {
            fputs("worst deviation ", f);
            html_num(f, r->worst_dev);
            fputs(" at t = ", f);
            html_num(f, r->worst_t);
            fputs(" s (", f);
            html_num(f, r->worst_ratio);
            fprintf(f, " of the tolerance), outside the tube at %ld of %ld instants; NRMSE ", r->outside, r->checked);
            html_num(f, 100 * r->nrmse);
            fputs(" %", f);
        }
        fputs("</p>\n<div>\n", f);
        html_plots(f, ref, run, al, r, refpath, runpath, 0);
        fputs("</div>\n", f);
        if (!r->pass && isfinite(r->worst_t)) {
            fputs("<p class=\"note\">around the worst instant (dotted line):</p>\n<div>\n", f);
            html_plots(f, ref, run, al, r, refpath, runpath, 1);
            fputs("</div>\n", f);
        }
    }
    fputs("</body>\n</html>\n", f);
    if (fclose(f) != 0 || rename(tmp, path) != 0)
        goto fail;
    printf("spool diff: report in %s\n", path);
    free(path);
    free(tmp);
    return 0;
fail:
    diag_plain_error("cannot write '%s': %s", path, strerror(errno));
    free(path);
    free(tmp);
    return 1;
}
