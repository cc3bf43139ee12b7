/*
** sim_orifice_drain.c: examples/orifice_drain.spool settles where the orifice passes the source
** flow (closed form), and the volume's stored oil equals the net flow that went in.
*/
#define _POSIX_C_SOURCE 200809L
#include "simcheck.h"

#include <math.h>
#include <stdio.h>

/* examples/orifice_drain.spool and the defaults of models/lib/hydraulics.spool, in SI units */
static const double Q = 2e-3 / 60;            /* source: 2 L/min */
static const double V = 0.05e-3;              /* volume: 0.05 L */
static const double A = 0.5e-6, CD = 0.7, RHO = 880, DP_LAM = 0.1e5;   /* orifice */
static const double BETA0 = 17000e5, R_AIR = 0.06, GAMMA = 1.4, PA = 101325;   /* oil */

/* bulk_modulus(p, beta0, R, pa, g) of hydraulics.spool (thesis eq. 2.22) */
static double beta(double p)
{
    double r = pow(PA / (PA + p), 1 / GAMMA);
    return BETA0 * (1 + R_AIR * r) / (1 + R_AIR * r * BETA0 / (GAMMA * (PA + p)));
}

/* The oil volume the chamber takes in while its pressure rises from 0 to p:
   der(p) = beta(p)/V * q_in, so q_in dt = V/beta(p) dp. Simpson's rule, 2000 panels: beta varies on
   the scale of pa = 1 bar against p up to 40 bar, so the quadrature error is < 1e-10 relative. */
static double stored(double p)
{
    const int n = 2000;
    double h = p / n, s = V / beta(0) + V / beta(p);
    int i;
    for (i = 1; i < n; i++)
        s += (i % 2 ? 4 : 2) * V / beta(i * h);
    return s * h / 3;
}

