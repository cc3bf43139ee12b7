/*
** sim_sampled.c: an every-block counter integrated by CVODE and Euler, with stop
** times on and off the sample grid (a stop time left behind t once broke CVODE).
*/
#define _POSIX_C_SOURCE 200809L
#include "simcheck.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

static const char sampled_model[] =
    "// A counter ticking every 10 ms drives a ramp (written by tests/sim/sim_sampled.c).\n"
    "model Sampled {\n"
    "    state y = 0;\n"
    "    discrete n = 0;\n"
    "    every 10 ms { n = pre(n) + 1; }\n"
    "    der(y) = n;\n"
    "    output count = n;\n"
    "    output y_out = y;\n"
    "}\n";

/* Closed form: the block fires at k*10 ms, k >= 1, so n(t) = floor(t/0.01) and
   y(t) = 0.01*(1 + ... + (n-1)) + n*(t - 0.01*n). */
static double y_exact(double t)
{
    double n = floor(t / 0.01 + 1e-9);
    return 0.01 * n * (n - 1) / 2 + n * (t - 0.01 * n);
}

static void run_case(const char *solver, const char *stop, const char *sample)
{
    const char *args[] = { "sampled.spool", "--solver", solver, "--stop", stop, "--sample", sample,
                           "--rtol", "1e-10", "--atol", "1e-12", "--output", "sampled.csv", NULL };
    Csv c;
    int rc = sc_run("run.out", "run.err", args), i, ok = 1;
    double worst = 0, tstop = atof(stop);
    sc_check(rc == 0, "%s, stop %s s: spool run exits 0 (got %d)", solver, stop, rc);
    if (rc != 0 || csv_read(sc_tmp("sampled.csv"), &c) != 0)
        return;
    for (i = 0; i < c.nrow; i++) {
        double t = csv_at(&c, i, 0), y = csv_at(&c, i, csv_col(&c, "y_out"));
        /* a row at a tick instant comes before and after the event: both are on the closed form */
        worst = fmax(worst, fabs(y - y_exact(t)));
    }
    /* y is piecewise linear in t between ticks, so CVODE (rtol 1e-10) and Euler
       (exact for a constant slope) leave only rounding: 1e-9 is far above that
       and far below one tick's contribution (1e-4) */
    ok = worst <= 1e-9;
    sc_check(ok, "%s, stop %s s: max |y - closed form| = %.3g (limit 1e-9)", solver, stop, worst);
    sc_check(fabs(csv_at(&c, c.nrow - 1, 0) - tstop) < 1e-12, "%s, stop %s s: the run reaches the stop time", solver,
             stop);
    csv_free(&c);
}

int main(int argc, char **argv)
{
    sc_init(argc, argv, "sampled");
    if (sc_write(sc_tmp("sampled.spool"), sampled_model) != 0) {
        sc_check(0, "write sampled.spool");
        return sc_finish();
    }
    run_case("cvode", "0.035", "0.005");          /* stop between two ticks */
    run_case("cvode", "0.3", "0.1");              /* stop on a tick that 30*0.01 misses by ulps */
    run_case("euler", "0.035", "0.005");
    return sc_finish();
}
