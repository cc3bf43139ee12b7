/*
** csv.c: the runtime's CSV input tables and atomically written results (CSV, --jacobians).
** Inputs are matched to the model by column name and interpolated linearly in time.
*/
#define _POSIX_C_SOURCE 200809L
#define _XOPEN_SOURCE 700                        /* realpath */
#include "spoolrt.h"

#include <errno.h>
#include <float.h>
#include <math.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <unistd.h>

/* ------------------------------------------------------------- reading */

/* The cells of one line, split in place. */
typedef struct Cells {
    char **z;
    int n, cap;
} Cells;

static int is_blank(int c)
{
    return c == ' ' || c == '\t' || c == '\r' || c == '\n';
}

static char *trim(char *z)
{
    char *end;
    while (is_blank((unsigned char)*z))
        z++;
    end = z + strlen(z);
    while (end > z && is_blank((unsigned char)end[-1]))
        *--end = '\0';
    return z;
}

static int line_is_blank(const char *z)
{
    for (; *z; z++)
        if (!is_blank((unsigned char)*z))
            return 0;
    return 1;
}

/* Split line at commas into trimmed cells. Returns 0, or -1 out of memory. */
static int split(char *line, Cells *c)
{
    char *z = line;
    c->n = 0;
    for (;;) {
        char *comma = strchr(z, ',');
        if (comma)
            *comma = '\0';
        if (c->n == c->cap) {
            int cap = c->cap ? 2 * c->cap : 16;
            char **nz = realloc(c->z, (size_t)cap * sizeof *nz);
            if (!nz)
                return -1;
            c->z = nz;
            c->cap = cap;
        }
        c->z[c->n++] = trim(z);
        if (!comma)
            return 0;
        z = comma + 1;
    }
}

/* A header cell may be quoted: "piston.x" */
static char *unquote(char *z)
{
    size_t n = strlen(z);
    if (n >= 2 && z[0] == '"' && z[n - 1] == '"') {
        z[n - 1] = '\0';
        return z + 1;
    }
    return z;
}

/* A whole cell as a finite number. */
static int parse_number(const char *z, double *v)
{
    char *end;
    if (!*z)
        return -1;
    errno = 0;
    *v = strtod(z, &end);
    if (*end != '\0' || !isfinite(*v))
        return -1;
    return 0;
}

/* Header: time, then one column per signal. Fills tab->ncol and tab->col. */
static int read_header(SpoolTable *tab, const SpoolModel *m, Cells *c)
{
    const char *path = tab->path;
    int i, j, k;

    for (j = 0; j < c->n; j++) {
        c->z[j] = unquote(c->z[j]);
        if (!*c->z[j]) {
            spool_error("%s:1: column %d of the header has no name", path, j + 1);
            return 1;
        }
    }
    if (strcmp(c->z[0], "time") != 0) {
        spool_error("%s:1: the first column must be 'time', not '%s'", path, c->z[0]);
        return 1;
    }
    for (j = 1; j < c->n; j++)
        for (k = 0; k < j; k++)
            if (strcmp(c->z[j], c->z[k]) == 0) {
                spool_error("%s:1: column '%s' appears twice (columns %d and %d)",
                            path, c->z[j], k + 1, j + 1);
                return 1;
            }

    tab->ncol = c->n - 1;
    for (i = 0; i < m->n_u; i++)
        tab->col[i] = -1;
    for (j = 1; j < c->n; j++) {
        for (i = 0; i < m->n_u; i++)
            if (strcmp(m->inputs[i].name, c->z[j]) == 0)
                break;
        if (i < m->n_u)
            tab->col[i] = j - 1;
        else
            spool_warning("%s:1: column '%s' is not an input of model '%s'; it is ignored",
                          path, c->z[j], m->name);
    }
    /* a file given for the inputs must give all of them: a misspelt column
       silently replaced by a default would be a wrong run (defaults apply
       only when no input file is given) */
    for (i = 0; i < m->n_u; i++)
        if (tab->col[i] < 0) {
            if (!m->inputs[i].doc || !m->inputs[i].doc[0])
                spool_error("%s:1: no column for input '%s', which has no default", path, m->inputs[i].name);
            else
                spool_error("%s:1: no column for input '%s' of model '%s'", path, m->inputs[i].name, m->name);
            return 1;
        }
    return 0;
}

