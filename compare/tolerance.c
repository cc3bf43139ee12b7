/*
** tolerance.c: tolerance files for spool diff: one line per glob of signal names, each setting
** some of abs, rel, time-tol, nrmse, ignore; '#' starts a comment. Format: docs/regression.md.
*/
#include "compare.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* glob -> { char | '*' | '?' }: '*' any run of characters, '?' one. */
int tol_glob(const char *g, const char *z)
{
    const char *star = NULL, *retry = NULL;
    while (*z) {
        if (*g == '*') {
            star = ++g;
            retry = z;
        } else if (*g == '?' || *g == *z) {
            g++;
            z++;
        } else if (star) {
            g = star;
            z = ++retry;
        } else {
            return 0;
        }
    }
    while (*g == '*')
        g++;
    return *g == '\0';
}

static Tol tol_apply(Tol t, const Tol *set, unsigned mask)
{
    if (mask & TOL_ABS) t.abs = set->abs;
    if (mask & TOL_REL) t.rel = set->rel;
    if (mask & TOL_TIME) t.time_tol = set->time_tol;
    if (mask & TOL_NRMSE) t.nrmse = set->nrmse;
    if (mask & TOL_IGNORE) t.ignore = set->ignore;
    if (mask & TOL_NRMSE_BY) t.nrmse_mean = set->nrmse_mean;
    return t;
}

Tol tol_for(const TolSet *ts, const char *name, Tol base, const TolRule *over)
{
    int i;
    for (i = 0; ts && i < ts->nrule; i++)
        if (tol_glob(ts->rule[i].glob, name))
            base = tol_apply(base, &ts->rule[i].set, ts->rule[i].mask);
    if (over)
        base = tol_apply(base, &over->set, over->mask);
    return base;
}

static int is_space(char c)
{
    return c == ' ' || c == '\t' || c == '\r';
}

/* A value: a number, optionally followed by a unit ("0.1 bar", "2ms",
   "1 %"), converted to SI. Time keys need a time or a plain number. */
static int tol_value(const char *text, int key, double *out, const char **why)
{
    char *end;
    double v = strtod(text, &end);
    Unit u;
    const char *bad;

    *why = "a non-negative number";
    if (end == text || !isfinite(v) || v < 0)
        return 0;
    while (is_space(*end))
        end++;
    if (key == TOL_TIME) {
        *why = "a non-negative time (seconds, or with a unit: 2ms, 100us)";
        return driver_parse_duration(text, out) && *out >= 0;
    }
    if (*end == '%' && end[1] == '\0') {
        v /= 100;
    } else if (*end) {
        if (key == TOL_REL || key == TOL_NRMSE) {
            *why = "a non-negative number or a percentage (0.01, 1%)";
            return 0;
        }
        *why = "a non-negative number, optionally with a unit (5e3, 0.05 bar, 1 L/min)";
        if (!unit_parse(end, &u, &bad) || u.offset != 0)
            return 0;
        v *= u.scale;
    }
    *out = v;
    return 1;
}

static Span tol_span(int file, const char *text, const char *lo, const char *hi)
{
    Span s;
    s.file = file;
    s.lo = (int)(lo - text);
    s.hi = (int)(hi - text);
    return s;
}

