/*
** table.c: result CSVs read fast for comparison: the file mapped into memory, each cell parsed
** in place (exact decimal fast path, strtod beyond it), every mistake reported as file:line:col.
*/
#define _POSIX_C_SOURCE 200809L
#define _DEFAULT_SOURCE                               /* madvise(MADV_HUGEPAGE) */
#include "compare.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

/* "path:line:col: error: message", the line and a caret under col (1-based;
   0: no caret), as diag prints for a model; kept in t->err until
   table_read prints it (two files read at once report in order). */
static void table_error(Table *t, const char *text, size_t len, long line, int col, const char *fmt, ...)
    PRINTF_LIKE(6, 7);
static void table_error(Table *t, const char *text, size_t len, long line, int col, const char *fmt, ...)
{
    va_list ap;
    size_t bol = 0, eol, n, used;
    long l;
    char msg[512];

    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    t->err = xmalloc(strlen(t->path) + sizeof msg + 2 * 170 + 64);
    used = (size_t)sprintf(t->err, "%s:%ld:%d: error: %s\n", t->path, line, col > 0 ? col : 1, msg);
    if (!text || col <= 0)
        return;
    for (l = 1; l < line && bol < len; bol++)     /* the start of the line */
        if (text[bol] == '\n')
            l++;
    for (eol = bol; eol < len && text[eol] != '\n' && text[eol] != '\r'; eol++)
        ;
    n = eol - bol;
    if (n == 0 || (size_t)col > n + 1)
        return;
    if (n > 160)                                  /* a long row: its start is enough */
        n = 160;
    if ((size_t)col > 160)
        return;
    sprintf(t->err + used, "    %.*s\n    %*s^\n", (int)n, text + bol, col - 1, "");
}