/* Append one data row; checks cell count, numbers and increasing time. */
static int read_row(SpoolTable *tab, Cells *c, long ln, int *cap)
{
    const char *path = tab->path;
    int j;
    double v;

    if (c->n != tab->ncol + 1) {
        spool_error("%s:%ld: %d cell%s, but the header has %d", path, ln, c->n,
                    c->n == 1 ? "" : "s", tab->ncol + 1);
        return 1;
    }
    if (tab->nrow == *cap) {
        int ncap = *cap ? 2 * *cap : 64;
        double *nt = realloc(tab->time, (size_t)ncap * sizeof *nt);
        double *nv;
        if (!nt)
            goto oom;
        tab->time = nt;
        nv = realloc(tab->val, (size_t)ncap * (size_t)(tab->ncol ? tab->ncol : 1) * sizeof *nv);
        if (!nv)
            goto oom;
        tab->val = nv;
        *cap = ncap;
    }
    for (j = 0; j < c->n; j++) {
        if (parse_number(c->z[j], &v) != 0) {
            spool_error("%s:%ld: cell %d: '%s' is not a number", path, ln, j + 1, c->z[j]);
            return 1;
        }
        if (j == 0)
            tab->time[tab->nrow] = v;
        else
            tab->val[(size_t)tab->nrow * (size_t)tab->ncol + (size_t)(j - 1)] = v;
    }
    if (tab->nrow > 0 && !(tab->time[tab->nrow] > tab->time[tab->nrow - 1])) {
        spool_error("%s:%ld: time %.10g is not greater than the time %.10g before it",
                    path, ln, tab->time[tab->nrow], tab->time[tab->nrow - 1]);
        return 1;
    }
    tab->nrow++;
    return 0;
oom:
    spool_error("%s:%ld: out of memory", path, ln);
    return 1;
}

int spool_table_read(SpoolTable *tab, const SpoolModel *m, const char *path)
{
    FILE *f = NULL;
    char *line = NULL;
    size_t linecap = 0;
    Cells c = { NULL, 0, 0 };
    long ln = 0;
    ssize_t got;
    int cap = 0, rc = 1, have_header = 0;

    memset(tab, 0, sizeof *tab);
    tab->path = path;
    tab->col = malloc((size_t)(m->n_u ? m->n_u : 1) * sizeof *tab->col);
    if (!tab->col) {
        spool_error("%s: out of memory", path);
        return 1;
    }
    f = fopen(path, "r");
    if (!f) {
        spool_error("%s: cannot open input: %s", path, strerror(errno));
        goto done;
    }
    while ((got = getline(&line, &linecap, f)) != -1) {
        ln++;
        /* a NUL byte would end the cell early ("16\0 00" read as 16) */
        if (strlen(line) != (size_t)got) {
            spool_error("%s:%ld: a NUL byte at column %d; the file is not a text CSV", path, ln,
                        (int)strlen(line) + 1);
            goto done;
        }
        if (!have_header) {
            if (line_is_blank(line)) {
                spool_error("%s:%ld: expected a header line of signal names, found an empty line", path, ln);
                goto done;
            }
            /* a spreadsheet's UTF-8 byte order mark is not part of 'time' */
            if (strncmp(line, "\xEF\xBB\xBF", 3) == 0)
                memmove(line, line + 3, strlen(line + 3) + 1);
            if (split(line, &c) != 0) {
                spool_error("%s:%ld: out of memory", path, ln);
                goto done;
            }
            if (read_header(tab, m, &c) != 0)
                goto done;
            have_header = 1;
            continue;
        }
        if (line_is_blank(line))
            continue;                               /* blank lines, e.g. at the end, carry no data */
        if (split(line, &c) != 0) {
            spool_error("%s:%ld: out of memory", path, ln);
            goto done;
        }
        if (read_row(tab, &c, ln, &cap) != 0)
            goto done;
    }
    if (ferror(f)) {
        spool_error("%s:%ld: read error: %s", path, ln + 1, strerror(errno));
        goto done;
    }
    if (!have_header) {
        spool_error("%s:1: no header line (the file is empty)", path);
        goto done;
    }
    if (tab->nrow == 0) {
        spool_error("%s:%ld: the header is not followed by any data row", path, ln);
        goto done;
    }
    rc = 0;
done:
    free(c.z);
    free(line);
    if (f)
        fclose(f);
    if (rc != 0)
        spool_table_free(tab);
    return rc;
}

