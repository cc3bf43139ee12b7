/*
** sim_lang.c: the language examples simulated against closed forms: examples/arrays.spool
** (an instance array with per-element modifiers, for loops, sum), examples/inherit.spool
** (extends, a model used as a component) and examples/gearbox.spool (an enumeration, Integers,
** every with a parameter period, changed with --set; "0.5 N*m*max(...)" read as a call), and
** an array of ports connected in a for loop.
*/
#define _POSIX_C_SOURCE 200809L
#include "simcheck.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

/* Run examples/NAME.spool with the extra arguments into NAME.csv; 0 and c filled, or 1. */
static int run_example(const char *name, const char *const *extra, Csv *c)
{
    const char *args[24];
    char out[64];
    int n = 0, rc;
    snprintf(out, sizeof out, "%s.csv", strrchr(name, '/') ? strrchr(name, '/') + 1 : name);
    args[n++] = sc_src(name);
    while (*extra && n < 20)
        args[n++] = *extra++;
    args[n++] = "--output";
    args[n++] = sc_tmp(out);
    args[n] = NULL;
    rc = sc_run(NULL, "run.err", args);
    if (!sc_check(rc == 0, "%s: spool run exits 0 (got %d)", name, rc))
        return 1;
    return csv_read(sc_tmp(out), c);
}

/* n4: c[4].n as run (10, or 20 through --set 'c[4].n=20': a flat name with brackets) */
static void check_arrays(const char *set, double n4)
{
    const char *extra[] = { "--stop", "0.3", "--sample", "0.05", "--rtol", "1e-10", "--atol", "1e-6",
                            "--no-progress", NULL, NULL, NULL };
    Csv c;
    double worst = 0;
    int i, ip, it, is;
    if (set) {
        extra[9] = "--set";
        extra[10] = set;
    }
    if (run_example("examples/arrays.spool", extra, &c) != 0)
        return;
    ip = csv_col(&c, "p1");
    it = csv_col(&c, "t4");
    is = csv_col(&c, "total");
    for (i = 0; i < c.nrow && ip > 0 && it > 0 && is > 0; i++) {
        double t = csv_at(&c, i, 0);
        double p = 10e5 * (1 - exp(-t / 0.1));   /* each pack: R*C = 0.1 s, supply 10 bar */
        /* torque = n * 2 N*m/bar * p: c[4].n = 10 (the 4th modifier value); the total weighs
           the packs' n = 7, 7, 5, n4 by 0.1, 0.2, 0.3, 0.4 (7.6 * 2e-5 N*m/Pa * p for n4 = 10) */
        worst = fmax(worst, fabs(csv_at(&c, i, ip) - p) / 10e5);
        double wsum = 0.1 * 7 + 0.2 * 7 + 0.3 * 5 + 0.4 * n4;
        worst = fmax(worst, fabs(csv_at(&c, i, it) - n4 * 2e-5 * p) / (n4 * 2e-5 * 10e5));
        worst = fmax(worst, fabs(csv_at(&c, i, is) - wsum * 2e-5 * p) / (wsum * 2e-5 * 10e5));
    }
    /* rtol 1e-10 and atol 1e-6 Pa on 1e6 Pa: errors near 1e-9 of full scale; 1e-7 leaves room
       for the error's growth over the run and would still catch one wrong modifier value (0.1) */
    sc_check(c.nrow == 7 && worst < 1e-7, "arrays, c[4].n = %g: %d rows, max error / full scale = %.3g (limit 1e-7)",
             n4, c.nrow, worst);
    csv_free(&c);
}

static void check_inherit(void)
{
    static const char *const extra[] = { "--stop", "1", "--sample", "0.1", "--rtol", "1e-10", "--atol", "1e-12",
                                         "--no-progress", NULL };
    Csv c;
    double worst = 0;
    int i, jf, js;
    if (run_example("examples/inherit.spool", extra, &c) != 0)
        return;
    jf = csv_col(&c, "fast");
    js = csv_col(&c, "slow_y");
    for (i = 0; i < c.nrow && jf > 0 && js > 0; i++) {
        double t = csv_at(&c, i, 0), a = 10, b = 2;
        /* plant.lag is a FastLag: K = 2 (redeclared), T = 0.1 s (extends modifier), cmd = 0.5 from
           the parent: fast = 1 - exp(-a t); slow (T = 0.5 s) driven by it: y' = b (fast - y) */
        double fast = 1 - exp(-a * t);
        double slow = 1 - exp(-b * t) - b / (b - a) * (exp(-a * t) - exp(-b * t));
        worst = fmax(worst, fabs(csv_at(&c, i, jf) - fast));
        worst = fmax(worst, fabs(csv_at(&c, i, js) - slow));
    }
    /* values of order 1 at rtol 1e-10: 1e-7 is far above the solver's error and far below what
       K = 1 or T = 1 s (the base's defaults) would give (above 0.1) */
    sc_check(c.nrow == 11 && worst < 1e-7, "inherit: %d rows, max |error| = %.3g (limit 1e-7)", c.nrow, worst);
    csv_free(&c);
}

/* The gearbox at sample period ts: after tick k (at k*ts) the count is k; the phase is
   fill (1) for k <= 2, torque (2) for k <= 4, inertia (3) at k = 5, done (4) after; the gear
   shifts to 2 at the tick after the inertia phase (k = 6); speed integrates 2/gear m/s^2. */
