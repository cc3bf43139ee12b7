/*
** options.c: the spool command line. Checks every option against the commands it belongs to and
** the form of its value, and fills Args for main.c's pipeline; the simulator's options pass through.
*/
#include "spoolc.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

const char *const opt_command_names[] = {"", "check", "compile", "run", "report", "fmu", "rt", "diff", "plot", "golden"};  /* ORDER CMD */
static const char usage_text[] =
    "usage: spool COMMAND FILE [options]\n"
    "       spool diff REF.csv RUN.csv [options]\n"
    "       spool plot RUN.csv [REF.csv] -o FILE.svg [--signals a,b,...]\n"
    "       spool golden FILE GOLDEN.csv [options]\n"
    "       spool fmu FILE -o NAME.fmu [--step H] [options]\n"
    "\n"
    "Commands:\n"
    "  check FILE            parse and analyse the model; print diagnostics, exit 1 on errors\n"
    "  compile FILE -o DIR   write DIR/NAME.c, DIR/NAME.h and DIR/NAME_spool.c\n"
    "  run FILE              compile, build a simulator with the C compiler, run it, write CSV\n"
    "  report FILE           classify the states for the real-time step: time constants, groups\n"
    "  fmu FILE -o NAME.fmu  an FMI 2.0 co-simulation FMU of the model's real-time step (docs/fmu.md)\n"
    "  rt FILE               run NAME_step in real time: a periodic loop, inputs and outputs over UDP,\n"
    "                        task execution time statistics at the end (docs/realtime.md)\n"
    "  diff REF RUN          compare two result CSVs inside a tolerance tube; exit 0 all signals\n"
    "                        pass, 1 one fails, 2 bad input (docs/regression.md)\n"
    "  plot RUN [REF]        plot results as SVG\n"
    "  golden FILE GOLDEN    run the model (run's options) and diff its result against GOLDEN\n"
    "                        (diff's options and exit status)\n"
    "\n"
    "Options of every command:\n"
    "  --help, --version\n"
    "Options of the commands that read a model (all but diff and plot):\n"
    "  -I DIR                also look for imported files in DIR (repeatable)\n"
    "  --model NAME          accepted but not used yet: the last model in FILE is built\n"
    "\n"
    "check:\n"
    "  --dump-ast            print the syntax tree\n"
    "  --dump-flat           print the flat system as flattening made it\n"
    "  --dump-alias          print the flat system after alias elimination\n"
    "  --dump-index          print the equations index reduction differentiated and the states it chose\n"
    "  --dump-blt            print the BLT blocks in evaluation order\n"
    "compile:\n"
    "  -o DIR                output directory (created if missing)\n"
    "  --step H              fixed step of NAME_step (default 1ms; also for run and report)\n"
    "  --scheme S            formula of NAME_step: ros2 (default; second order) or euler (linearly\n"
    "                        implicit Euler, one stage; also for run and report)\n"
    "report (from Jacobians along a CVODE reference run, rtol 1e-8, from t = 0):\n"
    "  --horizon T           length of the reference run (default 0.5s), sampled 50 times\n"
    "  --input FILE          input CSV of the reference run (default: the model's input defaults;\n"
    "                        also for compile --step, and run --solver rt takes its own --input)\n"
    "  --verify-tol X        the step is run against CVODE over the horizon (also for compile --step\n"
    "                        and run --solver rt); above an NRMSE of X (0.01 or 1%) on a state or\n"
    "                        output, refuse: no code is written (default: warn above 1%)\n"
    "  --no-verify           skip that run\n"
    "run (passed to the simulator):\n"
    "  --solver S            cvode (default), euler, rk4, or rt (the generated step function)\n"
    "  --t0 T, --stop T      start and stop time (default 0 and 1s)\n"
    "  --rtol R, --atol A    CVODE tolerances (default 1e-6; per-state atol of the model, else 1e-8)\n"
    "  --sample DT           output interval\n"
    "  --times T1,T2,...     output at these times instead\n"
    "  --input FILE          input CSV: a 'time' column, then columns named after model inputs\n"
    "  --output FILE, -o FILE  result CSV (default: standard output)\n"
    "  --all                 write every variable, not only the outputs\n"
    "  --jacobians FILE      also write t, the states and the Jacobian at every output row (spool report reads it)\n"
    "  --jacobians-steps     write them at every internal CVODE step instead (the reference run's fold check)\n"
    "  --set NAME=VALUE      override a parameter, in SI units (repeatable; also -p)\n"
    "  --no-progress         no progress lines on standard error\n"
    "  --allow-nonfinite     write NaN/Inf values instead of stopping (exit 1) at the first one\n"
    "  --no-partial          a failed run keeps no OUTPUT.partial.csv of the rows before the failure\n"
    "  --on-invalid fail|warn  --solver rt: a step that left the region where it is valid (status bit 1,\n"
    "                        docs/numerics.md) stops the run, exit 1, or is warned about (default warn)\n"
    "  --max-rows N          bound on the rows written, event rows included (default 2e7)\n"
    "  --list                print the model's signals and parameters instead of running\n"
    "rt (the real-time step's options --step, --scheme, --horizon, --verify-tol, --no-verify; then for the runner):\n"
    "  -o DIR                build the runner into DIR (NAME_rt, its sources, NAME_rt.h) and do not run it\n"
    "  --stop T              stop after T of model time (default: run until SIGINT or SIGTERM)\n"
    "  --port [HOST:]P       UDP port of the input packets (default 127.0.0.1:0: any free port, printed)\n"
    "  --peer HOST:P         where the output packets go (default: the sender of the last input packet)\n"
    "  --wait-input          initialise from the first input packet and start the clock then\n"
    "  --set NAME=VALUE      override a parameter (also -p)\n"
    "  --no-realtime         do not try SCHED_FIFO and mlockall; --priority N: SCHED_FIFO priority (80)\n"
    "  --stop-on-fail        end the run at the first step that reports a failure\n"
    "  --on-invalid fail|warn  a step outside its valid region (status 2): a failed step, or a warning\n"
    "                        counted in invalid_steps (default warn)\n"
    "diff and golden (the tolerances of every signal; a tolerance file sets them per signal):\n"
    "  --tol FILE            tolerance file: lines 'GLOB key=value...' (docs/regression.md)\n"
    "  --abs A, --rel R      value tolerance abs + rel*|ref| (default 0 and 1e-3)\n"
    "  --time-tol T          width of the tube in time around REF's steps and kinks (default 0)\n"
    "  --nrmse N             also bound the NRMSE, RMSE/(max-min of REF): 0.01 or 1%\n"
    "  --signals a,b,...     compare (plot) only these signals; globs such as p_* allowed\n"
    "  --report DIR          write DIR/index.html with a plot per failing signal\n"
    "  --report-all          ... and per passing signal\n"
    "  --update              golden: rewrite GOLDEN with the new result, print what changed\n"
    "plot:\n"
    "  -o FILE, --output FILE  the SVG to write\n"
    "fmu (and the options of compile --step: --step, --scheme, --horizon, --input, --verify-tol, --no-verify):\n"
    "  -o NAME.fmu           the FMU to write (replaced only when the whole FMU is built)\n"
    "\n"
    "Times are seconds or carry a unit: 2, 2s, 1ms, 0.1ms, 100us, 1e-3.\n";