void spool_table_eval(const SpoolTable *tab, int n_u, double t, double *u)
{
    const double *T = tab->time;
    int n = tab->nrow, lo, hi, i;
    double a;

    /* find lo with T[lo] <= t < T[lo+1]; outside [T[0], T[n-1]] clamp */
    if (t <= T[0]) {
        lo = 0;
        a = 0;
    } else if (t >= T[n - 1]) {
        lo = n - 1;
        a = 0;
    } else {
        lo = 0;
        hi = n - 1;                                 /* invariant: T[lo] <= t < T[hi] */
        while (hi - lo > 1) {
            int mid = lo + (hi - lo) / 2;
            if (T[mid] <= t)
                lo = mid;
            else
                hi = mid;
        }
        a = (t - T[lo]) / (T[lo + 1] - T[lo]);
    }
    for (i = 0; i < n_u; i++) {
        int j = tab->col[i];
        const double *v0;
        if (j < 0)
            continue;
        v0 = tab->val + (size_t)lo * (size_t)tab->ncol + (size_t)j;
        u[i] = a == 0 ? v0[0] : v0[0] + a * (v0[tab->ncol] - v0[0]);
    }
}

void spool_table_free(SpoolTable *tab)
{
    free(tab->time);
    free(tab->val);
    free(tab->col);
    tab->time = tab->val = NULL;
    tab->col = NULL;
    tab->nrow = tab->ncol = 0;
}

/* ------------------------------------------------------------- writing */

/*
** Temporary files in progress, for the signal handler: SIGINT, SIGTERM or
** SIGHUP removes them (unlink is async-signal-safe) and the process then
** dies of the signal, so a simulator stopped by a signal (or by spool, its
** parent) never renames a result into place and its parent sees 128+signal.
** The one piece of process state of libspoolrt; at most MAX_TEMPS at once.
*/
enum { MAX_TEMPS = 4 };
static char *volatile temps[MAX_TEMPS];
static volatile sig_atomic_t stopped;

static void on_stop_signal(int sig)
{
    int i;
    stopped = 1;
    for (i = 0; i < MAX_TEMPS; i++)
        if (temps[i])
            unlink(temps[i]);
    signal(sig, SIG_DFL);
    raise(sig);
}

void spool_writer_signals(void)
{
    static const int sigs[] = { SIGINT, SIGTERM, SIGHUP };
    struct sigaction sa, old;
    size_t i;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_stop_signal;
    sigfillset(&sa.sa_mask);
    for (i = 0; i < sizeof sigs / sizeof sigs[0]; i++)
        if (sigaction(sigs[i], NULL, &old) == 0 && old.sa_handler != SIG_IGN)   /* nohup stays nohup */
            sigaction(sigs[i], &sa, NULL);
}

void spool_writer_register(char *tmp)
{
    int i;
    for (i = 0; i < MAX_TEMPS; i++)
        if (!temps[i]) {
            temps[i] = tmp;
            return;
        }
}

void spool_writer_unregister(const char *tmp)
{
    int i;
    for (i = 0; i < MAX_TEMPS; i++)
        if (temps[i] == tmp)
            temps[i] = NULL;
}

int spool_writer_stopped(void)
{
    return stopped != 0;
}

/* The canonical name of path, which need not exist: realpath of it, else
   of its directory with the last component appended. Fresh, or NULL. */
