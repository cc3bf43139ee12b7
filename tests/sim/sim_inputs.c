/*
** sim_inputs.c: an input CSV drives a first-order lag (closed-form step response), and bad input
** CSVs stop the run with an error and no result file.
*/
#define _POSIX_C_SOURCE 200809L
#include "simcheck.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define TAU 0.1

static const char lag_model[] =
    "// First-order lag driven by an input (written by tests/sim/sim_inputs.c).\n"
    "model Lag {\n"
    "    parameter tau: s = 0.1 s;\n"
    "    state y = 0;\n"
    "    input u = 0;\n"
    "    der(y) = (u - y)/tau;\n"
    "    output y_out = y;\n"
    "}\n";

/* The same lag with an input that has no default value: nothing but the CSV can give u. */
static const char lag_nodefault_model[] =
    "// First-order lag whose input has no default (written by tests/sim/sim_inputs.c).\n"
    "model LagNoDefault {\n"
    "    parameter tau: s = 0.1 s;\n"
    "    state y = 0;\n"
    "    input u;\n"
    "    der(y) = (u - y)/tau;\n"
    "    output y_out = y;\n"
    "}\n";

/* A run that must fail: exit 1, a `spool: error:` line containing every string of want[], no
   result file and no temporary left beside it. */
static void expect_failure(const char *what, const char *model, const char *csv_name, const char *csv,
                           const char *const *want)
{
    char out[96], err[96], prefix[128];
    const char *args[] = { model, "--input", csv_name, "--stop", "1", "--output", out, NULL };
    const char *p;
    char *msg, *line;
    int rc, found = 0;

    snprintf(out, sizeof out, "%s.out.csv", csv_name);
    snprintf(err, sizeof err, "%s.err", csv_name);
    snprintf(prefix, sizeof prefix, "%s.", out);
    if (sc_write(sc_tmp(csv_name), csv) != 0) {
        sc_check(0, "%s: write %s", what, csv_name);
        return;
    }
    printf("  %s: %s = \"", what, csv_name);
    for (p = csv; *p; p++)
        if (*p == '\n')
            fputs("\\n", stdout);
        else
            putchar(*p);
    printf("\"\n");
    rc = sc_run(NULL, err, args);
    msg = sc_slurp(sc_tmp(err));
    sc_check(rc == 1, "%s: exit status 1 (got %d)", what, rc);
    /* the message: one stderr line starting with "spool: error:" that names the problem */
    for (line = msg ? strtok(msg, "\n") : NULL; line; line = strtok(NULL, "\n")) {
        printf("  stderr: %s\n", line);
        if (strncmp(line, "spool: error:", 13) == 0) {
            const char *const *w;
            int all = 1;
            for (w = want; *w; w++)
                all &= strstr(line, *w) != NULL;
            found |= all;
        }
    }
    {
        char names[256] = "";
        const char *const *w;
        for (w = want; *w; w++)
            snprintf(names + strlen(names), sizeof names - strlen(names), "%s\"%s\"", w == want ? "" : ", ", *w);
        sc_check(found, "%s: a 'spool: error:' line naming %s", what, names);
    }
    free(msg);
    sc_check(!sc_exists(sc_tmp(out)), "%s: no result file %s", what, out);
    sc_check(sc_count_prefix(prefix) == 0, "%s: no temporary %s* left behind", what, prefix);
}

int main(int argc, char **argv)
{
    Csv c;
    int rc, i, iy;
    double worst = 0;

    sc_init(argc, argv, "inputs");
    if (sc_write(sc_tmp("lag.spool"), lag_model) != 0 || sc_write(sc_tmp("lag_nodefault.spool"), lag_nodefault_model) != 0
        || sc_write(sc_tmp("step.csv"), "time,u\n0,1\n1,1\n") != 0) {
        sc_check(0, "write the models and input CSVs into %s", sc_tmpdir());
        return sc_finish();
    }

    /* Step response: u = 1 from t = 0 (the table clamps beyond its ends, interpolates between its
       rows), so y = 1 - e^{-t/tau}. CVODE at rtol 1e-10 leaves errors near 1e-10; 1e-6 of the step
       height is the accuracy asked, and would catch an input sampled late by 1e-5 tau. */
    {
        const char *a[] = { "lag.spool", "--input", "step.csv", "--rtol", "1e-10", "--atol", "1e-12", "--stop", "1",
                            "--sample", "0.01", "--output", "step.out.csv", NULL };
        rc = sc_run(NULL, "step.err", a);
    }
    if (sc_check(rc == 0, "step input: spool run exits 0 (got %d)", rc) && csv_read(sc_tmp("step.out.csv"), &c) == 0) {
        if ((iy = csv_col(&c, "y_out")) >= 0) {
            for (i = 0; i < c.nrow; i++) {
                double t = csv_at(&c, i, 0);
                worst = fmax(worst, fabs(csv_at(&c, i, iy) - (1 - exp(-t / TAU))));
            }
            sc_check(c.nrow == 101, "step input: %d rows (expected 101)", c.nrow);
            sc_check(worst <= 1e-6, "step input: max |y - (1 - e^(-t/tau))| = %.3e (limit 1e-6)", worst);
        }
        csv_free(&c);
    }

    /* Bad input CSVs. A file given with --input that lacks a column for an input is a mistake
       (here a misspelt header), not a request for the default; a time column must increase
       strictly (linear interpolation divides by the time difference). */
    {
        static const char *const w_missing[] = { "'u'", NULL };
        static const char *const w_time[] = { "nonincreasing.csv", "time", NULL };
        static const char *const w_back[] = { "decreasing.csv", "time", NULL };
        expect_failure("missing column", "lag.spool", "missing.csv", "time,w\n0,1\n1,1\n", w_missing);
        expect_failure("missing column, no default", "lag_nodefault.spool", "missing2.csv", "time,w\n0,1\n1,1\n",
                       w_missing);
        expect_failure("repeated time", "lag.spool", "nonincreasing.csv", "time,u\n0,0\n0.5,0\n0.5,1\n1,1\n", w_time);
        expect_failure("decreasing time", "lag.spool", "decreasing.csv", "time,u\n0,0\n0.5,1\n0.2,1\n", w_back);
    }
    return sc_finish();
}
