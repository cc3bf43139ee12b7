/*
** test_runtime.c: libspoolrt against closed-form solutions, SUNDIALS' reference output and bad input.
** `test_runtime CASE` runs one case (ctest registers each); without an argument all of them run.
*/
#define _POSIX_C_SOURCE 200809L
#include "../unit/check.h"
#include "harness.h"
#include "spoolrt.h"

#include <stdlib.h>
#include <sys/stat.h>
#include <sys/types.h>

#define PI 3.14159265358979323846

/* read a result; a test cannot go on without one */
#define READ_OR_RETURN(c, path) do { ASSERT(0, csv_read(c, path)); if ((c)->nrow == 0) { csv_free(c); return; } } while (0)

/* ------------------------------------------------------------ spring: closed form */

/* x'' + 2 zeta omega x' + omega^2 x = 0, x(0) = 1, x'(0) = 0 (underdamped) */
static double spring_x(double t, double omega, double zeta)
{
    double s = zeta * omega, wd = omega * sqrt(1 - zeta * zeta);
    return exp(-s * t) * (cos(wd * t) + s / wd * sin(wd * t));
}

/* k-th zero of spring_x: cos(wd t) + (s/wd) sin(wd t) = 0; even k cross downwards */
static double spring_zero(int k, double omega, double zeta)
{
    double s = zeta * omega, wd = omega * sqrt(1 - zeta * zeta);
    return (atan(s / wd) + PI / 2 + k * PI) / wd;
}

/* largest |x - exact| over the rows of a spring result */
static double spring_error(const Csv *c, double omega)
{
    int i, cx = csv_col(c, "x");
    double e = 0;
    for (i = 0; i < c->nrow; i++) {
        double d = fabs(CSV(c, i, cx) - spring_x(CSV(c, i, 0), omega, 0.1));
        if (d > e)
            e = d;
    }
    return e;
}

/* the first row at time t (within tol), or -1 */
static int row_at(const Csv *c, double t, double tol, int from)
{
    int i;
    for (i = from; i < c->nrow; i++)
        if (fabs(CSV(c, i, 0) - t) <= tol)
            return i;
    return -1;
}

static int rows_at(const Csv *c, double t, double tol)
{
    int i, n = 0;
    for (i = 0; i < c->nrow; i++)
        n += fabs(CSV(c, i, 0) - t) <= tol;
    return n;
}

/*
** CVODE at rtol 1e-10, atol 1e-12 against the closed form. The tolerance
** 1e-8 on x (amplitude 1) allows for the global error: CVODE bounds the
** local error per step near rtol*|x| + atol, and over the ~6 oscillation
** periods and few thousand steps of this run these add up to some 1e-9;
** the measured error is printed.
*/
static void test_cvode_spring(void)
{
    const char *out = spath("spring_cvode.csv");
    Csv c;
    double e;
    ASSERT(0, run(&spring_model, "--stop 2 --rtol 1e-10 --atol 1e-12 --sample 10ms --no-progress --output %s", out));
    READ_OR_RETURN(&c, out);
    ASSERT_STR("time", c.name[0]);
    ASSERT_STR("x", c.name[1]);
    ASSERT_STR("crossings", c.name[2]);
    e = spring_error(&c, 10);
    printf("cvode spring: max |x - exact| = %.3g\n", e);
    ASSERT_TRUE(e < 1e-8);
    ASSERT_NEAR(2.0, CSV(&c, c.nrow - 1, 0), 0);
    csv_free(&c);

    /* default tolerances (rtol 1e-6, atol 1e-8): still within 1e-4 */
    ASSERT(0, run(&spring_model, "--stop 2 --no-progress --output %s", out));
    READ_OR_RETURN(&c, out);
    e = spring_error(&c, 10);
    printf("cvode spring, default tolerances: max |x - exact| = %.3g\n", e);
    ASSERT_TRUE(e < 1e-4);
    csv_free(&c);
}

/*
** Rows at the roots: every zero of x in (0, 2] has a row within 1e-8 s (the
** state error near 1e-10 over a slope |v| of several m/s puts CVODE's root
** within ~1e-10 s). Downward crossings fire the when-event, which changes d:
** a row before (count k/2) and a row after (count k/2 + 1). Upward ones
** change nothing: a single row.
*/
static void test_cvode_events(void)
{
    const char *out = spath("spring_events.csv");
    Csv c;
    int k, ncross = 0, cc;
    ASSERT(0, run(&spring_model, "--stop 2 --rtol 1e-10 --atol 1e-12 --sample 10ms --no-progress --output %s", out));
    READ_OR_RETURN(&c, out);
    cc = csv_col(&c, "crossings");
    for (k = 0; spring_zero(k, 10, 0.1) <= 2; k++) {
        double tk = spring_zero(k, 10, 0.1);
        int r = row_at(&c, tk, 1e-8, 0);
        ASSERT_TRUE(r >= 0);
        if (r < 0)
            continue;
        ASSERT_NEAR(0.0, CSV(&c, r, 1), 1e-8);
        if (k % 2 == 0) {
            ASSERT(2, rows_at(&c, tk, 1e-8));
            ASSERT_NEAR(k / 2, CSV(&c, r, cc), 0);
            ASSERT_NEAR(k / 2 + 1, CSV(&c, r + 1, cc), 0);
            ncross++;
        } else {
            ASSERT(1, rows_at(&c, tk, 1e-8));
        }
    }
    ASSERT(6, k);
    ASSERT_NEAR(ncross, CSV(&c, c.nrow - 1, cc), 0);
    ASSERT(201 + 6 + 3, c.nrow);                  /* grid, a row per root, a second per event */
    csv_free(&c);
}

