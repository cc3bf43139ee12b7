/*
** parser.y: the Spool grammar (pure bison parser building the AST).
** Conflicts are resolved by precedence declarations; %expect 0 must stay 0.
*/
%code requires {
#include "spoolc.h"
#include "parse_int.h"
}

%code provides {
int spool_yylex(SPOOL_YYSTYPE *lval, SPOOL_YYLTYPE *lloc, void *scanner);
}

%code {
#include <string.h>

#define YYLLOC_DEFAULT(Cur, Rhs, N)                                   \
    do {                                                              \
        if (N) {                                                      \
            (Cur).file = YYRHSLOC(Rhs, 1).file;                       \
            (Cur).lo = YYRHSLOC(Rhs, 1).lo;                           \
            (Cur).hi = YYRHSLOC(Rhs, N).hi;                           \
        } else {                                                      \
            (Cur).file = YYRHSLOC(Rhs, 0).file;                       \
            (Cur).lo = (Cur).hi = YYRHSLOC(Rhs, 0).hi;                \
        }                                                             \
    } while (0)
#define YYLOCATION_PRINT(File, Loc) ((void)0)

static void spool_yyerror(SPOOL_YYLTYPE *loc, void *scanner, ParseState *ps, const char *msg)
{
    (void)ps;
    (void)scanner;
    if (strcmp(msg, "memory exhausted") == 0)     /* bison's stack limit, YYMAXDEPTH */
        diag_error(*loc, "nested too deeply for the parser; split the expression with intermediate variables");
    else
        diag_error(*loc, "%s", msg);
}

#define A (ps->arena)

static Node *mk(ParseState *ps, NodeKind k, Span s)
{
    return ast_new(ps->arena, k, s);
}

static Node *binop(ParseState *ps, int op, Node *a, Node *b, Span s)
{
    Node *n = mk(ps, NK_BINARY, s);
    n->op = op;
    n->a = a;
    n->b = b;
    return n;
}

/* A word that is no unit (unit_word's flag 1) is reported where it cannot be
   a type: inside a unit expression, or declaring what takes no type. */
static void unit_unknown(Node *u)
{
    if (u->flag) {
        diag_error(u->span, "unknown unit '%s'", u->str);
        u->flag = 0;
        u->unit = unit_one();
    }
}

static Node *decl(ParseState *ps, NodeKind k, Span s, const char *name, Span ns, Node *unit, Node *val)
{
    Node *n = mk(ps, k, s);
    n->name = name;
    n->name_span = ns;
    if (unit && unit->flag && (k == NK_PARAM || k == NK_DISCRETE || k == NK_OUTPUT)) {
        n->str = unit->str;                      /* a type name (Integer, an enum): sema resolves it */
        n->unit_span = unit->span;
    } else if (unit) {
        unit_unknown(unit);
        n->unit = unit->unit;
        n->has_unit = 1;
        n->unit_span = unit->span;
    }
    n->a = val;
    return n;
}

/* decl() for a declarator "name" or "name[size]" (NK_REF, c: size) */
static Node *decl_d(ParseState *ps, NodeKind k, Span s, Node *d, Node *unit, Node *val)
{
    Node *n = decl(ps, k, s, d->name, d->name_span, unit, val);
    n->c = d->c;
    return n;
}

/* a*b or a/b of two unit nodes, refused as units.c refuses it in literals */
static Node *unit_combine(Node *a, Node *b, int op, Span s)
{
    const char *why;
    unit_unknown(a);
    unit_unknown(b);
    why = unit_combine_error(a->unit, b->unit);
    if (why)
        diag_error(a->unit.offset != 0 ? a->span : b->span, "%s", why);
    else
        a->unit = op == '*' ? unit_mul(a->unit, b->unit) : unit_div(a->unit, b->unit);
    a->span = s;
    return a;
}

/* A unit expression node: NK_STR carrying a Unit. */
static Node *unit_word(ParseState *ps, const char *w, Span s)
{
    Node *n = mk(ps, NK_STR, s);
    Unit u;
    const char *bad = NULL;
    if (!unit_parse(w, &u, &bad)) {
        n->flag = 1;                              /* no unit: a type name, or unit_unknown reports it */
        u = unit_one();
    }
    n->unit = u;
    n->str = w;
    return n;
}
}

