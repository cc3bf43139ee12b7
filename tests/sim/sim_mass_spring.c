/*
** sim_mass_spring.c: examples/mass_spring.spool against the closed-form damped oscillation:
** CVODE and RK4 accuracy, the observed orders of RK4 and explicit Euler, a parameter override.
*/
#define _POSIX_C_SOURCE 200809L
#include "simcheck.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

/* The model's parameters and start values (examples/mass_spring.spool). */
#define M_KG 1.0
#define K_NM 400.0
#define C_NSM 4.0
#define X0 0.010                      /* 10 mm, released from rest */
#define PI 3.14159265358979323846

/* m x'' + c x' + k x = 0, x(0) = x0, x'(0) = 0, underdamped (zeta < 1):
   x(t) = x0 e^{-zeta wn t} (cos wd t + zeta/sqrt(1 - zeta^2) sin wd t)
   v(t) = -x0 wn^2/wd e^{-zeta wn t} sin wd t
   (in v the cosine terms cancel because zeta/sqrt(1 - zeta^2) wd = zeta wn). */
static void exact(double k, double t, double *x, double *v)
{
    const double wn = sqrt(k / M_KG), zeta = C_NSM / (2 * sqrt(k * M_KG));
    const double wd = wn * sqrt(1 - zeta * zeta), e = exp(-zeta * wn * t);
    *x = X0 * e * (cos(wd * t) + zeta / sqrt(1 - zeta * zeta) * sin(wd * t));
    *v = -X0 * wn * wn / wd * e * sin(wd * t);
}

/* Largest errors of one run over its sample grid; -1 if the CSV could not be read. */
typedef struct Err {
    double ex, ev;                    /* max |x - x_exact|, max |v - v_exact| */
    int nrow, grid_ok;                /* rows read; 1 if row i is at t = i*sample */
} Err;

static Err run_errors(const char *tag, double k, const char *const *args, double sample)
{
    Err e = { -1, -1, 0, 0 };
    char out[64], err[64];
    Csv c;
    int rc, ix, iv, i;

    snprintf(out, sizeof out, "%s.csv", tag);
    snprintf(err, sizeof err, "%s.err", tag);
    {
        const char *a[24];
        int n = 0;
        a[n++] = sc_src("examples/mass_spring.spool");
        for (; *args; args++)
            a[n++] = *args;
        a[n++] = "--output";
        a[n++] = out;
        a[n] = NULL;
        rc = sc_run(NULL, err, a);
    }
    if (!sc_check(rc == 0, "%s: spool run exits 0 (got %d)", tag, rc) || csv_read(sc_tmp(out), &c) != 0)
        return e;
    ix = csv_col(&c, "position");
    iv = csv_col(&c, "velocity");
    if (ix >= 0 && iv >= 0) {
        e.ex = e.ev = 0;
        e.nrow = c.nrow;
        e.grid_ok = 1;
        for (i = 0; i < c.nrow; i++) {
            double t = csv_at(&c, i, 0), x, v;
            exact(k, t, &x, &v);
            if (fabs(t - i * sample) > 1e-9)
                e.grid_ok = 0;
            if (fabs(csv_at(&c, i, ix) - x) > e.ex)
                e.ex = fabs(csv_at(&c, i, ix) - x);
            if (fabs(csv_at(&c, i, iv) - v) > e.ev)
                e.ev = fabs(csv_at(&c, i, iv) - v);
        }
    }
    csv_free(&c);
    return e;
}

/* Accuracy against the closed form, relative to the amplitudes: x0 for position and x0*wn (the
   largest speed an undamped release from x0 reaches) for velocity. */
static void check_accuracy(const char *what, Err e, double k, double tol, int nrow)
{
    const double vamp = X0 * sqrt(k / M_KG);
    if (e.nrow == 0)
        return;
    sc_check(e.nrow == nrow && e.grid_ok, "%s: %d rows on the sample grid (expected %d)", what, e.nrow, nrow);
    sc_check(e.ex <= tol * X0, "%s: max |x - exact| = %.3e m = %.2e x0 (limit %.0e x0)", what, e.ex, e.ex / X0, tol);
    sc_check(e.ev <= tol * vamp, "%s: max |v - exact| = %.3e m/s = %.2e x0 wn (limit %.0e x0 wn)", what, e.ev,
             e.ev / vamp, tol);
}

/* Observed order log2(e(h)/e(h/2)) over three step sizes h, h/2, h/4, for one solver. */
static void check_order(const char *solver, const char *const steps[3], double lo, double hi, double asym)
{
    const char *args[] = { "--solver", solver, "--step", NULL, "--stop", "2", "--sample", "0.02", NULL };
    double err[3], p[2];
    char tag[64];
    int i;

    for (i = 0; i < 3; i++) {
        Err e;
        args[3] = steps[i];
        snprintf(tag, sizeof tag, "%s_h%s", solver, steps[i]);
        e = run_errors(tag, K_NM, args, 0.02);
        if (e.nrow == 0 || !e.grid_ok || e.ex <= 0) {
            sc_check(0, "%s at h = %s: a usable run", solver, steps[i]);
            return;
        }
        err[i] = e.ex;
        printf("  %s h = %s: max |x - exact| = %.4e m\n", solver, steps[i], err[i]);
    }
    for (i = 0; i < 2; i++) {
        p[i] = log2(err[i] / err[i + 1]);
        sc_check(p[i] >= lo && p[i] <= hi, "%s order from h = %s to %s: %.3f (limit [%.1f, %.1f])", solver, steps[i],
                 steps[i + 1], p[i], lo, hi);
    }
    /* In the asymptotic range the error is C h^p with C fixed, so the two estimates agree; a
       large step still outside it shows up as a drift between them. */
    sc_check(fabs(p[0] - p[1]) <= asym, "%s in the asymptotic range: the two orders differ by %.3f (limit %.2f)",
             solver, fabs(p[0] - p[1]), asym);
}

