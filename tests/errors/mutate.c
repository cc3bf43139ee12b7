/*
** mutate.c: write damaged copies of model files, for mutate.sh.
** Deterministic: the same seed gives the same files on every machine.
*/
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* xorshift32: small, and the same everywhere (rand() is not) */
static unsigned long rng_state;

static unsigned rng(unsigned n)
{
    unsigned long x = rng_state;
    x ^= (x << 13) & 0xffffffffUL;
    x ^= x >> 17;
    x ^= (x << 5) & 0xffffffffUL;
    rng_state = x & 0xffffffffUL;
    return n ? (unsigned)(rng_state % n) : 0;
}

typedef struct Buf {
    char *p;
    size_t n, cap;
} Buf;

static void buf_need(Buf *b, size_t n)
{
    if (n <= b->cap)
        return;
    b->cap = 2 * n + 64;
    b->p = realloc(b->p, b->cap);
    if (!b->p) {
        fputs("mutate: out of memory\n", stderr);
        exit(2);
    }
}

static void buf_insert(Buf *b, size_t at, const char *s, size_t n)
{
    buf_need(b, b->n + n);
    memmove(b->p + at + n, b->p + at, b->n - at);
    memcpy(b->p + at, s, n);
    b->n += n;
}

static void buf_delete(Buf *b, size_t at, size_t n)
{
    memmove(b->p + at, b->p + at + n, b->n - at - n);
    b->n -= n;
}

static int is_word(char c)
{
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '.';
}

static int is_space(char c)
{
    return c == ' ' || c == '\t' || c == '\n' || c == '\r';
}

/* A random token: a run of word characters or one other non-blank byte.
   Sets *at and *len; 0 if the buffer holds none. */
static int pick_token(const Buf *b, size_t *at, size_t *len)
{
    size_t i, tries;
    for (tries = 0; tries < 64 && b->n; tries++) {
        i = rng((unsigned)b->n);
        if (is_space(b->p[i]))
            continue;
        if (is_word(b->p[i])) {
            size_t lo = i, hi = i;
            while (lo > 0 && is_word(b->p[lo - 1]))
                lo--;
            while (hi < b->n && is_word(b->p[hi]))
                hi++;
            *at = lo;
            *len = hi - lo;
        } else {
            *at = i;
            *len = 1;
        }
        return 1;
    }
    return 0;
}

/* Words and bytes worth dropping into a model: keywords, operators, brackets,
   odd bytes. */
static const char *const snippets[] = {
    "model", "component", "connector", "function", "import", "parameter", "state", "var",
    "input", "output", "discrete", "port", "connect", "when", "every", "reinit", "if",
    "then", "else", "der", "pre", "time", "table", "table2", "sqrt", "and", "not",
    "(", ")", "{", "}", "[", "]", ";", ",", ".", "=", "==", "+", "-", "*", "/", "^",
    "@", ":", "\"", "/*", "*/", "//", "0", "1e309", "-1", "bar", "degC", "m/s", "1/0",
    "x", "der(x)", "@atol(0)", "\n", "\t", "\x01", "\xff", "\xc3\xa9",
};
enum { NSNIPPETS = sizeof snippets / sizeof snippets[0] };