/* ---------------------------------------------------------------- fixed step */

static double fixed_error(const char *solver, double h)
{
    const char *out = spath("spring_fixed.csv");
    Csv c;
    double e = -1;
    if (run(&spring_model, "--solver %s --step %.17g --stop 1 --sample 0.1 --no-progress --output %s",
            solver, h, out) != 0 || csv_read(&c, out) != 0) {
        fprintf(stderr, "%s", err);
        return -1;
    }
    e = spring_error(&c, 10);
    csv_free(&c);
    return e;
}

/* Order from halving h twice: log2 of the error ratio, 4 for RK4, with a
   +-0.3 band for the not-yet-asymptotic first halving (omega*h = 0.2). */
static void test_rk4_order(void)
{
    double e1 = fixed_error("rk4", 0.02), e2 = fixed_error("rk4", 0.01), e3 = fixed_error("rk4", 0.005);
    double p1 = log2(e1 / e2), p2 = log2(e2 / e3);
    printf("rk4: errors %.3g %.3g %.3g, orders %.3f %.3f\n", e1, e2, e3, p1, p2);
    ASSERT_NEAR(4.0, p1, 0.3);
    ASSERT_NEAR(4.0, p2, 0.3);
}

static void test_euler_order(void)
{
    double e1 = fixed_error("euler", 1e-3), e2 = fixed_error("euler", 5e-4), e3 = fixed_error("euler", 2.5e-4);
    double p1 = log2(e1 / e2), p2 = log2(e2 / e3);
    printf("euler: errors %.3g %.3g %.3g, orders %.3f %.3f\n", e1, e2, e3, p1, p2);
    ASSERT_NEAR(1.0, p1, 0.1);
    ASSERT_NEAR(1.0, p2, 0.1);
}

/* Fixed step: an event row at the first step boundary after each downward
   zero, with the count after the event; none at upward zeros. */
static void test_fixed_events(void)
{
    const char *out = spath("spring_fixed_events.csv");
    const double h = 1e-3;
    Csv c;
    int k, cc;
    ASSERT(0, run(&spring_model, "--solver rk4 --step 1ms --stop 2 --sample 0.1 --no-progress --output %s", out));
    READ_OR_RETURN(&c, out);
    cc = csv_col(&c, "crossings");
    ASSERT(21 + 2, c.nrow);                       /* the event near 0.79 falls on the row at 0.8 */
    for (k = 0; k <= 4; k += 2) {
        double tb = ceil(spring_zero(k, 10, 0.1) / h) * h;
        int r = row_at(&c, tb, 1e-9, 0);
        ASSERT_TRUE(r >= 0);
        if (r >= 0)
            ASSERT_NEAR(k / 2 + 1, CSV(&c, r, cc), 0);
    }
    csv_free(&c);
}

/* --solver rt: the model's Heun step at its own 1 ms */
static void test_rt(void)
{
    const char *out = spath("spring_rt.csv");
    Csv c;
    double e;
    ASSERT(0, run(&spring_model, "--solver rt --stop 1 --sample 0.1 --no-progress --output %s", out));
    READ_OR_RETURN(&c, out);
    e = spring_error(&c, 10);
    printf("rt (Heun, 1 ms): max |x - exact| = %.3g\n", e);
    ASSERT_TRUE(e < 5e-4);                        /* Heun: ~(omega h)^2 omega t / 6 ~ 2e-4 */
    csv_free(&c);
    ASSERT(0, run(&spring_model, "--solver rt --step 1ms --stop 10ms --no-progress --output %s", out));
    ASSERT(1, run(&spring_model, "--solver rt --step 2ms --no-progress --output %s", out));
    ASSERT_HAS(err, "spool: error: the step function of model 'spring' is compiled for a step of 0.001 s");
    ASSERT(1, run(&lag_model, "--solver rt --no-progress --output %s", out));
    ASSERT_HAS(err, "spool: error: model 'lag' has no real-time step function");
}

/* ---------------------------------------------------------------- inputs */

static const double interp_t[] = { -0.5, -0.25, 0, 0.25, 0.5, 1, 1.5, 2, 2.5, 3, 3.25, 3.5 };
static const double interp_u[] = { 0, 0, 0, 0.5, 1, 2, 2, 2, 0.5, -1, -1, -1 };

static void check_interp(const char *solver)
{
    const char *in = spath("interp.csv"), *out = spath("interp_out.csv");
    Csv c;
    int i, cu;
    write_file(in, "time,u\n0,0\n1,2\n2,2\n3,-1\n");
    ASSERT(0, run(&lag_model, "--solver %s --step 0.25 --input %s --t0 -0.5 --stop 3.5 "
                  "--times -0.25,0,0.25,0.5,1,1.5,2,2.5,3,3.25,3.5 --no-progress --output %s", solver, in, out));
    READ_OR_RETURN(&c, out);
    cu = csv_col(&c, "u_in");
    ASSERT(12, c.nrow);
    for (i = 0; i < c.nrow && i < 12; i++) {
        ASSERT_NEAR(interp_t[i], CSV(&c, i, 0), 1e-12);
        ASSERT_NEAR(interp_u[i], CSV(&c, i, cu), 1e-12);
    }
    csv_free(&c);
}

