/*
** main.c: the spool command. Reads the command line, then runs the pipeline
** parse -> check -> flatten -> alias -> index -> schedule (BLT) -> emit, stopping at the first stage with errors.
*/
#include "spoolc.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef enum { CMD_NONE, CMD_CHECK, CMD_COMPILE, CMD_RUN, CMD_REPORT, CMD__COUNT } Command;  /* ORDER CMD */
static const char *const command_names[] = {"", "check", "compile", "run", "report"};     /* ORDER CMD */

enum { DUMP_AST = 1, DUMP_FLAT = 2, DUMP_BLT = 4, DUMP_ALIAS = 8, DUMP_INDEX = 16 };

typedef struct Args {
    Command cmd;
    const char *file;                             /* the model file */
    const char *outdir;                           /* compile: -o DIR */
    const char *model;                            /* --model: accepted, not used yet */
    double step;                                  /* --step in seconds; default 1 ms */
    double horizon;                               /* report: --horizon of the reference run, default 0.5 s */
    int step_given;                               /* --step on the command line: compile emits NAME_step */
    const char *input;                            /* report: --input CSV of the reference run, or NULL */
    int scheme;                                   /* --scheme: SCHEME_* of NAME_step */
    int dump;                                     /* check: DUMP_* bits */
    char **sim;                                   /* run: options for the simulator (spool_main) */
    int nsim;
    const char **include;                         /* -I DIR, in order */
    int ninclude, capinclude;
} Args;

static const char usage_text[] =
    "usage: spool COMMAND FILE [options]\n"
    "\n"
    "Commands:\n"
    "  check FILE            parse and analyse the model; print diagnostics, exit 1 on errors\n"
    "  compile FILE -o DIR   write DIR/NAME.c, DIR/NAME.h and DIR/NAME_spool.c\n"
    "  run FILE              compile, build a simulator with the C compiler, run it, write CSV\n"
    "  report FILE           classify the states for the real-time step: time constants, groups\n"
    "\n"
    "Options of every command:\n"
    "  -I DIR                also look for imported files in DIR (repeatable)\n"
    "  --model NAME          accepted but not used yet: the last model in FILE is built\n"
    "  --help, --version\n"
    "\n"
    "check:\n"
    "  --dump-ast            print the syntax tree\n"
    "  --dump-flat           print the flat system after alias elimination\n"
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
    "  --set NAME=VALUE      override a parameter, in SI units (repeatable; also -p)\n"
    "  --no-progress         no progress lines on standard error\n"
    "  --list                print the model's signals and parameters instead of running\n"
    "\n"
    "Times are seconds or carry a unit: 2, 2s, 1ms, 0.1ms, 100us, 1e-3.\n";

/* How an option's value is checked. ORDER VAL */
enum { VAL_NONE, VAL_TEXT, VAL_TIME, VAL_STEP, VAL_TIMES, VAL_POSITIVE, VAL_SOLVER, VAL_SET, VAL_SCHEME };
static const char *const value_what[] = {                                  /* ORDER VAL */
    "", "a value", "a time (seconds, or with a unit: 2s, 10ms, 100us)",
    "a positive time (seconds, or with a unit: 1ms, 0.1ms, 100us)", "a comma-separated list of times",
    "a positive number", "a solver (cvode, euler, rk4 or rt)", "NAME=VALUE with a number as value",
    "a scheme (ros2 or euler)"};

/* What main does with an option. */
enum { OPT_INCLUDE, OPT_MODEL, OPT_HELP, OPT_VERSION, OPT_OUTDIR, OPT_STEP, OPT_DUMP, OPT_SIM,
       OPT_HORIZON, OPT_REPORT_INPUT, OPT_SCHEME };

