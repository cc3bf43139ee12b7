/*
** pipeline.h: the compiler's stages for the unit tests that need a schedule (test_stiff.c,
** test_verify.c): parse -> check -> flatten -> alias -> index -> schedule, as spool_pipeline
** runs them, or NULL with the diagnostics on stderr. Include after spoolc.h.
*/
#ifndef PIPELINE_H
#define PIPELINE_H

static const Schedule *unit_schedule(Arena *a, const char *src)
{
    Node *ast = parse_string(a, "test.spool", src);
    Program *prog;
    FlatSystem *fs;
    if (diag_errors())
        return NULL;
    prog = sema_check(a, ast, "test.spool", NULL, 0);
    if (diag_errors() || !prog)
        return NULL;
    fs = flat_build(a, prog);
    if (diag_errors() || !fs)
        return NULL;
    alias_eliminate(fs);
    index_reduce(fs);
    if (diag_errors())
        return NULL;
    return sched_build(fs);
}

#endif