/* linear between rows, clamped before the first and after the last */
static void test_input_interp(void)
{
    const char *in = spath("crlf.csv"), *out = spath("crlf_out.csv");
    Csv c;
    check_interp("cvode");
    check_interp("euler");
    /* a byte order mark, CRLF, blanks around cells, a quoted header name, a trailing blank line */
    write_file(in, "\xEF\xBB\xBFtime , \"u\"\r\n0, 1\r\n2 ,3\r\n\r\n");
    ASSERT(0, run(&lag_model, "--input %s --times 1 --no-progress --output %s", in, out));
    READ_OR_RETURN(&c, out);
    ASSERT(2, c.nrow);
    ASSERT_NEAR(2.0, CSV(&c, 1, csv_col(&c, "u_in")), 1e-12);
    csv_free(&c);
}

/* an input file must give every input (a misspelt column is an error, not a
   silent default); without a file, inputs take the model's defaults (u = 0.5 + t) */
static void test_input_defaults(void)
{
    const char *in = spath("bogus.csv"), *out = spath("defaults_out.csv");
    char expect[700];
    Csv c;
    write_file(in, "time,bogus\n0,5\n1,6\n");
    ASSERT(1, run(&lag_model, "--input %s --times 0.25,0.75 --no-progress --output %s", in, out));
    snprintf(expect, sizeof expect, "spool: warning: %s:1: column 'bogus' is not an input of model 'lag'", in);
    ASSERT_HAS(err, expect);
    ASSERT_HAS(err, "no column for input 'u' of model 'lag'");
    ASSERT(0, file_exists(out));
    ASSERT(0, run(&lag_model, "--times 0.5 --no-progress --output %s", out));
    READ_OR_RETURN(&c, out);
    ASSERT_NEAR(1.0, CSV(&c, 1, csv_col(&c, "u_in")), 1e-12);
    csv_free(&c);
}

/* a one-row CSV holds u = 1: x = K (1 - exp(-t/tau)); same tolerance argument as the spring */
static void test_input_cvode(void)
{
    const char *in = spath("step.csv"), *out = spath("step_out.csv");
    Csv c;
    int i;
    double e = 0;
    write_file(in, "time,u\n0,1\n");
    ASSERT(0, run(&lag_model, "--input %s --rtol 1e-10 --atol 1e-12 --no-progress --output %s", in, out));
    READ_OR_RETURN(&c, out);
    ASSERT(501, c.nrow);                          /* default: (stop - t0)/500 */
    for (i = 0; i < c.nrow; i++) {
        double d = fabs(CSV(&c, i, 1) - 2 * (1 - exp(-CSV(&c, i, 0) / 0.1)));
        if (d > e)
            e = d;
    }
    printf("cvode lag: max |x - exact| = %.3g\n", e);
    ASSERT_TRUE(e < 1e-8);
    csv_free(&c);
}

/* ---------------------------------------------------------------- CSV errors */

static const struct {
    const char *file, *text;
    int line;                                     /* 0: message without a line */
    const char *message;
} bad_csv[] = {
    { "empty.csv", "", 1, "no header line" },
    { "blank_header.csv", "\n0,1\n", 1, "expected a header line" },
    { "not_time.csv", "Time,u\n0,1\n", 1, "the first column must be 'time', not 'Time'" },
    { "unnamed.csv", "time,,u\n0,1,2\n", 1, "column 2 of the header has no name" },
    { "twice.csv", "time,u,u\n0,1,2\n", 1, "column 'u' appears twice" },
    { "header_only.csv", "time,u\n", 1, "the header is not followed by any data row" },
    { "word.csv", "time,u\n0,1\n1,abc\n", 3, "cell 2: 'abc' is not a number" },
    { "empty_cell.csv", "time,u\n0,\n", 2, "cell 2: '' is not a number" },
    { "nan.csv", "time,u\n0,nan\n", 2, "cell 2: 'nan' is not a number" },
    { "suffix.csv", "time,u\n0,1V\n", 2, "cell 2: '1V' is not a number" },
    { "bad_time.csv", "time,u\nzero,1\n", 2, "cell 1: 'zero' is not a number" },
    { "short.csv", "time,u\n0,1\n1\n", 3, "1 cell, but the header has 2" },
    { "long.csv", "time,u\n0,1,2\n", 2, "3 cells, but the header has 2" },
    { "equal.csv", "time,u\n0,1\n1,2\n\n1,3\n", 5, "time 1 is not greater than the time 1 before it" },
    { "back.csv", "time,u\n0,1\n-1,2\n", 3, "time -1 is not greater than the time 0 before it" },
};

static void test_csv_errors(void)
{
    char out[600], expect[800];
    size_t i;

    snprintf(out, sizeof out, "%s", spath("never.csv"));
    for (i = 0; i < sizeof bad_csv / sizeof bad_csv[0]; i++) {
        const char *in = spath(bad_csv[i].file);
        write_file(in, bad_csv[i].text);
        ASSERT(1, run(&lag_model, "--input %s --no-progress --output %s", in, out));
        snprintf(expect, sizeof expect, "spool: error: %s:%d: %s", in, bad_csv[i].line, bad_csv[i].message);
        ASSERT_HAS(err, expect);
        ASSERT(0, file_exists(out));
    }
    /* missing file: no line to point at */
    ASSERT(1, run(&lag_model, "--input %s --no-progress --output %s", spath("missing.csv"), out));
    snprintf(expect, sizeof expect, "spool: error: %s: cannot open input: ", spath("missing.csv"));
    ASSERT_HAS(err, expect);
    ASSERT(0, file_exists(out));
    ASSERT(0, count_files("never.csv"));          /* no temporary file left either */
}

/* ---------------------------------------------------------------- row text */