/* 10^0 .. 10^22 are exact doubles. */
static const double pow10_exact[] = {
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11,
    1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

/* A number from p (before end): decimal digits into a 64-bit mantissa; when
   it is below 2^53 and the power of ten at most 22, m*10^e (or m/10^-e) is
   one correctly rounded operation on exact operands (Clinger's fast path),
   the same double strtod gives. Everything else (more digits, nan, inf, hex)
   goes to strtod on a copy. Returns the end of the number, or NULL. */
static const char *num_parse(const char *p, const char *end, double *out)
{
    const char *s = p, *q, *f;
    unsigned long long m = 0;
    int neg = 0, nd, frac = 0, ex = 0, exneg = 0, e;

    if (p < end && (*p == '-' || *p == '+'))
        neg = *p++ == '-';
    for (q = p; q < end && (unsigned)(*q - '0') < 10; q++)
        m = m * 10 + (unsigned)(*q - '0');
    nd = (int)(q - p);
    if (q < end && *q == '.') {
        for (f = ++q; q < end && (unsigned)(*q - '0') < 10; q++)
            m = m * 10 + (unsigned)(*q - '0');
        frac = (int)(q - f);
        nd += frac;
    }
    if (nd == 0)
        goto slow;                                /* nan, inf, or not a number */
    if (q < end && (*q == 'e' || *q == 'E')) {
        const char *x = q + 1;
        if (x < end && (*x == '-' || *x == '+'))
            exneg = *x++ == '-';
        if (x == end || (unsigned)(*x - '0') >= 10)
            return NULL;
        for (; x < end && (unsigned)(*x - '0') < 10; x++)
            if (ex < 10000)
                ex = ex * 10 + (*x - '0');
        q = x;
    }
    e = (exneg ? -ex : ex) - frac;
    if (nd > 19 || m > (1ull << 53) || e < -22 || e > 22)
        goto slow;                                /* 19 digits cannot overflow 64 bits */
    *out = e >= 0 ? (double)m * pow10_exact[e] : (double)m / pow10_exact[-e];
    if (neg)
        *out = -*out;
    return q;
slow: {
        char buf[128], *stop;
        size_t n = 0;
        while (s + n < end && n < sizeof buf - 1 && s[n] != ',' && s[n] != '\n' && s[n] != '\r'
               && s[n] != ' ' && s[n] != '\t')
            n++;
        if (n == 0 || n == sizeof buf - 1)
            return NULL;
        memcpy(buf, s, n);
        buf[n] = '\0';
        *out = strtod(buf, &stop);
        if (stop == buf)
            return NULL;
        return s + (stop - buf);
    }
}

/* A large array (a column, an alignment) in 2 MB pages where the kernel offers
   them on request (transparent huge pages, "madvise"): a 1.9 M-row column
   then faults 8 times instead of 3700, a tenth of the reading's time. */
void *table_big(size_t bytes)
{
#ifdef MADV_HUGEPAGE
    if (bytes >= (size_t)4 << 20) {
        size_t page = (size_t)2 << 20, round = (bytes + page - 1) / page * page;
        void *p;
        if (posix_memalign(&p, page, round) == 0) {
            madvise(p, round, MADV_HUGEPAGE);
            return p;
        }
    }
#endif
    return xmalloc(bytes);
}

static void table_clear(Table *t)
{
    int j;
    for (j = 0; j < t->ncol; j++) {
        free(t->name ? t->name[j] : NULL);
        free(t->col ? t->col[j] : NULL);
    }
    free(t->name);
    free(t->col);
    t->name = NULL;
    t->col = NULL;
    t->ncol = 0;
    t->nrow = 0;
}

/* The header: names split at commas, trimmed; none empty, none twice, one
   of them "time". Returns the offset after the header line, or -1. */
static long table_header(Table *t, const char *z, size_t len)
{
    size_t i = 0, eol;
    int j, k, cap = 0;

    for (eol = 0; eol < len && z[eol] != '\n'; eol++)
        ;
    for (;;) {
        size_t a = i, b;
        while (a < eol && (z[a] == ' ' || z[a] == '\t'))
            a++;
        for (b = a; b < eol && z[b] != ','; b++)
            ;
        i = b;
        while (b > a && (z[b - 1] == ' ' || z[b - 1] == '\t' || z[b - 1] == '\r'))
            b--;
        if (b == a) {
            table_error(t, z, len, 1, (int)a + 1, "empty column name in the header");
            return -1;
        }
        if (t->ncol == cap) {
            cap = cap ? 2 * cap : 16;
            t->name = xrealloc(t->name, (size_t)cap * sizeof *t->name);
        }
        t->name[t->ncol] = xmalloc(b - a + 1);
        memcpy(t->name[t->ncol], z + a, b - a);
        t->name[t->ncol][b - a] = '\0';
        for (k = 0; k < t->ncol; k++)
            if (strcmp(t->name[k], t->name[t->ncol]) == 0) {
                table_error(t, z, len, 1, (int)a + 1, "column '%s' appears twice in the header", t->name[k]);
                t->ncol++;
                return -1;
            }
        t->ncol++;
        if (i >= eol)
            break;
        i++;                                      /* the comma */
    }
    t->tcol = -1;
    for (j = 0; j < t->ncol; j++)
        if (strcmp(t->name[j], "time") == 0)
            t->tcol = j;
    if (t->tcol < 0) {
        table_error(t, z, len, 1, 1, "no 'time' column in the header");
        return -1;
    }
    return eol < len ? (long)eol + 1 : (long)len;
}

/* The rows: ncol numbers each, time never decreasing. 0 or -1. */
static int table_rows(Table *t, const char *z, size_t len, size_t start)
{
    const char *p = z + start, *end = z + len;
    long line = 2, cap = 0;
    int j;
    double tprev = -INFINITY;

    t->col = calloc((size_t)t->ncol, sizeof *t->col);
    if (!t->col)
        INTERNAL("out of memory");
    {                                             /* the rows: at most the lines left, plus one unterminated */
        const char *z1 = z + start, *nl;
        cap = 1;
        while ((nl = memchr(z1, '\n', (size_t)(end - z1))) != NULL) {
            cap++;
            z1 = nl + 1;
        }
    }
    for (j = 0; j < t->ncol; j++)
        t->col[j] = table_big((size_t)cap * sizeof **t->col);
    while (p < end) {
        const char *bol = p;
        if (*p == '\n' || (*p == '\r' && p + 1 < end && p[1] == '\n')) {
            const char *q = p;                    /* blank lines may only end the file */
            while (q < end && (*q == '\n' || *q == '\r' || *q == ' ' || *q == '\t'))
                q++;
            if (q == end)
                break;
            table_error(t, z, len, line, 1, "empty line between rows");
            return -1;
        }
        if (t->nrow == cap) {
            cap *= 2;
            for (j = 0; j < t->ncol; j++)
                t->col[j] = xrealloc(t->col[j], (size_t)cap * sizeof **t->col);
        }
        for (j = 0; j < t->ncol; j++) {
            const char *q;
            double v;
            while (p < end && (*p == ' ' || *p == '\t'))
                p++;
            if (p == end || *p == ',' || *p == '\n' || *p == '\r') {
                if (p == end || *p != ',')
                    table_error(t, z, len, line, (int)(p - bol) + 1,
                                "row has %d cells, the header %d", j, t->ncol);
                else
                    table_error(t, z, len, line, (int)(p - bol) + 1, "empty cell (column '%s')", t->name[j]);
                return -1;
            }
            q = num_parse(p, end, &v);
            if (q) {
                while (q < end && (*q == ' ' || *q == '\t'))
                    q++;
                if (q < end && *q != ',' && *q != '\n' && *q != '\r')
                    q = NULL;
            }
            if (!q) {
                const char *w = p;
                while (w < end && *w != ',' && *w != '\n' && *w != '\r')
                    w++;
                table_error(t, z, len, line, (int)(p - bol) + 1, "cell '%.*s' (column '%s') is not a number",
                            (int)(w - p > 40 ? 40 : w - p), p, t->name[j]);
                return -1;
            }
            t->col[j][t->nrow] = v;
            p = q;
            if (j + 1 < t->ncol) {
                if (p == end || *p != ',') {
                    table_error(t, z, len, line, (int)(p - bol) + 1,
                                "row has %d cells, the header %d", j + 1, t->ncol);
                    return -1;
                }
                p++;
            }
        }
        if (p < end && *p == '\r')
            p++;
        if (p < end && *p != '\n') {
            table_error(t, z, len, line, (int)(p - bol) + 1, "row has more than the header's %d cells", t->ncol);
            return -1;
        }
        if (p < end)
            p++;
        {
            double tt = t->col[t->tcol][t->nrow];
            if (!isfinite(tt)) {
                table_error(t, z, len, line, 1, "time is not a finite number");
                return -1;
            }
            if (tt < tprev) {
                table_error(t, z, len, line, 1, "time %.10g is less than the time %.10g before it", tt, tprev);
                return -1;
            }
            tprev = tt;
        }
        t->nrow++;
        line++;
    }
    if (t->nrow == 0) {
        table_error(t, z, len, 2, 0, "no rows after the header");
        return -1;
    }
    return 0;
}

/* A message without a line, kept in t->err as table_error's. */
static void table_say(Table *t, const char *fmt, ...) PRINTF_LIKE(2, 3);
static void table_say(Table *t, const char *fmt, ...)
{
    va_list ap;
    t->err = xmalloc(strlen(t->path) + 600);
    va_start(ap, fmt);
    vsnprintf(t->err, strlen(t->path) + 600, fmt, ap);
    va_end(ap);
}

/* table_read without printing: the message stays in t->err. */
static int table_load(const char *path, Table *t)
{
    int fd;
    struct stat st;
    const char *z;
    size_t len;
    long start;
    int rc = CMP_BAD_INPUT;

    memset(t, 0, sizeof *t);
    t->path = path;
    fd = open(path, O_RDONLY);
    if (fd < 0 || fstat(fd, &st) != 0) {
        table_say(t, "spool: error: cannot read '%s': %s\n", path, strerror(errno));
            if (fd >= 0)
            close(fd);
        return CMP_BAD_INPUT;
    }
    if (!S_ISREG(st.st_mode) || st.st_size == 0) {
        table_say(t, "%s:1:1: error: %s\n", path, S_ISREG(st.st_mode) ? "empty file: expected a header line of signal names" : "not a regular file");
            close(fd);
        return CMP_BAD_INPUT;
    }
    len = (size_t)st.st_size;
#ifdef MAP_POPULATE
    z = mmap(NULL, len, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);   /* one fault for the file, not one a page */
#else
    z = mmap(NULL, len, PROT_READ, MAP_PRIVATE, fd, 0);
#endif
    close(fd);
    if (z == MAP_FAILED) {
        table_say(t, "spool: error: cannot map '%s': %s\n", path, strerror(errno));
            return CMP_BAD_INPUT;
    }
    posix_madvise((void *)z, len, POSIX_MADV_SEQUENTIAL);
    start = table_header(t, z, len);
    if (start >= 0 && table_rows(t, z, len, (size_t)start) == 0)
        rc = 0;
    munmap((void *)z, len);
    if (rc != 0)
        table_clear(t);
    return rc;
}

static void table_print_error(Table *t)
{
    if (t->err) {
        fputs(t->err, stderr);
        free(t->err);
        t->err = NULL;
    }
}

int table_read(const char *path, Table *t)
{
    int rc = table_load(path, t);
    table_print_error(t);
    return rc;
}

typedef struct TableJob {
    const char *path;
    Table *t;
    int rc;
} TableJob;

static void *table_job(void *arg)
{
    TableJob *j = arg;
    j->rc = table_load(j->path, j->t);
    return NULL;
}

int table_read_two(const char *path_a, Table *a, const char *path_b, Table *b)
{
    TableJob jb;
    pthread_t th;
    int ra, threaded;

    jb.path = path_b;
    jb.t = b;
    jb.rc = 0;
    threaded = pthread_create(&th, NULL, table_job, &jb) == 0;
    ra = table_load(path_a, a);
    if (threaded)
        pthread_join(th, NULL);
    else
        table_job(&jb);
    table_print_error(a);                         /* in the order of the command line */
    table_print_error(b);
    if (ra || jb.rc) {
        if (!ra) table_clear(a);
        if (!jb.rc) table_clear(b);
        return CMP_BAD_INPUT;
    }
    return 0;
}

void table_free(Table *t)
{
    table_clear(t);
    free(t->err);
    t->err = NULL;
}

int table_col(const Table *t, const char *name)
{
    int j;
    for (j = 0; j < t->ncol; j++)
        if (strcmp(t->name[j], name) == 0)
            return j;
    return -1;
}
