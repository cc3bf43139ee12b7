/*
** test_stiff.c: unit tests of stiff.c, eigenvalues, participation factors and the state partition.
** Small models built from source, with synthetic Jacobian files written to a temporary directory.
*/
#define _POSIX_C_SOURCE 200809L
#include "spoolc.h"
#include "check.h"
#include "pipeline.h"

#include <complex.h>
#include <stdlib.h>
#include <unistd.h>


static Arena *arena;
static char dir[512];
static FILE *diag_out;

/* the schedule of src (pipeline.h) */
static const Schedule *build(const char *src)
{
    return unit_schedule(arena, src);
}

/* index in schedule order of the state called name */
static int state(const Schedule *s, const char *name)
{
    int i;
    for (i = 0; i < s->nstates; i++)
        if (strcmp(s->fs->vars[s->states[i]].name, name) == 0)
            return i;
    fprintf(stderr, "no state '%s'\n", name);
    exit(2);
}

/*
** A --jacobians file for s with npoints points at times t[p]; J holds the
** points' matrices one after the other, each ROW-major over the names in
** `order` (so tests read like the maths) and written column-major in
** schedule order as the runtime does.
*/
static const char *samples(const char *file, const Schedule *s, const char *const *order, int npoints,
                           const double *t, const double *J)
{
    const char *path = arena_printf(arena, "%s/%s", dir, file);
    FILE *f = fopen(path, "w");
    int n = s->nstates, p, i, j, *at = xmalloc((size_t)n * sizeof *at);

    for (i = 0; i < n; i++)
        at[i] = state(s, order[i]);
    fprintf(f, "# spool jacobians n=%d\n# states", n);
    for (i = 0; i < n; i++)
        fprintf(f, " %s", s->fs->vars[s->states[i]].name);
    fputc('\n', f);
    for (p = 0; p < npoints; p++) {
        const double *Jp = J + (size_t)p * n * n;
        double *col = xmalloc((size_t)n * n * sizeof *col);
        for (i = 0; i < n; i++)                   /* row i, column j of `order` */
            for (j = 0; j < n; j++)
                col[at[i] + (size_t)at[j] * n] = Jp[i * n + j];
        fprintf(f, "%.17g", t[p]);
        for (i = 0; i < n; i++)
            fprintf(f, " 0");
        for (i = 0; i < n * n; i++)
            fprintf(f, " %.17g", col[i]);
        fputc('\n', f);
        free(col);
    }
    fclose(f);
    free(at);
    return path;
}

static StiffState *st(StiffResult *r, const Schedule *s, const char *name)
{
    return &r->st[state(s, name)];
}

/* ---------------------------------------------------------------- modes */

/* Null vector of the 3 x 3 (J - lambda I) (transposed when left): the cross product of two rows;
   0 where no pair gives a nonzero one (rank below 2, or NaN), which makes the caller's
   participation factors NaN and fails its checks. */
static void null3(const double *J, double complex lam, int left, double complex *v)
{
    double complex A[3][3], best = 0;
    int i, j, a, b;
    v[0] = v[1] = v[2] = 0;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++)
            A[i][j] = (left ? J[j * 3 + i] : J[i * 3 + j]) - (i == j ? lam : 0);
    for (a = 0; a < 3; a++)                       /* the pair of rows with the largest cross product */
        for (b = a + 1; b < 3; b++) {
            double complex c[3];
            c[0] = A[a][1] * A[b][2] - A[a][2] * A[b][1];
            c[1] = A[a][2] * A[b][0] - A[a][0] * A[b][2];
            c[2] = A[a][0] * A[b][1] - A[a][1] * A[b][0];
            if (cabs(c[0]) + cabs(c[1]) + cabs(c[2]) > cabs(best)) {
                best = cabs(c[0]) + cabs(c[1]) + cabs(c[2]);
                memcpy(v, c, sizeof c);
            }
        }
}