/* The file at path holds exactly want (up to 16 KiB). */
static void assert_file_text(const char *path, const char *want)
{
    static char got[16384];
    FILE *f = fopen(path, "r");
    size_t n;
    ASSERT_TRUE(f != NULL);
    if (!f)
        return;
    n = fread(got, 1, sizeof got - 1, f);
    fclose(f);
    got[n] = '\0';
    ASSERT_STR(want, got);
}

/* A row longer than csv.c's 4 KiB buffer (written in pieces): 400 values
   of the longest texts, "-1.234567891e-300" and the like, and printf's own
   (NaN, a tie), as one line equal to the snprintf of its values. */
static void test_row_text_long(void)
{
    enum { NV = 400 };
    const char *path = spath("rowlong.csv");
    static char want[NV * 24 + 64];
    double v[NV];
    SpoolWriter w;
    size_t len;
    int i;

    for (i = 0; i < NV; i++)
        v[i] = i % 7 == 3 ? NAN : i % 7 == 5 ? 1234567890.5 : -1.2345678912345 * pow(10, -300 + 3 * i % 600);
    len = (size_t)snprintf(want, sizeof want, "%.10g", 0.25);
    for (i = 0; i < NV; i++)
        len += (size_t)snprintf(want + len, sizeof want - len, ",%.10g", v[i]);
    snprintf(want + len, sizeof want - len, "\n");
    ASSERT_TRUE(len > 4096);
    ASSERT(0, spool_writer_create(&w, path));
    ASSERT(0, spool_writer_row(&w, 0.25, v, NV));
    ASSERT(0, spool_writer_commit(&w));
    assert_file_text(path, want);
}

/* Every value of a row is "%.10g" text: whole numbers below 1e10 take a
   digits-only path in csv.c (whole_10g) and must give printf's very text,
   -0 and the limits 9999999999 and 1e10 included; other finite values
   take spool_format_10g's digits (unit.test_format10g checks them on
   millions), NaN and infinity printf. Each row of the file is compared
   with the snprintf of its values. */
static void test_row_text(void)
{
    static const double v[] = {0, -0.0, 1, -1, 7, 10, 700000, -30000, 9999999999.0, -9999999999.0, 1e10,
                               -1e10, 123456789012.0, 4503599627370496.0, 0.5, -2.5, 26.13, 1e-300, 1e300,
                               NAN, INFINITY, -INFINITY};
    static const SpoolSignal sig[] = {{"a", "1", ""}, {"b", "1", ""}};
    enum { NV = sizeof v / sizeof v[0] };
    const char *path = spath("rowtext.csv");
    char want[NV * 2 * 40 + 64], line[128];
    SpoolWriter w;
    size_t len = 0;
    int i;

    ASSERT(0, spool_writer_open(&w, path, sig, 2));
    len += (size_t)snprintf(want + len, sizeof want - len, "time,a,b\n");
    for (i = 0; i < NV; i++) {
        const double row[2] = {v[i], -v[i]};
        ASSERT(0, spool_writer_row(&w, v[i], row, 2));
        snprintf(line, sizeof line, "%.10g,%.10g,%.10g\n", v[i], row[0], row[1]);
        len += (size_t)snprintf(want + len, sizeof want - len, "%s", line);
    }
    ASSERT(0, spool_writer_commit(&w));
    assert_file_text(path, want);
    test_row_text_long();
}

/* ---------------------------------------------------------------- atomic output */

static void test_atomic_output(void)
{
    const char *out = spath("atomic.csv"), *bad = spath("atomic_bad.csv");
    char text[64] = "";
    FILE *f;
    struct stat st;
    mode_t mask;

    /* Euler at omega*h = 10 grows 10x a step: the run fails mid-way, after many rows */
    ASSERT(1, run(&spring_model, "--solver euler --set omega=1000 --step 0.01 --stop 10 --no-progress --output %s", out));
    ASSERT_HAS(err, "spool: error: derivative of state 'v' of model 'spring' is ");
    ASSERT_HAS(err, "inf at t = ");
    ASSERT(0, file_exists(out));
    ASSERT(0, count_files("atomic.csv"));

    /* CVODE gives up mid-run on a growing oscillation (zeta < 0), after rows at t = 0 ... 12 */
    ASSERT(1, run(&spring_model, "--set zeta=-3 --stop 100 --no-progress --output %s", out));
    /* named in the model's terms: the state, the time, the parameters set (issue 12) */
    ASSERT_HAS(err, "spool: error: derivative of state 'v' of model 'spring' is -inf at t = 12.");
    /* final, not retried: the trial time is within rounding of the last finite derivative (cv_rhs) */
    ASSERT_HAS(err, "(CVODE CV_RHSFUNC_FAIL, step ");
    ASSERT_HAS(err, "parameter set: zeta = -3");
    ASSERT(0, file_exists(out));
    ASSERT(0, count_files("atomic.csv"));
    /* and at its first call: tau = 0 makes the right-hand side infinite */
    ASSERT(1, run(&lag_model, "--set tau=0 --no-progress --output %s", out));
    ASSERT_HAS(err, "spool: error: derivative of state 'x' of model 'lag' is inf at t = 0 s (CVODE CV_FIRST_RHSFUNC_ERR");
    ASSERT(0, count_files("atomic.csv"));

    /* an earlier result survives a failed run untouched */
    write_file(out, "old\n");
    write_file(bad, "time,u\n0,x\n");
    ASSERT(1, run(&lag_model, "--input %s --no-progress --output %s", bad, out));
    ASSERT(1, run(&spring_model, "--solver euler --set omega=1000 --step 0.01 --stop 10 --no-progress --output %s", out));
    f = fopen(out, "r");
    ASSERT_TRUE(f != NULL);
    if (f) {
        if (!fgets(text, sizeof text, f))
            text[0] = '\0';
        fclose(f);
    }
    ASSERT_STR("old\n", text);
    ASSERT(1, count_files("atomic.csv"));

    /* a good run replaces it, with the permissions a plain fopen would give */
    ASSERT(0, run(&spring_model, "--stop 10ms --no-progress --output %s", out));
    ASSERT(0, stat(out, &st));
    mask = umask(022);
    umask(mask);
    ASSERT((long)(0666 & ~mask), (long)(st.st_mode & 0777));
    ASSERT(1, count_files("atomic.csv"));

    /* a directory that does not exist */
    ASSERT(1, run(&spring_model, "--stop 10ms --no-progress --output %s/no/such/dir.csv", scratch()));
    ASSERT_HAS(err, "cannot create a temporary file beside it");
}

