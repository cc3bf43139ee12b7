/*
** cli.c: spool_main, the command line of a simulator linked from a generated model.
** Parses the options of `spool run` into SpoolRunOptions and calls spool_run.
*/
#include "spoolrt.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* ORDER OPT: the enum, the table below and the switch in spool_main */
enum {
    OPT_SOLVER, OPT_STEP, OPT_STOP, OPT_T0, OPT_RTOL, OPT_ATOL, OPT_INPUT, OPT_OUTPUT,
    OPT_SAMPLE, OPT_TIMES, OPT_ALL, OPT_SET, OPT_NO_PROGRESS, OPT_HELP, OPT_LIST, OPT_JACOBIANS, OPT_JACOBIANS_STEPS,
    OPT_ALLOW_NONFINITE, OPT_MAX_ROWS, OPT_NO_PARTIAL, OPT_ON_INVALID
};

static const struct {
    const char *name;
    int id;
    int has_value;
} options[] = {
    { "--solver", OPT_SOLVER, 1 },   { "--step", OPT_STEP, 1 },       { "--stop", OPT_STOP, 1 },
    { "--t0", OPT_T0, 1 },           { "--rtol", OPT_RTOL, 1 },       { "--atol", OPT_ATOL, 1 },
    { "--input", OPT_INPUT, 1 },     { "--output", OPT_OUTPUT, 1 },   { "-o", OPT_OUTPUT, 1 },
    { "--sample", OPT_SAMPLE, 1 },   { "--times", OPT_TIMES, 1 },     { "--all", OPT_ALL, 0 },
    { "--set", OPT_SET, 1 },         { "-p", OPT_SET, 1 },            { "--no-progress", OPT_NO_PROGRESS, 0 },
    { "--help", OPT_HELP, 0 },       { "-h", OPT_HELP, 0 },           { "--list", OPT_LIST, 0 },
    { "--jacobians", OPT_JACOBIANS, 1 }, { "--jacobians-steps", OPT_JACOBIANS_STEPS, 0 },
    { "--allow-nonfinite", OPT_ALLOW_NONFINITE, 0 }, { "--max-rows", OPT_MAX_ROWS, 1 },
    { "--no-partial", OPT_NO_PARTIAL, 0 },   { "--on-invalid", OPT_ON_INVALID, 1 },
};

static const char usage_text[] =
    "Options:\n"
    "  --solver cvode|euler|rk4|rt  integrator (default cvode; rt: the generated step function)\n"
    "  --t0 T          start time (default 0)\n"
    "  --stop T        stop time (default 1 s, or the last of --times)\n"
    "  --step H        fixed step of euler and rk4 (default: the model's step, else 1 ms)\n"
    "  --rtol R        CVODE relative tolerance (default 1e-6)\n"
    "  --atol A        CVODE absolute tolerance for all states (default: per state from the model, else 1e-8)\n"
    "  --sample DT     output interval (default: (stop - t0)/500 for cvode, every step otherwise)\n"
    "  --times T1,T2,...  output at these times instead\n"
    "  --input FILE    input CSV: a 'time' column, then columns named after model inputs\n"
    "  --output FILE, -o FILE  result CSV (default: standard output)\n"
    "  --all           write every variable, not only the outputs\n"
    "  --jacobians FILE  also write t, the states and the Jacobian (column-major) at every output row\n"
    "  --jacobians-steps  write them at every internal CVODE step instead (the trajectory, not the grid)\n"
    "  --set NAME=VALUE, -p NAME=VALUE  override a parameter (SI units; repeatable)\n"
    "  --no-progress   no progress lines on standard error\n"
    "  --allow-nonfinite  write NaN and Inf values instead of stopping at the first one\n"
    "  --max-rows N    bound on the rows written, event rows included (default 2e7)\n"
    "  --no-partial    a failed run keeps no OUTPUT.partial.csv of the rows before the failure\n"
    "  --on-invalid fail|warn  --solver rt: a step outside the region where it is valid (status bit 1)\n"
    "                  stops the run (fail) or is warned about (warn, the default)\n"
    "  --list          print the model's signals and parameters\n"
    "  --help          print this text\n"
    "Times take plain seconds or a unit of time: 2, 2s, 10ms, 50us, 100ns, 1.5min, 2h.\n";

/* A duration: a number of seconds, or a number and a unit of time, as
   `spool run` accepts and passes on: s, ms, us, ns, min, h, with or
   without a blank between. Small prefixes divide by an exact power of ten,
   as the compiler does, so both turn "3ms" into the same double. */
