/*
** check_dct.c: models/dct.spool over the five scenarios of models/data/dct_*.csv, shortened to
** their first seconds (one launch, four shifts; the full 3-minute runs are in docs/library.md).
** Per scenario, one CVODE run at rtol 1e-8 and one run of the 1 ms real-time step (ROS2):
**   under CVODE the slip energy equals the heat stored plus the heat to the air plus the heat
**     to the coolant to 1e-6 of the slip energy at every output row, and every temperature
**     stays in a plausible range;
**   the 1 ms step against that CVODE run:
**     NRMSE (RMSE over the range of the CVODE signal, as spool diff computes it) of the clutch
**     pressures <= 1 %, of every temperature <= 0.5 % (the limits); the clutch oil inlet
**     and sump figures printed beside the paper's NRMSE (model against car) for the same signals.
*/
#define _POSIX_C_SOURCE 200809L
#include "simcheck.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

typedef struct Scenario { const char *name, *stop; double paper_in, paper_sump; } Scenario;

/* The paper's NRMSE table (NOTES.md): clutch oil inlet / sump, model against the car */
static const Scenario SCEN[] = {
    { "handling", "12", 0.02, 0.03 },     /* four shifts */
    { "thrust_first", "12", 0.04, 0.12 }, /* one race start and most of its acceleration */
    { "reverse", "12", 0.15, 0.06 },      /* one pull-away in reverse */
    { "const55", "20", 0.09, 0.06 },
    { "const240", "20", 0.06, 0.11 },
};
#define NSCEN (int)(sizeof SCEN / sizeof SCEN[0])

static const char *TEMPS[] = { "T_clutch1", "T_clutch2", "T_oil_in", "T_bell", "T_sump", "T_housing", "T_cool_out" };
#define NTEMP (int)(sizeof TEMPS / sizeof TEMPS[0])

static int run(const Scenario *s, const char *solver, const char *rtol, const char *out)
{
    char input[512];
    const char *a[20];
    int n = 0;
    snprintf(input, sizeof input, "%s", sc_src("models/data/"));
    strncat(input, "dct_", sizeof input - strlen(input) - 1);
    strncat(input, s->name, sizeof input - strlen(input) - 1);
    strncat(input, ".csv", sizeof input - strlen(input) - 1);
    a[n++] = sc_src("models/dct.spool");
    a[n++] = "--input"; a[n++] = input;
    a[n++] = "--stop"; a[n++] = s->stop;
    a[n++] = "--sample"; a[n++] = "0.01";
    if (solver) { a[n++] = "--solver"; a[n++] = solver; a[n++] = "--step"; a[n++] = "1ms"; a[n++] = "--no-verify"; }
    if (rtol) { a[n++] = "--rtol"; a[n++] = rtol; }
    a[n++] = "--output"; a[n++] = out;
    a[n] = NULL;
    return sc_run(NULL, "err.txt", a);
}

static int balance(const Scenario *s)
{
    char out[64];
    Csv c;
    int i, k, es, ea, ec, eh, bad = 0;
    double worst = 0, e_end;
    snprintf(out, sizeof out, "ref_%s.csv", s->name);
    if (!sc_check(run(s, NULL, "1e-8", out) == 0, "%s: CVODE run (rtol 1e-8)", s->name) || csv_read(sc_tmp(out), &c) != 0)
        return 1;
    es = csv_col(&c, "slip_energy"); ea = csv_col(&c, "heat_air"); ec = csv_col(&c, "heat_coolant");
    eh = csv_col(&c, "heat_stored");
    e_end = csv_at(&c, c.nrow - 1, es);
    for (i = 0; i < c.nrow; i++) {
        double b = csv_at(&c, i, es) - csv_at(&c, i, eh) - csv_at(&c, i, ea) - csv_at(&c, i, ec);
        worst = fmax(worst, fabs(b) / e_end);
    }
    /* every scenario slips: at least 1 kJ in its first seconds */
    sc_check(e_end > 1e3, "%s: slip energy %.6g J over %s s", s->name, e_end, s->stop);
    /* the limit; a linear invariant of the flows, so CVODE keeps it far tighter */
    sc_check(worst <= 1e-6, "%s: slip energy = stored + air + coolant to %.2e of the slip energy (limit 1e-6)", s->name,
             worst);
    /* plausible: nothing below the coldest source (air 25 degC) or above 250 degC (a clutch pack)
       or 150 degC (the oil, its usual limit); the start is 50 degC, the coolant 88 degC */
    for (k = 0; k < NTEMP; k++) {
        int col = csv_col(&c, TEMPS[k]);
        double hi = strncmp(TEMPS[k], "T_clutch", 8) == 0 ? 250 + 273.15 : 150 + 273.15, mn = 1e9, mx = -1e9;
        for (i = 0; i < c.nrow; i++) {
            mn = fmin(mn, csv_at(&c, i, col));
            mx = fmax(mx, csv_at(&c, i, col));
        }
        if (mn < 298.15 - 1e-6 || mx > hi) {
            bad++;
            printf("  %s: %s from %.2f to %.2f degC\n", s->name, TEMPS[k], mn - 273.15, mx - 273.15);
        }
    }
    sc_check(bad == 0, "%s: temperatures within 25 degC .. 150 degC (oil, housing), 250 degC (clutches)", s->name);
    csv_free(&c);
    return 0;
}