#define ON(c) (1u << (c))
#define EVERY_CMD (ON(CMD_CHECK) | ON(CMD_COMPILE) | ON(CMD_RUN) | ON(CMD_REPORT))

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
    {"-I",            OPT_INCLUDE, VAL_TEXT,     EVERY_CMD, 0, NULL},
    {"--model",       OPT_MODEL,   VAL_TEXT,     EVERY_CMD, 0, NULL},
    {"--help",        OPT_HELP,    VAL_NONE,     EVERY_CMD | ON(CMD_NONE), 0, NULL},
    {"-h",            OPT_HELP,    VAL_NONE,     EVERY_CMD | ON(CMD_NONE), 0, NULL},
    {"--version",     OPT_VERSION, VAL_NONE,     EVERY_CMD | ON(CMD_NONE), 0, NULL},
    {"--dump-ast",    OPT_DUMP,    VAL_NONE,     ON(CMD_CHECK), DUMP_AST, NULL},
    {"--dump-flat",   OPT_DUMP,    VAL_NONE,     ON(CMD_CHECK), DUMP_FLAT, NULL},
    {"--dump-blt",    OPT_DUMP,    VAL_NONE,     ON(CMD_CHECK), DUMP_BLT, NULL},
    {"--dump-alias",  OPT_DUMP,    VAL_NONE,     ON(CMD_CHECK), DUMP_ALIAS, NULL},
    {"--dump-index",  OPT_DUMP,    VAL_NONE,     ON(CMD_CHECK), DUMP_INDEX, NULL},
    {"-o",            OPT_OUTDIR,  VAL_TEXT,     ON(CMD_COMPILE), 0, NULL},
    {"--step",        OPT_STEP,    VAL_STEP,     ON(CMD_COMPILE) | ON(CMD_RUN) | ON(CMD_REPORT), 0, NULL},
    {"--horizon",     OPT_HORIZON, VAL_STEP,     ON(CMD_REPORT) | ON(CMD_COMPILE) | ON(CMD_RUN), 0, NULL},
    {"--scheme",      OPT_SCHEME,  VAL_SCHEME,   ON(CMD_REPORT) | ON(CMD_COMPILE) | ON(CMD_RUN), 0, NULL},
    {"--input",       OPT_REPORT_INPUT, VAL_TEXT, ON(CMD_REPORT) | ON(CMD_COMPILE), 0, NULL},
    {"--solver",      OPT_SIM,     VAL_SOLVER,   ON(CMD_RUN), 0, NULL},
    {"--t0",          OPT_SIM,     VAL_TIME,     ON(CMD_RUN), 0, NULL},
    {"--stop",        OPT_SIM,     VAL_TIME,     ON(CMD_RUN), 0, NULL},
    {"--rtol",        OPT_SIM,     VAL_POSITIVE, ON(CMD_RUN), 0, NULL},
    {"--atol",        OPT_SIM,     VAL_POSITIVE, ON(CMD_RUN), 0, NULL},
    {"--sample",      OPT_SIM,     VAL_STEP,     ON(CMD_RUN), 0, NULL},
    {"--times",       OPT_SIM,     VAL_TIMES,    ON(CMD_RUN), 0, NULL},
    {"--input",       OPT_SIM,     VAL_TEXT,     ON(CMD_RUN), 0, NULL},
    {"--output",      OPT_SIM,     VAL_TEXT,     ON(CMD_RUN), 0, NULL},
    {"-o",            OPT_SIM,     VAL_TEXT,     ON(CMD_RUN), 0, "--output"},
    {"--all",         OPT_SIM,     VAL_NONE,     ON(CMD_RUN), 0, NULL},
    {"--jacobians",   OPT_SIM,     VAL_TEXT,     ON(CMD_RUN), 0, NULL},
    {"--set",         OPT_SIM,     VAL_SET,      ON(CMD_RUN), 0, NULL},
    {"-p",            OPT_SIM,     VAL_SET,      ON(CMD_RUN), 0, "--set"},
    {"--no-progress", OPT_SIM,     VAL_NONE,     ON(CMD_RUN), 0, NULL},
    {"--list",        OPT_SIM,     VAL_NONE,     ON(CMD_RUN), 0, NULL},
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
static int args_parse(Arena *a, Args *o, int argc, char **argv)
{
    int i, icmd, help = 0, version = 0, only_files = 0;
    const char *step_text = NULL;

    memset(o, 0, sizeof *o);
    o->step = 1e-3;
    o->horizon = 0.5;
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
        diag_plain_error("missing command: check, compile, run or report");
        return args_fail();
    }
    for (i = 1; i < CMD__COUNT; i++)
        if (strcmp(argv[icmd], command_names[i]) == 0)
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
            if (o->file) {
                diag_plain_error("unexpected argument '%s': spool %s takes one model file",
                                 arg, command_names[o->cmd]);
                return args_fail();
            }
            o->file = arg;
            continue;
        }
        if (!(op = opt_find(arg, (int)o->cmd, &att))) {
            if (opt_find(arg, -1, &att))
                diag_plain_error("option '%s' does not apply to 'spool %s'", arg, command_names[o->cmd]);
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
        case OPT_SCHEME:
            o->scheme = strcmp(val, "euler") == 0 ? SCHEME_EULER : SCHEME_ROS2;
            break;
        case OPT_SIM:
            o->sim[o->nsim++] = (char *)(op->sim ? op->sim : op->name);
            if (val)
                o->sim[o->nsim++] = (char *)val;
            if (strcmp(op->name, "--input") == 0)
                o->input = val;                   /* run --solver rt: the reference run sees it too */
            break;
        default:                                  /* help, version: done in the first pass */
            break;
        }
    }

    if (!o->file) {
        diag_plain_error("missing model file: spool %s FILE", command_names[o->cmd]);
        return args_fail();
    }
    if (o->cmd == CMD_COMPILE && !o->outdir) {
        diag_plain_error("missing output directory: spool compile FILE -o DIR");
        return args_fail();
    }
    if (o->cmd == CMD_RUN && step_text) {         /* euler and rk4 step as well as NAME_step */
        o->sim[o->nsim++] = "--step";
        o->sim[o->nsim++] = (char *)step_text;
    }
    return -1;
}