/* Participation against an independent computation, and the complex pair's bookkeeping. */
static void test_modes(void)
{
    /* row-major for the reference computation; stiff_modes takes column-major */
    static const double Jr[9] = { -1, 5, 0.3,
                                  -5, -1, 0.2,
                                  0.7, 0.1, -3 };
    double Jc[9], lr[3], li[3], P[9], sum;
    int i, k, npair = 0;

    for (i = 0; i < 3; i++)
        for (k = 0; k < 3; k++)
            Jc[i + k * 3] = Jr[i * 3 + k];
    ASSERT(0, stiff_modes(3, Jc, lr, li, P, NULL));
    for (k = 0; k < 3; k++) {
        double complex r[3], l[3], lam = lr[k] + I * li[k];
        double w[3], tot = 0;
        null3(Jr, lam, 0, r);
        null3(Jr, lam, 1, l);                     /* l^T J = lambda l^T */
        for (i = 0; i < 3; i++)
            tot += w[i] = cabs(l[i] * r[i]);
        sum = 0;
        for (i = 0; i < 3; i++) {
            ASSERT_NEAR(w[i] / tot, P[i + k * 3], 1e-9);
            sum += P[i + k * 3];
        }
        ASSERT_NEAR(1, sum, 1e-12);
        npair += li[k] != 0;
    }
    ASSERT(2, npair);                             /* about -1 +- 5i, and one real mode */
    for (k = 0; k + 1 < 3; k++)
        if (li[k] > 0) {
            ASSERT_NEAR(-li[k], li[k + 1], 0);
            for (i = 0; i < 3; i++)
                ASSERT_NEAR(P[i + k * 3], P[i + (k + 1) * 3], 0);
        }

    /* oscillator x' = v, v' = -w^2 x - 2 zeta w v: both states take half of both modes */
    {
        const double w0 = 1000, zeta = 0.05;
        double J2[4] = { 0, -w0 * w0, 1, -2 * zeta * w0 }, l2[2], i2[2], P2[4];
        ASSERT(0, stiff_modes(2, J2, l2, i2, P2, NULL));
        for (i = 0; i < 4; i++)
            ASSERT_NEAR(0.5, P2[i], 1e-12);
        ASSERT_NEAR(-zeta * w0, l2[0], 1e-9);
        ASSERT_NEAR(w0 * sqrt(1 - zeta * zeta), fabs(i2[0]), 1e-9);
    }

    /* a diagonal matrix: each state is its own mode */
    {
        double J3[9] = { -3, 0, 0, 0, -1e5, 0, 0, 0, -7 }, l3[3], i3[3], P3[9];
        ASSERT(0, stiff_modes(3, J3, l3, i3, P3, NULL));
        for (k = 0; k < 3; k++) {
            int who = l3[k] == -3 ? 0 : l3[k] == -1e5 ? 1 : 2;
            for (i = 0; i < 3; i++)
                ASSERT_NEAR(i == who ? 1 : 0, P3[i + k * 3], 1e-15);
        }
    }

    /* an exact Jordan block: l and r share no entry; the weights still sum to 1 */
    {
        double J4[4] = { -2, 0, 1, -2 }, l4[2], i4[2], P4[4];
        ASSERT(0, stiff_modes(2, J4, l4, i4, P4, NULL));
        ASSERT_NEAR(1, P4[0] + P4[1], 1e-12);
        ASSERT_NEAR(1, P4[2] + P4[3], 1e-12);
    }
}

/* ---------------------------------------------------------------- partition */

static const char two_src[] =
    "model Two {\n"
    "    state fast = 1;\n"
    "    state slow = 1;\n"
    "    der(fast) = -1e5*fast;\n"
    "    der(slow) = -slow;\n"
    "}\n";

