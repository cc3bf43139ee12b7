/*
** harness.c: scratch files, spool_main with captured stderr, and CSV read-back for the runtime tests.
** Test code: a few static buffers are fine here, the runtime itself keeps none.
*/
#define _POSIX_C_SOURCE 200809L
#include "harness.h"
#include "compare.h"                              /* table_read: the CSV reader of spool diff */

#include <dirent.h>
#include <fcntl.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static char scratch_dir[512];
static char err_buf[16384];
const char *err = err_buf;

const char *scratch(void)
{
    if (!scratch_dir[0]) {
        const char *tmp = getenv("TMPDIR");
        snprintf(scratch_dir, sizeof scratch_dir, "%s/spoolrt-test.XXXXXX", tmp && *tmp ? tmp : "/tmp");
        if (!mkdtemp(scratch_dir)) {
            perror("mkdtemp");
            exit(2);
        }
    }
    return scratch_dir;
}

const char *spath(const char *name)
{
    static char ring[64][600];
    static int next;
    char *p = ring[next++ % 64];
    int n = snprintf(p, sizeof ring[0], "%s/%s", scratch(), name);
    if (n < 0 || (size_t)n >= sizeof ring[0]) {   /* a cut path would name another file */
        fprintf(stderr, "spath: '%s/%s' is longer than %zu bytes\n", scratch(), name, sizeof ring[0] - 1);
        exit(2);
    }
    return p;
}

void write_file(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    if (!f || fputs(text, f) == EOF || fclose(f) != 0) {
        perror(path);
        exit(2);
    }
}

int file_exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0;
}

int count_files(const char *prefix)
{
    DIR *dir = opendir(scratch());
    struct dirent *e;
    int n = 0;
    if (!dir)
        return -1;
    while ((e = readdir(dir)) != NULL)
        if (strncmp(e->d_name, prefix, strlen(prefix)) == 0)
            n++;
    closedir(dir);
    return n;
}

void remove_scratch(void)
{
    DIR *dir;
    struct dirent *e;
    if (!scratch_dir[0] || getenv("SPOOL_TEST_KEEP"))
        return;
    dir = opendir(scratch_dir);
    if (dir) {
        while ((e = readdir(dir)) != NULL)
            if (strcmp(e->d_name, ".") != 0 && strcmp(e->d_name, "..") != 0)
                remove(spath(e->d_name));
        closedir(dir);
    }
    rmdir(scratch_dir);
}

int run(const SpoolModel *m, const char *fmt, ...)
{
    static char errpath[600];
    char line[4096], *argv[128], *tok;
    int argc = 0, rc, saved, fd;
    FILE *f;
    size_t n;
    va_list ap;

    va_start(ap, fmt);
    vsnprintf(line, sizeof line, fmt, ap);
    va_end(ap);
    argv[argc++] = (char *)m->name;
    for (tok = strtok(line, " "); tok && argc < 127; tok = strtok(NULL, " "))
        argv[argc++] = tok;
    argv[argc] = NULL;

    snprintf(errpath, sizeof errpath, "%s/stderr.txt", scratch());  /* not spath: its ring holds the caller's names */
    fflush(stderr);
    saved = dup(STDERR_FILENO);
    fd = open(errpath, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (saved < 0 || fd < 0) {
        perror("capturing stderr");
        exit(2);
    }
    dup2(fd, STDERR_FILENO);
    close(fd);
    rc = spool_main(m, argc, argv);
    fflush(stderr);
    dup2(saved, STDERR_FILENO);
    close(saved);

    err_buf[0] = '\0';
    f = fopen(errpath, "r");
    if (f) {
        n = fread(err_buf, 1, sizeof err_buf - 1, f);
        err_buf[n] = '\0';
        fclose(f);
    }
    if (getenv("SPOOL_TEST_VERBOSE")) {
        int i;
        printf("$");
        for (i = 0; i < argc; i++)
            printf(" %s", argv[i]);
        printf("\n%s[exit %d]\n", err_buf, rc);
    }
    return rc;
}

/* A result CSV through compare/table.c, the reader spool diff uses (its
   messages: file:line:col on stderr), copied into the row-major Csv. */
int csv_read(Csv *c, const char *path)
{
    Table t;
    long i;
    int j;

    memset(c, 0, sizeof *c);
    if (table_read(path, &t) != 0)
        return -1;
    c->ncol = t.ncol;
    c->nrow = (int)t.nrow;
    c->name = calloc((size_t)t.ncol, sizeof *c->name);
    c->v = malloc((size_t)t.nrow * (size_t)t.ncol * sizeof *c->v);
    if (!c->name || !c->v) {
        table_free(&t);
        csv_free(c);
        return -1;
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

void csv_free(Csv *c)
{
    int i;
    for (i = 0; i < c->ncol; i++)
        free(c->name[i]);
    free(c->name);
    free(c->v);
    memset(c, 0, sizeof *c);
}

int csv_col(const Csv *c, const char *name)
{
    int i;
    for (i = 0; i < c->ncol; i++)
        if (strcmp(c->name[i], name) == 0)
            return i;
    return -1;
}