/* How an option's value is checked. ORDER VAL */
enum { VAL_NONE, VAL_TEXT, VAL_TIME, VAL_STEP, VAL_TIMES, VAL_POSITIVE, VAL_SOLVER, VAL_SET, VAL_SCHEME,
       VAL_NONNEG, VAL_TIME_NONNEG, VAL_FRACTION, VAL_ON_INVALID };
static const char *const value_what[] = {                                  /* ORDER VAL */
    "", "a value", "a time (seconds, or with a unit: 2s, 10ms, 100us)",
    "a positive time (seconds, or with a unit: 1ms, 0.1ms, 100us)", "a comma-separated list of times",
    "a positive number", "a solver (cvode, euler, rk4 or rt)", "NAME=VALUE with a number as value",
    "a scheme (ros2 or euler)", "a non-negative number",
    "a non-negative time (seconds, or with a unit: 2ms, 100us)", "a fraction or a percentage (0.01, 1%)",
    "fail or warn"};

/* What main does with an option. */
enum { OPT_INCLUDE, OPT_MODEL, OPT_HELP, OPT_VERSION, OPT_OUTDIR, OPT_STEP, OPT_DUMP, OPT_SIM,
       OPT_HORIZON, OPT_REPORT_INPUT, OPT_SCHEME, OPT_TOLFILE, OPT_ABS, OPT_REL, OPT_TIME_TOL, OPT_NRMSE,
       OPT_SIGNALS, OPT_REPORT_DIR, OPT_REPORT_ALL, OPT_PLOT_OUT, OPT_UPDATE, OPT_VERIFY_TOL, OPT_NO_VERIFY };

