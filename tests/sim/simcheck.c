/*
** simcheck.c: run `spool run` from a check program, read the CSV it writes, count the checks.
** Everything a check writes goes to one mkdtemp directory, removed when all checks pass.
*/
#define _XOPEN_SOURCE 700              /* realpath, mkdtemp, getline */
#include "simcheck.h"
#include "compare.h"                              /* table_read: the CSV reader of spool diff */

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

static const char *g_spool, *g_src;
static char g_tmp[1024];
static int g_pass, g_fail;

/* ------------------------------------------------------------- CSV */

/* A result CSV through compare/table.c, the reader spool diff uses (its
   messages: file:line:col on stderr), copied into the row-major Csv. */
int csv_read(const char *path, Csv *c)
{
    Table t;
    long i;
    int j;

    memset(c, 0, sizeof *c);
    if (table_read(path, &t) != 0)
        return 1;
    c->ncol = t.ncol;
    c->nrow = (int)t.nrow;
    c->name = calloc((size_t)t.ncol, sizeof *c->name);
    c->v = malloc((size_t)t.nrow * (size_t)t.ncol * sizeof *c->v);
    if (!c->name || !c->v) {
        table_free(&t);
        csv_free(c);
        return 1;
    }
    for (j = 0; j < t.ncol; j++) {
        c->name[j] = malloc(strlen(t.name[j]) + 1);
        if (c->name[j])
            strcpy(c->name[j], t.name[j]);
        for (i = 0; i < t.nrow; i++)
            c->v[(size_t)i * (size_t)t.ncol + (size_t)j] = t.col[j][i];
    }
    table_free(&t);
    return 0;
}

int csv_col(const Csv *c, const char *name)
{
    int i;
    for (i = 0; i < c->ncol; i++)
        if (strcmp(c->name[i], name) == 0)
            return i;
    sc_check(0, "column '%s' in the CSV header", name);
    return -1;
}

double csv_at(const Csv *c, int row, int col)
{
    return c->v[(size_t)row * (size_t)c->ncol + (size_t)col];
}

void csv_free(Csv *c)
{
    int i;
    for (i = 0; c->name && i < c->ncol; i++)
        free(c->name[i]);
    free(c->name);
    free(c->v);
    memset(c, 0, sizeof *c);
}

/* ------------------------------------------------------------- files and runs */

void sc_init(int argc, char **argv, const char *name)
{
    const char *base = getenv("TMPDIR");
    if (argc < 3) {
        fprintf(stderr, "usage: %s SPOOL SOURCE_DIR\n", argv[0]);
        exit(2);
    }
    /* absolute, since runs happen inside the temporary directory */
    g_spool = realpath(argv[1], NULL);
    g_src = realpath(argv[2], NULL);
    if (!g_spool || !g_src) {
        fprintf(stderr, "%s: %s: %s\n", argv[0], g_spool ? argv[2] : argv[1], strerror(errno));
        exit(2);
    }
    snprintf(g_tmp, sizeof g_tmp, "%s/spool-%s-XXXXXX", base && *base ? base : "/tmp", name);
    if (!mkdtemp(g_tmp)) {
        fprintf(stderr, "%s: mkdtemp %s: %s\n", argv[0], g_tmp, strerror(errno));
        exit(2);
    }
    printf("%s: spool %s, sources %s, output in %s\n", name, g_spool, g_src, g_tmp);
}

const char *sc_spool(void) { return g_spool; }
const char *sc_srcdir(void) { return g_src; }
const char *sc_tmpdir(void) { return g_tmp; }

static const char *rotate(const char *dir, const char *name)
{
    static char buf[8][4096];  /* > g_tmp + NAME_MAX */
    static int k;
    char *b = buf[k++ & 7];
    snprintf(b, sizeof buf[0], "%s/%s", dir, name);
    return b;
}

const char *sc_tmp(const char *name) { return rotate(g_tmp, name); }
const char *sc_src(const char *rel) { return rotate(g_src, rel); }

static int redirect(const char *path, int fd)
{
    int f = open(path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (f < 0)
        return -1;
    if (dup2(f, fd) < 0)
        return -1;
    close(f);
    return 0;
}

int sc_run(const char *stdout_name, const char *stderr_name, const char *const *args)
{
    const char *argv[64];
    int n = 0, status;
    pid_t pid;

    argv[n++] = g_spool;
    argv[n++] = "run";
    printf("  $ spool run");
    for (; *args && n < 62; args++) {
        argv[n++] = *args;
        printf(" %s", *args);
    }
    argv[n++] = "--no-progress";
    argv[n] = NULL;
    printf("\n");
    fflush(stdout);

    pid = fork();
    if (pid < 0) {
        printf("  fork: %s\n", strerror(errno));
        return -1;
    }
    if (pid == 0) {
        /* the child writes nothing into the source tree: run it in the temporary directory */
        if (chdir(g_tmp) != 0
            || redirect(stdout_name ? sc_tmp(stdout_name) : "/dev/null", 1) != 0
            || redirect(sc_tmp(stderr_name ? stderr_name : "stderr.txt"), 2) != 0)
            _exit(126);
        execv(g_spool, (char *const *)argv);
        _exit(127);
    }
    while (waitpid(pid, &status, 0) < 0)
        if (errno != EINTR)
            return -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

char *sc_slurp(const char *path)
{
    FILE *f = fopen(path, "rb");
    char *z = NULL;
    size_t n = 0, cap = 0, got;
    if (!f)
        return NULL;
    do {
        if (n + 4096 + 1 > cap) {
            char *nz = realloc(z, cap = 2 * cap + 4096 + 1);
            if (!nz) {
                free(z);
                fclose(f);
                return NULL;
            }
            z = nz;
        }
        got = fread(z + n, 1, 4096, f);
        n += got;
    } while (got > 0);
    z[n] = '\0';
    fclose(f);
    return z;
}

int sc_exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0;
}

int sc_write(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    int bad;
    if (!f)
        return 1;
    bad = fputs(text, f) < 0;
    bad |= fclose(f) != 0;
    return bad;
}

int sc_count_prefix(const char *prefix)
{
    DIR *d = opendir(g_tmp);
    struct dirent *e;
    int n = 0;
    if (!d)
        return -1;
    while ((e = readdir(d)) != NULL)
        n += strncmp(e->d_name, prefix, strlen(prefix)) == 0;
    closedir(d);
    return n;
}

/* ------------------------------------------------------------- counting */

int sc_check(int ok, const char *fmt, ...)
{
    va_list ap;
    printf("  %s: ", ok ? "PASS" : "FAIL");
    va_start(ap, fmt);
    vprintf(fmt, ap);
    va_end(ap);
    printf("\n");
    if (ok)
        g_pass++;
    else
        g_fail++;
    return ok;
}

static void remove_tmpdir(void)
{
    DIR *d = opendir(g_tmp);
    struct dirent *e;
    if (!d)
        return;
    while ((e = readdir(d)) != NULL)
        if (strcmp(e->d_name, ".") != 0 && strcmp(e->d_name, "..") != 0)
            remove(sc_tmp(e->d_name));
    closedir(d);
    rmdir(g_tmp);
}

int sc_finish(void)
{
    printf("%d passed, %d failed\n", g_pass, g_fail);
    if (g_fail == 0 && g_pass > 0)
        remove_tmpdir();
    else
        printf("(outputs kept in %s)\n", g_tmp);
    return g_fail == 0 && g_pass > 0 ? 0 : 1;
}

double sc_relerr(double a, double b)
{
    return b == 0 ? fabs(a - b) : fabs(a - b) / fabs(b);
}