/* NRMSE of column name of b against a, on the rows both have at one time (the last row of an
   instant with events) */
static double nrmse(const Csv *a, const Csv *b, const char *name)
{
    int ta = csv_col(a, "time"), tb = csv_col(b, "time"), ca = csv_col(a, name), cb = csv_col(b, name);
    int i = 0, j = 0, n = 0;
    double s = 0, mn = 1e300, mx = -1e300;
    while (i < a->nrow && j < b->nrow) {
        double x = csv_at(a, i, ta), y = csv_at(b, j, tb);
        if (i + 1 < a->nrow && csv_at(a, i + 1, ta) == x) { i++; continue; }
        if (j + 1 < b->nrow && csv_at(b, j + 1, tb) == y) { j++; continue; }
        if (fabs(x - y) < 1e-9) {
            double r = csv_at(a, i, ca), d = csv_at(b, j, cb) - r;
            s += d * d;
            mn = fmin(mn, r);
            mx = fmax(mx, r);
            n++;
            i++; j++;
        } else if (x < y) i++;
        else j++;
    }
    return n > 0 && mx > mn ? sqrt(s / n) / (mx - mn) : HUGE_VAL;
}

static void realtime(const Scenario *s)
{
    char ref[64], out[64];
    Csv a, b;
    int k;
    snprintf(ref, sizeof ref, "ref_%s.csv", s->name);
    snprintf(out, sizeof out, "rt_%s.csv", s->name);
    if (!sc_check(run(s, "rt", NULL, out) == 0, "%s: 1 ms step", s->name) || csv_read(sc_tmp(ref), &a) != 0)
        return;
    if (csv_read(sc_tmp(out), &b) != 0) {
        csv_free(&a);
        return;
    }
    {
        double n_in = nrmse(&a, &b, "T_oil_in"), n_sump = nrmse(&a, &b, "T_sump");
        double n_p1 = nrmse(&a, &b, "p1"), n_p2 = nrmse(&a, &b, "p2");
        printf("%-12s NRMSE 1 ms step vs CVODE: oil inlet %.3f %%, sump %.3f %% (paper, model vs car: %.0f %%, %.0f %%); "
               "p1 %.3f %%, p2 %.3f %%\n", s->name, 100 * n_in, 100 * n_sump, 100 * s->paper_in, 100 * s->paper_sump,
               100 * n_p1, 100 * n_p2);
        for (k = 0; k < NTEMP; k++) {
            double n = nrmse(&a, &b, TEMPS[k]);
            sc_check(n <= 0.005, "%s: %s within 0.5 %% NRMSE (%.3f %%)", s->name, TEMPS[k], 100 * n);
        }
        sc_check(n_in <= 0.005 && n_sump <= 0.005, "%s: oil inlet and sump temperatures within 0.5 %% NRMSE", s->name);
        /* a clutch that stays open over the window has no pressure range: its NRMSE is not a measure */
        sc_check(n_p1 <= 0.01 || !isfinite(n_p1), "%s: p1 within 1 %% NRMSE (%.3f %%)", s->name, 100 * n_p1);
        sc_check(n_p2 <= 0.01 || !isfinite(n_p2), "%s: p2 within 1 %% NRMSE (%.3f %%)", s->name, 100 * n_p2);
    }
    csv_free(&a);
    csv_free(&b);
}

int main(int argc, char **argv)
{
    int i;
    sc_init(argc, argv, "dct");
    for (i = 0; i < NSCEN; i++)
        if (balance(&SCEN[i]) == 0)
            realtime(&SCEN[i]);
    return sc_finish();
}