#define ON(c) (1u << (c))
#define EVERY_CMD (ON(CMD_CHECK) | ON(CMD_COMPILE) | ON(CMD_RUN) | ON(CMD_REPORT) | ON(CMD_FMU) | ON(CMD_RT))
#define MODEL_CMD (EVERY_CMD | ON(CMD_GOLDEN))        /* the commands that read a model */
#define ANY_CMD (MODEL_CMD | ON(CMD_DIFF) | ON(CMD_PLOT) | ON(CMD_NONE))
#define DIFF_CMD (ON(CMD_DIFF) | ON(CMD_GOLDEN))        /* the commands that compare */
#define SIM_CMD (ON(CMD_RUN) | ON(CMD_GOLDEN))          /* the commands that run the simulator */
#define RT_CMD (ON(CMD_REPORT) | ON(CMD_COMPILE) | SIM_CMD | ON(CMD_FMU) | ON(CMD_RT))   /* the real-time step's options */
#define STEP_CMD (SIM_CMD | ON(CMD_RT))                 /* ... or NAME_step in real time */

typedef struct Option {
    const char *name;
    int what;                                     /* OPT_* */
    int val;                                      /* VAL_* */
    unsigned cmds;                                /* ON(command) bits of the commands it belongs to */
    int dump;                                     /* OPT_DUMP: DUMP_* bit */
    const char *sim;                              /* OPT_SIM: name for the simulator, NULL: the same */
} Option;