/* ---------------------------------------------------------------- command line */

static int nrows(const SpoolModel *m, const char *args)
{
    const char *out = spath("cli.csv");
    Csv c;
    int n;
    remove(out);
    if (run(m, "%s --no-progress --output %s", args, out) != 0 || csv_read(&c, out) != 0)
        return -1;
    n = c.nrow;
    csv_free(&c);
    return n;
}

static double last_time(void)
{
    Csv c;
    double t;
    if (csv_read(&c, spath("cli.csv")) != 0)
        return -1;
    t = CSV(&c, c.nrow - 1, 0);
    csv_free(&c);
    return t;
}

static void test_cli(void)
{
    const char *out = spath("cli.csv");
    Csv c;

    ASSERT(21, nrows(&spring_model, "--stop 20ms --step 1ms --solver euler"));
    ASSERT_NEAR(0.02, last_time(), 1e-15);
    ASSERT(5, nrows(&spring_model, "--stop=20ms --step=1ms --solver=euler --sample=5ms"));
    ASSERT(6, nrows(&spring_model, "--stop 500us --step 100us --solver euler"));
    ASSERT_NEAR(5e-4, last_time(), 1e-18);
    ASSERT(3, nrows(&spring_model, "--stop 0.15s --step 1e-3 --solver rk4 --sample 0.1"));
    ASSERT_NEAR(0.15, last_time(), 0);            /* a last, shorter interval ends on stop */
    ASSERT(5, nrows(&spring_model, "--times 0.1,200ms"));  /* stop defaults to the last time; two rows at the event near 0.159 */
    ASSERT_NEAR(0.2, last_time(), 0);
    ASSERT(7, nrows(&lag_model, "--stop 0.01min --sample 100000000ns"));  /* 0.6 s every 0.1 s */
    ASSERT_NEAR(0.6, last_time(), 1e-15);
    ASSERT(5, nrows(&lag_model, "--stop 0.0001h --sample 0.1s"));          /* 0.36 s: 0, ..., 0.3, 0.36 */
    ASSERT(501, nrows(&lag_model, ""));
    ASSERT(11, nrows(&lag_model, "--t0 1 --stop 2 --sample 0.1"));

    /* --all: every variable, by the vars table */
    ASSERT(0, run(&spring_model, "--all --stop 10ms --no-progress --output %s", out));
    READ_OR_RETURN(&c, out);
    ASSERT(5, c.ncol);
    ASSERT_STR("v", c.name[2]);
    ASSERT_STR("a", c.name[3]);
    ASSERT_NEAR(-100.0, CSV(&c, 0, 3), 1e-12);    /* a(0) = -omega^2 x0 */
    csv_free(&c);

    /* --set, -p: derive() runs after the override (omega_d moves the zeros) */
    ASSERT(0, run(&spring_model, "--set omega=20 -p zeta=0.1 --stop 0.5 --rtol 1e-10 --atol 1e-12 --no-progress --output %s", out));
    READ_OR_RETURN(&c, out);
    ASSERT_TRUE(row_at(&c, spring_zero(0, 20, 0.1), 1e-8, 0) >= 0);
    csv_free(&c);

    remove(out);                                  /* none of the runs below may leave a result */
    ASSERT(1, run(&spring_model, "--bogus"));
    ASSERT_HAS(err, "spool: error: unknown option '--bogus'");
    ASSERT(1, run(&spring_model, "extra"));
    ASSERT_HAS(err, "spool: error: unknown option 'extra'");
    ASSERT(1, run(&spring_model, "--step"));
    ASSERT_HAS(err, "spool: error: --step needs a value");
    ASSERT(1, run(&spring_model, "--step abc"));
    ASSERT_HAS(err, "spool: error: --step: 'abc' is not a positive duration");
    ASSERT(1, run(&spring_model, "--step -1ms"));
    ASSERT_HAS(err, "spool: error: --step: '-1ms' is not a positive duration");
    ASSERT(1, run(&spring_model, "--stop 1d"));
    ASSERT_HAS(err, "spool: error: --stop: '1d' is not a time");
    ASSERT(1, run(&spring_model, "--stop 1kg"));
    ASSERT_HAS(err, "spool: error: --stop: '1kg' is not a time");
    ASSERT(1, run(&spring_model, "--all=1"));
    ASSERT_HAS(err, "spool: error: --all takes no value");
    ASSERT(1, run(&spring_model, "--solver ode45"));
    ASSERT_HAS(err, "spool: error: --solver: 'ode45' is not a solver");
    ASSERT(1, run(&spring_model, "--rtol 0"));
    ASSERT_HAS(err, "spool: error: --rtol: '0' is not a positive number");
    ASSERT(1, run(&spring_model, "--set omega"));
    ASSERT_HAS(err, "spool: error: --set: 'omega' is not NAME=VALUE");
    ASSERT(1, run(&spring_model, "-p omega=fast"));
    ASSERT_HAS(err, "spool: error: -p: 'omega=fast' is not NAME=VALUE");
    ASSERT(1, run(&spring_model, "--set nope=1 --no-progress --output %s", out));
    ASSERT_HAS(err, "spool: error: model 'spring' has no parameter 'nope'");
    ASSERT(1, run(&spring_model, "--stop 0"));
    ASSERT_HAS(err, "spool: error: --stop 0 s must come after --t0 0 s");
    ASSERT(1, run(&spring_model, "--times 0.3,0.1 --no-progress --output %s", out));
    ASSERT_HAS(err, "spool: error: output times must increase: 0.1 follows 0.3");
    ASSERT(1, run(&spring_model, "--times 0.5 --stop 0.2 --no-progress --output %s", out));
    ASSERT_HAS(err, "spool: error: output time 0.5 is outside the simulated span");
    ASSERT(1, run(&spring_model, "--times 0.1,x"));
    ASSERT_HAS(err, "spool: error: --times: '0.1,x' is not a comma-separated list of times");
    ASSERT(1, run(&spring_model, "--solver euler --sample 1.5ms --no-progress --output %s", out));
    ASSERT_HAS(err, "spool: error: the output interval 0.0015 s is not a multiple of the step 0.001 s");
    ASSERT(1, run(&spring_model, "--solver euler --stop 1.0005 --no-progress --output %s", out));
    ASSERT_HAS(err, "is not a whole number of steps of 0.001 s");
    ASSERT(1, run(&spring_model, "--solver rk4 --stop 1 --times 0.0015 --no-progress --output %s", out));
    ASSERT_HAS(err, "spool: error: output time 0.0015 s is not a multiple of the step 0.001 s");
    ASSERT(0, file_exists(out));
}