static char *canonical(const char *path)
{
    char *r = realpath(path, NULL), *dir, *slash, *out;
    const char *base;
    size_t n;
    if (r)
        return r;
    n = strlen(path);
    dir = malloc(n + 2);
    if (!dir)
        return NULL;
    memcpy(dir, path, n + 1);
    slash = strrchr(dir, '/');
    if (slash == dir) {
        base = path + 1;
        strcpy(dir, "/");
    } else if (slash) {
        *slash = '\0';
        base = path + (slash - dir) + 1;
    } else {
        base = path;
        strcpy(dir, ".");
    }
    r = realpath(dir, NULL);
    free(dir);
    if (!r)
        return NULL;
    out = malloc(strlen(r) + strlen(base) + 2);
    if (out)
        sprintf(out, "%s/%s", strcmp(r, "/") == 0 ? "" : r, base);
    free(r);
    return out;
}

/* Do a and b name one file? Existing files by device and inode, others by canonical name. */
static int same_file(const char *a, const char *b)
{
    struct stat sa, sb;
    char *ca, *cb;
    int same;
    if (stat(a, &sa) == 0 && stat(b, &sb) == 0)
        return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
    ca = canonical(a);
    cb = canonical(b);
    same = ca && cb ? strcmp(ca, cb) == 0 : strcmp(a, b) == 0;
    free(ca);
    free(cb);
    return same;
}

int spool_outputs_check(const SpoolRunOptions *o)
{
    if (o->output_csv && o->input_csv && same_file(o->output_csv, o->input_csv)) {
        spool_error("%s: the output is the input file (--input %s); nothing is written", o->output_csv, o->input_csv);
        return 1;
    }
    if (o->jacobians && o->input_csv && same_file(o->jacobians, o->input_csv)) {
        spool_error("%s: the --jacobians file is the input file (--input %s); nothing is written", o->jacobians,
                    o->input_csv);
        return 1;
    }
    if (o->jacobians && o->output_csv && same_file(o->jacobians, o->output_csv)) {
        spool_error("%s: the --jacobians file is the output file (--output %s); nothing is written", o->jacobians,
                    o->output_csv);
        return 1;
    }
    /* where a failed run keeps its rows (spool_writer_keep_partial) must not be an input either */
    if (o->output_csv && (o->input_csv || o->jacobians)) {
        char *partial = spool_partial_name(o->output_csv);
        const char *clash = !partial ? NULL
                          : o->input_csv && same_file(partial, o->input_csv) ? o->input_csv
                          : o->jacobians && same_file(partial, o->jacobians) ? o->jacobians : NULL;
        if (clash)
            spool_error("%s: a failed run would keep its rows in %s, which is %s; nothing is written",
                        o->output_csv, partial, clash == o->input_csv ? "the input file" : "the --jacobians file");
        free(partial);
        if (clash)
            return 1;
    }
    return 0;
}

/* A path written in place, without a temporary file: a FIFO or character
   device (a pipe, a terminal, /dev/null), or a name under /dev/ or
   /proc/self/fd/ (/dev/stdout: the shell's redirection must stay the file it
   opened). A block device, directory or socket is refused (-1). 0: a regular
   file or nothing yet, replaced atomically. */
static int direct_kind(const char *path, const struct stat *st, int exists)
{
    if (strncmp(path, "/dev/", 5) == 0 || strncmp(path, "/proc/self/fd/", 14) == 0)
        return exists && (S_ISDIR(st->st_mode) || S_ISBLK(st->st_mode)) ? -1 : 1;
    if (!exists || S_ISREG(st->st_mode))
        return 0;
    if (S_ISFIFO(st->st_mode) || S_ISCHR(st->st_mode))
        return 1;
    return -1;
}