/* An option may appear twice for different commands (-o); both take a value. */
static const Option options[] = {
    {"-I",            OPT_INCLUDE, VAL_TEXT,     MODEL_CMD, 0, NULL},
    {"--model",       OPT_MODEL,   VAL_TEXT,     MODEL_CMD, 0, NULL},
    {"--help",        OPT_HELP,    VAL_NONE,     ANY_CMD, 0, NULL},
    {"-h",            OPT_HELP,    VAL_NONE,     ANY_CMD, 0, NULL},
    {"--version",     OPT_VERSION, VAL_NONE,     ANY_CMD, 0, NULL},
    {"--dump-ast",    OPT_DUMP,    VAL_NONE,     ON(CMD_CHECK), DUMP_AST, NULL},
    {"--dump-flat",   OPT_DUMP,    VAL_NONE,     ON(CMD_CHECK), DUMP_FLAT, NULL},
    {"--dump-blt",    OPT_DUMP,    VAL_NONE,     ON(CMD_CHECK), DUMP_BLT, NULL},
    {"--dump-alias",  OPT_DUMP,    VAL_NONE,     ON(CMD_CHECK), DUMP_ALIAS, NULL},
    {"--dump-index",  OPT_DUMP,    VAL_NONE,     ON(CMD_CHECK), DUMP_INDEX, NULL},
    {"-o",            OPT_OUTDIR,  VAL_TEXT,     ON(CMD_COMPILE) | ON(CMD_RT), 0, NULL},
    {"--step",        OPT_STEP,    VAL_STEP,     RT_CMD, 0, NULL},
    {"--horizon",     OPT_HORIZON, VAL_STEP,     RT_CMD, 0, NULL},
    {"--scheme",      OPT_SCHEME,  VAL_SCHEME,   RT_CMD, 0, NULL},
    {"--input",       OPT_REPORT_INPUT, VAL_TEXT, ON(CMD_REPORT) | ON(CMD_COMPILE) | ON(CMD_FMU) | ON(CMD_RT), 0, NULL},
    {"--verify-tol",  OPT_VERIFY_TOL, VAL_FRACTION, RT_CMD, 0, NULL},
    {"--no-verify",   OPT_NO_VERIFY, VAL_NONE,   RT_CMD, 0, NULL},
    {"--solver",      OPT_SIM,     VAL_SOLVER,   SIM_CMD, 0, NULL},
    {"--t0",          OPT_SIM,     VAL_TIME,     SIM_CMD, 0, NULL},
    {"--stop",        OPT_SIM,     VAL_TIME,     STEP_CMD, 0, NULL},
    {"--rtol",        OPT_SIM,     VAL_POSITIVE, SIM_CMD, 0, NULL},
    {"--atol",        OPT_SIM,     VAL_POSITIVE, SIM_CMD, 0, NULL},
    {"--sample",      OPT_SIM,     VAL_STEP,     SIM_CMD, 0, NULL},
    {"--times",       OPT_SIM,     VAL_TIMES,    SIM_CMD, 0, NULL},
    {"--input",       OPT_SIM,     VAL_TEXT,     SIM_CMD, 0, NULL},
    {"--output",      OPT_SIM,     VAL_TEXT,     ON(CMD_RUN), 0, NULL},
    {"-o",            OPT_SIM,     VAL_TEXT,     ON(CMD_RUN), 0, "--output"},
    {"--all",         OPT_SIM,     VAL_NONE,     SIM_CMD, 0, NULL},
    {"--jacobians",   OPT_SIM,     VAL_TEXT,     ON(CMD_RUN), 0, NULL},
    {"--jacobians-steps", OPT_SIM, VAL_NONE,     ON(CMD_RUN), 0, NULL},
    {"--set",         OPT_SIM,     VAL_SET,      STEP_CMD, 0, NULL},
    {"-p",            OPT_SIM,     VAL_SET,      STEP_CMD, 0, "--set"},
    {"--no-progress", OPT_SIM,     VAL_NONE,     SIM_CMD, 0, NULL},
    {"--allow-nonfinite", OPT_SIM, VAL_NONE,     ON(CMD_RUN), 0, NULL},
    {"--max-rows",    OPT_SIM,     VAL_POSITIVE, ON(CMD_RUN), 0, NULL},
    {"--no-partial",  OPT_SIM,     VAL_NONE,     ON(CMD_RUN), 0, NULL},
    {"--on-invalid",  OPT_SIM,     VAL_ON_INVALID, ON(CMD_RUN) | ON(CMD_RT), 0, NULL},
    {"--list",        OPT_SIM,     VAL_NONE,     ON(CMD_RUN), 0, NULL},
    {"--port",        OPT_SIM,     VAL_TEXT,     ON(CMD_RT), 0, NULL},
    {"--peer",        OPT_SIM,     VAL_TEXT,     ON(CMD_RT), 0, NULL},
    {"--wait-input",  OPT_SIM,     VAL_NONE,     ON(CMD_RT), 0, NULL},
    {"--no-realtime", OPT_SIM,     VAL_NONE,     ON(CMD_RT), 0, NULL},
    {"--priority",    OPT_SIM,     VAL_POSITIVE, ON(CMD_RT), 0, NULL},
    {"--stop-on-fail", OPT_SIM,    VAL_NONE,     ON(CMD_RT), 0, NULL},
    {"--tol",         OPT_TOLFILE, VAL_TEXT,     DIFF_CMD, 0, NULL},
    {"--abs",         OPT_ABS,     VAL_NONNEG,   DIFF_CMD, 0, NULL},
    {"--rel",         OPT_REL,     VAL_NONNEG,   DIFF_CMD, 0, NULL},
    {"--time-tol",    OPT_TIME_TOL, VAL_TIME_NONNEG, DIFF_CMD, 0, NULL},
    {"--nrmse",       OPT_NRMSE,   VAL_FRACTION, DIFF_CMD, 0, NULL},
    {"--signals",     OPT_SIGNALS, VAL_TEXT,     DIFF_CMD | ON(CMD_PLOT), 0, NULL},
    {"--report-all",  OPT_REPORT_ALL, VAL_NONE,  DIFF_CMD, 0, NULL},
    {"--report",      OPT_REPORT_DIR, VAL_TEXT,  DIFF_CMD, 0, NULL},
    {"-o",            OPT_PLOT_OUT, VAL_TEXT,    ON(CMD_PLOT) | ON(CMD_FMU), 0, NULL},
    {"--output",      OPT_PLOT_OUT, VAL_TEXT,    ON(CMD_PLOT), 0, NULL},
    {"--update",      OPT_UPDATE,  VAL_NONE,     ON(CMD_GOLDEN), 0, NULL},
};
enum { NOPTIONS = sizeof options / sizeof options[0] };

