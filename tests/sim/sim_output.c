/*
** sim_output.c: the result CSV is written atomically (a failed run leaves no file, or the old one
** untouched) and its header is time, then the outputs, or with --all every state too.
*/
#define _POSIX_C_SOURCE 200809L
#include "simcheck.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAXSIG 64

/* Names of one section of `spool run FILE --list` ("states (2):" then one indented line each). */
static int list_section(const char *listing, const char *section, char names[][64])
{
    const char *z = strstr(listing, section);
    int n, i;
    if (!z || sscanf(z + strlen(section), " (%d):", &n) != 1 || n > MAXSIG)
        return -1;
    z = strchr(z, '\n');
    for (i = 0; i < n && z; i++) {
        if (sscanf(z + 1, " %63s", names[i]) != 1)
            return -1;
        z = strchr(z + 1, '\n');
    }
    return i == n ? n : -1;
}

/* The header line of a CSV file (caller frees), without its newline. */
static char *header_of(const char *path)
{
    char *z = sc_slurp(path), *nl;
    if (z && (nl = strchr(z, '\n')))
        *nl = '\0';
    return z;
}

/* Is name one of the comma-separated cells of header? */
static int has_cell(const char *header, const char *name)
{
    size_t n = strlen(name);
    const char *z = header;
    for (;;) {
        if (strncmp(z, name, n) == 0 && (z[n] == ',' || z[n] == '\0'))
            return 1;
        if (!(z = strchr(z, ',')))
            return 0;
        z++;
    }
}

/* Headers of one model: default run gives exactly time,<outputs>; --all has every state and
   output; both runs leave no temporary beside the result. */
static void check_headers(const char *tag, const char *model)
{
    char states[MAXSIG][64], outputs[MAXSIG][64], expect[8192], f_list[96], f_out[96], f_all[96], pre[96];
    char *listing, *h;
    int ns, no, i, rc, ok;

    snprintf(f_list, sizeof f_list, "%s.list", tag);
    snprintf(f_out, sizeof f_out, "%s.csv", tag);
    snprintf(f_all, sizeof f_all, "%s.all.csv", tag);
    {
        const char *a[] = { model, "--list", NULL };
        rc = sc_run(f_list, NULL, a);
    }
    listing = sc_slurp(sc_tmp(f_list));
    ns = listing ? list_section(listing, "states", states) : -1;
    no = listing ? list_section(listing, "outputs", outputs) : -1;
    free(listing);
    if (!sc_check(rc == 0 && ns > 0 && no > 0, "%s: --list names %d states and %d outputs", tag, ns, no))
        return;

    {
        const char *a[] = { model, "--stop", "0.01", "--sample", "0.005", "--output", f_out, NULL };
        rc = sc_run(NULL, NULL, a);
    }
    strcpy(expect, "time");
    for (i = 0; i < no; i++)
        snprintf(expect + strlen(expect), sizeof expect - strlen(expect), ",%s", outputs[i]);
    h = header_of(sc_tmp(f_out));
    sc_check(rc == 0 && h && strcmp(h, expect) == 0, "%s: header '%s' (expected '%s')", tag, h ? h : "(no file)", expect);
    free(h);

    {
        const char *a[] = { model, "--stop", "0.01", "--sample", "0.005", "--all", "--output", f_all, NULL };
        rc = sc_run(NULL, NULL, a);
    }
    h = header_of(sc_tmp(f_all));
    ok = rc == 0 && h && strncmp(h, "time,", 5) == 0;
    for (i = 0; ok && i < ns; i++)
        ok = has_cell(h, states[i]);
    for (i = 0; ok && i < no; i++)
        ok = has_cell(h, outputs[i]);
    sc_check(ok, "%s: --all header '%s' holds time, all %d states and all %d outputs", tag, h ? h : "(no file)", ns, no);
    free(h);
    snprintf(pre, sizeof pre, "%s.csv.", tag);
    sc_check(sc_count_prefix(pre) == 0, "%s: no temporary %s* left behind", tag, pre);
    snprintf(pre, sizeof pre, "%s.all.csv.", tag);
    sc_check(sc_count_prefix(pre) == 0, "%s: no temporary %s* left behind", tag, pre);
}

/* A failing run: exit 1, an error, and out either absent or (if it held old) unchanged. */
static void check_failure(const char *what, const char *const *args, const char *out, const char *old)
{
    char err[96], pre[96];
    char *msg, *now;
    int rc;

    snprintf(err, sizeof err, "stderr-%s.txt", out);  /* not out.*: that is the temporaries */
    snprintf(pre, sizeof pre, "%s.", out);
    if (old && sc_write(sc_tmp(out), old) != 0) {
        sc_check(0, "%s: write %s", what, out);
        return;
    }
    rc = sc_run(NULL, err, args);
    msg = sc_slurp(sc_tmp(err));
    if (msg)
        printf("  stderr: %s", msg);
    sc_check(rc == 1 && msg && strstr(msg, "spool: error:"), "%s: exit 1 with a 'spool: error:' message (got %d)", what, rc);
    free(msg);
    if (old) {
        now = sc_slurp(sc_tmp(out));
        sc_check(now && strcmp(now, old) == 0, "%s: the existing %s is left as it was", what, out);
        free(now);
    } else {
        sc_check(!sc_exists(sc_tmp(out)), "%s: no result file %s", what, out);
    }
    sc_check(sc_count_prefix(pre) == 0, "%s: no temporary %s* left behind", what, pre);
}

int main(int argc, char **argv)
{
    sc_init(argc, argv, "output");
    {
        const char *ms = sc_src("examples/mass_spring.spool");
        /* fails before the simulation starts */
        const char *bad_set[] = { ms, "--set", "no_such_parameter=3", "--output", "badset.csv", NULL };
        /* fails after rows were written: Euler at h = 0.5 s on wn = 20 rad/s grows |1 + lambda h| ~ 10
           per step and overflows near t = 155 s; by then some 300 rows are in the temporary file */
        const char *diverge[] = { ms, "--solver", "euler", "--step", "0.5", "--stop", "1000", "--sample", "0.5",
                                  "--output", "diverge.csv", NULL };
        const char *diverge_old[] = { ms, "--solver", "euler", "--step", "0.5", "--stop", "1000", "--sample", "0.5",
                                      "--output", "kept.csv", NULL };
        check_failure("bad --set name", bad_set, "badset.csv", NULL);
        check_failure("diverging run", diverge, "diverge.csv", NULL);
        check_failure("diverging run over an existing file", diverge_old, "kept.csv", "time,old\n0,1\n");
    }
    check_headers("mass_spring", sc_src("examples/mass_spring.spool"));
    check_headers("orifice_drain", sc_src("examples/orifice_drain.spool"));
    return sc_finish();
}