int spool_writer_create(SpoolWriter *w, const char *path)
{
    struct stat st;
    int fd, exists, kind;
    mode_t mask, mode;

    w->f = NULL;
    w->path = path;
    w->tmp = NULL;
    w->target = NULL;
    w->direct = 0;
    if (!path) {
        w->f = stdout;
        return 0;
    }
    exists = stat(path, &st) == 0;              /* through symbolic links: the file they name */
    if (!exists && errno != ENOENT) {
        spool_error("%s: cannot write the output: %s", path, strerror(errno));
        return 1;
    }
    kind = direct_kind(path, &st, exists);
    if (kind < 0) {
        spool_error("%s: is a %s, not a file to write a result to; nothing is written", path,
                    S_ISDIR(st.st_mode) ? "directory" : S_ISBLK(st.st_mode) ? "block device" : "special file");
        return 1;
    }
    if (kind > 0) {
        w->direct = 1;
        w->f = fopen(path, "w");
        if (!w->f) {
            spool_error("%s: cannot open for writing: %s", path, strerror(errno));
            return 1;
        }
        return 0;
    }
    /* a symbolic link is written through: its target is replaced, beside itself */
    w->target = realpath(path, NULL);
    if (!w->target) {
        struct stat lst;
        if (lstat(path, &lst) == 0 && S_ISLNK(lst.st_mode)) {
            spool_error("%s: is a symbolic link to a missing file; nothing is written", path);
            return 1;
        }
        w->target = malloc(strlen(path) + 1);
        if (w->target)
            strcpy(w->target, path);
    }
    if (!w->target) {
        spool_error("%s: out of memory", path);
        return 1;
    }
    {
        size_t len = strlen(w->target);
        w->tmp = malloc(len + sizeof ".tmpXXXXXX");
        if (!w->tmp) {
            spool_error("%s: out of memory", path);
            free(w->target);
            w->target = NULL;
            return 1;
        }
        memcpy(w->tmp, w->target, len);
        memcpy(w->tmp + len, ".tmpXXXXXX", sizeof ".tmpXXXXXX");
        /* same directory as the result, so the final rename cannot cross file systems */
        fd = mkstemp(w->tmp);
        if (fd < 0) {
            spool_error("%s: cannot create a temporary file beside it: %s", path, strerror(errno));
            free(w->tmp);
            w->tmp = NULL;
            free(w->target);
            w->target = NULL;
            return 1;
        }
        spool_writer_register(w->tmp);
        /* mkstemp makes the file private (0600): a file replaced keeps its mode,
           a new one gets what a plain fopen would. umask can only be read by setting it. */
        mask = umask(022);
        umask(mask);
        mode = exists ? (st.st_mode & 07777) : (0666 & ~mask);
        if (fchmod(fd, mode) != 0) {
            spool_error("%s: cannot set permissions: %s", w->tmp, strerror(errno));
            close(fd);
            spool_writer_discard(w);
            return 1;
        }
        w->f = fdopen(fd, "w");
        if (!w->f) {
            spool_error("%s: cannot open for writing: %s", w->tmp, strerror(errno));
            close(fd);
            spool_writer_discard(w);
            return 1;
        }
    }
    return 0;
}

/* The end of a header line: a failed write discards the file. */
static int header_done(SpoolWriter *w)
{
    if (fputc('\n', w->f) == EOF) {
        spool_error("%s: write error: %s", w->path ? w->path : "standard output", strerror(errno));
        spool_writer_discard(w);
        return 1;
    }
    return 0;
}

int spool_writer_open(SpoolWriter *w, const char *path, const SpoolSignal *sig, int n)
{
    int i;
    if (spool_writer_create(w, path) != 0)
        return 1;
    fputs("time", w->f);
    for (i = 0; i < n; i++) {
        fputc(',', w->f);
        fputs(sig[i].name, w->f);
    }
    return header_done(w);
}

/* The text %.10g gives v when v is a whole number below 1e10 in magnitude
   (at most 10 digits: printf prints exactly them, no exponent, no point),
   into b; its length, or 0 when v is no such number. Many row values are
   such numbers (a gear, a flag, a phase, a pressure at its supply value):
   the FTP-75's rows at --sample 0.01 took 29 % fewer instructions so
   (callgrind, 20 s of the cycle). */
