/*
** bench_step.c: nanoseconds per call of a generated NAME_step, as a median
** over batches; linked with one model's NAME.c and NAME_spool.c (bench/run.sh).
*/
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "spool.h"

extern const SpoolModel MODEL_SYM;

enum { BATCH_MAX = 100000, BATCH_MIN = 1000, NBATCH = 21 }; /* the median of 21 batch means */

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* usage: bench [--step-only]: --step-only skips the CVODE scenario (for the
   repeated runs of bench/run.sh) */
int main(int argc, char **argv)
{
    const SpoolModel *m = &MODEL_SYM;
    int step_only = argc > 1 && strcmp(argv[1], "--step-only") == 0;
    double *x = calloc((size_t)m->n_x + 1, sizeof *x), *d = calloc((size_t)m->n_d + 1, sizeof *d);
    double *u = calloc((size_t)m->n_u + 1, sizeof *u), *p = calloc((size_t)m->n_p + 1, sizeof *p);
    double ns[NBATCH], t = 0, h = m->step, sink = 0;
    long batch = BATCH_MAX, warm = 0;
    int b, k, i, status = 0;                      /* the steps' statuses, or-ed: a HIL task tests each */
    if (!m->rt_step) {
        fprintf(stderr, "bench_step: %s has no step function (compile with --step)\n", m->name);
        return 1;
    }
    m->defaults(p);
    m->input_defaults(0, p, u);
    m->init(0, u, p, x, d);
    /* warm-up: this machine runs the first fraction of a second of a busy
       process slower (about 280 against 190 ns per rig step when measured
       at once); steps for 1 s first, not counted. The steps it took size
       the batches: about 20 ms each (BATCH_MAX for the rig; a step of
       10 us, as the 4-speed had, would otherwise take 40 s per figure) */
    {
        double t0 = now();
        while (now() - t0 < 1.0) {
            for (k = 0; k < 100; k++)
                status |= m->rt_step(t, x, d, u, p);
            warm += 100;
        }
        batch = warm / 50 < BATCH_MIN ? BATCH_MIN : warm / 50 > BATCH_MAX ? BATCH_MAX : warm / 50;
    }
    /* 1: NAME_step alone; 2: the loop a HIL task runs: default inputs (the
       fill profile table), one step, events (the 1 ms PID) at the boundary */
    for (i = 0; i < 2; i++) {
        m->init(0, u, p, x, d);
        t = 0;
        for (b = 0; b < NBATCH; b++) {
            double t0 = now();
            if (i == 0)
                for (k = 0; k < batch; k++)
                    status |= m->rt_step(t, x, d, u, p);
            else
                for (k = 0; k < batch; k++) {
                    m->input_defaults(t, p, u);
                    status |= m->rt_step(t, x, d, u, p);
                    t += h;
                    m->event(t, x, d, u, p);
                }
            ns[b] = (now() - t0) / (double)batch * 1e9;
        }
        for (k = 0; k < m->n_x; k++)
            sink += x[k];                         /* keep the work observable */
        qsort(ns, NBATCH, sizeof *ns, cmp);
        printf("%s: %s %.1f ns (median of %d batches of %ld steps; min %.1f, max %.1f)%s\n", m->name,
               i == 0 ? "NAME_step          " : "inputs+step+events ", ns[NBATCH / 2], NBATCH, batch, ns[0],
               ns[NBATCH - 1], isfinite(sink) && !status ? "" : " (a step reported a non-finite value!)");
    }
    /* the same 2 s scenario, in process: CVODE at the reference tolerance
       against the fixed-step solver, outputs every 1 ms to a scratch file */
    if (!step_only) {
        SpoolRunOptions o;
        double wall[2][3];
        char path[] = "/tmp/spool-bench-XXXXXX";
        int fd = mkstemp(path), r, sol;
        if (fd >= 0)
            close(fd);
        for (sol = 0; sol < 2; sol++)
            for (r = 0; r < 3; r++) {
                double t0;
                memset(&o, 0, sizeof o);
                o.solver = sol == 0 ? SPOOL_CVODE : SPOOL_RT;
                o.stop = 2;
                o.sample = 1e-3;
                o.rtol = 1e-8;
                o.atol = 1e-10;
                o.output_csv = path;
                t0 = now();
                if (spool_run(m, &o) != 0)
                    return 1;
                wall[sol][r] = now() - t0;
            }
        unlink(path);
        qsort(wall[0], 3, sizeof(double), cmp);
        qsort(wall[1], 3, sizeof(double), cmp);
        printf("%s: 2 s of simulated time with outputs every 1 ms: CVODE (rtol 1e-8) %.1f ms, fixed step %.1f ms"
               " (medians of 3); speed-up %.1f\n", m->name, wall[0][1] * 1e3, wall[1][1] * 1e3, wall[0][1] / wall[1][1]);
    }
    free(x);
    free(d);
    free(u);
    free(p);
    return 0;
}
