/*
** test_diag.c: the exact text of diagnostics, caret lines included, and error counting.
** Each case writes to a temporary stream and compares what came out.
*/
#include "spoolc.h"
#include "check.h"

static FILE *stream;
static char got[4096];

/* what the diagnostics since the last call wrote */
static const char *output(void)
{
    size_t n;
    fflush(stream);
    rewind(stream);
    n = fread(got, 1, sizeof got - 1, stream);
    got[n] = '\0';
    fclose(stream);
    stream = tmpfile();
    diag_set_stream(stream);
    return got;
}

static Span span_of(int file, const char *word, int len)
{
    const SrcFile *f = diag_file(file);
    const char *p = strstr(f->text, word);
    Span s;
    s.file = file;
    s.lo = (int)(p - f->text);
    s.hi = s.lo + (len >= 0 ? len : (int)strlen(word));
    return s;
}

static void test_basic(void)
{
    const char *src =
        "component Volume {\n"
        "    parameter V: m3 = 1.7 L;\n"
        "    der(p) = beta / V * a.q;\n"
        "}\n";
    int f = diag_add_file("models/at4.spool", src, (int)strlen(src));
    int line, col;

    ASSERT(0, f);
    ASSERT(1, diag_nfiles());
    ASSERT_STR("models/at4.spool", diag_file(f)->path);
    ASSERT((long long)strlen(src), diag_file(f)->len);

    diag_error(span_of(f, "beta / V * a.q", -1),
               "unit mismatch: left side is %s, right side is %s", "Pa/s", "m3/s");
    diag_note(span_of(f, "V:", 1), "'%s' declared here with unit %s", "V", "m3");
    ASSERT_STR("models/at4.spool:3:14: error: unit mismatch: left side is Pa/s, right side is m3/s\n"
               "        der(p) = beta / V * a.q;\n"
               "                 ^~~~~~~~~~~~~~\n"
               "models/at4.spool:2:15: note: 'V' declared here with unit m3\n"
               "        parameter V: m3 = 1.7 L;\n"
               "                  ^\n",
               output());
    ASSERT(1, diag_errors());                         /* notes do not count */

    diag_line_col(span_of(f, "component", -1), &line, &col);
    ASSERT(1, line);
    ASSERT(1, col);
    diag_line_col(span_of(f, "}", -1), &line, &col);
    ASSERT(4, line);
    ASSERT(1, col);

    /* a span running over the end of its line is underlined to the end only */
    diag_error(span_of(f, "1.7 L;\n    der", -1), "spans lines");
    ASSERT_STR("models/at4.spool:2:23: error: spans lines\n"
               "        parameter V: m3 = 1.7 L;\n"
               "                          ^~~~~~\n",
               output());
    ASSERT(2, diag_errors());

    /* an empty span still gets its caret */
    {
        Span s = span_of(f, "= beta", 0);
        diag_error(s, "expected an expression");
        s.hi = s.lo - 3;                              /* hi before lo: as if empty */
        diag_error(s, "again");
    }
    ASSERT_STR("models/at4.spool:3:12: error: expected an expression\n"
               "        der(p) = beta / V * a.q;\n"
               "               ^\n"
               "models/at4.spool:3:12: error: again\n"
               "        der(p) = beta / V * a.q;\n"
               "               ^\n",
               output());
}

static void test_tabs(void)
{
    const char *src = "model M {\n\tvar x: m;\n\t\tx = \ty;\n}\n";
    int f = diag_add_file("tabs.spool", src, -1);
    diag_error(span_of(f, "y;", 1), "unknown name '%s'", "y");
    diag_error(span_of(f, "x:", 1), "first tab");
    ASSERT_STR("tabs.spool:3:8: error: unknown name 'y'\n"
               "    \t\tx = \ty;\n"
               "    \t\t    \t^\n"
               "tabs.spool:2:6: error: first tab\n"
               "    \tvar x: m;\n"
               "    \t    ^\n",
               output());
}