%define api.pure full
%define api.prefix {spool_yy}
%define parse.error detailed
%locations
%param {void *scanner}
%parse-param {ParseState *ps}
%expect 0

%union {
    double num;
    const char *str;
    Literal lit;
    Node *node;
    NodeList list;
}

%token TK_IMPORT "import" TK_CONNECTOR "connector" TK_POTENTIAL "potential" TK_FLOW "flow"
%token TK_FUNCTION "function" TK_COMPONENT "component" TK_MODEL "model"
%token TK_PARAMETER "parameter" TK_PORT "port" TK_INPUT "input" TK_OUTPUT "output"
%token TK_STATE "state" TK_VAR "var" TK_DISCRETE "discrete" TK_CONNECT "connect"
%token TK_WHEN "when" TK_EVERY "every" TK_REINIT "reinit"
%token TK_INITIAL "initial"
%token TK_IF "if" TK_THEN "then" TK_ELSE "else" TK_TIME "time"
%token TK_AND "and" TK_OR "or" TK_NOT "not"
%token TK_FOR "for" TK_EXTENDS "extends" TK_TYPE "type" TK_ENUM "enum"
%token TK_LE "<=" TK_GE ">=" TK_EQ "==" TK_NE "!=" TK_LT "<" TK_GT ">"
%token <num> TK_NUMBER "number"
%token <lit> TK_QUANTITY "number with unit"
%token <str> TK_IDENT "identifier" TK_STRING "string"

%type <node> item connector connvar function formal component member decl instance modifier
%type <node> initial_sec when_stmt expr primary ref unit uterm matrix row annot opt_unit
%type <node> enum_type dname for_member extends_member for_item
%type <list> items connvars formals formal_list members modifiers modifier_list refs args arg_list
%type <list> enum_literals for_items
%type <list> ieqs stmts rows row_elems annots
%type <num> sint

/* precedence, lowest first */
%precedence TK_ELSE
%left TK_OR
%left TK_AND
%precedence TK_NOT
%nonassoc TK_LT TK_LE TK_GT TK_GE TK_EQ TK_NE
%left '+' '-'
%left '*' '/'
%precedence UMINUS
%right '^'

%%

file:
    items                           { ps->root = mk(ps, NK_FILE, @$); ps->root->list = $1; }
    ;

items:
    %empty                          { memset(&$$, 0, sizeof $$); }
  | items item                      { $$ = $1; if ($2) ast_push(A, &$$, $2); }
    ;

/* item -> import | connector | function | component | model */
item:
    "import" TK_STRING ';'          { $$ = mk(ps, NK_IMPORT, @$); $$->str = $2; }
  | connector
  | function
  | component
  | enum_type
  | error ';'                       { $$ = NULL; yyerrok; }
  | error '}'                       { $$ = NULL; yyerrok; }
    ;

/* connector -> CONNECTOR name { {POTENTIAL|FLOW} name : unit ; } */
connector:
    "connector" TK_IDENT '{' connvars '}'
                                    { $$ = mk(ps, NK_CONNECTOR, @$); $$->name = $2; $$->name_span = @2; $$->list = $4; }
    ;

connvars:
    %empty                          { memset(&$$, 0, sizeof $$); }
  | connvars connvar                { $$ = $1; if ($2) ast_push(A, &$$, $2); }
    ;

connvar:
    "potential" TK_IDENT opt_unit ';'
                                    { $$ = decl(ps, NK_CONN_VAR, @$, $2, @2, $3, NULL); $$->flag = 1; }
  | "flow" TK_IDENT opt_unit ';'    { $$ = decl(ps, NK_CONN_VAR, @$, $2, @2, $3, NULL); $$->flag = 2; }
  | error ';'                       { $$ = NULL; yyerrok; }
    ;