/* line -> glob { key '=' value | 'ignore' } [ '#' comment ] */
static int tol_line(Arena *a, TolSet *ts, int file, const char *text, char *z, long line)
{
    static const struct { const char *name; unsigned bit; } keys[] = {
        {"abs", TOL_ABS}, {"rel", TOL_REL}, {"time-tol", TOL_TIME}, {"nrmse", TOL_NRMSE}, {"nrmse-by", TOL_NRMSE_BY}};
    TolRule r;
    char *p = z, *g;
    size_t k;

    memset(&r, 0, sizeof r);
    r.line = line;
    while (is_space(*p))
        p++;
    if (!*p)
        return 0;
    for (g = p; *p && !is_space(*p); p++)
        ;
    r.glob = arena_strndup(a, g, (size_t)(p - g));
    if (strchr(r.glob, '=')) {
        diag_error(tol_span(file, text, g, p), "a line starts with a signal name or a glob such as 'p_*', not a key");
        return -1;
    }
    for (;;) {
        char *w, *eq, *we, save;
        const char *why;
        double v;
        while (is_space(*p))
            p++;
        if (!*p)
            break;
        for (w = p; *p && !is_space(*p); p++)
            ;
        we = p;
        if (we - w == 6 && strncmp(w, "ignore", 6) == 0) {
            r.mask |= TOL_IGNORE;
            r.set.ignore = 1;
            continue;
        }
        eq = memchr(w, '=', (size_t)(we - w));
        if (!eq) {
            diag_error(tol_span(file, text, w, we), "expected KEY=VALUE (abs, rel, time-tol, nrmse) or 'ignore'");
            return -1;
        }
        for (k = 0; k < sizeof keys / sizeof keys[0]; k++)
            if ((size_t)(eq - w) == strlen(keys[k].name) && strncmp(w, keys[k].name, (size_t)(eq - w)) == 0)
                break;
        if (k == sizeof keys / sizeof keys[0]) {
            diag_error(tol_span(file, text, w, eq), "unknown key '%.*s': abs, rel, time-tol, nrmse, nrmse-by or ignore",
                       (int)(eq - w), w);
            return -1;
        }
        if (r.mask & keys[k].bit) {
            diag_error(tol_span(file, text, w, eq), "'%s' given twice on one line", keys[k].name);
            return -1;
        }
        /* a unit may follow after a blank: "abs=0.1 bar"; take words up to the next '=' word */
        while (*p) {
            char *n = p, *ne;
            while (is_space(*n))
                n++;
            for (ne = n; *ne && !is_space(*ne); ne++)
                ;
            if (ne == n || memchr(n, '=', (size_t)(ne - n)) || (ne - n == 6 && strncmp(n, "ignore", 6) == 0))
                break;
            p = we = ne;
        }
        save = *we;
        *we = '\0';
        if (keys[k].bit == TOL_NRMSE_BY) {
            if (strcmp(eq + 1, "range") != 0 && strcmp(eq + 1, "mean") != 0) {
                diag_error(tol_span(file, text, eq + 1, we), "nrmse-by: '%s' is not 'range' or 'mean'", eq + 1);
                *we = save;
                return -1;
            }
            r.set.nrmse_mean = strcmp(eq + 1, "mean") == 0;
            r.mask |= TOL_NRMSE_BY;
            *we = save;
            continue;
        }
        if (!tol_value(eq + 1, (int)keys[k].bit, &v, &why)) {
            diag_error(tol_span(file, text, eq + 1, we), "%s: '%s' is not %s", keys[k].name, eq + 1, why);
            *we = save;
            return -1;
        }
        *we = save;
        r.mask |= keys[k].bit;
        switch (keys[k].bit) {
        case TOL_ABS: r.set.abs = v; break;
        case TOL_REL: r.set.rel = v; break;
        case TOL_TIME: r.set.time_tol = v; break;
        default: r.set.nrmse = v; break;
        }
    }
    if (!r.mask) {
        diag_error(tol_span(file, text, g, g + strlen(r.glob)), "'%s' sets nothing: give abs=, rel=, time-tol=, nrmse= or ignore", r.glob);
        return -1;
    }
    ts->rule = arena_grow(a, ts->rule, &ts->cap, ts->nrule + 1, sizeof *ts->rule);
    ts->rule[ts->nrule++] = r;
    return 0;
}

int tol_read(Arena *a, const char *path, TolSet *ts)
{
    FILE *f = fopen(path, "rb");
    char *text, *copy, *z;
    size_t len = 0, cap = 4096, n;
    long line = 1;
    int file;

    memset(ts, 0, sizeof *ts);
    if (!f) {
        diag_plain_error("cannot read tolerance file '%s': %s", path, strerror(errno));
        return CMP_BAD_INPUT;
    }
    text = xmalloc(cap);
    while ((n = fread(text + len, 1, cap - len - 1, f)) > 0) {
        len += n;
        if (len + 1 == cap)
            text = xrealloc(text, cap *= 2);
    }
    fclose(f);
    text[len] = '\0';
    file = diag_add_file(path, text, (int)len);
    copy = arena_strndup(a, text, len);           /* split in place; offsets into copy are offsets into the file */
    free(text);
    for (z = copy; ; line++) {
        char *nl = strchr(z, '\n'), *hash;
        if (nl)
            *nl = '\0';
        if ((hash = strchr(z, '#')))
            *hash = '\0';
        if (tol_line(a, ts, file, copy, z, line) != 0)
            return CMP_BAD_INPUT;
        if (!nl)
            break;
        z = nl + 1;
    }
    return 0;
}