/* Every command-line mistake ends the same way: the message, then this. */
static int args_fail(void)
{
    diag_note(NO_SPAN, "run 'spool --help' for usage");
    return 1;
}

/* Does arg name op? *attached: its value in the same word ("--stop=2",
   "-Ilib"), or NULL. */
static int opt_match(const Option *op, const char *arg, const char **attached)
{
    size_t n = strlen(op->name);

    *attached = NULL;
    if (strncmp(arg, op->name, n) != 0)
        return 0;
    if (arg[n] == '\0')
        return 1;
    if (op->val == VAL_NONE)
        return 0;
    if (op->name[1] != '-') {                     /* -Ilib */
        *attached = arg + n;
        return 1;
    }
    if (arg[n] == '=') {
        *attached = arg + n + 1;
        return 1;
    }
    return 0;
}

/* The option arg names for command cmd; with cmd < 0, for any command. */
static const Option *opt_find(const char *arg, int cmd, const char **attached)
{
    int i;
    for (i = 0; i < NOPTIONS; i++)
        if ((cmd < 0 || (options[i].cmds & ON(cmd))) && opt_match(&options[i], arg, attached))
            return &options[i];
    return NULL;
}

static int is_number(const char *z, double *v)
{
    char *end;
    *v = strtod(z, &end);
    return end != z && *end == '\0' && isfinite(*v);
}

/* Check an option's value and return it in the form the simulator takes
   (times in plain seconds); NULL after an error. */
static const char *opt_value(Arena *a, const Option *op, const char *v)
{
    const char *eq;
    double x;

    switch (op->val) {
    case VAL_TEXT:
        if (*v)
            return v;
        break;
    case VAL_TIME:
    case VAL_STEP:
        if (driver_parse_duration(v, &x) && (op->val == VAL_TIME || x > 0))
            return driver_seconds(a, x);
        break;
    case VAL_TIMES: {
        const char *p = v, *out = "";
        for (;;) {
            size_t n = strcspn(p, ",");
            char *item = arena_strndup(a, p, n);
            if (!driver_parse_duration(item, &x))
                break;
            out = arena_printf(a, "%s%s%s", out, *out ? "," : "", driver_seconds(a, x));
            if (!p[n])
                return out;
            p += n + 1;
        }
        break;
    }
    case VAL_POSITIVE:
        if (is_number(v, &x) && x > 0)
            return v;
        break;
    case VAL_SOLVER:
        if (!strcmp(v, "cvode") || !strcmp(v, "euler") || !strcmp(v, "rk4") || !strcmp(v, "rt"))
            return v;
        break;
    case VAL_SCHEME:
        if (!strcmp(v, "ros2") || !strcmp(v, "euler"))
            return v;
        break;
    case VAL_ON_INVALID:
        if (!strcmp(v, "fail") || !strcmp(v, "warn"))
            return v;
        break;
    case VAL_NONNEG:
        if (is_number(v, &x) && x >= 0)
            return v;
        break;
    case VAL_TIME_NONNEG:
        if (driver_parse_duration(v, &x) && x >= 0)
            return driver_seconds(a, x);
        break;
    case VAL_FRACTION: {                          /* 0.01 or 1% */
        size_t n = strlen(v);
        int pct = n > 1 && v[n - 1] == '%';
        if (is_number(pct ? arena_strndup(a, v, n - 1) : v, &x) && x >= 0)
            return driver_seconds(a, pct ? x / 100 : x);
        break;
    }
    case VAL_SET:
        eq = strchr(v, '=');
        if (eq && eq != v && is_number(eq + 1, &x))
            return v;
        break;
    }
    diag_plain_error("%s: '%s' is not %s", op->name, v, value_what[op->val]);
    return NULL;
}