/* ---------------------------------------------------------------- every-block */

/*
** ZOH: between samples x' = a (uh - x), so exactly
**   x[k+1] = uh[k] + (x[k] - uh[k]) e^(-aT),  uh[k] = Kp (r - x[k]).
** CVODE must land on each sample instant (stop time): a row before the
** block (uh[k-1]) and one after (uh[k]). The tolerance 1e-8 is that of the
** spring test; RK4 at 1 ms (a h = 1e-3) is far inside it.
*/
static void check_zoh(const char *args, int two_rows)
{
    const char *out = spath("zoh.csv");
    const double a = 1, Kp = 2, r = 1, T = 0.1;
    double xk = 0, uk = Kp * r;
    Csv c;
    int k, row;
    ASSERT(0, run(&zoh_model, "%s --stop 1 --sample 0.05 --no-progress --output %s", args, out));
    READ_OR_RETURN(&c, out);
    ASSERT_NEAR(uk, CSV(&c, 0, 2), 0);            /* the block runs at t0 */
    ASSERT(two_rows ? 1 + 10 * 2 + 10 : 1 + 20, c.nrow);
    for (k = 1; k <= 10; k++) {
        double uprev = uk;
        xk = uk + (xk - uk) * exp(-a * T);
        uk = Kp * (r - xk);
        row = row_at(&c, k * T, 1e-12, 0);
        ASSERT_TRUE(row >= 0);
        if (row < 0)
            break;
        ASSERT_NEAR(xk, CSV(&c, row, 1), 1e-8);
        if (two_rows) {
            ASSERT_NEAR(uprev, CSV(&c, row, 2), 1e-9);  /* %.10g in the CSV */
            row++;
            ASSERT_NEAR(xk, CSV(&c, row, 1), 1e-8);
        }
        ASSERT_NEAR(uk, CSV(&c, row, 2), 1e-8);
    }
    csv_free(&c);
}

static void test_every_block(void)
{
    check_zoh("--rtol 1e-10 --atol 1e-12", 1);
    check_zoh("--solver rk4 --step 1ms", 0);
}

/* ---------------------------------------------------------------- n_x == 0 */

static void test_algebraic(void)
{
    const char *out = spath("clock.csv");
    Csv c;
    int r;
    ASSERT(0, run(&clock_model, "--stop 0.5 --sample 0.05 --no-progress --output %s", out));
    READ_OR_RETURN(&c, out);
    /* rows: 0, 11 grid points, a second row at 0.1..0.5, two at the root 0.237 */
    ASSERT(1 + 10 + 5 + 2, c.nrow);
    ASSERT_NEAR(1.0, CSV(&c, 0, 3), 0);           /* tick at t0 */
    r = row_at(&c, 0.237, 1e-14, 0);
    ASSERT_TRUE(r >= 0);
    if (r >= 0) {
        ASSERT_NEAR(0.0, CSV(&c, r, 2), 0);
        ASSERT_NEAR(1.0, CSV(&c, r + 1, 2), 0);
        ASSERT_NEAR(0.474, CSV(&c, r, 1), 1e-12);
    }
    ASSERT_NEAR(6.0, CSV(&c, c.nrow - 1, 3), 0);  /* ticks at 0, 0.1, ..., 0.5 */
    ASSERT_NEAR(0.5, CSV(&c, c.nrow - 1, 0), 0);
    csv_free(&c);

    /* fixed step without states: events only; the flag rises at the first step >= 0.237 */
    ASSERT(0, run(&clock_model, "--solver euler --step 1ms --stop 0.5 --sample 0.05 --no-progress --output %s", out));
    READ_OR_RETURN(&c, out);
    r = row_at(&c, 0.237, 1.5e-3, 0);
    ASSERT_TRUE(r >= 0 && CSV(&c, r, 2) == 1 && CSV(&c, r - 1, 2) == 0);
    csv_free(&c);
}

