/*
** check_thermal.c: models/lib/thermal.spool against closed forms (the models in tests/thermal).
** - cooling.spool: a 10 kJ/K capacity at 90 degC cooling through 100 W/K to 20 degC follows
**   Q = G*(T0 - Ta)*exp(-t*G/C) to 1e-8 relative at rtol = atol = 1e-12;
** - sump.spool: the sump's mixing (continuous eq. 4) is first order with tau = m/m_dot = 22 s, to 1e-8;
** - cooler.spool: the exchanger (parallel and counter flow) against the effectiveness-NTU closed
**   form to 1e-6 on every row, through equal capacity rates and equal (zero) inlet differences;
**   oil side heat = coolant side heat (eq. 6) to rounding; Q = UA*LMTD of its end differences;
** - lmtd.spool: lmtd() against (d1 - d2)/ln(d1/d2) (written with log1p, exact near equality),
**   its limit d1 at equal differences, both branches of the series switch, 0 where they cross.
*/
#define _POSIX_C_SOURCE 200809L
#include "simcheck.h"

#include <math.h>
#include <stdio.h>

static int run(const char *model, const char *out, const char *stop, const char *sample, const char *set)
{
    const char *a[20];
    int n = 0;
    a[n++] = sc_src(model);
    a[n++] = "--rtol"; a[n++] = "1e-12";
    a[n++] = "--atol"; a[n++] = "1e-12";
    a[n++] = "--stop"; a[n++] = stop;
    a[n++] = "--sample"; a[n++] = sample;
    if (set) { a[n++] = "--set"; a[n++] = set; }
    a[n++] = "--output"; a[n++] = out;
    a[n] = NULL;
    return sc_run(NULL, "err.txt", a);
}

/* worst |f(row) - ref(row)| / |ref(row)| of column name against an exponential A*exp(-t/tau) + B */
static double exp_err(const Csv *c, const char *name, double A, double tau, double B)
{
    int i, t = csv_col(c, "time"), k = csv_col(c, name);
    double worst = 0;
    for (i = 0; i < c->nrow; i++) {
        double ref = A * exp(-csv_at(c, i, t) / tau) + B;
        worst = fmax(worst, sc_relerr(csv_at(c, i, k), ref));
    }
    return worst;
}

/* effectiveness-NTU, written with Cmin/Cmax (not the library's form) */
static double entu(int counter, double dT, double UA, double Ch, double Cc)
{
    double cmin = fmin(Ch, Cc), cmax = fmax(Ch, Cc), cr = cmin / cmax, ntu = UA / cmin, eps;
    if (!counter)
        eps = (1 - exp(-ntu * (1 + cr))) / (1 + cr);
    else if (fabs(1 - cr) < 1e-12)
        eps = ntu / (1 + ntu);
    else
        eps = (1 - exp(-ntu * (1 - cr))) / (1 - cr * exp(-ntu * (1 - cr)));
    return eps * cmin * dT;
}

static void cooler(int counter)
{
    Csv c;
    int i, rows = 0, seen_equal = 0, seen_zero = 0;
    double eq = 0, bal = 0, lm = 0;
    const char *csv = counter ? "counter.csv" : "parallel.csv";
    if (!sc_check(run("tests/thermal/cooler.spool", csv, "10", "0.5", counter ? "counter=1" : "counter=0") == 0,
                  "%s cooler runs", counter ? "counter-flow" : "parallel-flow")
        || csv_read(sc_tmp(csv), &c) != 0)
        return;
    for (i = 0; i < c.nrow; i++) {
        double t = csv_at(&c, i, csv_col(&c, "time"));
        double m = 0.1 + 0.04 * t, Toi = 383.15 - 4 * t;          /* the inputs of cooler.spool */
        double Q = csv_at(&c, i, csv_col(&c, "Q")), ref = entu(counter, Toi - 361.15, 250, m * 2000, 0.2 * 3600);
        double Qo = csv_at(&c, i, csv_col(&c, "Qo")), Qc = csv_at(&c, i, csv_col(&c, "Qc"));
        double d1 = csv_at(&c, i, csv_col(&c, "d1")), d2 = csv_at(&c, i, csv_col(&c, "d2"));
        double l = csv_at(&c, i, csv_col(&c, "lm"));
        /* 1e-6 relative; 1e-7 W absolute where Q passes 0: time is printed to 10 digits, which
           moves Toi by up to 4 K/s * 5e-10 s and Q by 250 W/K times that */
        eq = fmax(eq, fabs(Q - ref) / (1e-6 * fabs(ref) + 1e-7));
        /* the outputs are printed to 10 significant digits: 1e-9 relative covers their rounding */
        bal = fmax(bal, fabs(Qo - Qc) / (1e-9 * fabs(Qc) + 1e-9));
        if (d1 * d2 > 0 && fabs(d1 - d2) > 1e-6)
            lm = fmax(lm, fabs(250 * l - Q) / (1e-6 * fabs(Q)));
        if (t == 6.5) seen_equal = 1;
        if (t == 5.5) seen_zero = fabs(Q) <= 1e-9 && fabs(l) <= 1e-12 && isfinite(l); /* Toi - 361.15 is 6e-14 K, not 0, in doubles */
        rows++;
    }
    sc_check(eq <= 1, "%s: Q against effectiveness-NTU on %d rows: worst error %.3g of its tolerance", csv, rows, eq);
    sc_check(seen_equal, "%s: a row at equal capacity rates (t = 6.5 s)", csv);
    sc_check(seen_zero, "%s: Q = 0 and LMTD = 0 at equal inlet temperatures (t = 5.5 s)", csv);
    sc_check(bal <= 1, "%s: oil side heat = coolant side heat (eq. 6): worst %.3g of 1e-9 relative", csv, bal);
    sc_check(lm <= 1, "%s: Q = UA*LMTD(dT1, dT2): worst %.3g of 1e-6 relative", csv, lm);
    csv_free(&c);
}

