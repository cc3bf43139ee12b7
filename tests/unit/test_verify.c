/*
** test_verify.c: unit tests of verify.c, the NRMSE of the real-time step's verification:
** the floors of its denominator (@nominal, a state's atol), the classes that carry them from
** a state to the output that reads it, and what the scale was. Result CSVs written to a
** temporary directory stand in for the verification's two runs.
*/
#define _POSIX_C_SOURCE 200809L
#include "spoolc.h"
#include "check.h"
#include "pipeline.h"

#include <stdlib.h>
#include <unistd.h>

static Arena *arena;
static char dir[512];

/* the schedule of src (pipeline.h) */
static const Schedule *build(const char *src)
{
    return unit_schedule(arena, src);
}

static int signal(const VerifyResult *r, const char *name)
{
    int i;
    for (i = 0; i < r->n; i++)
        if (strcmp(r->name[i], name) == 0)
            return i;
    return -1;
}

/* The test's signals at time t, the reference's (run 0) or the step's (run 1). */
static double value(const char *name, double t, int run)
{
    if (strcmp(name, "p") == 0)                   /* 315 Pa of a 7 bar range, 25 Pa off: the at4 C24 case */
        return 30000 + 315 * t + (run ? 25 : 0);
    if (strcmp(name, "w") == 0 || strcmp(name, "w_out") == 0)
        return 1e-16 * t + (run ? 2e-14 : 0);     /* rounding noise, far under atol 1e-8 */
    if (strcmp(name, "y") == 0)
        return 1 + t + (run ? 0.02 : 0);          /* range 1 above its atol 1e-3: 2 % */
    if (strcmp(name, "p_out") == 0)               /* range 1 bar, 0.1 bar off: 1.43 % of the 7 bar */
        return 1e5 + 1e5 * t + (run ? 1e4 : 0);
    if (strcmp(name, "q") == 0)
        return 2 + (run ? 0.01 : 0);              /* constant: its magnitude */
    return 0;
}

static const char *write_csv(const VerifyResult *r, const char *file, int run)
{
    const char *path = arena_printf(arena, "%s/%s", dir, file);
    FILE *f = fopen(path, "w");
    int i, k;
    if (!f)
        return NULL;
    fputs("time", f);
    for (i = 0; i < r->n; i++)
        fprintf(f, ",%s", r->name[i]);
    fputc('\n', f);
    for (k = 0; k <= 10; k++) {
        fprintf(f, "%.17g", 0.1 * k);
        for (i = 0; i < r->n; i++)
            fprintf(f, ",%.17g", value(r->name[i], 0.1 * k, run));
        fputc('\n', f);
    }
    fclose(f);
    return path;
}

/* Every signal's NRMSE and scale. The values are written exactly as %.17g, so the
   figures are the formula's to rounding: tolerances 1e-9 relative. */
static void test_floors(void)
{
    const Schedule *s = build("model Scales {\n"
                              "    state p: Pa = 3 bar;\n"
                              "    state w: J = 0;\n"
                              "    state y: 1 = 1 @atol(1e-3);\n"
                              "    der(p) = -p / 1 s;\n"
                              "    der(w) = -w / 1 s;\n"
                              "    der(y) = -y / 1 s;\n"
                              "    output p_out: Pa = p @nominal(7 bar);\n"
                              "    output w_out: J = w;\n"
                              "    output q: 1 = 2 * y;\n"
                              "}\n");
    VerifyResult r;
    const char *ref, *run;
    int p, w, y, po, wo, q;
    ASSERT_TRUE(s != NULL);
    if (!s)
        return;
    verify_signals(arena, s, &r);
    p = signal(&r, "p"), w = signal(&r, "w"), y = signal(&r, "y");
    po = signal(&r, "p_out"), wo = signal(&r, "w_out"), q = signal(&r, "q");
    ASSERT_TRUE(p >= 0 && w >= 0 && y >= 0 && po >= 0 && wo >= 0 && q >= 0);
    if (p < 0 || w < 0 || y < 0 || po < 0 || wo < 0 || q < 0)
        return;
    /* the output's @nominal reaches the state it reads, a state's atol the output that reads it */
    ASSERT_NEAR(7e5, r.nominal[p], 0);
    ASSERT_NEAR(7e5, r.nominal[po], 0);
    ASSERT_NEAR(1e-8, r.atol[w], 0);              /* the runtime's default */
    ASSERT_NEAR(1e-8, r.atol[wo], 0);
    ASSERT_NEAR(1e-3, r.atol[y], 0);
    ASSERT_NEAR(0, r.atol[q], 0);                 /* 2*y is no alias of y: no floor */
    ASSERT_NEAR(0, r.nominal[q], 0);
    ref = write_csv(&r, "ref.csv", 0);
    run = write_csv(&r, "run.csv", 1);
    ASSERT_TRUE(ref && run);
    if (!ref || !run)
        return;
    ASSERT(0, verify_compare(ref, run, &r));
    ASSERT(11, r.rows);
    ASSERT('n', r.by[p]);                         /* 315 Pa of range: 7.9 % unfloored */
    ASSERT_NEAR(25.0 / 7e5, r.nrmse[p], 1e-9 * 25.0 / 7e5);
    ASSERT('a', r.by[w]);
    ASSERT_NEAR(2e-14 / 1e-8, r.nrmse[w], 1e-9 * 2e-6);
    ASSERT('a', r.by[wo]);
    ASSERT('r', r.by[y]);
    ASSERT_NEAR(0.02, r.nrmse[y], 1e-9 * 0.02);
    ASSERT('n', r.by[po]);                        /* a real error stays above 1 % of the nominal */
    ASSERT_NEAR(1e4 / 7e5, r.nrmse[po], 1e-9 * 1e4 / 7e5);
    ASSERT('m', r.by[q]);
    ASSERT_NEAR(0.01 / 2, r.nrmse[q], 1e-9 * 0.005);
    ASSERT(po, r.worst);                          /* the outputs are judged */
    remove(ref);
    remove(run);
}

int main(void)
{
    const char *tmp = getenv("TMPDIR");
    arena = arena_new();
    snprintf(dir, sizeof dir, "%s/spool-verify-XXXXXX", tmp && *tmp ? tmp : "/tmp");
    if (!mkdtemp(dir)) {
        perror("mkdtemp");
        return 2;
    }
    test_floors();
    rmdir(dir);
    arena_free(arena);
    return CHECK_DONE();
}
