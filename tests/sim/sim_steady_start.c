/*
** sim_steady_start.c: examples/steady_start.spool starts at its equilibrium, which is known in
** closed form: the initial equations der(vol.p) = 0 and der(lag.y) = 0 are solved by NAME_init's
** Newton iteration from the start values. With a start value outside the iteration's basin the
** run stops with a message naming the state and the residuals, exit status 1 and no output file.
*/
#define _POSIX_C_SOURCE 200809L
#include "simcheck.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* examples/steady_start.spool in SI units */
static const double PS = 10e5;                /* supply pressure, Pa */
static const double A1 = 1e-6, A2 = 0.5e-6;   /* orifice areas, m2; both turbulent (dp_lam = 0) */
static const double K = 3, U = 2;             /* lag gain and input */

int main(int argc, char **argv)
{
    /* equal flows Cd*A1*sqrt(2/rho)*sqrt(ps - p) = Cd*A2*sqrt(2/rho)*sqrt(p) */
    const double pstar = PS * A1 * A1 / (A1 * A1 + A2 * A2), ystar = K * U;
    int rc, i, it, ip, idp, iy, idy;
    double worst_p = 0, worst_y = 0;
    Csv c;

    sc_init(argc, argv, "steady_start");
    printf("closed form: p* = %.10g Pa, y* = %.10g\n", pstar, ystar);
    {
        const char *a[] = { sc_src("examples/steady_start.spool"), "--rtol", "1e-10", "--stop", "0.5", "--sample", "0.1",
                            "--output", "out.csv", NULL };
        rc = sc_run(NULL, "stderr.txt", a);
    }
    if (!sc_check(rc == 0, "spool run exits 0 (got %d; see stderr.txt)", rc) || csv_read(sc_tmp("out.csv"), &c) != 0)
        return sc_finish();
    it = csv_col(&c, "time");
    ip = csv_col(&c, "p");
    idp = csv_col(&c, "dp");
    iy = csv_col(&c, "y");
    idy = csv_col(&c, "dy");
    if (it < 0 || ip < 0 || idp < 0 || iy < 0 || idy < 0)
        return sc_finish();
    /* At t0. Newton converges quadratically to rounding (the Jacobian is exact); the CSV's 10
       significant digits add at most 5e-10 of the leading digit, 6e-11 relative for 8e5 and 6. */
    sc_check(csv_at(&c, 0, it) == 0 && sc_relerr(csv_at(&c, 0, ip), pstar) <= 1e-10,
             "p(0) = %.10g Pa, analytic %.10g Pa, rel err %.2e (limit 1e-10)", csv_at(&c, 0, ip), pstar,
             sc_relerr(csv_at(&c, 0, ip), pstar));
    sc_check(sc_relerr(csv_at(&c, 0, iy), ystar) <= 1e-10, "y(0) = %.10g, analytic %.10g, rel err %.2e (limit 1e-10)",
             csv_at(&c, 0, iy), ystar, sc_relerr(csv_at(&c, 0, iy), ystar));
    /* der at t0: the start value 6 bar alone would give der(p) of order 1e8 Pa/s (2 bar off an
       equilibrium with a time constant of ~1 ms); 1e-10 of p* per second is 8e-5 Pa/s. */
    sc_check(fabs(csv_at(&c, 0, idp)) <= 1e-10 * pstar, "der(vol.p)(0) = %.3g Pa/s (limit %.1e)", csv_at(&c, 0, idp),
             1e-10 * pstar);
    sc_check(fabs(csv_at(&c, 0, idy)) <= 1e-10 * ystar, "der(lag.y)(0) = %.3g 1/s (limit %.1e)", csv_at(&c, 0, idy),
             1e-10 * ystar);
    /* and it stays there: no start transient */
    for (i = 0; i < c.nrow; i++) {
        worst_p = fmax(worst_p, sc_relerr(csv_at(&c, i, ip), pstar));
        worst_y = fmax(worst_y, sc_relerr(csv_at(&c, i, iy), ystar));
    }
    sc_check(c.nrow >= 6 && worst_p <= 1e-10 && worst_y <= 1e-10,
             "over %d rows to 0.5 s: max rel err of p %.2e, of y %.2e (limit 1e-10)", c.nrow, worst_p, worst_y);
    csv_free(&c);

    /* From 1 bar, Newton follows the bulk modulus down to its zero at -1 atm (beta(p) -> 0 makes
       der(p) = 0 too, and 0/0 below): the run must stop before writing anything. */
    {
        const char *a[] = { sc_src("examples/steady_start.spool"), "--set", "vol.p0=1e5", "--stop", "0.5",
                            "--output", "bad.csv", NULL };
        char *err;
        rc = sc_run(NULL, "bad.txt", a);
        err = sc_slurp(sc_tmp("bad.txt"));
        sc_check(rc == 1, "a start outside Newton's basin: exit status 1 (got %d)", rc);
        sc_check(err && strstr(err, "spool: error: the initial equations did not converge") && strstr(err, "state 'vol.p'")
                     && strstr(err, "steady_start.spool:30: initial equation der(vol.p) = 0: residual"),
                 "the message names the state and the equation with its residual:\n%s", err ? err : "(none)");
        sc_check(!sc_exists(sc_tmp("bad.csv")), "no output file after the failure");
        free(err);
    }

    /* Through a Newton block: the residual der(y) = (z - y)/T is read after NAME_solve and
       differentiated by forward differences; z^3 + z = 10 has the root z = 2, so y(0) = 2. The
       difference quotient of a residual linear in y is exact to rounding: 1e-10 as above. */
    {
        const char *a[] = { sc_src("tests/sim/models/steady_newton.spool"), "--stop", "0.1", "--sample", "0.05", "--output",
                            "newton.csv", NULL };
        rc = sc_run(NULL, "newton.txt", a);
    }
    if (sc_check(rc == 0, "the model with a Newton block runs (exit %d)", rc) && csv_read(sc_tmp("newton.csv"), &c) == 0) {
        int iyo = csv_col(&c, "yo"), izo = csv_col(&c, "zo");
        if (iyo >= 0 && izo >= 0) {
            sc_check(sc_relerr(csv_at(&c, 0, iyo), 2) <= 1e-10 && sc_relerr(csv_at(&c, 0, izo), 2) <= 1e-10,
                     "through a Newton block: y(0) = %.10g, z(0) = %.10g, both 2 (limit 1e-10)", csv_at(&c, 0, iyo),
                     csv_at(&c, 0, izo));
            sc_check(sc_relerr(csv_at(&c, c.nrow - 1, iyo), 2) <= 1e-10, "and y stays at 2 (%.10g at the end)",
                     csv_at(&c, c.nrow - 1, iyo));
        }
        csv_free(&c);
    }
    return sc_finish();
}