/* ---------------------------------------------------------------- Robertson */

/*
** Robertson as in SUNDIALS' cvRoberts_dns (rtol 1e-4, atol 1e-8, 1e-14,
** 1e-6, its output times, its two roots y1 = 1e-4 and y3 = 0.01) against
** the same model at rtol 1e-10, atol 1e-22 (a reference some six orders
** tighter). The example's printed output was matched digit for digit once,
** when CVODE's first step came from the first output time as in the
** example; it now comes from the tolerances and the run's end, so the steps
** differ and the comparison is with the solution instead (the example's last
** y1, 6.93e-8 at 4e10 s, is 33 % from the solution, 5.21e-8; its own atol
** of 1e-8 allows that). Each value within 20 of its tolerances, 20*(1e-4*|y|
** + atol): CVODE bounds the local error per step by the tolerance and its
** global error over this run's stiff decay stays within some ten times it
** (measured: at most 6.7 times; SPOOL_TEST_VERBOSE=1 prints it); the root
** times within 20e-4 relative.
*/
static void test_roberts(void)
{
    static const double atol[3] = { 1e-8, 1e-14, 1e-6 };
    const char *out = spath("roberts.csv"), *ref = spath("roberts_ref.csv");
    const char *times = "--times 0.4,4,40,400,4e3,4e4,4e5,4e6,4e7,4e8,4e9,4e10 --no-progress";
    Csv c, r;
    int i, j;
    double worst = 0;
    ASSERT(0, run(&roberts_model, "--rtol 1e-4 %s --output %s", times, out));
    ASSERT(0, run(&roberts_model, "--rtol 1e-10 --atol 1e-22 %s --output %s", times, ref));
    READ_OR_RETURN(&c, out);
    if (csv_read(&r, ref) != 0) {
        csv_free(&c);
        ASSERT_TRUE(0);
        return;
    }
    ASSERT(15, c.nrow);
    ASSERT(15, r.nrow);
    for (i = 1; i < c.nrow && i < r.nrow; i++) {
        int ok = fabs(CSV(&c, i, 0) - CSV(&r, i, 0)) <= 20e-4 * CSV(&r, i, 0);
        for (j = 1; j <= 3; j++) {
            double e = fabs(CSV(&c, i, j) - CSV(&r, i, j)) / (1e-4 * fabs(CSV(&r, i, j)) + atol[j - 1]);
            ok = ok && e <= 20;
            worst = e > worst ? e : worst;
        }
        if (!ok)
            fprintf(stderr, "roberts row %d: %.4e %.6e %.6e %.6e, reference %.4e %.6e %.6e %.6e\n", i, CSV(&c, i, 0),
                    CSV(&c, i, 1), CSV(&c, i, 2), CSV(&c, i, 3), CSV(&r, i, 0), CSV(&r, i, 1), CSV(&r, i, 2), CSV(&r, i, 3));
        ASSERT_TRUE(ok);
    }
    if (getenv("SPOOL_TEST_VERBOSE"))
        fprintf(stderr, "roberts: worst error %.3g tolerances\n", worst);
    csv_free(&r);
    csv_free(&c);
}

/* ---------------------------------------------------------------- --jacobians */

/* A --jacobians file read back: its two header lines, then nrow lines of
   ncol numbers each (t, n states, n*n Jacobian entries). */
typedef struct JacFile {
    char head[2][256];
    int nrow, ncol;                   /* ncol: numbers on the first data line */
    int ragged;                       /* some line has another count */
    double v[64][16];
} JacFile;

static int jac_read(JacFile *j, const char *path)
{
    char line[4096];
    int k = 0;
    FILE *f = fopen(path, "r");
    memset(j, 0, sizeof *j);
    if (!f)
        return -1;
    while (fgets(line, sizeof line, f)) {
        char *p = line, *end;
        int n = 0;
        if (k < 2) {
            size_t len = strcspn(line, "\n");
            if (len >= sizeof j->head[0])
                len = sizeof j->head[0] - 1;
            memcpy(j->head[k], line, len);
            j->head[k++][len] = '\0';
            continue;
        }
        for (;; n++) {
            double x = strtod(p, &end);
            if (end == p)
                break;
            if (j->nrow < 64 && n < 16)
                j->v[j->nrow][n] = x;
            p = end;
        }
        if (j->nrow == 0)
            j->ncol = n;
        else if (n != j->ncol)
            j->ragged = 1;
        j->nrow++;
    }
    fclose(f);
    return 0;
}