/* function -> FUNCTION name ( formals ) [: unit] = expr ; */
function:
    "function" TK_IDENT '(' formals ')' opt_unit '=' expr ';'
                                    { $$ = decl(ps, NK_FUNCTION, @$, $2, @2, $6, $8); $$->list = $4; }
    ;

formals:
    %empty                          { memset(&$$, 0, sizeof $$); }
  | formal_list
    ;

formal_list:
    formal                          { memset(&$$, 0, sizeof $$); ast_push(A, &$$, $1); }
  | formal_list ',' formal          { $$ = $1; ast_push(A, &$$, $3); }
    ;

formal:
    TK_IDENT opt_unit               { $$ = decl(ps, NK_FORMAL, @$, $1, @1, $2, NULL); }
    ;

/* component -> {COMPONENT|MODEL} name { members } */
component:
    "component" TK_IDENT '{' members '}'
                                    { $$ = mk(ps, NK_COMPONENT, @$); $$->name = $2; $$->name_span = @2; $$->list = $4; }
  | "model" TK_IDENT '{' members '}'
                                    { $$ = mk(ps, NK_COMPONENT, @$); $$->name = $2; $$->name_span = @2; $$->list = $4; $$->flag = 1; }
    ;

members:
    %empty                          { memset(&$$, 0, sizeof $$); }
  | members member                  { $$ = $1; if ($2) ast_push(A, &$$, $2); }
    ;

member:
    decl annots ';'                 { $$ = $1; $$->annots = $2; }
  | instance annots ';'             { $$ = $1; $$->annots = $2; }
  | expr '=' expr ';'               { $$ = mk(ps, NK_EQUATION, @$); $$->a = $1; $$->b = $3; }
  | "connect" '(' refs ')' ';'      { $$ = mk(ps, NK_CONNECT, @$); $$->list = $3; }
  | when_stmt
  | for_member
  | extends_member
  | initial_sec
  | error ';'                       { $$ = NULL; yyerrok; }
    ;

/* initial_sec -> INITIAL equation { expr = expr ; ... }: equations that hold
   at t0 only; 'equation' is not reserved, the action checks the word */
initial_sec:
    "initial" TK_IDENT '{' ieqs '}' {
                                      $$ = mk(ps, NK_INITIAL, @$); $$->list = $4;
                                      if (strcmp($2, "equation") != 0)
                                          diag_error(@2, "expected 'equation' after 'initial', found '%s'", $2);
                                    }
    ;

ieqs:
    %empty                          { memset(&$$, 0, sizeof $$); }
  | ieqs expr '=' expr ';'          { Node *n = mk(ps, NK_EQUATION, span_join(@2, @5)); n->a = $2; n->b = $4; $$ = $1; ast_push(A, &$$, n); }
  | ieqs error ';'                  { $$ = $1; yyerrok; }
    ;

/* for_member -> FOR name in expr : expr { members }   ('in' is no keyword: ports are often called in) */
for_member:
    "for" TK_IDENT TK_IDENT expr ':' expr '{' for_items '}'
                                    {
                                      if (strcmp($3, "in") != 0)
                                          diag_error(@3, "syntax error, unexpected identifier '%s', expecting 'in'", $3);
                                      $$ = mk(ps, NK_FOR, @$); $$->name = $2; $$->name_span = @2;
                                      $$->a = $4; $$->b = $6; $$->list = $8;
                                    }
    ;

/* a for loop holds equations, connections, events and for loops, no declarations */
for_items:
    %empty                          { memset(&$$, 0, sizeof $$); }
  | for_items for_item              { $$ = $1; if ($2) ast_push(A, &$$, $2); }
    ;

for_item:
    expr '=' expr ';'               { $$ = mk(ps, NK_EQUATION, @$); $$->a = $1; $$->b = $3; }
  | "connect" '(' refs ')' ';'      { $$ = mk(ps, NK_CONNECT, @$); $$->list = $3; }
  | when_stmt
  | for_member
  | error ';'                       { $$ = NULL; yyerrok; }
    ;