int main(int argc, char **argv)
{
    Csv c;
    sc_init(argc, argv, "thermal");

    if (sc_check(run("tests/thermal/cooling.spool", "cooling.csv", "500", "5", NULL) == 0, "cooling runs")
        && csv_read(sc_tmp("cooling.csv"), &c) == 0) {
        /* rtol 1e-12; the CSV's 10 digits add 5e-11 */
        double e = exp_err(&c, "Q", 100 * 70, 100, 0);
        sc_check(e <= 1e-8, "capacity through a conductance: Q = 7000 W*exp(-t/100 s) to %.2e (limit 1e-8)", e);
        e = exp_err(&c, "T", 70, 100, 293.15);
        sc_check(e <= 1e-8, "T = 20 degC + 70 K*exp(-t/100 s) to %.2e (limit 1e-8)", e);
        csv_free(&c);
    }
    if (sc_check(run("tests/thermal/sump.spool", "sump.csv", "110", "1", NULL) == 0, "sump runs")
        && csv_read(sc_tmp("sump.csv"), &c) == 0) {
        double e = exp_err(&c, "Q", 0.25 * 2000 * 60, 22, 0);
        sc_check(e <= 1e-8, "sump mixing: Q = 30 kW*exp(-t/22 s) to %.2e (limit 1e-8)", e);
        e = exp_err(&c, "T", -60, 22, 373.15);
        sc_check(e <= 1e-8, "sump T = 100 degC - 60 K*exp(-t/22 s) to %.2e (limit 1e-8)", e);
        csv_free(&c);
    }
    cooler(0);
    cooler(1);
    if (sc_check(run("tests/thermal/lmtd.spool", "lmtd.csv", "12", "0.25", NULL) == 0, "lmtd runs")
        && csv_read(sc_tmp("lmtd.csv"), &c) == 0) {
        int i, near = 0, eq = 0, crossed = 0, bad = 0;
        double worst = 0;
        for (i = 0; i < c.nrow; i++) {
            double d2 = csv_at(&c, i, csv_col(&c, "x2")), l = csv_at(&c, i, csv_col(&c, "lm"));
            double ln = csv_at(&c, i, csv_col(&c, "lm_neg"));
            if (!isfinite(l) || !isfinite(ln))
                bad++;
            if (d2 > 0) {
                double ref = d2 == 10 ? 10 : (10 - d2) / log1p((10 - d2) / d2);
                worst = fmax(worst, fmax(sc_relerr(l, ref), sc_relerr(-ln, ref)));
                if (d2 == 10) eq++;
                else if (fabs(d2 - 10) < 2e-3) near++;
            } else {
                crossed++;
                /* 0 where they cross; the row at the crossing instant itself (|d2| at rounding)
                   may still show the branch before the event, d1/ln(d1/|d2|), finite */
                if ((l != 0 || ln != 0) && fabs(d2) > 1e-12) bad++;
            }
        }
        /* the library's series and its log/exp branch are exact to rounding; the CSV's 10
           significant digits round lm by up to 5e-10 relative (and d2, its reference's input) */
        sc_check(worst <= 1e-9 && eq > 0 && near >= 2,
                 "lmtd = (d1 - d2)/ln(d1/d2), d1 at equality: worst %.2e (limit 1e-9) over %d equal and %d near-equal rows",
                 worst, eq, near);
        sc_check(bad == 0 && crossed > 0, "lmtd finite everywhere and 0 on %d rows where the differences cross (%d bad)",
                 crossed, bad);
        csv_free(&c);
    }
    return sc_finish();
}
