/*
** diag.c: the source table and error reporting.
** "path:line:col: error: message", the source line, and a caret under the span.
*/
#include "spoolc.h"

#include <stdlib.h>
#include <string.h>

const Span NO_SPAN = {-1, 0, 0};

/* One loaded file: the SrcFile, the offset of each line's start, then its
   path and text copied into the same block, so a file is one allocation and
   diag_file pointers stay valid as the table grows. */
static struct {
    SrcFile **files;
    int nfiles, cap;
    int nerrors;                                  /* errors, not notes */
    FILE *out;                                    /* NULL: stderr */
} diag;

int diag_add_file(const char *path, const char *text, int len)
{
    size_t plen = strlen(path);
    SrcFile *f;
    char *p;
    int *bol, i, nlines = 1;

    if (!text)
        text = "";
    if (len < 0)
        len = (int)strlen(text);
    if (diag.nfiles == diag.cap) {
        diag.cap = diag.cap ? 2 * diag.cap : 8;
        diag.files = xrealloc(diag.files, (size_t)diag.cap * sizeof *diag.files);
    }
    for (i = 0; i < len; i++)
        nlines += text[i] == '\n';
    f = xmalloc(sizeof *f + (size_t)nlines * sizeof *bol + plen + 1 + (size_t)len + 1);
    bol = (int *)(f + 1);
    bol[0] = 0;
    for (i = 0, nlines = 1; i < len; i++)
        if (text[i] == '\n')
            bol[nlines++] = i + 1;
    f->bol = bol;
    f->nlines = nlines;
    p = (char *)(bol + nlines);
    mem_copy(p, path, plen + 1);
    f->path = p;
    p += plen + 1;
    mem_copy(p, text, (size_t)len);
    p[len] = '\0';
    f->text = p;
    f->len = len;
    diag.files[diag.nfiles] = f;
    return diag.nfiles++;
}

const SrcFile *diag_file(int i)
{
    return i >= 0 && i < diag.nfiles ? diag.files[i] : NULL;
}

int diag_nfiles(void)
{
    return diag.nfiles;
}

int diag_errors(void)
{
    return diag.nerrors;
}

void diag_set_stream(FILE *f)
{
    diag.out = f;
}

/* The stream is a setting, not state, and survives a reset. */
void diag_reset(void)
{
    int i;
    for (i = 0; i < diag.nfiles; i++)
        free(diag.files[i]);
    free(diag.files);
    diag.files = NULL;
    diag.nfiles = diag.cap = 0;
    diag.nerrors = 0;
}

Span span_join(Span a, Span b)
{
    if (a.file < 0)
        return b;
    if (b.file < 0 || b.file != a.file)
        return a;
    if (b.lo < a.lo)
        a.lo = b.lo;
    if (b.hi > a.hi)
        a.hi = b.hi;
    return a;
}

/* An offset clamped into [0, len]: spans past the end report at the end. */
static int diag_clamp(const SrcFile *f, int off)
{
    return off < 0 ? 0 : off > f->len ? f->len : off;
}

void diag_line_col(Span s, int *line, int *col)
{
    const SrcFile *f = diag_file(s.file);
    int lo, a = 0, b;

    if (!f) {
        *line = *col = 0;
        return;
    }
    lo = diag_clamp(f, s.lo);
    b = f->nlines - 1;
    while (a < b) {                               /* the last line starting at or before lo */
        int m = a + (b - a + 1) / 2;
        if (f->bol[m] <= lo)
            a = m;
        else
            b = m - 1;
    }
    *line = a + 1;
    *col = lo - f->bol[a] + 1;
}

/* Bytes that continue a UTF-8 sequence take no column on a terminal. */
static int diag_is_cont(char c)
{
    return ((unsigned char)c & 0xC0) == 0x80;
}

/* The source line holding s.lo and a caret line under it:
       der(p) = beta / V * a.q;
                ^~~~~~~~~~~
   The caret prefix copies the line's tabs so that it lines up however wide
   a tab is shown. Underlining stops at the end of the line. Nothing is
   printed for a span outside the file or on an empty line (a span at the
   end of a file that ends in a newline is on such a line). */
static void diag_show_line(FILE *out, const SrcFile *f, Span s)
{
    int bol, eol, end, i, lo, hi;

    if (s.lo < 0 || s.lo > f->len)
        return;
    lo = s.lo;
    hi = s.hi < lo ? lo : s.hi > f->len ? f->len : s.hi;
    for (bol = lo; bol > 0 && f->text[bol - 1] != '\n'; bol--)
        ;
    for (eol = lo; eol < f->len && f->text[eol] != '\n'; eol++)
        ;
    end = eol;                                    /* shown part: without a CR of CRLF */
    if (end > bol && f->text[end - 1] == '\r')
        end--;
    if (end == bol)
        return;

    fputs("    ", out);
    fwrite(f->text + bol, 1, (size_t)(end - bol), out);
    fputs("\n    ", out);
    for (i = bol; i < lo; i++)
        if (f->text[i] == '\t')
            fputc('\t', out);
        else if (!diag_is_cont(f->text[i]))
            fputc(' ', out);
    fputc('^', out);
    if (hi > end)
        hi = end;
    for (i = lo + 1; i < hi; i++)
        if (!diag_is_cont(f->text[i]))
            fputc('~', out);
    fputc('\n', out);
}

static void diag_vreport(const char *kind, Span s, const char *fmt, va_list ap)
{
    FILE *out = diag.out ? diag.out : stderr;
    const SrcFile *f = diag_file(s.file);

    if (f) {
        int line, col;
        diag_line_col(s, &line, &col);
        fprintf(out, "%s:%d:%d: %s: ", f->path, line, col, kind);
    } else {
        fprintf(out, "spool: %s: ", kind);
    }
    vfprintf(out, fmt, ap);
    fputc('\n', out);
    if (f)
        diag_show_line(out, f, s);
    fflush(out);
}

void diag_error(Span s, const char *fmt, ...)
{
    va_list ap;
    diag.nerrors++;
    va_start(ap, fmt);
    diag_vreport("error", s, fmt, ap);
    va_end(ap);
}

void diag_note(Span s, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    diag_vreport("note", s, fmt, ap);
    va_end(ap);
}

void diag_plain_error(const char *fmt, ...)
{
    va_list ap;
    diag.nerrors++;
    va_start(ap, fmt);
    diag_vreport("error", NO_SPAN, fmt, ap);
    va_end(ap);
}