/* The pipeline: each stage reports through diag, and the next one runs only
   on a clean result. Dumps print as soon as their stage is done. */
/* spool run --solver rt needs the generated step */
static int wants_rt(const Args *o)
{
    int i;
    for (i = 0; i < o->nsim; i++)
        if (strcmp(o->sim[i], "--solver") == 0 && i + 1 < o->nsim && strcmp(o->sim[i + 1], "rt") == 0)
            return 1;                             /* args_parse splits "--solver=rt" */
    return 0;
}

static int *stiff_groups(Arena *a, const StiffResult *sr)
{
    int *g = arena_alloc(a, sizeof(int) * (size_t)(sr->n + 1)), i;
    for (i = 0; i < sr->n; i++)
        g[i] = sr->st[i].group;
    return g;
}

/* What replaced each reduced state, and the step's operation budget. */
static void report_reduced(const Schedule *s, const EmitOptions *eo)
{
    const FlatSystem *fs = s->fs;
    int i, j, k;
    for (i = 0; i < s->nstates; i++) {
        int x = s->states[i];
        if (eo->group[i] != GROUP_REDUCED)
            continue;
        printf("reduced %s:\n", fs->vars[x].name);
        if (eo->rt->fs->vars[x].alias_of >= 0) {      /* equal (up to sign) to another unknown */
            int r = eo->rt->fs->vars[x].alias_of;
            printf("    %s = %s%s\n", fs->vars[x].name, eo->rt->fs->vars[x].alias_sign < 0 ? "-" : "", fs->vars[r].name);
            x = r;
        }
        for (j = 0; j < eo->rt->nsteps; j++)
            for (k = 0; k < eo->rt->steps[j].n; k++) {
                const SchedStep *st = &eo->rt->steps[j];
                if (st->vars[k] != x)
                    continue;
                fputs("    ", stdout);
                if (st->kind == SK_ASSIGN) {
                    printf("%s := ", fs->vars[x].name);   /* the quasi-steady equation, solved */
                    expr_print(stdout, st->value[0], flat_name_var, (void *)fs);
                } else {
                    printf("Newton (%d iterations) on 0 = ", NEWTON_ITERS);
                    expr_print(stdout, st->resid[k], flat_name_var, (void *)fs);
                }
                fputc('\n', stdout);
            }
    }
}

