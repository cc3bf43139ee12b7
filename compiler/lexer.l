/*
** lexer.l: the Spool scanner (reentrant, bison bridge, byte-offset locations).
** A number directly followed by a unit word ("17000 bar", "3.67 L/min") is one token.
*/
%option reentrant bison-bridge bison-locations nodefault noyywrap nounput noinput
%option never-interactive
%option extra-type="struct LexExtra *"
%option prefix="spool_yy"

%top{
#define _POSIX_C_SOURCE 200809L
}

%{
#include "spoolc.h"
#include "parse_int.h"
#include "parser.h"

#define YYSTYPE SPOOL_YYSTYPE
#define YYLTYPE SPOOL_YYLTYPE

#include <stdlib.h>
#include <string.h>

#define YY_USER_ACTION                                  \
    yylloc->file = yyextra->file;                       \
    yylloc->lo = yyextra->offset;                       \
    yyextra->offset += (int)yyleng;                     \
    yylloc->hi = yyextra->offset;

/* Words that may follow a number without being its unit: "if x > 0 then". */
static int is_keyword(const char *s, size_t n)
{
    static const char *const kw[] = {
        "then", "else", "and", "or", "not", "if", "connect", "when", "every",
        NULL
    };
    int i;
    for (i = 0; kw[i]; i++)
        if (strlen(kw[i]) == n && memcmp(kw[i], s, n) == 0)
            return 1;
    return 0;
}

static Span here(YYLTYPE *l, int lo, int hi)
{
    Span s;
    s.file = l->file;
    s.lo = lo;
    s.hi = hi;
    return s;
}

static size_t word_len(const char *s)
{
    return strspn(s, "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz_0123456789");
}

/* Length of the numeric part of "12.5e-3 bar": digits, fraction, exponent. */
static int num_len(const char *s)
{
    const char *p = s;
    while (*p >= '0' && *p <= '9')
        p++;
    if (*p == '.')
        for (p++; *p >= '0' && *p <= '9'; p++)
            ;
    if (*p == 'e' || *p == 'E') {
        const char *q = p + 1;
        if (*q == '+' || *q == '-')
            q++;
        if (*q >= '0' && *q <= '9') {
            while (*q >= '0' && *q <= '9')
                q++;
            p = q;
        }
    }
    return (int)(p - s);
}

/* TK_QUANTITY: value in the literal's unit, and the unit; converted by the parser. */
static int quantity(const char *text, int nlen, const char *w, YYSTYPE *lval, YYLTYPE *loc)
{
    char buf[64];
    Unit u;
    const char *bad = NULL, *why = NULL;
    int ulo = loc->lo + (int)(w - text);
    size_t n = (size_t)nlen < sizeof buf - 1 ? (size_t)nlen : sizeof buf - 1;
    memcpy(buf, text, n);
    buf[n] = '\0';
    lval->lit.value = strtod(buf, NULL);
    lval->lit.unit_span = here(loc, ulo, loc->hi);
    if (!unit_parse_why(w, &u, &bad, &why)) {
        const char *b = bad ? bad : w;
        int blo = ulo + (int)(b - w);
        int bl = (int)word_len(b);
        if (why)                                  /* the unit parser said what is wrong */
            diag_error(here(loc, blo, blo + (bl ? bl : 1)), "%s", why);
        else if (b > w + 1 && (b[-1] == '*' || b[-1] == '/') && bl > 0)
            /* "2 m*k": a variable glued to the unit; say how to write the product */
            diag_error(here(loc, blo, blo + bl), "unknown unit '%.*s' in '%.*s %s'; to %s (%.*s %.*s) by '%.*s', "
                       "write a space: %.*s %.*s %c %s", bl, b, nlen, text, w, b[-1] == '*' ? "multiply" : "divide",
                       nlen, text, (int)(b - 1 - w), w, bl, b, nlen, text, (int)(b - 1 - w), w, b[-1], b);
        else
            diag_error(here(loc, blo, blo + (bl ? bl : 1)), "unknown unit '%.*s'", bl ? bl : (int)strlen(b), b);
        u = unit_one();
    }
    lval->lit.unit = u;
    return TK_QUANTITY;
}
%}

DIGIT   [0-9]
NUM     ({DIGIT}+"."?{DIGIT}*|"."{DIGIT}+)([eE][-+]?{DIGIT}+)?
WORD    [A-Za-z_][A-Za-z0-9_]*
UPOW    "^"("-"?{DIGIT}+|"("-?{DIGIT}+"/"{DIGIT}+")")
UNIT    {WORD}{UPOW}?([*/]{WORD}{UPOW}?)*

%x COMMENT

%%

[ \t\r\n\f\v]+          { /* white space */ }
"//"[^\n]*              { /* line comment */ }
"/*"                    { yyextra->comment_start = yylloc->lo; BEGIN(COMMENT); }
<COMMENT>"*/"           { BEGIN(INITIAL); }
<COMMENT>[^*]+          { }
<COMMENT>"*"            { }
<COMMENT><<EOF>>        {
                          diag_error(here(yylloc, yyextra->comment_start, yyextra->comment_start + 2),
                                     "unterminated comment");
                          BEGIN(INITIAL);
                          yyterminate();
                        }