static void test_end_of_file(void)
{
    const char *nonl = "model M { x = 1";                 /* no final newline */
    const char *nl = "model M {\n";
    int a = diag_add_file("nonl.spool", nonl, -1);
    int b = diag_add_file("nl.spool", nl, -1);
    Span s;

    s.file = a;
    s.lo = s.hi = (int)strlen(nonl);
    diag_error(s, "unexpected end of file");
    s.file = b;
    s.lo = s.hi = (int)strlen(nl);                    /* on the empty line after the newline */
    diag_error(s, "unexpected end of file");
    ASSERT_STR("nonl.spool:1:16: error: unexpected end of file\n"
               "    model M { x = 1\n"
               "                   ^\n"
               "nl.spool:2:1: error: unexpected end of file\n",
               output());

    /* past the end, or negative: a position, no source line, no crash */
    s.file = a;
    s.lo = 1000;
    s.hi = 2000;
    diag_error(s, "far away");
    s.lo = 10;
    s.hi = 2000;
    diag_error(s, "runs off the end");
    s.lo = -5;
    s.hi = 2;
    diag_error(s, "before the start");
    ASSERT_STR("nonl.spool:1:16: error: far away\n"
               "nonl.spool:1:11: error: runs off the end\n"
               "    model M { x = 1\n"
               "              ^~~~~\n"
               "nonl.spool:1:1: error: before the start\n",
               output());
}

static void test_no_file(void)
{
    Span bogus = {42, 0, 3};
    int before = diag_errors();
    diag_error(NO_SPAN, "no input files");
    diag_note(NO_SPAN, "try 'spool --help'");
    diag_plain_error("cannot open '%s'", "missing.spool");
    diag_error(bogus, "file index out of range");
    ASSERT_STR("spool: error: no input files\n"
               "spool: note: try 'spool --help'\n"
               "spool: error: cannot open 'missing.spool'\n"
               "spool: error: file index out of range\n",
               output());
    ASSERT(3, diag_errors() - before);
    ASSERT(1, diag_file(42) == NULL);
    ASSERT(1, diag_file(-1) == NULL);
}

static void test_odd_lines(void)
{
    /* CRLF: the CR is not shown; UTF-8 continuation bytes take no column in the caret line */
    const char *src = "a = 1;\r\nb = \xc2\xb5 + c;\r\n\r\nd = 2;\n";
    int f = diag_add_file("odd.spool", src, -1);
    Span s;
    diag_error(span_of(f, "a = 1", -1), "crlf");
    diag_error(span_of(f, "c;", 1), "after utf-8");
    s.file = f;
    s.lo = (int)(strstr(src, "\r\n\r\n") - src) + 2;  /* the empty line */
    s.hi = s.lo + 1;
    diag_error(s, "empty line");
    ASSERT_STR("odd.spool:1:1: error: crlf\n"
               "    a = 1;\n"
               "    ^~~~~\n"
               "odd.spool:2:10: error: after utf-8\n"
               "    b = \xc2\xb5 + c;\n"
               "            ^\n"
               "odd.spool:3:1: error: empty line\n",
               output());

    /* text is copied, so the caller's buffer may go away */
    {
        char buf[] = "x = y;";
        int g = diag_add_file("copy.spool", buf, 3);
        buf[0] = 'Q';
        ASSERT_STR("x =", diag_file(g)->text);
        ASSERT(3, diag_file(g)->len);
    }
}

static void test_join_and_reset(void)
{
    Span a = {1, 10, 20}, b = {1, 5, 12}, c = {2, 0, 100}, j;
    j = span_join(a, b);
    ASSERT(1, j.file);
    ASSERT(5, j.lo);
    ASSERT(20, j.hi);
    j = span_join(NO_SPAN, a);
    ASSERT(10, j.lo);
    j = span_join(a, NO_SPAN);
    ASSERT(20, j.hi);
    j = span_join(a, c);                              /* different files: the first wins */
    ASSERT(1, j.file);
    ASSERT(10, j.lo);
    j = span_join(NO_SPAN, NO_SPAN);
    ASSERT(-1, j.file);

    ASSERT(1, diag_errors() > 0);
    ASSERT(1, diag_nfiles() > 0);
    diag_reset();
    ASSERT(0, diag_errors());
    ASSERT(0, diag_nfiles());
    ASSERT(0, diag_add_file("again.spool", "x", 1));  /* indices start over */
    diag_error(span_of(0, "x", -1), "after reset");
    ASSERT_STR("again.spool:1:1: error: after reset\n"
               "    x\n"
               "    ^\n",
               output());
    ASSERT(1, diag_errors());
}

int main(void)
{
    stream = tmpfile();
    if (!stream) {
        perror("tmpfile");
        return 1;
    }
    diag_set_stream(stream);
    test_basic();
    test_tabs();
    test_end_of_file();
    test_no_file();
    test_odd_lines();
    test_join_and_reset();
    diag_reset();
    diag_set_stream(NULL);
    fclose(stream);
    return CHECK_DONE();
}