static void report_opcount(const Schedule *s, const EmitOptions *eo)
{
    OpCount c;
    if (emit_step_opcount(s, eo, &c) == 0) {
        printf("step formula: %s\n", emit_step_scheme(eo) == SCHEME_ROS2
                   ? "ROS2 (two stages, second order, L-stable; Heun on the explicit states)"
                   : eo->rt && !eo->rt->jac && eo->scheme == SCHEME_ROS2
                   ? "linearly implicit Euler (first order, L-stable; the real-time system keeps a Newton block, so no symbolic Jacobian for ROS2)"
                   : "linearly implicit Euler (one stage, first order, L-stable; explicit Euler on the explicit states)");
        printf("step operations: %ld add/sub, %ld mul, %ld div, %ld sqrt, %ld pow/exp/log/trig, %ld compare\n",
               c.add, c.mul, c.div, c.sqrt, c.transc, c.cmp);
    }
}

/* The step's fixed pivot order at the sampled points (stiff_pivot_check):
   a line per block for report; for compile and run a warning where it is
   unsafe (a pivot below 1e-8: I - c*J nearly singular in that order). */
static void check_pivots(Arena *a, const Schedule *s, const StiffResult *sr, const EmitOptions *eo, int print)
{
    const FlatSystem *fs = s->fs;
    int *blk = arena_alloc(a, sizeof(int) * (size_t)(s->nstates + 1));
    int *pos = arena_alloc(a, sizeof(int) * (size_t)(s->nstates + 1));
    int nb = emit_step_blocks(s, eo, blk, pos), used, b, i;
    double ch[2], *lo, *hi;
    int nch = 0;
    if (nb <= 0)
        return;
    if (emit_step_scheme(eo) == SCHEME_ROS2)
        ch[nch++] = (1 + sqrt(0.5)) * eo->step;   /* I - gamma*h*J */
    ch[nch++] = eo->step;                         /* I - h*J */
    lo = arena_alloc(a, sizeof(double) * (size_t)(nb + 1));
    hi = arena_alloc(a, sizeof(double) * (size_t)(nb + 1));
    used = stiff_pivot_check(sr, eo->group, blk, pos, nb, ch, nch, lo, hi);
    for (b = 0; b < nb; b++) {
        int bad = lo[b] < 1e-8, m = 0;
        for (i = 0; i < s->nstates; i++)
            m += blk[i] == b;
        if (print) {
            printf("block %d (%d state%s:", b, m, m == 1 ? "" : "s");
            for (i = 0; i < s->nstates; i++)
                if (blk[i] == b)
                    printf(" %s", fs->vars[s->states[i]].name);
            printf("): fixed pivot order, |pivot| from %.3g to %.3g over %d points%s\n", lo[b], hi[b], used,
                   bad ? " (warning: nearly singular in this order)" : "");
        } else if (bad)
            fprintf(stderr, "spool: warning: block %d of the step's LU has a pivot of %.3g at a sampled point: "
                            "its fixed pivot order is unsafe there\n", b, lo[b]);
    }
}

