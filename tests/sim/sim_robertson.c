/*
** sim_robertson.c: examples/robertson.spool against the expected output SUNDIALS ships with
** cvRoberts_dns (DESIGN.md section 6): every printed time, root time and species value.
*/
#define _POSIX_C_SOURCE 200809L
#include "simcheck.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define DEFAULT_OUT "/usr/share/doc/libsundials-dev/examples/cvode/serial/cvRoberts_dns.out"
#define SKIP 77                       /* SKIP_RETURN_CODE of the ctest entry */
#define MAXROW 64

/* The output times cvRoberts_dns asks for: 0.4, then 10 times further each time. */
static const char *const times_arg = "0.4,4,40,400,4000,4e4,4e5,4e6,4e7,4e8,4e9,4e10";
static const double times[] = { 0.4, 4, 40, 400, 4000, 4e4, 4e5, 4e6, 4e7, 4e8, 4e9, 4e10 };
#define NTIMES ((int)(sizeof times / sizeof times[0]))

/* One "At t = ..." line of the reference; root: the line is followed by rootsfound[]. */
typedef struct Ref {
    double t, y[3];
    int root;
} Ref;

static int read_reference(const char *path, Ref *ref, int *n)
{
    FILE *f = fopen(path, "r");
    char line[512];
    *n = 0;
    if (!f)
        return -1;
    while (fgets(line, sizeof line, f) && *n < MAXROW) {
        Ref r;
        if (sscanf(line, " At t = %lf y = %lf %lf %lf", &r.t, &r.y[0], &r.y[1], &r.y[2]) == 4) {
            r.root = 0;
            ref[(*n)++] = r;
        } else if (strstr(line, "rootsfound[]") && *n > 0) {
            ref[*n - 1].root = 1;
        }
    }
    fclose(f);
    return 0;
}

/* "Reproduced to 4 significant digits" (DESIGN.md section 6), tested as |a - b| <= 0.5e-3 |b|
   rather than by rounding both sides, which would turn a difference of 1e-9 across a rounding
   boundary into a failure. The reference prints times to 5 and values to 7 significant digits, so
   its own rounding uses at most 1e-4 of this bound. Our run uses the same method (BDF, Newton,
   dense direct solver), tolerances and root functions, so it is expected to agree far better;
   4 digits leaves room for what legitimately differs: the SUNDIALS version that printed the
   reference, the order of floating-point operations in the generated right-hand side and its
   symbolic Jacobian (cvRoberts_dns supplies its own), and with them a slightly different step
   sequence whose global error at rtol 1e-4 can reach the 4th digit. */
static int same4(double a, double b)
{
    return fabs(a - b) <= 0.5e-3 * fabs(b);
}

static int is_requested(double t)
{
    int i;
    for (i = 0; i < NTIMES; i++)
        if (fabs(t - times[i]) <= 1e-9 * times[i])   /* the CSV prints 10 significant digits */
            return 1;
    return 0;
}

int main(int argc, char **argv)
{
    const char *refpath = argc > 3 ? argv[3] : DEFAULT_OUT;
    Ref ref[MAXROW];
    int nref, nroot_ref = 0, nroot = 0, i, j, rc, col[3];
    Csv c;
    static const char *const names[3] = { "y1_out", "y2_out", "y3_out" };

    if (read_reference(refpath, ref, &nref) != 0 || nref == 0) {
        printf("SKIP: %s not found or has no 'At t =' lines (Debian's libsundials-dev installs it)\n",
               refpath);
        return SKIP;
    }
    sc_init(argc, argv, "robertson");
    printf("reference %s: %d rows\n", refpath, nref);
    {
        const char *args[] = { sc_src("examples/robertson.spool"), "--rtol", "1e-4", "--times", times_arg,
                               "--stop", "4e10", "--output", "out.csv", NULL };
        rc = sc_run(NULL, "stderr.txt", args);
    }
    if (!sc_check(rc == 0, "spool run exits 0 (got %d; see stderr.txt)", rc) || csv_read(sc_tmp("out.csv"), &c) != 0)
        return sc_finish();
    for (j = 0; j < 3; j++)
        if ((col[j] = csv_col(&c, names[j])) < 0)
            return sc_finish();

    /* Row 0 is the initial state (y = 1, 0, 0 at t0 = 0); SUNDIALS does not print it. */
    sc_check(c.nrow > 0 && csv_at(&c, 0, 0) == 0 && csv_at(&c, 0, col[0]) == 1 && csv_at(&c, 0, col[1]) == 0
                 && csv_at(&c, 0, col[2]) == 0,
             "first row is the initial state t = 0, y = (1, 0, 0)");

    /* Every reference row, in order, against the CSV rows after the initial one. */
    for (i = 0; i < nref; i++)
        nroot_ref += ref[i].root;
    for (i = 1; i < c.nrow; i++)
        nroot += !is_requested(csv_at(&c, i, 0));
    sc_check(c.nrow - 1 == nref, "%d rows after t0 (the reference prints %d)", c.nrow - 1, nref);
    sc_check(nroot == nroot_ref && nroot == 2,
             "%d root rows, i.e. times not among the %d requested (reference: %d roots)", nroot, NTIMES, nroot_ref);

    for (i = 0; i < nref && i + 1 < c.nrow; i++) {
        const Ref *r = &ref[i];
        double t = csv_at(&c, i + 1, 0);
        int root = !is_requested(t);
        sc_check(same4(t, r->t) && root == r->root, "%-4s t = %.10g, reference %.4e, rel diff %.2e (limit 5e-4)",
                 r->root ? "root" : "", t, r->t, sc_relerr(t, r->t));
        /* the species within 20 of the run's tolerances, 20*(1e-4*|y| + atol):
           both runs bound the local error per step by them, but from
           different steps (Spool's first step comes from the tolerances and
           the end of the run, the example's from its first output time; and
           at most 1/100 of the span), and CVODE's global error over this
           stiff decay stays within some ten times the tolerance (measured:
           6.7, y2 at 4e10 s, where the example's own y1, 6.93e-8, is a third
           above the solution, 5.21e-8) */
        for (j = 0; j < 3; j++) {
            static const double atol[3] = { 1e-8, 1e-14, 1e-6 };
            double y = csv_at(&c, i + 1, col[j]), tol = 1e-4 * fabs(r->y[j]) + atol[j];
            sc_check(fabs(y - r->y[j]) <= 20 * tol, "  y%d = %.10g, reference %.6e, %.2g tolerances (limit 20)",
                     j + 1, y, r->y[j], fabs(y - r->y[j]) / tol);
        }
    }
    csv_free(&c);
    return sc_finish();
}