static int whole_10g(char *b, double v)
{
    char r[12];
    long long k;
    int n = 0, len = 0;
    if (!(fabs(v) < 1e10) || v != floor(v))      /* NaN and infinity fail the first test */
        return 0;
    if (signbit(v))
        b[len++] = '-';                           /* -0 too, as printf prints it */
    k = (long long)fabs(v);
    do {
        r[n++] = (char)('0' + k % 10);
        k /= 10;
    } while (k > 0);
    while (n > 0)
        b[len++] = r[--n];
    return len;
}

#if LDBL_MANT_DIG == 64 || LDBL_MANT_DIG == 113
/* 10^k for 0 <= k <= 27: exact in a 64-bit mantissa (10^k = 5^k 2^k, 5^27 < 2^64) */
static const long double pow10_exact[28] = {
    1e0L, 1e1L, 1e2L, 1e3L, 1e4L, 1e5L, 1e6L, 1e7L, 1e8L, 1e9L, 1e10L, 1e11L, 1e12L, 1e13L,
    1e14L, 1e15L, 1e16L, 1e17L, 1e18L, 1e19L, 1e20L, 1e21L, 1e22L, 1e23L, 1e24L, 1e25L, 1e26L, 1e27L
};

/* 2^(p-1) for the long double's p mantissa bits (IEEE binary: x87's 64, binary128's 113; not
   double-double, whose sum would keep the fraction): x + it - it rounds x (0 <= x < 2^(p-2)) */
#if LDBL_MANT_DIG == 64
#define LDBL_ROUND 0x1p63L
#else
#define LDBL_ROUND 0x1p112L
#endif

/* a 10^k, multiplied or divided by exact powers of ten: at most 1 + |k|/27 roundings */
static long double scale10(long double a, int k)
{
    for (; k > 27; k -= 27)
        a *= pow10_exact[27];
    for (; k < -27; k += 27)
        a /= pow10_exact[27];
    return k >= 0 ? a * pow10_exact[k] : a / pow10_exact[-k];
}