int main(int argc, char **argv)
{
    const double K = CD * A * sqrt(2 / RHO);
    /* q = K dp / (dp^2 + dp_lam^2)^(1/4) = Q  <=>  Q^4 (dp^2 + dp_lam^2) = K^4 dp^4, a quadratic in
       dp^2; with r = Q/K (so no power of Q or K underflows): dp^2 = (r^4 + sqrt(r^8 + 4 r^4 dp_lam^2))/2 */
    const double r = Q / K, r4 = r * r * r * r;
    const double dp = sqrt((r4 + sqrt(r4 * r4 + 4 * r4 * DP_LAM * DP_LAM)) / 2);
    /* dq/ddp = K (dp^2/2 + dp_lam^2) / (dp^2 + dp_lam^2)^(5/4); linearised, the chamber is a first
       order lag with tau = V / (beta(dp) dq/ddp). */
    const double dqdp = K * (dp * dp / 2 + DP_LAM * DP_LAM) / pow(dp * dp + DP_LAM * DP_LAM, 1.25);
    const double tau = V / (beta(dp) * dqdp);
    /* Filling from 0 takes at least stored(dp)/Q even with the orifice shut. */
    const double tfill = stored(dp) / Q;
    const double stop = 1, tsettled = 0.5;
    int rc, i, it, ip, iq, ivp, isq, ivq, ioq, iob, ita, isp, iap, iop, n_after = 0;
    double worst_p = 0, worst_q = 0, worst_kcl = 0, worst_pot = 0, inflow = 0, pend, qend;
    Csv c;

    sc_init(argc, argv, "orifice_drain");
    printf("closed form: K = %.6e m3/s/Pa^0.5, dp = %.10g Pa (%.6g bar); beta(dp) = %.4g Pa, dq/ddp = %.4e m3/s/Pa\n",
           K, dp, dp / 1e5, beta(dp), dqdp);
    printf("time constant at steady state tau = %.4g s; filling with the orifice shut would take %.4g s\n", tau, tfill);
    /* Settled means the distance to the steady state has shrunk by e^{-20} = 2e-9 below its size at
       the end of the fill: 20 tau after a generous 2 x tfill (the orifice only slows the fill). */
    sc_check(tsettled >= 2 * tfill + 20 * tau, "t = %g s is past 2 x fill time + 20 tau = %.3g s", tsettled,
             2 * tfill + 20 * tau);

    {
        const char *a[] = { sc_src("examples/orifice_drain.spool"), "--rtol", "1e-10", "--stop", "1", "--sample", "1e-3",
                            "--all", "--output", "out.csv", NULL };
        rc = sc_run(NULL, "stderr.txt", a);
    }
    if (!sc_check(rc == 0, "spool run exits 0 (got %d; see stderr.txt)", rc) || csv_read(sc_tmp("out.csv"), &c) != 0)
        return sc_finish();
    it = 0;
    ip = csv_col(&c, "p");
    iq = csv_col(&c, "q");
    ivp = csv_col(&c, "vol.p");
    isq = csv_col(&c, "src.out.q");
    ivq = csv_col(&c, "vol.a.q");
    ioq = csv_col(&c, "orf.a.q");
    iob = csv_col(&c, "orf.b.q");
    ita = csv_col(&c, "tank.a.q");
    isp = csv_col(&c, "src.out.p");
    iap = csv_col(&c, "vol.a.p");
    iop = csv_col(&c, "orf.a.p");
    if (ip < 0 || iq < 0 || ivp < 0 || isq < 0 || ivq < 0 || ioq < 0 || iob < 0 || ita < 0 || isp < 0 || iap < 0
        || iop < 0)
        return sc_finish();
    sc_check(c.nrow == 1001 && fabs(csv_at(&c, c.nrow - 1, it) - stop) <= 1e-12, "%d rows from 0 to %g s", c.nrow, stop);

    for (i = 0; i < c.nrow; i++) {
        double t = csv_at(&c, i, it), p = csv_at(&c, i, ip), q = csv_at(&c, i, iq);
        double kcl = fabs(csv_at(&c, i, isq) + csv_at(&c, i, ivq) + csv_at(&c, i, ioq));
        double kcl2 = fabs(csv_at(&c, i, iob) + csv_at(&c, i, ita));
        double pot = fmax(fmax(fabs(csv_at(&c, i, isp) - p), fabs(csv_at(&c, i, iap) - p)),
                          fmax(fabs(csv_at(&c, i, iop) - p), fabs(csv_at(&c, i, ivp) - p)));
        worst_kcl = fmax(worst_kcl, fmax(kcl, kcl2));
        worst_pot = fmax(worst_pot, pot);
        if (t >= tsettled - 1e-12) {
            n_after++;
            worst_p = fmax(worst_p, sc_relerr(p, dp));
            worst_q = fmax(worst_q, sc_relerr(q, Q));
        }
        /* net inflow of the volume, trapezoidal rule on the 1 ms grid (below) */
        if (i > 0)
            inflow += 0.5 * (csv_at(&c, i, ivq) + csv_at(&c, i - 1, ivq)) * (t - csv_at(&c, i - 1, it));
    }
    pend = csv_at(&c, c.nrow - 1, ip);
    qend = csv_at(&c, c.nrow - 1, iq);

    /* Steady state. rtol 1e-10 bounds the solver's error far below 1e-6; the CSV's 10 digits add
       5e-11 relative. 1e-6 is the accuracy asked of the model, a millionth of 40 bar = 4 Pa. */
    sc_check(sc_relerr(pend, dp) <= 1e-6, "p(%g s) = %.10g Pa, analytic %.10g Pa, rel err %.2e (limit 1e-6)", stop, pend,
             dp, sc_relerr(pend, dp));
    sc_check(sc_relerr(qend, Q) <= 1e-6, "q(%g s) = %.10g m3/s, source Q = %.10g m3/s, rel err %.2e (limit 1e-6)", stop,
             qend, Q, sc_relerr(qend, Q));
    sc_check(n_after > 0 && worst_p <= 1e-6 && worst_q <= 1e-6,
             "settled: over the %d rows from %g s on, max rel err of p %.2e and of q %.2e (limit 1e-6)", n_after,
             tsettled, worst_p, worst_q);

    /* Connection sets: flows into the components of a set sum to zero, potentials are equal. Each
       flow is at most Q = 3.3e-5 m3/s printed to 10 digits, so rounding alone leaves up to
       3 x 5e-15 m3/s; allow 1e-8 Q = 3.3e-13 m3/s. Equal pressures are copies of one value and
       print identically; allow 1e-9 dp = 4 mPa. */
    sc_check(worst_kcl <= 1e-8 * Q, "flow balance of both connection sets at every row: max |sum q| = %.2e m3/s (limit %.1e)",
             worst_kcl, 1e-8 * Q);
    sc_check(worst_pot <= 1e-9 * dp, "src.out.p = vol.a.p = orf.a.p = vol.p = p at every row: max diff %.2e Pa (limit %.1e)",
             worst_pot, 1e-9 * dp);

    /* Oil conservation: what flowed into the volume (source minus orifice, integrated over time) is
       what its compressibility stores at the final pressure, the integral of V/beta(p) dp from 0.
       The trapezoidal rule on 1 ms samples errs by dt^2/12 * integral |q''|; the net inflow changes
       on the fill's time scale (~tfill, and tau at the end), which puts the error near 1e-5 of the
       total; allow 1e-4. */
    {
        double st = stored(pend);
        sc_check(sc_relerr(inflow, st) <= 1e-4,
                 "oil stored: integral of net inflow %.8e m3, integral V/beta dp %.8e m3, rel diff %.2e (limit 1e-4)",
                 inflow, st, sc_relerr(inflow, st));
    }
    csv_free(&c);
    return sc_finish();
}