static int spool_pipeline(Arena *a, const Args *o)
{
    Node *ast;
    Program *prog;
    FlatSystem *fs;
    IndexResult *ir;
    Schedule *s;
    EmitOptions eo;
    StiffResult sr;

    ast = parse_file(a, o->file, NO_SPAN);        /* parse.c, lexer.l, parser.y */
    if (diag_errors()) return 1;
    if (o->dump & DUMP_AST) ast_dump(stdout, ast, 0);
    prog = sema_check(a, ast, o->file, o->include, o->ninclude);           /* sema.c, units.c */
    if (diag_errors()) return 1;
    fs = flat_build(a, prog);                     /* flatten.c, expr.c */
    if (diag_errors()) return 1;
    if (o->dump & DUMP_FLAT) flat_dump(stdout, fs);
    alias_eliminate(fs);                          /* alias.c */
    if (o->dump & DUMP_ALIAS) flat_dump(stdout, fs);
    ir = index_reduce(fs);                        /* index.c, blt.c */
    if (diag_errors()) return 1;
    if (o->dump & DUMP_INDEX) index_dump(stdout, fs, ir);
    s = sched_build(fs);                          /* schedule.c, blt.c */
    if (diag_errors()) return 1;
    if (!s) INTERNAL("sched_build failed without a diagnostic");
    index_check_starts(s);                        /* index.c: start values of the states it dropped */
    if (diag_errors()) return 1;
    if (o->dump & DUMP_BLT) sched_dump_blt(stdout, s);

    memset(&eo, 0, sizeof eo);
    eo.outdir = o->outdir;
    eo.step = o->step;
    eo.scheme = o->scheme;
    if (o->cmd == CMD_REPORT || (o->cmd == CMD_COMPILE && o->step_given) || (o->cmd == CMD_RUN && wants_rt(o))) {
        /* the real-time partition: a reference run, stiff.c, then the reduced system */
        if (driver_stiffness(a, s, o->file, o->step, o->horizon, o->input, &sr) != 0)
            return 1;
        int *group = stiff_groups(a, &sr);
        {   /* an annotated reduction whose quasi-steady equation is singular
               somewhere would divide by zero in the step: refused */
            int i;
            for (i = 0; i < sr.n; i++)
                if (group[i] == GROUP_REDUCED && sr.st[i].singular) {
                    const char *why = arena_printf(a, "quasi-steady equation singular at t = %.6g s", sr.st[i].singular_t);
                    group[i] = sr.st[i].group = GROUP_IMPLICIT;
                    sr.st[i].reason = arena_printf(a, "annotated @reduce, refused: %s", why);
                    if (o->cmd != CMD_REPORT)     /* report shows it in its table */
                        fprintf(stderr, "spool: warning: @reduce of '%s' refused: %s; it is integrated implicitly\n",
                                fs->vars[sr.st[i].var].name, why);
                }
        }
        eo.group = group;
        eo.rt = sched_build_rt(fs, s, eo.group);  /* schedule.c */
        if (diag_errors()) return 1;
    }

    if (o->cmd == CMD_REPORT) {
        stiff_report(stdout, s, &sr);
        index_summary(stdout, fs);                /* index.c: the states index reduction chose */
        report_reduced(s, &eo);                   /* as derived, before the parameter work moves out */
    }
    if (o->cmd != CMD_CHECK)
        sched_hoist_params(s, (Schedule *)eo.rt);  /* schedule.c: parameter work moves to _params_derive */

    if (eo.group && o->cmd != CMD_REPORT)
        check_pivots(a, s, &sr, &eo, 0);
    switch (o->cmd) {
    case CMD_COMPILE:                             /* emit.c */
        return driver_compile(s, &eo);
    case CMD_RUN:                                 /* emit.c, then cc and the simulator */
        return driver_build_and_run(s, &eo, o->sim, o->nsim);
    case CMD_REPORT:
        report_opcount(s, &eo);
        check_pivots(a, s, &sr, &eo, 1);
        return 0;
    default:                                      /* check */
        return 0;
    }
}

int main(int argc, char **argv)
{
    Arena *a = arena_new();
    Args o;
    int rc = args_parse(a, &o, argc, argv);

    if (rc < 0)
        rc = spool_pipeline(a, &o);
    if (fflush(stdout) != 0 || ferror(stdout)) {
        diag_plain_error("cannot write to standard output");
        rc = 1;
    }
    arena_free(a);
    diag_reset();
    return rc;
}