{NUM}[ \t]*{UNIT}       {
                          /* a number with its unit, unless the word is a keyword */
                          int nlen = num_len(yytext);
                          const char *w = yytext + nlen;
                          size_t wl;
                          while (*w == ' ' || *w == '\t')
                              w++;
                          wl = word_len(w);
                          /* "1e4*y" matched as "1" + unit "e4*y": the exponent belongs to the number */
                          if (wl == 0 || !((*w >= 'A' && *w <= 'Z') || (*w >= 'a' && *w <= 'z') || *w == '_') ||
                              is_keyword(w, wl)) {
                              yyextra->offset -= (int)yyleng - nlen;
                              yylloc->hi = yyextra->offset;
                              yyless(nlen);
                              yylval->num = strtod(yytext, NULL);
                              return TK_NUMBER;
                          }
                          {
                              /* "600 N*m*max(a, b)": a word followed by '(' is a call, never a unit word */
                              const char *src = diag_file(yyextra->file)->text;
                              int next = yyextra->offset, cut = (int)yyleng;
                              while (src[next] == ' ' || src[next] == '\t')
                                  next++;
                              if (src[next] == '(') {
                                  while (cut > nlen && word_len(yytext + cut - 1) > 0)
                                      cut--;
                                  if (cut > nlen && (yytext[cut - 1] == '*' || yytext[cut - 1] == '/'))
                                      cut--;
                                  if (cut <= (int)(w - yytext))
                                      cut = nlen;       /* no unit left: the number alone */
                                  yyextra->offset -= (int)yyleng - cut;
                                  yylloc->hi = yyextra->offset;
                                  yyless(cut);
                                  if (cut == nlen) {
                                      yylval->num = strtod(yytext, NULL);
                                      return TK_NUMBER;
                                  }
                              }
                          }
                          return quantity(yytext, nlen, w, yylval, yylloc);
                        }
{NUM}                   { yylval->num = strtod(yytext, NULL); return TK_NUMBER; }

"import"                { return TK_IMPORT; }
"connector"             { return TK_CONNECTOR; }
"potential"             { return TK_POTENTIAL; }
"flow"                  { return TK_FLOW; }
"function"              { return TK_FUNCTION; }
"component"             { return TK_COMPONENT; }
"model"                 { return TK_MODEL; }
"parameter"             { return TK_PARAMETER; }
"port"                  { return TK_PORT; }
"input"                 { return TK_INPUT; }
"output"                { return TK_OUTPUT; }
"state"                 { return TK_STATE; }
"var"                   { return TK_VAR; }
"discrete"              { return TK_DISCRETE; }
"connect"               { return TK_CONNECT; }
"when"                  { return TK_WHEN; }
"every"                 { return TK_EVERY; }
"reinit"                { return TK_REINIT; }
"initial"               { return TK_INITIAL; }
"if"                    { return TK_IF; }
"then"                  { return TK_THEN; }
"else"                  { return TK_ELSE; }
"and"|"&&"              { return TK_AND; }
"or"|"||"               { return TK_OR; }
"not"|"!"               { return TK_NOT; }
"time"                  { return TK_TIME; }
"for"                   { return TK_FOR; }
"extends"               { return TK_EXTENDS; }
"type"                  { return TK_TYPE; }
"enum"                  { return TK_ENUM; }

{WORD}                  { yylval->str = arena_strndup(yyextra->arena, yytext, yyleng); return TK_IDENT; }

\"([^"\\\n]|\\.)*\"     {
                          char *s = arena_strndup(yyextra->arena, yytext + 1, yyleng - 2);
                          char *r = s, *w = s;
                          for (; *r; r++) {                   /* \" and \\ only */
                              if (*r == '\\' && r[1])
                                  r++;
                              *w++ = *r;
                          }
                          *w = '\0';
                          yylval->str = s;
                          return TK_STRING;
                        }
\"([^"\\\n]|\\.)*       { diag_error(*yylloc, "unterminated string literal"); yylval->str = ""; return TK_STRING; }

"<="                    { return TK_LE; }
">="                    { return TK_GE; }
"=="                    { return TK_EQ; }
"!="                    { return TK_NE; }
"<"                     { return TK_LT; }
">"                     { return TK_GT; }
[-+*/^(){}\[\],;:=.@]   { return yytext[0]; }

[\xC2-\xF4][\x80-\xBF]{1,3} {
                          /* one UTF-8 character, one error (not one per byte) */
                          diag_error(*yylloc, "stray character '%s' in model (a model is ASCII outside comments "
                                     "and strings)", yytext);
                        }

.                       {
                          unsigned char c = (unsigned char)yytext[0];
                          if (c >= 32 && c < 127)
                              diag_error(*yylloc, "stray '%c' in model", c);
                          else
                              diag_error(*yylloc, "stray byte 0x%02x in model", c);
                        }

%%