/* extends_member -> EXTENDS Type [( modifiers )] ; */
extends_member:
    "extends" TK_IDENT ';'          { $$ = mk(ps, NK_EXTENDS, @$); $$->str = $2; $$->unit_span = @2; }
  | "extends" TK_IDENT '(' modifiers ')' ';'
                                    { $$ = mk(ps, NK_EXTENDS, @$); $$->str = $2; $$->unit_span = @2; $$->list = $4; }
    ;

/* enum_type -> TYPE name = ENUM ( literal, ... ) ; */
enum_type:
    "type" TK_IDENT '=' "enum" '(' enum_literals ')' ';'
                                    { $$ = mk(ps, NK_ENUM, @$); $$->name = $2; $$->name_span = @2; $$->list = $6; }
    ;

enum_literals:
    TK_IDENT                        { Node *l = mk(ps, NK_REF, @1); l->name = $1; memset(&$$, 0, sizeof $$); ast_push(A, &$$, l); }
  | enum_literals ',' TK_IDENT      { Node *l = mk(ps, NK_REF, @3); l->name = $3; $$ = $1; ast_push(A, &$$, l); }
    ;

/* dname -> name | name [ size ] : a declarator */
dname:
    TK_IDENT                        { $$ = mk(ps, NK_REF, @$); $$->name = $1; }
  | TK_IDENT '[' expr ']'           { $$ = mk(ps, NK_REF, @$); $$->name = $1; $$->name_span = @1; $$->c = $3; }
    ;

decl:
    "parameter" dname opt_unit              { $$ = decl_d(ps, NK_PARAM, @$, $2, $3, NULL); }
  | "parameter" dname opt_unit '=' expr     { $$ = decl_d(ps, NK_PARAM, @$, $2, $3, $5); }
  | "port" dname ':' TK_IDENT               { $$ = decl_d(ps, NK_PORT, @$, $2, NULL, NULL); $$->str = $4; $$->unit_span = @4; }
  | "input" dname opt_unit                  { $$ = decl_d(ps, NK_INPUT, @$, $2, $3, NULL); }
  | "input" dname opt_unit '=' expr         { $$ = decl_d(ps, NK_INPUT, @$, $2, $3, $5); }
  | "output" dname opt_unit                 { $$ = decl_d(ps, NK_OUTPUT, @$, $2, $3, NULL); }
  | "output" dname opt_unit '=' expr        { $$ = decl_d(ps, NK_OUTPUT, @$, $2, $3, $5); }
  | "state" dname opt_unit                  { $$ = decl_d(ps, NK_STATE, @$, $2, $3, NULL); }
  | "state" dname opt_unit '=' expr         { $$ = decl_d(ps, NK_STATE, @$, $2, $3, $5); }
  | "var" dname opt_unit                    { $$ = decl_d(ps, NK_VAR, @$, $2, $3, NULL); }
  | "discrete" dname opt_unit               { $$ = decl_d(ps, NK_DISCRETE, @$, $2, $3, NULL); }
  | "discrete" dname opt_unit '=' expr      { $$ = decl_d(ps, NK_DISCRETE, @$, $2, $3, $5); }
    ;

annots:
    %empty                          { memset(&$$, 0, sizeof $$); }
  | annots annot                    { $$ = $1; ast_push(A, &$$, $2); }
    ;

/* annot -> @name [( args )] */
annot:
    '@' TK_IDENT                    { $$ = mk(ps, NK_ANNOT, @$); $$->name = $2; $$->name_span = @2; }
  | '@' TK_IDENT '(' args ')'       { $$ = mk(ps, NK_ANNOT, @$); $$->name = $2; $$->name_span = @2; $$->list = $4; }
    ;

/* instance -> Type name [( modifiers )] */
instance:
    TK_IDENT dname                  { $$ = mk(ps, NK_INSTANCE, @$); $$->str = $1; $$->unit_span = @1; $$->name = $2->name; $$->name_span = $2->name_span; $$->c = $2->c; }
  | TK_IDENT dname '(' modifiers ')'
                                    { $$ = mk(ps, NK_INSTANCE, @$); $$->str = $1; $$->unit_span = @1; $$->name = $2->name; $$->name_span = $2->name_span; $$->c = $2->c; $$->list = $4; }
    ;

