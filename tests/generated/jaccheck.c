/*
** jaccheck.c: the emitted analytic Jacobian against central differences of
** the emitted right-hand side, at the start point and at a perturbed point.
*/
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "spool.h"

extern const SpoolModel MODEL_SYM;

/* Each entry against its own size: a central difference with step
   h = 1e-6*max(|x|, nominal) carries truncation O(h^2), about 1e-12 of the
   entry, and rounding of about eps*|f_i|/h in row i. An entry passes within
   TOL of its own magnitude plus ROUND times that rounding bound: 1e-4 still
   catches a wrong partial derivative (those are off by O(1)), and a small
   entry in a column with a large one is checked as strictly as the large one. */
#define TOL 1e-4
#define ROUND 100.0

static int checked, skipped;                      /* entries compared, entries at a switch */
static int checked_sparse;                        /* CSC entries compared with the dense ones */

static int check_at(const SpoolModel *m, double *x, double *d, const double *u, const double *p, const char *where)
{
    int n = m->n_x, i, j, bad = 0;
    double *J = calloc((size_t)(n * n + 1), sizeof *J);
    double *fp = calloc((size_t)n + 1, sizeof *fp), *fm = calloc((size_t)n + 1, sizeof *fm);
    double *f0 = calloc((size_t)n + 1, sizeof *f0);
    m->rhs(0, x, d, u, p, f0);
    m->jac(0, x, d, u, p, J);
    for (j = 0; j < n; j++) {
        /* step: 1e-6 of the state's magnitude, or of its nominal size near zero
           (1 bar for pressures, 1 otherwise), so rounding stays far below TOL */
        double nominal = m->states[j].unit[0] == 'P' && m->states[j].unit[1] == 'a' ? 1e5 : 1;
        double x0 = x[j], h = 1e-6 * fmax(fabs(x0), nominal);
        x[j] = x0 + h;
        m->rhs(0, x, d, u, p, fp);
        x[j] = x0 - h;
        m->rhs(0, x, d, u, p, fm);
        x[j] = x0;
        for (i = 0; i < n; i++) {
            double fd = (fp[i] - fm[i]) / (2 * h);
            double round = ROUND * 2.2e-16 * (fabs(fp[i]) + fabs(fm[i]) + fabs(f0[i])) / h;
            double tol = TOL * fmax(fabs(fd), fabs(J[i + j * n])) + round + 1e-12;
            /* at a switching point (an if, a stop, a clamp) the two one-sided
               differences disagree: no derivative to compare with there */
            double fwd = (fp[i] - f0[i]) / h, bwd = (f0[i] - fm[i]) / h;
            if (fabs(fwd - bwd) > TOL * (fabs(fwd) + fabs(bwd)) + 2 * round + 1e-12) {
                skipped++;
                continue;
            }
            checked++;
            if (fabs(fd - J[i + j * n]) > tol) {
                printf("FAIL %s %s: d der(%s)/d %s analytic %.10g, difference %.10g\n", m->name, where,
                       m->states[i].name, m->states[j].name, J[i + j * n], fd);
                bad = 1;
            }
        }
    }
    /* the sparse form (models of more than 16 states): every structural
       nonzero equals the dense entry just compared (the same expression,
       so to the last bit), every entry outside the pattern is exactly 0,
       and the pattern is CSC (colptr ascending, rows ascending in a column) */
    if (m->jac_csc) {
        long *cp = calloc((size_t)n + 1, sizeof *cp), *rv = calloc((size_t)m->jac_nnz + 1, sizeof *rv), k;
        double *val = calloc((size_t)m->jac_nnz + 1, sizeof *val);
        char *in = calloc((size_t)n * (size_t)n + 1, 1);
        m->jac_pattern(cp, rv);
        m->jac_csc(0, x, d, u, p, val);
        if (cp[0] != 0 || cp[n] != m->jac_nnz) {
            printf("FAIL %s %s: CSC colptr[0] = %ld, colptr[n] = %ld, nnz %ld\n", m->name, where, cp[0], cp[n], m->jac_nnz);
            bad = 1;
        }
        for (j = 0; j < n && !bad; j++)
            for (k = cp[j]; k < cp[j + 1]; k++) {
                i = (int)rv[k];
                if (i < 0 || i >= n || (k > cp[j] && rv[k - 1] >= i) || val[k] != J[i + j * n]) {
                    printf("FAIL %s %s: CSC entry %ld (row %d, column %d) %.17g, dense %.17g\n", m->name, where, k, i, j,
                           val[k], i >= 0 && i < n ? J[i + j * n] : 0.0);
                    bad = 1;
                    break;
                }
                in[i + (size_t)j * (size_t)n] = 1;
                checked_sparse++;
            }
        for (i = 0; i < n * n && !bad; i++)
            if (!in[i] && J[i] != 0) {
                printf("FAIL %s %s: dense entry %d is %g outside the sparse pattern\n", m->name, where, i, J[i]);
                bad = 1;
            }
        free(cp);
        free(rv);
        free(val);
        free(in);
    }
    free(J);
    free(f0);
    free(fp);
    free(fm);
    return bad;
}

int main(void)
{
    const SpoolModel *m = &MODEL_SYM;
    double *x = calloc((size_t)m->n_x + 1, sizeof *x), *d = calloc((size_t)m->n_d + 1, sizeof *d);
    double *u = calloc((size_t)m->n_u + 1, sizeof *u), *p = calloc((size_t)m->n_p + 1, sizeof *p);
    int i, bad;
    m->defaults(p);
    m->input_defaults(0, p, u);
    m->init(0, u, p, x, d);
    bad = check_at(m, x, d, u, p, "at start");
    for (i = 0; i < m->n_x; i++)                  /* a second point away from the start */
        x[i] = x[i] * 1.3 + 0.01 * (fabs(x[i]) + 1e-2) * (i % 2 ? 1 : -1) + 0.5e5 * (m->states[i].unit[0] == 'P');
    bad |= check_at(m, x, d, u, p, "perturbed");
    if (checked == 0)                             /* every entry at a switch: nothing was tested */
        bad = 1;
    if (m->jac_csc && checked_sparse == 0)       /* a sparse form with nothing in it */
        bad = 1;
    printf("%s: %d state%s, Jacobian %s (%d entries compared, %d at a switch, %d CSC entries)\n", m->name, m->n_x,
           m->n_x == 1 ? "" : "s", bad ? "WRONG" : "matches differences", checked, skipped, checked_sparse);
    free(x);
    free(d);
    free(u);
    free(p);
    return bad;
}