/* First pass: the index of the command word, the first argument that is
   neither an option nor an option's value; 0 if there is none. Sets *help
   and *version when those are asked for anywhere. */
static int args_command(int argc, char **argv, int *help, int *version)
{
    const char *att;
    int i, icmd = 0;

    for (i = 1; i < argc && strcmp(argv[i], "--") != 0; i++) {
        const Option *op;
        if (argv[i][0] != '-' || argv[i][1] == '\0') {
            if (!icmd)
                icmd = i;
            continue;
        }
        if (!(op = opt_find(argv[i], -1, &att)))
            continue;                             /* reported by the second pass */
        if (op->what == OPT_HELP)
            *help = 1;
        else if (op->what == OPT_VERSION)
            *version = 1;
        else if (op->val != VAL_NONE && !att)
            i++;
    }
    return icmd;
}

/* Fill o from the command line. Returns -1 to go on with the pipeline, or
   the exit status: 0 after --help or --version, 1 after a mistake. */
int opt_parse(Arena *a, Args *o, int argc, char **argv)
{
    int i, icmd, help = 0, version = 0, only_files = 0;
    const char *step_text = NULL;

    memset(o, 0, sizeof *o);
    o->step = 1e-3;
    o->horizon = 0.5;
    o->verify_tol = 0.01;
    o->sim = arena_alloc(a, sizeof *o->sim * (size_t)(2 * argc + 2));

    icmd = args_command(argc, argv, &help, &version);
    if (help || (icmd && strcmp(argv[icmd], "help") == 0)) {
        fputs(usage_text, stdout);
        return 0;
    }
    if (version) {
        printf("spool %s\n", SPOOL_VERSION);
        return 0;
    }
    if (!icmd) {
        diag_plain_error("missing command: check, compile, run, report, fmu, rt, diff, plot or golden");
        return args_fail();
    }
    for (i = 1; i < CMD__COUNT; i++)
        if (strcmp(argv[icmd], opt_command_names[i]) == 0)
            o->cmd = (Command)i;
    if (o->cmd == CMD_NONE) {
        diag_plain_error("unknown command '%s'", argv[icmd]);
        return args_fail();
    }

    for (i = 1; i < argc; i++) {
        const char *arg = argv[i], *val, *att;
        const Option *op;

        if (i == icmd)
            continue;
        if (!only_files && strcmp(arg, "--") == 0) {
            only_files = 1;
            continue;
        }
        if (only_files || arg[0] != '-' || arg[1] == '\0') {
            if (o->file && !o->file2 && o->cmd >= CMD_DIFF) {   /* diff, plot, golden: a second file */
                o->file2 = arg;
                continue;
            }
            if (o->file && o->cmd >= CMD_DIFF) {
                diag_plain_error("unexpected argument '%s': spool %s takes two files", arg, opt_command_names[o->cmd]);
                return args_fail();
            }
            if (o->file) {
                diag_plain_error("unexpected argument '%s': spool %s takes one model file",
                                 arg, opt_command_names[o->cmd]);
                return args_fail();
            }
            o->file = arg;
            continue;
        }
        if (!(op = opt_find(arg, (int)o->cmd, &att))) {
            if (opt_find(arg, -1, &att))
                diag_plain_error("option '%s' does not apply to 'spool %s'", arg, opt_command_names[o->cmd]);
            else
                diag_plain_error("unknown option '%s'", arg);
            return args_fail();
        }
        val = NULL;
        if (op->val != VAL_NONE) {
            if (!att && i + 1 >= argc) {
                diag_plain_error("option '%s' needs %s", op->name, value_what[op->val]);
                return args_fail();
            }
            if (!(val = opt_value(a, op, att ? att : argv[++i])))
                return args_fail();
        }
        switch (op->what) {
        case OPT_INCLUDE:
            o->include = arena_grow(a, o->include, &o->capinclude, o->ninclude + 1, sizeof *o->include);
            o->include[o->ninclude++] = val;
            break;
        case OPT_MODEL:
            o->model = val;
            break;
        case OPT_OUTDIR:
            o->outdir = val;
            break;
        case OPT_STEP:
            step_text = val;
            o->step = strtod(val, NULL);          /* exact: see driver_seconds */
            o->step_given = 1;
            break;
        case OPT_DUMP:
            o->dump |= op->dump;
            break;
        case OPT_HORIZON:
            o->horizon = strtod(val, NULL);       /* exact: see driver_seconds */
            break;
        case OPT_REPORT_INPUT:
            o->input = val;
            break;
        case OPT_VERIFY_TOL:
            o->verify_tol = strtod(val, NULL);
            o->verify_strict = 1;
            break;
        case OPT_NO_VERIFY:
            o->no_verify = 1;
            break;
        case OPT_SCHEME:
            o->scheme = strcmp(val, "euler") == 0 ? SCHEME_EULER : SCHEME_ROS2;
            break;
        case OPT_TOLFILE:
            o->tolfile = val;
            break;
        case OPT_ABS:
        case OPT_REL:
        case OPT_TIME_TOL:
        case OPT_NRMSE: {
            static const unsigned bit[] = {1, 2, 4, 8};   /* TOL_ABS, TOL_REL, TOL_TIME, TOL_NRMSE of compare.h */
            double x = strtod(val, NULL);         /* exact: see driver_seconds */
            o->tol_given |= bit[op->what - OPT_ABS];
            if (op->what == OPT_ABS) o->abs = x;
            else if (op->what == OPT_REL) o->rel = x;
            else if (op->what == OPT_TIME_TOL) o->time_tol = x;
            else o->nrmse = x;
            break;
        }
        case OPT_SIGNALS:
            o->signals = val;
            break;
        case OPT_REPORT_DIR:
            o->report = val;
            break;
        case OPT_REPORT_ALL:
            o->report_all = 1;
            break;
        case OPT_PLOT_OUT:
            o->output = val;
            break;
        case OPT_UPDATE:
            o->update = 1;
            break;
        case OPT_SIM:
            o->sim[o->nsim++] = (char *)(op->sim ? op->sim : op->name);
            if (val)
                o->sim[o->nsim++] = (char *)val;
            if (strcmp(op->name, "--input") == 0)
                o->input = val;                   /* run --solver rt: the reference run sees it too */
            if (strcmp(op->name, "--solver") == 0)
                o->solver_rt = strcmp(val, "rt") == 0;   /* the last --solver counts, as in the simulator */
            break;
        default:                                  /* help, version: done in the first pass */
            break;
        }
    }

    if (o->cmd == CMD_DIFF && !o->file2) {
        diag_plain_error("missing file%s: spool diff REF.csv RUN.csv", o->file ? "" : "s");
        return args_fail();
    }
    if (o->cmd == CMD_PLOT && (!o->file || !o->output)) {
        diag_plain_error("missing %s: spool plot RUN.csv [REF.csv] -o FILE.svg", o->file ? "output file" : "result file");
        return args_fail();
    }
    if (o->cmd == CMD_GOLDEN && !o->file2) {
        diag_plain_error("missing %s: spool golden FILE GOLDEN.csv", o->file ? "golden file" : "model file");
        return args_fail();
    }
    if (!o->file) {
        diag_plain_error("missing model file: spool %s FILE", opt_command_names[o->cmd]);
        return args_fail();
    }
    if (o->cmd == CMD_FMU && !o->output) {
        diag_plain_error("missing output file: spool fmu FILE -o NAME.fmu");
        return args_fail();
    }
    if (o->cmd == CMD_COMPILE && !o->outdir) {
        diag_plain_error("missing output directory: spool compile FILE -o DIR");
        return args_fail();
    }
    if ((o->cmd == CMD_RUN || o->cmd == CMD_GOLDEN) && step_text) {         /* euler and rk4 step as well as NAME_step */
        o->sim[o->nsim++] = "--step";
        o->sim[o->nsim++] = (char *)step_text;
    }
    return -1;
}