static void check_gearbox(const char *ts_text, double ts)
{
    const char *extra[] = { "--stop", "0.2", "--sample", "0.01", "--solver", "rk4", "--no-progress", NULL, NULL, NULL };
    char set[64];
    Csv c;
    int i, bad = 0, in = 0, ip, ig, id, iv;
    double worst = 0;
    if (ts_text) {
        snprintf(set, sizeof set, "Ts=%s", ts_text);
        extra[7] = "--set";
        extra[8] = set;
    }
    if (run_example("examples/gearbox.spool", extra, &c) != 0)
        return;
    in = csv_col(&c, "n");
    ip = csv_col(&c, "ph");
    ig = csv_col(&c, "g");
    id = csv_col(&c, "drag");
    iv = csv_col(&c, "speed");
    for (i = 0; i < c.nrow && in > 0 && ip > 0 && ig > 0 && id > 0 && iv > 0; i++) {
        double t = csv_at(&c, i, 0);
        int k = (int)floor(t / ts + 1e-9);
        int ph = k <= 2 ? 1 : k <= 4 ? 2 : k == 5 ? 3 : 4;
        int g = k >= 6 ? 2 : 1;
        double v = t <= 6 * ts ? 2 * t : 12 * ts + (t - 6 * ts);
        bad += csv_at(&c, i, in) != k || csv_at(&c, i, ip) != ph || csv_at(&c, i, ig) != g ||
               csv_at(&c, i, id) != 0.5 * (g - 1);
        worst = fmax(worst, fabs(csv_at(&c, i, iv) - v));
    }
    /* counts, phases and gears are exact (whole numbers in doubles); the speed is piecewise
       linear between ticks on the step grid, so RK4 leaves rounding only: 1e-12 m/s */
    sc_check(c.nrow > 20 && bad == 0 && worst < 1e-12,
             "gearbox, Ts = %g s: %d rows, %d with a wrong count, phase, gear or drag; max |speed error| = %.3g",
             ts, c.nrow, bad, worst);
    csv_free(&c);
}

static const char star_model[] =
    "// Three sources into a star of resistors through an array of ports (tests/sim/sim_lang.c).\n"
    "connector Pin { potential v: V; flow i: A; }\n"
    "component R { parameter G: 1/ohm = 1 / 1 ohm; port a: Pin; port b: Pin; a.i = G * (a.v - b.v); a.i + b.i = 0; }\n"
    "component Star {\n"
    "    port leg[3]: Pin;\n"
    "    port c: Pin;\n"
    "    R r[3](G = {1 / 1 ohm, 1 / 2 ohm, 1 / 4 ohm});\n"
    "    for i in 1:3 { connect(leg[i], r[i].a); connect(r[i].b, c); }\n"
    "}\n"
    "component Src { parameter U: V = 1 V; port p: Pin; p.v = U; }\n"
    "model Net {\n"
    "    Star s;\n"
    "    Src u[3](U = {1 V, 2 V, 3 V});\n"
    "    for i in 1:3 { connect(u[i].p, s.leg[i]); }\n"
    "    output vc: V = s.c.v;\n"
    "    output i1: A = s.leg[1].i;\n"
    "}\n";

/* The star's centre, open (its flow is 0): vc = sum(G_k U_k) / sum(G_k) = 2.75 / 1.75 V; the
   flow into leg 1 is G_1 (U_1 - vc). Algebraic, so exact up to the CSV's 10 significant digits
   (5e-10 relative): 1e-9. */
static void check_port_array(void)
{
    const char *args[] = { "star.spool", "--stop", "1", "--sample", "1", "--no-progress", "--output", NULL, NULL };
    Csv c;
    int rc, i, iv, ii;
    double worst = 0, vc = 2.75 / 1.75;
    if (sc_write(sc_tmp("star.spool"), star_model) != 0) {
        sc_check(0, "write star.spool");
        return;
    }
    args[0] = sc_tmp("star.spool");
    args[7] = sc_tmp("star.csv");
    rc = sc_run(NULL, "star.err", args);
    if (!sc_check(rc == 0, "star: spool run exits 0 (got %d)", rc) || csv_read(sc_tmp("star.csv"), &c) != 0)
        return;
    iv = csv_col(&c, "vc");
    ii = csv_col(&c, "i1");
    for (i = 0; i < c.nrow && iv > 0 && ii > 0; i++) {
        worst = fmax(worst, fabs(csv_at(&c, i, iv) - vc));
        worst = fmax(worst, fabs(csv_at(&c, i, ii) - (1 - vc)));
    }
    sc_check(c.nrow == 2 && worst < 1e-9, "star (port array leg[3]): %d rows, max |error| = %.3g (limit 1e-9)",
             c.nrow, worst);
    csv_free(&c);
}

int main(int argc, char **argv)
{
    sc_init(argc, argv, "lang");
    check_arrays(NULL, 10);
    check_arrays("c[4].n=20", 20);
    check_inherit();
    check_gearbox(NULL, 0.01);
    check_gearbox("0.02", 0.02);                  /* the period is read at init: --set changes it */
    check_port_array();
    return sc_finish();
}