/*
** The text %.10g gives a finite nonzero v, into b (at most 17 bytes); its
** length, or 0 near a rounding tie (printf then prints v). The 10 digits are
** D = round(T), T = |v| 10^(9-E) in [1e9, 1e10), E the decimal exponent of
** |v|; printf's exponent X is E, or E + 1 where D reaches 1e10.
** Error bound: |v| is exact in long double (64-bit mantissa, 15-bit
** exponent: subnormal doubles are normal there). S, the computed T, takes at
** most 13 multiplications or divisions by exact powers of ten (|9 - E| <=
** 334) and one division by 10, each rounded to nearest with a relative
** error <= 2^-64; every value on the way lies between |v| and S, normal in
** long double. So |S - T| <= 15 2^-64 T < 1e-8 (T < 1e10).
** A |frac(S) - 0.5| of at least 1e-6, 100 times that bound, leaves no
** half-integer between S and T: round(S) = round(T); an exact tie (which
** printf rounds half to even) always falls back, and so do 2e-6 of all
** other values. Where T and S lie on two sides of 1e9 or 1e10, both round
** to the same power of ten: the same digits and exponent. The estimate of E
** below is E or E - 1; one too small, S >= 1e10 is divided by 10. An S left
** outside [1e9, 1e10) falls back (T within 1e-8 of 1e9, S just below).
** Assumes round-to-nearest, which libspoolrt never changes.
*/
static int digits_10g(char *b, double v)
{
    double a = fabs(v);
    unsigned long long bits, d;
    long double s, r, f;
    char dig[10];
    int n, e, nd, len = 0, i;

    if (!(a > 0) || !(a <= DBL_MAX))              /* 0, NaN and infinity */
        return 0;
    memcpy(&bits, &a, sizeof bits);
    n = (int)(bits >> 52 & 0x7ff) - 1023;          /* floor(log2 a), a normal */
    if (n == -1023) {
        frexp(a, &n);                               /* a subnormal */
        n--;
    }
    /* E or E - 1: floor(n log10 2), 78913 / 2^18 below log10 2 by 8e-7, exact for |n| <= 1650 */
    e = n >= 0 ? (n * 78913) >> 18 : -((-n * 78913 + 262143) >> 18);
    s = scale10(a, 9 - e);
    if (s >= 1e10L) {
        s /= 10;
        e++;
    }
    if (!(s >= 1e9L && s < 1e10L))
        return 0;
    /* round(S) by the long double's own rounding: adding 2^(p-1) leaves no
       fraction bit (S < 2^34), subtracting it again is exact; f = S -
       round(S), in [-0.5, 0.5], is exact too. No conversion of a long double
       to an integer (x87's fistp and its control-word changes: 2.5 % of the
       FTP-75's rows at one code placement, 8.5 % at another) */
    r = (s + LDBL_ROUND) - LDBL_ROUND;
    f = s - r;
    if (fabsl(fabsl(f) - 0.5L) < 1e-6L)
        return 0;
    d = (unsigned long long)(double)r;              /* an integer below 1e10: exact in double */
    if (d == 10000000000ULL) {
        d = 1000000000ULL;
        e++;
    }
    for (i = 9; i >= 0; i--) {
        dig[i] = (char)('0' + d % 10);
        d /= 10;
    }
    for (nd = 10; dig[nd - 1] == '0'; nd--)        /* trailing zeros go; dig[0] is not 0 */
        ;
    if (signbit(v))
        b[len++] = '-';
    if (e < -4 || e >= 10) {                        /* d.ddde+XX, at least two exponent digits */
        int ae = e < 0 ? -e : e;
        b[len++] = dig[0];
        if (nd > 1) {
            b[len++] = '.';
            memcpy(b + len, dig + 1, (size_t)(nd - 1));
            len += nd - 1;
        }
        b[len++] = 'e';
        b[len++] = e < 0 ? '-' : '+';
        if (ae >= 100)
            b[len++] = (char)('0' + ae / 100);
        b[len++] = (char)('0' + ae / 10 % 10);
        b[len++] = (char)('0' + ae % 10);
    } else if (e >= 0) {                            /* ddd.ddd: 9 - e decimals at most */
        memcpy(b + len, dig, (size_t)(e + 1));
        len += e + 1;
        if (nd > e + 1) {
            b[len++] = '.';
            memcpy(b + len, dig + e + 1, (size_t)(nd - e - 1));
            len += nd - e - 1;
        }
    } else {                                        /* 0.000ddd */
        b[len++] = '0';
        b[len++] = '.';
        for (i = -1; i > e; i--)
            b[len++] = '0';
        memcpy(b + len, dig, (size_t)nd);
        len += nd;
    }
    return len;
}
#else
/* long double no wider than double, or double-double: the error bound above does not hold; printf prints */
static int digits_10g(char *b, double v)
{
    (void)b;
    (void)v;
    return 0;
}
#endif

int spool_format_10g(char *b, double v)
{
    int len = whole_10g(b, v);
    return len ? len : digits_10g(b, v);
}

/* One row, "t,v_1,...,v_n\n" in %.10g: gathered in b and handed to stdio in
   one fwrite (one per 4 KiB for a long row), not one call per value. */
int spool_writer_row(SpoolWriter *w, double t, const double *v, int n)
{
    char b[4096];
    size_t len = 0;
    int i, bad = 0;
    for (i = -1; i < n && !bad; i++) {
        double x = i < 0 ? t : v[i];
        int k;
        if (sizeof b - len < 40) {                  /* room for ",", the longest %.10g (17) and "\n" */
            bad = fwrite(b, 1, len, w->f) != len;
            len = 0;
        }
        if (i >= 0)
            b[len++] = ',';
        k = spool_format_10g(b + len, x);
        if (k == 0)
            k = snprintf(b + len, sizeof b - len, "%.10g", x);
        len += (size_t)k;
    }
    if (!bad) {
        b[len++] = '\n';
        bad = fwrite(b, 1, len, w->f) != len;
    }
    if (bad) {
        spool_error("%s: write error: %s", w->path ? w->path : "standard output", strerror(errno));
        return 1;
    }
    return 0;
}