/* One fast real mode (-1e5), one slow (-1): at h = 1 ms fast is reduced, slow explicit. */
static void test_fast_slow(void)
{
    static const char *const order[] = { "fast", "slow" };
    static const double t[] = { 0, 0.25, 0.5 };
    static const double J[] = { -1e5, 0, 0, -1,
                                -1e5, 0, 0, -1,
                                -2e5, 0, 0, -0.5 };
    const Schedule *s = build(two_src);
    StiffResult r;

    ASSERT_TRUE(s != NULL);
    if (!s)
        return;
    ASSERT(0, stiff_analyse(arena, s, samples("two.jac", s, order, 3, t, J), 1e-3, &r));
    ASSERT(2, r.n);
    ASSERT(3, r.npoints);
    ASSERT_NEAR(1e-3, r.h, 0);
    ASSERT_NEAR(0, r.t_first, 0);
    ASSERT_NEAR(0.5, r.t_last, 0);
    ASSERT(GROUP_REDUCED, st(&r, s, "fast")->group);
    ASSERT(GROUP_EXPLICIT, st(&r, s, "slow")->group);
    ASSERT_NEAR(5e-6, st(&r, s, "fast")->tau, 1e-18);           /* the fastest point: -2e5 */
    ASSERT_NEAR(1, st(&r, s, "slow")->tau, 1e-15);
    ASSERT_HAS(st(&r, s, "fast")->reason, "fast: h*|lambda| >= 100");
    ASSERT_HAS(st(&r, s, "slow")->reason, "slow: h*|lambda| <= 0.001");
    ASSERT_NEAR(2.0 / 2e5, r.h_explicit, 1e-18);                 /* 2/|lambda| of the fastest real mode */

    /* at h = 10 us the fast mode is in between: h|lambda| from 1 to 2 -> implicit */
    ASSERT(0, stiff_analyse(arena, s, samples("two.jac", s, order, 3, t, J), 1e-5, &r));
    ASSERT(GROUP_IMPLICIT, st(&r, s, "fast")->group);
    ASSERT_HAS(st(&r, s, "fast")->reason, "stiff: h*|lambda| from 1 to 2");
    ASSERT(GROUP_EXPLICIT, st(&r, s, "slow")->group);
    /* and at 1 us everything is explicit */
    ASSERT(0, stiff_analyse(arena, s, samples("two.jac", s, order, 3, t, J), 1e-6, &r));
    ASSERT(GROUP_EXPLICIT, st(&r, s, "fast")->group);
}

static const char *report(const Schedule *s, const StiffResult *r);

/* h_explicit = min over modes of 2 (-Re lambda) / |lambda|^2 */
static void test_h_explicit(void)
{
    static const char src[] =
        "model Three { state a = 1; state b = 1; state c = 1;\n"
        "    der(a) = -10*a; der(b) = -200*b; der(c) = -3*c; }\n";
    static const char *const order[] = { "a", "b", "c" };
    static const double t[] = { 0 };
    static const double diag[] = { -10, 0, 0, 0, -200, 0, 0, 0, -3 };
    static const double damped[] = { -2, 20, 0, -20, -2, 0, 0, 0, -3 };   /* -2 +- 20i */
    static const double undamped[] = { 0, 1, 0, -400, 0, 0, 0, 0, -3 };   /* +- 20i */
    static const double zero[] = { 0, 0, 0, 0, 0, 0, 0, 0, 0 };
    const Schedule *s = build(src);
    StiffResult r;

    ASSERT_TRUE(s != NULL);
    if (!s)
        return;
    ASSERT(0, stiff_analyse(arena, s, samples("diag.jac", s, order, 1, t, diag), 1e-3, &r));
    ASSERT_NEAR(2.0 / 200, r.h_explicit, 1e-17);
    ASSERT_NEAR(0.1, st(&r, s, "a")->tau, 1e-16);
    ASSERT_NEAR(0.005, st(&r, s, "b")->tau, 1e-17);
    ASSERT(0, stiff_analyse(arena, s, samples("damped.jac", s, order, 1, t, damped), 1e-3, &r));
    ASSERT_NEAR(2.0 * 2 / (4 + 400), r.h_explicit, 1e-15);
    ASSERT_NEAR(1 / sqrt(404), st(&r, s, "a")->tau, 1e-14);
    ASSERT(0, stiff_analyse(arena, s, samples("undamped.jac", s, order, 1, t, undamped), 1e-3, &r));
    ASSERT_NEAR(0, r.h_explicit, 0);              /* explicit Euler grows an undamped oscillation at any h */
    ASSERT_NEAR(0, r.t_unstable, 0);
    ASSERT_HAS(report(s, &r), "largest stable explicit-Euler step: none (at t = 0 s an oscillating mode");
    ASSERT(0, stiff_analyse(arena, s, samples("zero.jac", s, order, 1, t, zero), 1e-3, &r));
    ASSERT_TRUE(isinf(r.h_explicit));
    ASSERT_TRUE(isinf(st(&r, s, "a")->tau));
    ASSERT(GROUP_EXPLICIT, st(&r, s, "a")->group);
    ASSERT_HAS(st(&r, s, "a")->reason, "integrator");
}