/* Damped frequency from the zero crossings of x, linearly interpolated between samples. */
static void check_frequency(double k)
{
    const double wn = sqrt(k / M_KG), zeta = C_NSM / (2 * sqrt(k * M_KG));
    const double wd = wn * sqrt(1 - zeta * zeta);
    double first = -1, last = -1, w;
    int n = 0, i, ix;
    Csv c;

    if (csv_read(sc_tmp("k100.csv"), &c) != 0 || (ix = csv_col(&c, "position")) < 0)
        return;
    for (i = 1; i < c.nrow; i++) {
        double x0 = csv_at(&c, i - 1, ix), x1 = csv_at(&c, i, ix);
        if ((x0 < 0) != (x1 < 0)) {
            double t0 = csv_at(&c, i - 1, 0), t1 = csv_at(&c, i, 0);
            double tz = t0 + (t1 - t0) * x0 / (x0 - x1);
            if (n++ == 0)
                first = tz;
            last = tz;
        }
    }
    csv_free(&c);
    if (!sc_check(n >= 3, "k = 100: %d zero crossings of x in 2 s", n))
        return;
    /* zero crossings of e^{-a t} cos(wd t - phi) are pi/wd apart */
    w = PI * (n - 1) / (last - first);
    /* Linear interpolation misplaces a crossing by about |x''/x'| dt^2 / 8 = (c/m) dt^2 / 8
       = 5e-7 s at dt = 1 ms, against pi/wd = 0.32 s between crossings: 2e-6 relative. The
       default k = 400 would give wd = 19.90 rad/s, twice as fast. */
    sc_check(fabs(w - wd) <= 1e-4 * wd, "k = 100: damped frequency from zero crossings %.6f rad/s, formula %.6f rad/s "
             "(limit 1e-4 relative; k = 400 would give %.3f)", w, wd, 20 * sqrt(1 - 0.01));
}

int main(int argc, char **argv)
{
    sc_init(argc, argv, "mass_spring");
    printf("closed form: wn = %.6g rad/s, zeta = %.3g, wd = %.6g rad/s, x0 = %g m\n", sqrt(K_NM / M_KG),
           C_NSM / (2 * sqrt(K_NM * M_KG)), sqrt(K_NM / M_KG) * sqrt(1 - 0.01), X0);

    /* CVODE at rtol 1e-10: its global error is a small multiple of the tolerance, so 1e-6 of the
       amplitude (the accuracy the issue asks of CVODE at rtol 1e-6) has a wide margin; the CSV's
       10 significant digits add at most 5e-13 m. */
    {
        const char *a[] = { "--rtol", "1e-10", "--atol", "1e-12", "--stop", "2", "--sample", "0.01", NULL };
        check_accuracy("cvode rtol 1e-10", run_errors("cvode", K_NM, a, 0.01), K_NM, 1e-6, 201);
    }
    /* RK4 at h = 0.1 ms: wn h = 2e-3, global error ~ (wn h)^4 wn T / 120 x0 = 5e-12 x0. */
    {
        const char *a[] = { "--solver", "rk4", "--step", "1e-4", "--stop", "2", "--sample", "0.01", NULL };
        check_accuracy("rk4 h 1e-4", run_errors("rk4", K_NM, a, 0.01), K_NM, 1e-6, 201);
    }

    /* Orders. The sample is 20 ms rather than 10 ms because fixed-step output times must be whole
       steps and 10 ms is not a multiple of 4 ms. RK4 at h = 4, 2, 1 ms: wn h <= 0.08 and the
       error is the phase lag (wn h)^5/120 per step, i.e. x0 e^{-zeta wn t} wn^5 h^4 t / 120, largest
       at t = 1/(zeta wn) = 0.5 s: 1.3e-8, 7.8e-10, 4.9e-11 m. The CSV's 10 significant digits
       resolve 5e-13 m, 1 % of the smallest, which moves an order estimate by < 0.015.
       Order 4 within +-0.3. */
    {
        static const char *const h[3] = { "4e-3", "2e-3", "1e-3" };
        check_order("rk4", h, 3.7, 4.3, 0.1);
    }
    /* Explicit Euler grows the amplitude by |1 + lambda h| per step, a relative error rate of
       about wd^2 h / 2 per second; with the decay the error is x0 e^{-2t} 200 h t, largest at
       t = 0.5 s: 3.7e-5, 1.8e-5, 0.9e-5 m at h = 0.1, 0.05, 0.025 ms (0.4 % of x0 and less).
       The O(h^2) remainder is of relative size 200 h t = 1 % of that, so the estimates sit within
       0.01 of 1 (at h = 1 ms the remainder would be 10 % and the estimates would drift).
       Order 1 within +-0.2. */
    {
        static const char *const h[3] = { "1e-4", "5e-5", "2.5e-5" };
        check_order("euler", h, 0.8, 1.2, 0.05);
    }

    /* Parameter override: k = 100 N/m gives wn = 10 rad/s, zeta = 0.2. The whole trajectory must
       follow the closed form for k = 100 (same 1e-6 as above), and its frequency the formula. */
    {
        const char *a[] = { "--set", "k=100", "--rtol", "1e-10", "--atol", "1e-12", "--stop", "2", "--sample",
                            "0.001", NULL };
        check_accuracy("cvode --set k=100", run_errors("k100", 100, a, 0.001), 100, 1e-6, 2001);
        check_frequency(100);
    }
    return sc_finish();
}