static int parse_duration(const char *z, double *v)
{
    static const struct {
        const char *unit;
        double mul, div;
    } units[] = {
        { "s", 1, 1 }, { "ms", 1, 1e3 }, { "us", 1, 1e6 }, { "ns", 1, 1e9 },
        { "min", 60, 1 }, { "h", 3600, 1 },
    };
    char *end;
    size_t i;

    *v = strtod(z, &end);
    if (end == z || !isfinite(*v))
        return -1;
    while (*end == ' ')
        end++;
    if (*end == '\0')
        return 0;
    for (i = 0; i < sizeof units / sizeof units[0]; i++)
        if (strcmp(end, units[i].unit) == 0) {
            *v = *v * units[i].mul / units[i].div;
            return isfinite(*v) ? 0 : -1;
        }
    return -1;
}

static int parse_number(const char *z, double *v)
{
    char *end;
    if (!*z)
        return -1;
    *v = strtod(z, &end);
    return *end == '\0' && isfinite(*v) ? 0 : -1;
}

/* --times 0.1,0.2,1ms: a fresh array */
static int parse_times(const char *z, double **out, int *n)
{
    const char *p;
    int count = 1, i = 0;
    double *t;
    char buf[64];

    for (p = z; *p; p++)
        count += *p == ',';
    t = malloc((size_t)count * sizeof *t);
    if (!t)
        return -1;
    for (p = z;; i++) {
        const char *comma = strchr(p, ',');
        size_t len = comma ? (size_t)(comma - p) : strlen(p);
        if (len >= sizeof buf)
            goto bad;
        memcpy(buf, p, len);
        buf[len] = '\0';
        if (parse_duration(buf, &t[i]) != 0)
            goto bad;
        if (!comma)
            break;
        p = comma + 1;
    }
    *out = t;
    *n = count;
    return 0;
bad:
    free(t);
    return -1;
}

static int print_table(const char *title, const SpoolSignal *sig, int n, const double *value)
{
    int i, wname = 4, wunit = 1;
    printf("%s (%d):\n", title, n);
    for (i = 0; i < n; i++) {
        int ln = (int)strlen(sig[i].name), lu = (int)strlen(sig[i].unit);
        if (ln > wname)
            wname = ln;
        if (lu > wunit)
            wunit = lu;
    }
    for (i = 0; i < n; i++) {
        printf("  %-*s  %-*s", wname, sig[i].name, wunit, sig[i].unit[0] ? sig[i].unit : "-");
        if (value)
            printf("  %-16.10g", value[i]);
        if (sig[i].doc && sig[i].doc[0])
            printf("  %s", sig[i].doc);
        printf("\n");
    }
    return 0;
}

/* --list: the signal tables, parameters with their default values */
static int list_model(const SpoolModel *m)
{
    double *p = calloc((size_t)(m->n_p + 1), sizeof *p);
    if (!p) {
        spool_error("out of memory");
        return 1;
    }
    if (m->defaults)
        m->defaults(p);
    printf("model %s\n", m->name);
    print_table("states", m->states, m->n_x, NULL);
    print_table("inputs", m->inputs, m->n_u, NULL);
    print_table("parameters", m->params, m->n_p, p);
    print_table("outputs", m->outputs, m->n_y, NULL);
    free(p);
    return 0;
}

static int bad_value(const char *opt, const char *val, const char *what)
{
    spool_error("%s: '%s' is not %s", opt, val, what);
    return 1;
}