/* A lightly damped oscillator with |lambda| h = 1: too fast for explicit, too slow to reduce. */
static void test_oscillator(void)
{
    static const char src[] =
        "model Osc { state x = 1; state v = 0; der(x) = v; der(v) = -1e6*x - 100*v; }\n";
    static const char *const order[] = { "x", "v" };
    static const double t[] = { 0, 1 };
    static const double J[] = { 0, 1, -1e6, -100,
                                0, 1, -1e6, -100 };
    const Schedule *s = build(src);
    StiffResult r;

    ASSERT_TRUE(s != NULL);
    if (!s)
        return;
    ASSERT(0, stiff_analyse(arena, s, samples("osc.jac", s, order, 2, t, J), 1e-3, &r));
    ASSERT(GROUP_IMPLICIT, st(&r, s, "x")->group);
    ASSERT(GROUP_IMPLICIT, st(&r, s, "v")->group);
    ASSERT_NEAR(1e-3, st(&r, s, "x")->tau, 1e-12);               /* 1/|lambda| = 1/omega */
    ASSERT_NEAR(1e-3, st(&r, s, "v")->tau, 1e-12);
    ASSERT_HAS(st(&r, s, "x")->reason, "stiff: h*|lambda| = 1 (explicit needs <= 0.5, reduced >= 5)");
    ASSERT_NEAR(2.0 * 50 / 1e6, r.h_explicit, 1e-15);
    /* the pair shares its modes: at h = 10 ms both are reduced together, J_RR = J is regular */
    ASSERT(0, stiff_analyse(arena, s, samples("osc.jac", s, order, 2, t, J), 1e-2, &r));
    ASSERT(GROUP_REDUCED, st(&r, s, "x")->group);
    ASSERT(GROUP_REDUCED, st(&r, s, "v")->group);
}

/*
** fast is fast everywhere, but at t = 0.25 its own entry of J vanishes
** (x' = 1*slow: its quasi-steady equation does not mention it) while it
** still takes part only in fast modes: it must go to implicit. slow is in
** between (slow at t = 0, fast at 0.25): implicit, and never a candidate.
*/
static void test_singular(void)
{
    static const char *const order[] = { "fast", "slow" };
    static const double t[] = { 0, 0.25 };
    static const double J[] = { -1e5, 0, 0, -1,
                                0, 1, -1e10, -3e5 };
    const Schedule *s = build(two_src);
    StiffResult r;

    ASSERT_TRUE(s != NULL);
    if (!s)
        return;
    ASSERT(0, stiff_analyse(arena, s, samples("sing.jac", s, order, 2, t, J), 1e-3, &r));
    ASSERT(GROUP_IMPLICIT, st(&r, s, "fast")->group);
    ASSERT_STR("quasi-steady equation singular at t = 0.25 s", st(&r, s, "fast")->reason);
    ASSERT(GROUP_IMPLICIT, st(&r, s, "slow")->group);
    ASSERT_HAS(st(&r, s, "slow")->reason, "stiff: ");
}