modifiers:
    %empty                          { memset(&$$, 0, sizeof $$); }
  | modifier_list
    ;

modifier_list:
    modifier                        { memset(&$$, 0, sizeof $$); ast_push(A, &$$, $1); }
  | modifier_list ',' modifier      { $$ = $1; ast_push(A, &$$, $3); }
    ;

modifier:
    TK_IDENT '=' expr               { $$ = mk(ps, NK_MODIFIER, @$); $$->name = $1; $$->name_span = @1; $$->a = $3; }
    ;

/* when_stmt -> WHEN expr { stmts } | EVERY expr { stmts } */
when_stmt:
    "when" expr '{' stmts '}'       { $$ = mk(ps, NK_WHEN, @$); $$->a = $2; $$->list = $4; }
  | "every" expr '{' stmts '}'      { $$ = mk(ps, NK_EVERY, @$); $$->a = $2; $$->list = $4; }
    ;

stmts:
    %empty                          { memset(&$$, 0, sizeof $$); }
  | stmts ref '=' expr ';'          { Node *n = mk(ps, NK_ASSIGN, span_join(@2, @5)); n->a = $2; n->b = $4; $$ = $1; ast_push(A, &$$, n); }
  | stmts "reinit" '(' ref ',' expr ')' ';'
                                    { Node *n = mk(ps, NK_REINIT, span_join(@2, @8)); n->a = $4; n->b = $6; $$ = $1; ast_push(A, &$$, n); }
  | stmts error ';'                 { $$ = $1; yyerrok; }
    ;

refs:
    ref                             { memset(&$$, 0, sizeof $$); ast_push(A, &$$, $1); }
  | refs ',' ref                    { $$ = $1; ast_push(A, &$$, $3); }
    ;

ref:
    TK_IDENT                        { $$ = mk(ps, NK_REF, @$); $$->name = $1; $$->name_span = @$; }
  | ref '.' TK_IDENT                { $$ = $1; $$->name = arena_printf(A, "%s.%s", $1->name, $3); $$->span = @$; $$->name_span = @$; }
  | ref '[' expr ']'                { $$ = $1; $$->name = arena_printf(A, "%s[]", $1->name); ast_push(A, &$$->list, $3); $$->span = @$; $$->name_span = @$; }
    ;

/* units in declarations: ": N/m", ": kg/m^3", ": 1" */
opt_unit:
    %empty                          { $$ = NULL; }
  | ':' unit                        { $$ = $2; }
    ;

unit:
    uterm
  | unit '*' uterm                  { $$ = unit_combine($1, $3, '*', @$); }
  | unit '/' uterm                  { $$ = unit_combine($1, $3, '/', @$); }
    ;

uterm:
    TK_IDENT                        { $$ = unit_word(ps, $1, @1); }
  | TK_NUMBER                       {
                                      $$ = mk(ps, NK_STR, @1); $$->unit = unit_one();
                                      if ($1 != 1.0)
                                          diag_error(@1, "a unit cannot be the number %g; write 1 for a dimensionless quantity", $1);
                                    }
  | '(' unit ')'                    { $$ = $2; unit_unknown($$); $$->span = @$; }
  | uterm '^' sint                  {
                                      $$ = $1;
                                      unit_unknown($1);
                                      if (unit_pow_error($1->unit))
                                          diag_error(@1, "%s", unit_pow_error($1->unit));
                                      else
                                          $$->unit = unit_pow($1->unit, $3);
                                      $$->span = @$;
                                    }
    ;

sint:
    TK_NUMBER                       { $$ = $1; }
  | '-' TK_NUMBER                   { $$ = -$2; }
  | '(' sint '/' TK_NUMBER ')'      {
                                      if ($4 == 0)
                                          diag_error(@4, "zero denominator in the exponent");
                                      $$ = $4 != 0 ? $2 / $4 : 0;
                                    }
    ;