/*
** Every output row has its line, with the exact doubles: t and x as the
** solver left them (compared with the CSV to its 10 digits), J as the
** model's jac gives it at that t and x (exact: %.17g reads back).
*/
static void test_jacobians(void)
{
    const char *out = spath("jac_out.csv"), *jf = spath("jac.txt");
    SpoolModel nojac = spring_model;
    double J[9], p[4];
    JacFile j;
    Csv c;
    int i, k, same;

    /* spring: J = [0 1; -omega^2 -2 zeta omega], column-major */
    ASSERT(0, run(&spring_model, "--stop 10ms --sample 5ms --no-progress --output %s --jacobians %s", out, jf));
    ASSERT(0, jac_read(&j, jf));
    ASSERT_STR("# spool jacobians n=2", j.head[0]);
    ASSERT_STR("# states x v", j.head[1]);
    ASSERT(3, j.nrow);
    ASSERT(7, j.ncol);
    ASSERT(0, j.ragged);
    READ_OR_RETURN(&c, out);
    ASSERT(c.nrow, j.nrow);
    for (i = 0; i < c.nrow && i < j.nrow; i++) {
        ASSERT_NEAR(CSV(&c, i, 0), j.v[i][0], 1e-12);
        ASSERT_NEAR(CSV(&c, i, 1), j.v[i][1], 1e-9);
        ASSERT_NEAR(0, j.v[i][3], 0);
        ASSERT_NEAR(-100, j.v[i][4], 0);
        ASSERT_NEAR(1, j.v[i][5], 0);
        ASSERT_NEAR(-2, j.v[i][6], 0);
    }
    csv_free(&c);

    /* with events: the second row at an event instant has its line too */
    ASSERT(0, run(&spring_model, "--stop 200ms --sample 50ms --no-progress --output %s --jacobians %s", out, jf));
    ASSERT(0, jac_read(&j, jf));
    READ_OR_RETURN(&c, out);
    ASSERT(7, c.nrow);                            /* 0, 50, 100, 150 (twice), 200 ms, and the crossing near 159 ms */
    ASSERT(c.nrow, j.nrow);
    csv_free(&c);

    /* Robertson: J depends on x, and on the exact x */
    ASSERT(0, run(&roberts_model, "--rtol 1e-4 --times 0.4,4,40 --no-progress --output %s --jacobians %s", out, jf));
    ASSERT(0, jac_read(&j, jf));
    ASSERT_STR("# spool jacobians n=3", j.head[0]);
    ASSERT_STR("# states y1 y2 y3", j.head[1]);
    ASSERT(5, j.nrow);                            /* 0, the root y3 = 0.01 near 0.264, 0.4, 4, 40 */
    ASSERT(13, j.ncol);
    same = j.nrow == 5 && j.ncol == 13;
    for (i = 0; i < j.nrow && same; i++) {
        roberts_model.jac(j.v[i][0], &j.v[i][1], NULL, NULL, NULL, J);
        for (k = 0; k < 9; k++)
            same = same && J[k] == j.v[i][4 + k];
    }
    ASSERT_TRUE(same);
    ASSERT_NEAR(0.4, j.v[2][0], 0);
    ASSERT_TRUE(j.v[2][2] > 0);                   /* y2 has risen: J no longer that of t = 0 */

    /* fixed-step solvers: a line per written step */
    ASSERT(0, run(&spring_model, "--solver euler --stop 3ms --no-progress --output %s --jacobians=%s", out, jf));
    ASSERT(0, jac_read(&j, jf));
    ASSERT(4, j.nrow);
    ASSERT_NEAR(0.003, j.v[3][0], 1e-15);
    spring_model.defaults(p);
    ASSERT_NEAR(p[2], j.v[1][1], 0);              /* x0: one Euler step from rest does not move x */

    /* a failed run leaves neither file, nor a temporary one */
    remove(jf);
    remove(out);
    ASSERT(1, run(&spring_model, "--solver euler --set omega=1000 --step 0.01 --stop 10 --no-progress "
                  "--output %s --jacobians %s", out, jf));
    ASSERT(0, file_exists(jf));
    ASSERT(0, count_files("jac.txt"));
    ASSERT(0, count_files("jac_out.csv"));

    /* a model without jac, an empty name, a directory that does not exist */
    nojac.jac = NULL;
    ASSERT(1, run(&nojac, "--stop 10ms --no-progress --output %s --jacobians %s", out, jf));
    ASSERT_HAS(err, "spool: error: model 'spring' has no Jacobian function for --jacobians");
    ASSERT(0, run(&nojac, "--stop 10ms --no-progress --output %s", out));
    ASSERT(1, run(&spring_model, "--stop 10ms --no-progress --output %s --jacobians=", out));
    ASSERT_HAS(err, "spool: error: --jacobians: '' is not a file name");
    ASSERT(1, run(&spring_model, "--stop 10ms --no-progress --output %s --jacobians %s/no/such/j.txt", out, scratch()));
    ASSERT_HAS(err, "cannot create a temporary file beside it");
}

/* ---------------------------------------------------------------- main */

static const struct {
    const char *name;
    void (*fn)(void);
} cases[] = {
    { "cvode_spring", test_cvode_spring },
    { "cvode_events", test_cvode_events },
    { "rk4_order", test_rk4_order },
    { "euler_order", test_euler_order },
    { "fixed_events", test_fixed_events },
    { "rt", test_rt },
    { "input_interp", test_input_interp },
    { "input_defaults", test_input_defaults },
    { "input_cvode", test_input_cvode },
    { "csv_errors", test_csv_errors },
    { "row_text", test_row_text },
    { "atomic_output", test_atomic_output },
    { "cli", test_cli },
    { "every_block", test_every_block },
    { "algebraic", test_algebraic },
    { "roberts", test_roberts },
    { "jacobians", test_jacobians },
};

int main(int argc, char **argv)
{
    size_t i;
    int found = 0;
    setvbuf(stdout, NULL, _IOLBF, 0);             /* keep the order of messages when stderr interleaves */
    for (i = 0; i < sizeof cases / sizeof cases[0]; i++)
        if (argc < 2 || strcmp(argv[1], cases[i].name) == 0) {
            cases[i].fn();
            found = 1;
        }
    remove_scratch();
    if (!found) {
        fprintf(stderr, "test_runtime: no case '%s'\n", argv[1]);
        return 2;
    }
    return CHECK_DONE();
}