/*
** a and b are fast in every mode they take part in, and J_RR over {a, b}
** is singular at t = 1 (rank 1) with no row or column vanishing; the SVD
** picks one to take out (a: the tie goes to the first), b stays reduced.
** c is in between (slow at t = 0, in a fast oscillation at t = 1).
*/
static void test_singular_block(void)
{
    static const char src[] =
        "model Block { state a = 1; state b = 1; state c = 1;\n"
        "    der(a) = -a; der(b) = -b; der(c) = -c; }\n";
    static const char *const order[] = { "a", "b", "c" };
    static const double t[] = { 0, 1 };
    static const double J[] = { -1e5, 0, 0, 0, -1e5, 0, 0, 0, -1,
                                -1e5, -1e5, 1e5,
                                -1e5, -1e5, -1e5,
                                -0.5e5, 0.5e5, -1 };
    const Schedule *s = build(src);
    StiffResult r;

    ASSERT_TRUE(s != NULL);
    if (!s)
        return;
    ASSERT(0, stiff_analyse(arena, s, samples("block.jac", s, order, 2, t, J), 1e-3, &r));
    ASSERT(GROUP_IMPLICIT, st(&r, s, "a")->group);
    ASSERT_HAS(st(&r, s, "a")->reason, "quasi-steady equation singular at t = 1 s");
    ASSERT(GROUP_REDUCED, st(&r, s, "b")->group);
    ASSERT(GROUP_IMPLICIT, st(&r, s, "c")->group);
}

/* @reduce, @implicit, @explicit win over the analysis; a singular @reduce is kept, with a warning. */
static void test_annotations(void)
{
    static const char src[] =
        "model Ann {\n"
        "    state r = 1 @reduce;\n"
        "    state i = 1 @implicit;\n"
        "    state e = 1 @explicit;\n"
        "    state f = 1;\n"
        "    der(r) = -r; der(i) = -i; der(e) = -1e5*e; der(f) = -1e5*f;\n"
        "}\n";
    static const char *const order[] = { "r", "i", "e", "f" };
    static const double t[] = { 0, 0.5 };
    static const double J[] = { -1, 0, 0, 0,   0, -1, 0, 0,   0, 0, -1e5, 0,   0, 0, 0, -1e5,
                                0, 0, 0, 0,    0, -1, 0, 0,   0, 0, -1e5, 0,   0, 0, 0, -1e5 };
    const Schedule *s = build(src);
    StiffResult r;

    ASSERT_TRUE(s != NULL);
    if (!s)
        return;
    ASSERT(0, stiff_analyse(arena, s, samples("ann.jac", s, order, 1, t, J), 1e-3, &r));
    ASSERT(GROUP_REDUCED, st(&r, s, "r")->group);
    ASSERT_STR("annotated @reduce", st(&r, s, "r")->reason);
    ASSERT(GROUP_IMPLICIT, st(&r, s, "i")->group);
    ASSERT_STR("annotated @implicit", st(&r, s, "i")->reason);
    ASSERT(GROUP_EXPLICIT, st(&r, s, "e")->group);
    ASSERT_STR("annotated @explicit", st(&r, s, "e")->reason);
    ASSERT(GROUP_REDUCED, st(&r, s, "f")->group);
    ASSERT_NEAR(1e-5, st(&r, s, "e")->tau, 1e-18);               /* the time constant is still reported */
    /* at t = 0.5 r's row vanishes: still reduced, as annotated, but the reason warns */
    ASSERT(0, stiff_analyse(arena, s, samples("ann.jac", s, order, 2, t, J), 1e-3, &r));
    ASSERT(GROUP_REDUCED, st(&r, s, "r")->group);
    ASSERT_HAS(st(&r, s, "r")->reason, "annotated @reduce (warning: quasi-steady equation singular at t = 0.5 s)");
    ASSERT(GROUP_REDUCED, st(&r, s, "f")->group);
}

/* ---------------------------------------------------------------- report and errors */

static char report_buf[4096];

static const char *report(const Schedule *s, const StiffResult *r)
{
    FILE *f = tmpfile();
    size_t n;
    stiff_report(f, s, r);
    rewind(f);
    n = fread(report_buf, 1, sizeof report_buf - 1, f);
    report_buf[n] = '\0';
    fclose(f);
    return report_buf;
}