static void mutate_once(Buf *b)
{
    size_t at, len, at2, len2;
    char tmp[512];
    switch (rng(8)) {
    case 0:                                   /* delete a byte */
        if (b->n)
            buf_delete(b, rng((unsigned)b->n), 1);
        break;
    case 1:                                   /* duplicate a byte */
        if (b->n) {
            at = rng((unsigned)b->n);
            buf_insert(b, at, b->p + at, 1);
        }
        break;
    case 2:                                   /* insert a random byte */
        tmp[0] = (char)rng(256);
        buf_insert(b, b->n ? rng((unsigned)b->n + 1) : 0, tmp, 1);
        break;
    case 3:                                   /* delete a token */
        if (pick_token(b, &at, &len))
            buf_delete(b, at, len);
        break;
    case 4:                                   /* duplicate a token */
        if (pick_token(b, &at, &len) && len < sizeof tmp) {
            memcpy(tmp, b->p + at, len);
            buf_insert(b, at, tmp, len);
        }
        break;
    case 5:                                   /* swap two tokens */
        if (pick_token(b, &at, &len) && pick_token(b, &at2, &len2) && len < sizeof tmp && len2 < sizeof tmp) {
            char t2[512];
            if (at > at2) {
                size_t s = at; at = at2; at2 = s;
                s = len; len = len2; len2 = s;
            }
            if (at + len > at2)
                break;                        /* overlapping: leave it */
            memcpy(tmp, b->p + at, len);
            memcpy(t2, b->p + at2, len2);
            buf_delete(b, at2, len2);
            buf_insert(b, at2, tmp, len);
            buf_delete(b, at, len);
            buf_insert(b, at, t2, len2);
        }
        break;
    case 6: {                                 /* insert a keyword, operator or odd byte */
        const char *s = snippets[rng(NSNIPPETS)];
        buf_insert(b, b->n ? rng((unsigned)b->n + 1) : 0, s, strlen(s));
        break;
    }
    default:                                  /* replace a token by another one of the file */
        if (pick_token(b, &at, &len) && pick_token(b, &at2, &len2) && len2 < sizeof tmp) {
            memcpy(tmp, b->p + at2, len2);
            buf_delete(b, at, len);
            buf_insert(b, at, tmp, len2);
        }
        break;
    }
}

static int read_file(const char *path, Buf *b)
{
    FILE *f = fopen(path, "rb");
    char chunk[4096];
    size_t got;
    if (!f)
        return 0;
    b->n = 0;
    while ((got = fread(chunk, 1, sizeof chunk, f)) > 0) {
        buf_need(b, b->n + got);
        memcpy(b->p + b->n, chunk, got);
        b->n += got;
    }
    fclose(f);
    return 1;
}

int main(int argc, char **argv)
{
    Buf src = {0}, b = {0};
    unsigned long seed;
    int count, i, k, nfiles;
    const char *outdir;

    if (argc < 5) {
        fputs("usage: mutate SEED COUNT OUTDIR FILE...\n"
              "writes OUTDIR/mutant_NNN.spool, COUNT damaged copies of the FILEs in turn\n", stderr);
        return 2;
    }
    seed = strtoul(argv[1], NULL, 10);
    count = atoi(argv[2]);
    outdir = argv[3];
    nfiles = argc - 4;
    for (i = 0; i < count; i++) {
        const char *path = argv[4 + i % nfiles];
        char name[4096];
        FILE *f;
        int nmut;
        rng_state = (seed * 2654435761UL + (unsigned long)i * 40503UL + 1) & 0xffffffffUL;
        if (!rng_state)
            rng_state = 1;
        if (!read_file(path, &src)) {
            fprintf(stderr, "mutate: cannot read '%s'\n", path);
            return 2;
        }
        buf_need(&b, src.n + 1);
        memcpy(b.p, src.p, src.n);
        b.n = src.n;
        nmut = 1 + (int)rng(4);                   /* one to four changes */
        for (k = 0; k < nmut; k++)
            mutate_once(&b);
        if (rng(16) == 0)                         /* sometimes cut the file short as well */
            b.n = rng((unsigned)b.n + 1);
        snprintf(name, sizeof name, "%s/mutant_%03d.spool", outdir, i);
        if (!(f = fopen(name, "wb")) || fwrite(b.p, 1, b.n, f) != b.n || fclose(f) != 0) {
            fprintf(stderr, "mutate: cannot write '%s'\n", name);
            return 2;
        }
        printf("%s\t%s\n", name, path);
    }
    free(src.p);
    free(b.p);
    return 0;
}