int spool_jacobians_open(SpoolWriter *w, const char *path, const SpoolSignal *states, int n)
{
    int i;
    if (spool_writer_create(w, path) != 0)
        return 1;
    fprintf(w->f, "# spool jacobians n=%d\n# states", n);
    for (i = 0; i < n; i++)
        fprintf(w->f, " %s", states[i].name);
    return header_done(w);
}

/* %.17g: the analysis reads back exactly the doubles the model computed */
int spool_jacobians_row(SpoolWriter *w, double t, const double *x, const double *J, int n)
{
    long i, nn = (long)n * n;
    int bad = fprintf(w->f, "%.17g", t) < 0;
    for (i = 0; i < n && !bad; i++)
        bad = fprintf(w->f, " %.17g", x[i]) < 0;
    for (i = 0; i < nn && !bad; i++)
        bad = fprintf(w->f, " %.17g", J[i]) < 0;
    if (bad || fputc('\n', w->f) == EOF) {
        spool_error("%s: write error: %s", w->path ? w->path : "standard output", strerror(errno));
        return 1;
    }
    return 0;
}

/* The writer lets go of its temporary file (no longer removed at a signal) and of the target. */
static void writer_forget(SpoolWriter *w)
{
    if (w->tmp) {
        spool_writer_unregister(w->tmp);
        free(w->tmp);
        w->tmp = NULL;
    }
    free(w->target);
    w->target = NULL;
}

/* The closed temporary file renamed to `to`, the result or its .partial.csv, and forgotten;
   a run ended by a signal never puts a file in place (spool_writer_register). 0, or 1 with
   the temporary file still the writer's (errno: rename's) for the caller to report and discard. */
static int writer_move(SpoolWriter *w, const char *to)
{
    if (spool_writer_stopped() || rename(w->tmp, to) != 0)
        return 1;
    writer_forget(w);
    return 0;
}

int spool_writer_commit(SpoolWriter *w)
{
    FILE *f = w->f;
    const char *name = w->path ? w->path : "standard output";

    w->f = NULL;
    if (fflush(f) != 0 || ferror(f)) {
        spool_error("%s: write error: %s", name, strerror(errno));
        if (f != stdout)
            fclose(f);
        spool_writer_discard(w);
        return 1;
    }
    if (f == stdout)
        return 0;
    if (fclose(f) != 0) {
        spool_error("%s: write error: %s", name, strerror(errno));
        spool_writer_discard(w);
        return 1;
    }
    if (w->direct)
        return 0;
    if (writer_move(w, w->target) != 0) {
        if (spool_writer_stopped())
            spool_error("%s: the run was stopped by a signal; the previous file is kept", w->path);
        else
            spool_error("%s: cannot rename %s onto it: %s", w->target, w->tmp, strerror(errno));
        spool_writer_discard(w);
        return 1;
    }
    return 0;
}

char *spool_partial_name(const char *path)
{
    size_t n = strlen(path);
    int csv = n > 4 && strcmp(path + n - 4, ".csv") == 0;
    char *r = malloc(n + sizeof ".partial.csv");
    if (!r)
        return NULL;
    memcpy(r, path, csv ? n - 4 : n);
    strcpy(r + (csv ? n - 4 : n), csv ? ".partial.csv" : ".partial");
    return r;
}

int spool_writer_keep_partial(SpoolWriter *w, char **kept)
{
    char *name = w->tmp ? spool_partial_name(w->target) : NULL;
    FILE *f = w->f;
    *kept = NULL;
    w->f = NULL;
    if (!name || fclose(f) != 0 || writer_move(w, name) != 0) {
        if (name)
            spool_error("%s: cannot keep the rows before the failure: %s", name, strerror(errno));
        free(name);
        spool_writer_discard(w);
        return 1;
    }
    *kept = name;
    return 0;
}

void spool_writer_discard(SpoolWriter *w)
{
    if (w->f && w->f != stdout)
        fclose(w->f);
    else if (w->f)
        fflush(w->f);
    w->f = NULL;
    if (w->tmp)
        remove(w->tmp);
    writer_forget(w);
}