static void test_report(void)
{
    static const char *const order[] = { "fast", "slow" };
    static const double t[] = { 0, 0.5 };
    static const double J[] = { -1e5, 0, 0, 0, -1e5, 0, 0, 0 };
    const Schedule *s = build(two_src);
    StiffResult r;

    ASSERT_TRUE(s != NULL);
    if (!s)
        return;
    ASSERT(0, stiff_analyse(arena, s, samples("rep.jac", s, order, 2, t, J), 1e-3, &r));
    ASSERT_STR("model Two: 2 states, step 0.001 s\n"
               "  state  unit  tau (s)  group     reason\n"
               "  fast   -     1e-05    reduced   fast: h*|lambda| >= 100 (reduction limit 5), quasi-steady equation well-posed\n"
               "  slow   -     inf      explicit  integrator: it takes part only in modes with lambda = 0\n"
               "groups: 1 explicit, 0 implicit, 1 reduced\n"
               "largest stable explicit-Euler step: 2e-05 s\n"
               "operating points: 2, t = 0 to 0.5 s\n",
               report(s, &r));
}

/* what diag wrote since the last call */
static const char *diag_text(void)
{
    static char buf[4096];
    size_t n;
    fflush(diag_out);
    rewind(diag_out);
    n = fread(buf, 1, sizeof buf - 1, diag_out);
    buf[n] = '\0';
    fclose(diag_out);
    diag_out = tmpfile();
    diag_set_stream(diag_out);
    return buf;
}

static void write_text(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    fputs(text, f);
    fclose(f);
}

static void test_bad_files(void)
{
    static const struct {
        const char *text, *message;
    } bad[] = {
        { "", "not a Jacobian file" },
        { "# spool jacobians n=3\n# states fast slow\n", "Jacobians of 3 states, but model Two has 2" },
        { "# spool jacobians n=2\n", "expected '# states'" },
        { "# spool jacobians n=2\n# states slow fast\n", "state 1 is 'slow', but model Two's state 1 is 'fast'" },
        { "# spool jacobians n=2\n# states fast slow extra\n", "more states than model Two has" },
        { "# spool jacobians n=2\n# states fast slow\n0 1 1 -1 0 0\n", ":3: expected 7 numbers" },
        { "# spool jacobians n=2\n# states fast slow\n0 1 1 -1 0 0 -1 x\n", "found 'x'" },
        { "# spool jacobians n=2\n# states fast slow\n", "no operating points" },
    };
    const char *path = arena_printf(arena, "%s/bad.jac", dir);
    const Schedule *s = build(two_src);
    StiffResult r;
    size_t i;

    ASSERT_TRUE(s != NULL);
    if (!s)
        return;
    for (i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        write_text(path, bad[i].text);
        ASSERT(1, stiff_analyse(arena, s, path, 1e-3, &r));
        ASSERT_HAS(diag_text(), bad[i].message);
    }
    ASSERT(1, stiff_analyse(arena, s, arena_printf(arena, "%s/missing.jac", dir), 1e-3, &r));
    ASSERT_HAS(diag_text(), "cannot read");
    /* a point that is not finite is left out; blank lines are nothing */
    write_text(path, "# spool jacobians n=2\n# states fast slow\n0 1 1 -1 0 0 -1\n\n1 1 1 nan 0 0 -1\n");
    ASSERT(0, stiff_analyse(arena, s, path, 1e-3, &r));
    ASSERT(1, r.npoints);
    diag_reset();
    diag_set_stream(diag_out);
}

int main(void)
{
    const char *tmp = getenv("TMPDIR");
    arena = arena_new();
    snprintf(dir, sizeof dir, "%s/spool-stiff-XXXXXX", tmp && *tmp ? tmp : "/tmp");
    if (!mkdtemp(dir)) {
        perror("mkdtemp");
        return 2;
    }
    diag_out = tmpfile();
    test_modes();
    test_fast_slow();
    test_h_explicit();
    test_oscillator();
    test_singular();
    test_singular_block();
    test_annotations();
    test_report();
    diag_set_stream(diag_out);
    test_bad_files();
    diag_set_stream(NULL);
    fclose(diag_out);
    {
        static const char *const files[] = { "two.jac", "diag.jac", "damped.jac", "undamped.jac", "zero.jac",
                                             "osc.jac", "sing.jac", "block.jac", "ann.jac", "rep.jac", "bad.jac" };
        size_t i;
        for (i = 0; i < sizeof files / sizeof files[0]; i++)
            remove(arena_printf(arena, "%s/%s", dir, files[i]));
        rmdir(dir);
    }
    arena_free(arena);
    return CHECK_DONE();
}
