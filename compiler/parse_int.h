/*
** parse_int.h: what the scanner and the parser share (and nobody else).
** The scanner's state lives in LexExtra, reached through yyextra: no globals.
*/
#ifndef PARSE_INT_H
#define PARSE_INT_H

#include "spoolc.h"

struct LexExtra {
    Arena *arena;
    int file;                                     /* diag file index */
    int offset;                                   /* byte offset of the next token */
    int comment_start;                            /* offset of an open block comment */
};

typedef struct Literal {                          /* a number with a unit: "17000 bar" */
    double value;                                 /* as written, before conversion */
    Unit unit;
    Span unit_span;
} Literal;

typedef struct ParseState {                       /* the parser's %parse-param */
    Arena *arena;
    void *scanner;
    Node *root;
} ParseState;

/* bison's location type is our Span (api.prefix spool_yy renames YYLTYPE) */
#define SPOOL_YYLTYPE Span
#define SPOOL_YYLTYPE_IS_DECLARED 1

#endif