int spool_main(const SpoolModel *m, int argc, char **argv)
{
    const char *prog = argc > 0 && argv[0] ? argv[0] : m->name;
    SpoolRunOptions o;
    double *times = NULL, *set_values = NULL;
    char **set_names = NULL;
    int nset = 0, rc = 1, i, help = 0, list = 0, have_stop = 0;

    memset(&o, 0, sizeof o);
    o.solver = SPOOL_CVODE;
    o.t0 = 0;
    o.stop = 1;
    o.step = 0;                                   /* spool_run: the model's step, else 1 ms */
    o.rtol = 1e-6;
    o.atol = 0;                                   /* spool_run: the model's per-state atol, else 1e-8 */
    o.progress = 1;

    set_names = calloc((size_t)(argc + 1), sizeof *set_names);
    set_values = calloc((size_t)(argc + 1), sizeof *set_values);
    if (!set_names || !set_values) {
        spool_error("out of memory");
        goto done;
    }

    for (i = 1; i < argc; i++) {
        const char *arg = argv[i], *val = NULL, *eq = NULL;
        size_t len = strlen(arg);
        size_t k;
        double v;

        /* --name=value as well as --name value */
        if (arg[0] == '-' && arg[1] == '-' && (eq = strchr(arg, '=')) != NULL)
            len = (size_t)(eq - arg);
        for (k = 0; k < sizeof options / sizeof options[0]; k++)
            if (strlen(options[k].name) == len && strncmp(options[k].name, arg, len) == 0)
                break;
        if (k == sizeof options / sizeof options[0]) {
            spool_error("unknown option '%s' (--help lists the options)", arg);
            goto done;
        }
        if (options[k].has_value) {
            if (eq)
                val = eq + 1;
            else if (i + 1 < argc)
                val = argv[++i];
            else {
                spool_error("%s needs a value", options[k].name);
                goto done;
            }
        } else if (eq) {
            spool_error("%s takes no value", options[k].name);
            goto done;
        }

        switch (options[k].id) {
        case OPT_SOLVER:
            if (strcmp(val, "cvode") == 0)
                o.solver = SPOOL_CVODE;
            else if (strcmp(val, "euler") == 0)
                o.solver = SPOOL_EULER;
            else if (strcmp(val, "rk4") == 0)
                o.solver = SPOOL_RK4;
            else if (strcmp(val, "rt") == 0)
                o.solver = SPOOL_RT;
            else {
                bad_value("--solver", val, "a solver (cvode, euler, rk4 or rt)");
                goto done;
            }
            break;
        case OPT_STEP:
        case OPT_SAMPLE:
            if (parse_duration(val, &v) != 0 || !(v > 0)) {
                bad_value(options[k].name, val, "a positive duration");
                goto done;
            }
            if (options[k].id == OPT_STEP)
                o.step = v;
            else
                o.sample = v;
            break;
        case OPT_STOP:
        case OPT_T0:
            if (parse_duration(val, &v) != 0) {
                bad_value(options[k].name, val, "a time (seconds, or with s, ms, us, ns, min or h)");
                goto done;
            }
            if (options[k].id == OPT_STOP) {
                o.stop = v;
                have_stop = 1;
            } else {
                o.t0 = v;
            }
            break;
        case OPT_RTOL:
        case OPT_ATOL:
            if (parse_number(val, &v) != 0 || !(v > 0)) {
                bad_value(options[k].name, val, "a positive number");
                goto done;
            }
            if (options[k].id == OPT_RTOL)
                o.rtol = v;
            else
                o.atol = v;
            break;
        case OPT_INPUT:
            o.input_csv = val;
            break;
        case OPT_OUTPUT:
            o.output_csv = val;
            break;
        case OPT_JACOBIANS:
            if (!*val) {
                bad_value("--jacobians", val, "a file name");
                goto done;
            }
            o.jacobians = val;
            break;
        case OPT_JACOBIANS_STEPS:
            o.jacobians_steps = 1;
            break;
        case OPT_TIMES:
            free(times);
            times = NULL;
            if (parse_times(val, &times, &o.ntimes) != 0) {
                bad_value("--times", val, "a comma-separated list of times");
                goto done;
            }
            o.times = times;
            break;
        case OPT_ALL:
            o.all = 1;
            break;
        case OPT_SET: {
            const char *e = strchr(val, '=');
            size_t nlen = e ? (size_t)(e - val) : 0;
            if (!e || nlen == 0 || parse_number(e + 1, &set_values[nset]) != 0) {
                bad_value(options[k].name, val, "NAME=VALUE with a number as value");
                goto done;
            }
            set_names[nset] = malloc(nlen + 1);
            if (!set_names[nset]) {
                spool_error("out of memory");
                goto done;
            }
            memcpy(set_names[nset], val, nlen);
            set_names[nset][nlen] = '\0';
            nset++;
            break;
        }
        case OPT_NO_PROGRESS:
            o.progress = 0;
            break;
        case OPT_ALLOW_NONFINITE:
            o.allow_nonfinite = 1;
            break;
        case OPT_NO_PARTIAL:
            o.no_partial = 1;
            break;
        case OPT_ON_INVALID:
            if (strcmp(val, "fail") != 0 && strcmp(val, "warn") != 0) {
                bad_value("--on-invalid", val, "fail or warn");
                goto done;
            }
            o.invalid_fail = !strcmp(val, "fail");
            break;
        case OPT_MAX_ROWS:
            if (parse_number(val, &v) != 0 || !(v >= 1)) {
                bad_value("--max-rows", val, "a number of rows, at least 1");
                goto done;
            }
            o.max_rows = v;
            break;
        case OPT_HELP:
            help = 1;
            break;
        case OPT_LIST:
            list = 1;
            break;
        }
    }

    if (help) {
        printf("usage: %s [options]\nSimulates model %s and writes its outputs as CSV.\n%s",
               prog, m->name, usage_text);
        rc = 0;
        goto done;
    }
    if (list) {
        rc = list_model(m);
        goto done;
    }
    if (!have_stop && o.times && o.ntimes > 0)
        o.stop = o.times[o.ntimes - 1];
    if (!(o.stop > o.t0)) {
        spool_error("--stop %.10g s must come after --t0 %.10g s", o.stop, o.t0);
        goto done;
    }
    o.set_names = (const char **)set_names;
    o.set_values = set_values;
    o.nset = nset;
    spool_writer_signals();
    rc = spool_run(m, &o);

done:
    for (i = 0; set_names && i < nset; i++)
        free(set_names[i]);
    free(set_names);
    free(set_values);
    free(times);
    return rc ? 1 : 0;
}
