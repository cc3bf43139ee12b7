/*
** main.c: the spool command: the pipeline parse -> check -> flatten -> alias -> index ->
** schedule (BLT) -> emit (or fmu), stopping at the first stage with errors. Options are read in options.c;
** diff, plot and golden (which runs the pipeline first) compare results in compare/.
*/
#include "spoolc.h"
#include "compare.h"                              /* diff, plot, golden */

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* The pipeline: each stage reports through diag, and the next one runs only
   on a clean result. Dumps print as soon as their stage is done. */
static int spool_pipeline(Arena *a, const Args *o)
{
    Node *ast;
    Program *prog;
    FlatSystem *fs;
    IndexResult *ir;
    Schedule *s;
    EmitOptions eo;
    StiffResult sr;
    Verification ver;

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
    if (o->cmd == CMD_REPORT || (o->cmd == CMD_COMPILE && o->step_given) || (o->cmd == CMD_RUN && o->solver_rt) ||
        o->cmd == CMD_FMU || o->cmd == CMD_RT) {
        /* the real-time partition: a reference run, stiff.c, then the reduced system */
        if (driver_stiffness(a, s, o->file, o->step, o->horizon, o->input, &sr) != 0)
            return 1;
        eo.group = stiff_groups(a, fs, &sr, o->cmd != CMD_REPORT);   /* stiff.c: the groups, refused @reduce */
        eo.rr_bound = stiff_rr_bound(&sr, eo.group);   /* stiff.c: NAME_step's validity indicator */
        eo.rt = sched_build_rt(fs, s, eo.group);  /* schedule.c */
        if (diag_errors()) return 1;
        eo.plan = rtplan_build(a, s, &eo);        /* rtplan.c: blocks, pivot order, LU of NAME_step */
        ver.tol = o->verify_tol;
        ver.strict = o->verify_strict;
        if (!o->no_verify && verify_step(a, fs, s, &eo, o->file, o->horizon, o->input, &ver) != 0)   /* verify.c */
            return 1;
        if (!o->no_verify && o->cmd != CMD_REPORT && verify_exceeds(&ver)) {
            verify_print(stderr, a, &ver, o->step, 0);
            if (ver.strict)
                return 1;                         /* compile writes nothing, run runs nothing */
        }
    }

    if (o->cmd == CMD_REPORT) {
        stiff_report(stdout, s, &sr);
        index_summary(stdout, fs);                /* index.c: the states index reduction chose */
        report_reduced(s, &eo);                   /* as derived, before the parameter work moves out */
    }
    if (o->cmd != CMD_CHECK)
        sched_hoist_params(s, (Schedule *)eo.rt);  /* schedule.c: parameter work moves to _params_derive */

    if (eo.group && o->cmd != CMD_REPORT)
        report_pivots(a, s, &sr, &eo, 0);
    switch (o->cmd) {
    case CMD_COMPILE:                             /* emit.c */
        return driver_compile(s, &eo);
    case CMD_FMU:                                 /* fmu.c: emit.c, cc, libzip */
        return fmu_export(s, &eo, o->output);
    case CMD_RUN:                                 /* emit.c, then cc and the simulator */
        return driver_build_and_run(s, &eo, o->sim, o->nsim);
    case CMD_RT:                                  /* emit.c, then cc and the real-time runner */
        return driver_rt(s, &eo, o->outdir, o->sim, o->nsim);
    case CMD_REPORT:
        report_opcount(s, &eo);
        report_pivots(a, s, &sr, &eo, 1);
        if (!o->no_verify)
            verify_print(stdout, a, &ver, o->step, 1);
        return ver.strict && verify_exceeds(&ver);
    default:                                      /* check */
        return 0;
    }
}

int main(int argc, char **argv)
{
    Arena *a = arena_new();
    Args o;
    int rc = opt_parse(a, &o, argc, argv);

    if (rc == 1 && o.cmd >= CMD_DIFF)
        rc = CMP_BAD_INPUT;                       /* diff's 1 means a signal failed */

    if (rc < 0 && o.cmd == CMD_DIFF)
        rc = cmp_diff(a, &o);                     /* compare/: no model involved */
    else if (rc < 0 && o.cmd == CMD_PLOT)
        rc = cmp_plot(a, &o);
    else if (rc < 0 && o.cmd == CMD_GOLDEN)
        rc = cmp_golden(a, &o, spool_pipeline);   /* the pipeline as for run, then diff */
    else if (rc < 0)
        rc = spool_pipeline(a, &o);
    if (driver_signalled() && rc != 0)
        rc = 128 + driver_signalled();            /* driver.c stopped its children and cleaned up */
    if (fflush(stdout) != 0 || ferror(stdout)) {
        diag_plain_error("cannot write to standard output");
        rc = 1;
    }
    arena_free(a);
    diag_reset();
    return rc;
}