/* expr -> if expr then expr else expr | expr binop expr | unop expr | primary */
expr:
    "if" expr "then" expr "else" expr
                                    { $$ = mk(ps, NK_IF, @$); $$->a = $2; $$->b = $4; $$->c = $6; }
  | expr "or" expr                  { $$ = binop(ps, OP_OR, $1, $3, @$); }
  | expr "and" expr                 { $$ = binop(ps, OP_AND, $1, $3, @$); }
  | "not" expr                      { $$ = mk(ps, NK_UNARY, @$); $$->op = OP_NOT; $$->a = $2; }
  | expr "<" expr                   { $$ = binop(ps, OP_LT, $1, $3, @$); }
  | expr "<=" expr                  { $$ = binop(ps, OP_LE, $1, $3, @$); }
  | expr ">" expr                   { $$ = binop(ps, OP_GT, $1, $3, @$); }
  | expr ">=" expr                  { $$ = binop(ps, OP_GE, $1, $3, @$); }
  | expr "==" expr                  { $$ = binop(ps, OP_EQ, $1, $3, @$); }
  | expr "!=" expr                  { $$ = binop(ps, OP_NE, $1, $3, @$); }
  | expr '+' expr                   { $$ = binop(ps, OP_ADD, $1, $3, @$); }
  | expr '-' expr                   { $$ = binop(ps, OP_SUB, $1, $3, @$); }
  | expr '*' expr                   { $$ = binop(ps, OP_MUL, $1, $3, @$); }
  | expr '/' expr                   { $$ = binop(ps, OP_DIV, $1, $3, @$); }
  | expr '^' expr                   { $$ = binop(ps, OP_POW, $1, $3, @$); }
  | '-' expr %prec UMINUS           { $$ = mk(ps, NK_UNARY, @$); $$->op = OP_NEG; $$->a = $2; }
  | '+' expr %prec UMINUS           { $$ = $2; }
  | primary
    ;

primary:
    TK_NUMBER                       { $$ = mk(ps, NK_NUM, @$); $$->num = $1; }
  | TK_QUANTITY                     {
                                      $$ = mk(ps, NK_NUM, @$);
                                      $$->num = $1.value * $1.unit.scale + $1.unit.offset;
                                      $$->unit = $1.unit; $$->has_unit = 1; $$->unit_span = $1.unit_span;
                                      $$->flag = 1;
                                    }
  | TK_STRING                       { $$ = mk(ps, NK_STR, @$); $$->str = $1; }
  | "time"                          { $$ = mk(ps, NK_TIME, @$); }
  | ref
  | ref '(' args ')'                { $$ = mk(ps, NK_CALL, @$); $$->name = $1->name; $$->name_span = $1->span; $$->list = $3; }
  | '(' expr ')'                    { $$ = $2; }
  | matrix
  | '{' arg_list '}'                { $$ = mk(ps, NK_ARRAY, @$); $$->list = $2; }
    ;

args:
    %empty                          { memset(&$$, 0, sizeof $$); }
  | arg_list
    ;

arg_list:
    expr                            { memset(&$$, 0, sizeof $$); ast_push(A, &$$, $1); }
  | arg_list ',' expr               { $$ = $1; ast_push(A, &$$, $3); }
    ;

/* matrix -> [ e, e, ... ; e, e, ... ] : table data */
matrix:
    '[' rows ']'                    { $$ = mk(ps, NK_MATRIX, @$); $$->list = $2; }
    ;

rows:
    row                             { memset(&$$, 0, sizeof $$); ast_push(A, &$$, $1); }
  | rows ';' row                    { $$ = $1; ast_push(A, &$$, $3); }
    ;

row:
    row_elems                       { $$ = mk(ps, NK_ROW, @$); $$->list = $1; }
    ;

row_elems:
    expr                            { memset(&$$, 0, sizeof $$); ast_push(A, &$$, $1); }
  | row_elems ',' expr              { $$ = $1; ast_push(A, &$$, $3); }
    ;

%%
