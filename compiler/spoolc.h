/*
** spoolc.h: the one internal header of the Spool compiler.
** Sections are named after the file that implements them, in pipeline order.
*/
#ifndef SPOOLC_H
#define SPOOLC_H

#include <stddef.h>
#include <stdio.h>
#include <stdarg.h>

#define SPOOL_VERSION "0.1.0"

#include <stdlib.h>
#include <string.h>

/* memcpy and qsort of n = 0 elements, whose pointers may then be NULL (an
   empty table): the C library's versions declare them non-null even then. */
static inline void *mem_copy(void *dst, const void *src, size_t n)
{
    return n ? memcpy(dst, src, n) : dst;
}
static inline void sort_n(void *base, size_t n, size_t size, int (*cmp)(const void *, const void *))
{
    if (n > 1)
        qsort(base, n, size, cmp);
}

#if defined(__GNUC__)
#define PRINTF_LIKE(f, a) __attribute__((format(printf, f, a)))
#define NORETURN __attribute__((noreturn))
#else
#define PRINTF_LIKE(f, a)
#define NORETURN
#endif

/* ---------------------------------------------------------------- arena.c */

typedef struct Arena Arena;

Arena *arena_new(void);
void arena_free(Arena *a);
void *arena_alloc(Arena *a, size_t n);            /* zeroed, 16-byte aligned */
char *arena_strdup(Arena *a, const char *s);
char *arena_strndup(Arena *a, const char *s, size_t n);
char *arena_printf(Arena *a, const char *fmt, ...) PRINTF_LIKE(2, 3);
/* growable array in the arena: old storage is simply abandoned */
void *arena_grow(Arena *a, void *p, int *cap, int need, size_t elem);

void *xmalloc(size_t n);                          /* aborts on out of memory */
void *xrealloc(void *p, size_t n);
NORETURN void internal_error(const char *file, int line, const char *fmt, ...) PRINTF_LIKE(3, 4);
#define INTERNAL(...) internal_error(__FILE__, __LINE__, __VA_ARGS__)

/* ----------------------------------------------------------------- diag.c */

/* A source span: byte offsets into one loaded file. Line and column are
   computed only when a diagnostic is printed. */
typedef struct Span {
    int file;                                     /* index into the source table, -1: none */
    int lo, hi;                                   /* byte offsets, hi exclusive */
} Span;

typedef struct SrcFile {
    const char *path;                             /* as given on the command line or resolved import */
    const char *text;                             /* whole file, NUL-terminated */
    int len;
    const int *bol;                               /* offset of the start of each line */
    int nlines;
} SrcFile;

int diag_add_file(const char *path, const char *text, int len);  /* returns file index */
const SrcFile *diag_file(int i);
int diag_nfiles(void);
void diag_line_col(Span s, int *line, int *col);
void diag_error(Span s, const char *fmt, ...) PRINTF_LIKE(2, 3);
void diag_note(Span s, const char *fmt, ...) PRINTF_LIKE(2, 3);
void diag_plain_error(const char *fmt, ...) PRINTF_LIKE(1, 2); /* "spool: error: ..." */
int diag_errors(void);                            /* errors reported so far */
void diag_set_stream(FILE *f);                    /* default stderr */
void diag_reset(void);                            /* forget files and counts (tests, fuzzing) */
Span span_join(Span a, Span b);
extern const Span NO_SPAN;

/* ---------------------------------------------------------------- units.c */

/* Dimension exponents over the SI base units, ORDER DIM. */
enum { DIM_M, DIM_KG, DIM_S, DIM_A, DIM_K, DIM_MOL, DIM_CD, NDIM };

typedef struct Dim {
    double e[NDIM];                               /* exponents; rational values allowed (sqrt) */
} Dim;

/* A unit: value_SI = value * scale + offset. offset is non-zero only for
   absolute temperatures such as degC, and only literals use it. */
typedef struct Unit {
    Dim dim;
    double scale;
    double offset;
} Unit;

/* Kind of unit knowledge of an expression during checking. */
typedef enum {
    UK_FREE,                                      /* undeclared: not checked */
    UK_LITERAL,                                   /* bare number: adapts to context */
    UK_KNOWN                                      /* declared dimension */
} UnitKnow;

int unit_lookup(const char *name, Unit *out);     /* one unit word such as "bar", "cm3", "rpm"; 0 if unknown */
int unit_parse(const char *text, Unit *out, const char **bad); /* "N/m", "L/min", "kg/m^3", "1" */
/* unit_parse that also says why it failed: *why is a static message such as
   "... cannot be combined with others; use K", or NULL for a word that is no
   unit; *bad points into text at the offending word or character (at the NUL
   if text ended). */
int unit_parse_why(const char *text, Unit *out, const char **bad, const char **why);
Unit unit_one(void);
/* The message for a product or quotient of a and b that must not be formed
   (an absolute temperature with an offset, degC, combined with anything),
   or NULL; units.c's parser and the declared-unit grammar both ask it. */
const char *unit_combine_error(Unit a, Unit b);
/* The same for a power of a. */
const char *unit_pow_error(Unit a);
Unit unit_mul(Unit a, Unit b);
Unit unit_div(Unit a, Unit b);
Unit unit_pow(Unit a, double p);
int dim_eq(Dim a, Dim b);
int dim_is_one(Dim a);
Dim dim_mul(Dim a, Dim b);
Dim dim_div(Dim a, Dim b);
Dim dim_pow(Dim a, double p);
/* Human form of a dimension, e.g. "Pa", "m3/s", "kg*m/s^2"; buffer owned by caller. */
const char *dim_str(Dim d, char *buf, size_t n);

/* ---------------------------------------------------------- lexer/parser */

typedef struct Node Node;

typedef enum {                                    /* ORDER NK */
    NK_FILE,          /* list: top-level items */
    NK_IMPORT,        /* str: path */
    NK_CONNECTOR,     /* name, list: NK_CONN_VAR */
    NK_CONN_VAR,      /* name, flag: 1 potential / 2 flow, unit */
    NK_FUNCTION,      /* name, list: NK_FORMAL, unit: result unit, a: body */
    NK_FORMAL,        /* name, unit */
    NK_COMPONENT,     /* name, list: members; flag: 1 for 'model' */
    NK_PARAM,         /* name, unit, a: default or NULL */
    NK_PORT,          /* name, str: connector type name */
    NK_INPUT,         /* name, unit, a: default expression or NULL */
    NK_OUTPUT,        /* name, unit, a: defining expression or NULL */
    NK_STATE,         /* name, unit, a: start value or NULL */
    NK_VAR,           /* name, unit */
    NK_DISCRETE,      /* name, unit, a: start value */
    NK_INSTANCE,      /* str: component type, name, list: NK_MODIFIER */
    NK_MODIFIER,      /* name, a: value */
    NK_EQUATION,      /* a: lhs, b: rhs */
    NK_CONNECT,       /* list: NK_REF */
    NK_WHEN,          /* a: condition, list: body (NK_ASSIGN, NK_REINIT) */
    NK_EVERY,         /* a: period, list: body (NK_ASSIGN) */
    NK_ASSIGN,        /* a: NK_REF target, b: value */
    NK_REINIT,        /* a: NK_REF state, b: value */
    NK_ANNOT,         /* name: reduce/implicit/explicit/..., list: args */
    NK_INITIAL,       /* list: NK_EQUATION, the equations of an 'initial equation' section */
    /* expressions */
    NK_NUM,           /* num (already SI), unit: literal unit if any, flag: 1 if it had a unit */
    NK_REF,           /* name: dotted path as written ("a.b.c"); "c[].n" with list: the index expressions */
    NK_TIME,
    NK_UNARY,         /* op: '-', '!', a */
    NK_BINARY,        /* op: TOKEN kind of operator, a, b */
    NK_IF,            /* a: cond, b: then, c: else */
    NK_CALL,          /* name, list: args (der, pre, builtins, user functions) */
    NK_TABLE,         /* table literal or csv: flag 1/2 dims, list: args, see parser */
    NK_MATRIX,        /* list of NK_ROW */
    NK_ROW,           /* list of NK_NUM expressions */
    NK_STR,           /* str */
    NK_ENUM,          /* name, list: NK_REF literals (type NAME = enum(a, b, ...)) */
    NK_EXTENDS,       /* str: base component, list: NK_MODIFIER */
    NK_FOR,           /* name: loop variable, a, b: first and last value, list: members */
    NK_ARRAY,         /* list: elements ({7, 7, 5, 10}) */
    NK__COUNT
} NodeKind;

typedef struct NodeList {
    Node **v;
    int n, cap;
} NodeList;

struct Node {
    NodeKind kind;
    Span span;
    const char *name;                             /* identifier or dotted path */
    Span name_span;
    const char *str;                              /* type name, path, string literal */
    int op;                                       /* operator token for NK_UNARY/NK_BINARY */
    int flag;
    double num;
    Unit unit;                                    /* declared or literal unit */
    int has_unit;
    Span unit_span;
    Node *a, *b, *c;                              /* declarations and instances: c is the array size or NULL */
    NodeList list;
    NodeList annots;                              /* @reduce etc. on declarations */
};

/* binary operators (NK_BINARY.op); ORDER OP */
enum { OP_ADD = 1, OP_SUB, OP_MUL, OP_DIV, OP_POW, OP_LT, OP_LE, OP_GT, OP_GE, OP_EQ, OP_NE,
       OP_AND, OP_OR, OP_NOT, OP_NEG };
const char *op_name(int op);

/* ast.c */
Node *ast_new(Arena *a, NodeKind k, Span s);
void ast_push(Arena *a, NodeList *l, Node *n);
void ast_dump(FILE *f, const Node *n, int depth);
const char *ast_kind_name(NodeKind k);

/* parse.c (wraps the flex scanner and bison parser): NULL on I/O error.
   Syntax errors are reported through diag and counted; the tree returned
   holds whatever parsed. */
Node *parse_file(Arena *a, const char *path, Span from);
Node *parse_string(Arena *a, const char *name, const char *text);
/* path opened for reading only if it is a regular file (a FIFO would wait for a
   writer): NULL with errno, EINVAL for one that is not regular; flatten.c's tables too */
FILE *parse_open_regular(const char *path);

/* --------------------------------------------------------------- expr.c */

/* The expression DAG of the flat system: hash-consed, simplified on
   construction, so equal subexpressions are the same pointer. */
typedef enum {                                    /* ORDER EX */
    EX_NUM,      /* num */
    EX_VAR,      /* var: index into FlatSystem.vars */
    EX_TIME,
    EX_NEG,      /* a[0] */
    EX_ADD, EX_SUB, EX_MUL, EX_DIV, EX_POW,      /* a[0] op a[1] */
    EX_LT, EX_LE, EX_GT, EX_GE, EX_EQ, EX_NE,     /* relations: value 1.0 or 0.0 */
    EX_AND, EX_OR, EX_NOT,
    EX_IF,       /* a[0] ? a[1] : a[2] */
    EX_CALL,     /* fn, a[0..nargs-1] */
    EX_TABLE1,   /* table: linear interpolation of a[0], clamped */
    EX_TABLE1D,  /* table: slope of the interpolant at a[0] (derivative of EX_TABLE1) */
    EX_TABLE2,   /* table: bilinear in a[0], a[1], clamped */
    EX_TABLE2DX, EX_TABLE2DY,                     /* partial slopes of EX_TABLE2 */
    EX_PRE,      /* var: value of a discrete variable before the event */
    EX__COUNT
} ExprKind;

typedef enum {                                    /* ORDER FN */
    FN_SQRT, FN_EXP, FN_LOG, FN_SIN, FN_COS, FN_TAN, FN_TANH, FN_ATAN, FN_ATAN2,
    FN_ABS, FN_SIGN, FN_MIN, FN_MAX, FN__COUNT
} BuiltinFn;

typedef struct Expr Expr;
struct Expr {
    ExprKind kind;
    int fn;                                       /* EX_CALL: BuiltinFn */
    int nargs;                                    /* children in a[], for every kind (0 for leaves) */
    Expr *a[3];
    double num;                                   /* EX_NUM */
    int var;                                      /* EX_VAR, EX_PRE */
    int table;                                    /* EX_TABLE*: index into FlatSystem.tables */
    unsigned hash;
    int id;                                       /* creation order: stable, for dumps and CSE */
    Expr *next_in_bucket;
};

typedef struct ExprPool ExprPool;

ExprPool *expr_pool_new(Arena *a);
Expr *expr_num(ExprPool *p, double v);
Expr *expr_var(ExprPool *p, int var);
Expr *expr_pre(ExprPool *p, int var);
Expr *expr_time(ExprPool *p);
Expr *expr_unary(ExprPool *p, ExprKind k, Expr *a);           /* EX_NEG, EX_NOT */
Expr *expr_binary(ExprPool *p, ExprKind k, Expr *a, Expr *b); /* EX_ADD..EX_OR */
Expr *expr_if(ExprPool *p, Expr *c, Expr *t, Expr *e);
Expr *expr_call(ExprPool *p, BuiltinFn fn, int nargs, Expr **args);
Expr *expr_table(ExprPool *p, ExprKind k, int table, Expr *x, Expr *y);  /* y NULL for 1-D */
/* convenience */
Expr *expr_add(ExprPool *p, Expr *a, Expr *b);
Expr *expr_sub(ExprPool *p, Expr *a, Expr *b);
Expr *expr_mul(ExprPool *p, Expr *a, Expr *b);
Expr *expr_div(ExprPool *p, Expr *a, Expr *b);
Expr *expr_neg(ExprPool *p, Expr *a);

int expr_is_num(const Expr *e, double v);
int expr_depends(const Expr *e, int var);         /* does e mention var (EX_VAR) */
/* Calls fn(ctx, var) once per distinct EX_VAR index in e (not EX_PRE). */
void expr_each_var(const Expr *e, void (*fn)(void *ctx, int var), void *ctx);
Expr *expr_subst(ExprPool *p, Expr *e, int var, Expr *with);
/* Replace every EX_VAR v for which map[v] != NULL by map[v]. */
Expr *expr_subst_map(ExprPool *p, Expr *e, Expr **map, int nvars);
/* e with every occurrence of the node target replaced by with. */
Expr *expr_replace(ExprPool *p, Expr *e, const Expr *target, Expr *with);
/* e's kind over the children kids[0..nargs-1] (the simplifying constructors);
   e itself where no child changed. */
Expr *expr_rebuild(ExprPool *p, Expr *e, Expr **kids);
/* If e is affine in var, e = coef*var + rest, with coef and rest free of var:
   returns 1 and sets *coef, *rest. Otherwise 0. */
int expr_linear(ExprPool *p, Expr *e, int var, Expr **coef, Expr **rest);
/* Constant value if e mentions no variable, pre(), time or table (table data
   lives in the FlatSystem, so a table of a constant is not constant here). */
int expr_const_value(const Expr *e, double *out);

/* Numeric value of e with vars[v] for EX_VAR and EX_PRE v, t for EX_TIME;
   table nodes call tab(ctx, node, a[0], a[1] or 0), or are NaN when tab is
   NULL. Arithmetic as in the emitted double code (fmin/fmax, pow); the
   untaken branch of an if is not evaluated. */
typedef double (*ExprTableEval)(void *ctx, const Expr *e, double x, double y);
double expr_eval(const Expr *e, const double *vars, double t);
double expr_eval_tab(const Expr *e, const double *vars, double t, ExprTableEval tab, void *ctx);

/* Symbolic derivative de/dvar; conditions of EX_IF are held constant. */
Expr *expr_diff(ExprPool *p, Expr *e, int var);
/* expr_diff, but tanh(u) by its secant through 0: d tanh(u) -> tanh(u)/u du
   (1 at u = 0). Not a derivative: the matrix of the real-time step. */
Expr *expr_diff_secant(ExprPool *p, Expr *e, int var);

const char *expr_fn_name(BuiltinFn fn);           /* "sqrt", ... */
int expr_fn_lookup(const char *name, int *nargs); /* -1 if not a builtin */

/* Printing: names come from a callback, name(ctx, f, node), which writes:
   - for EX_VAR, EX_PRE, EX_TIME: the whole operand ("piston.x", "pre(gear)",
     "time"; in C "s->x", "t"), printed as an atom without brackets;
   - for EX_TABLE1/1D/2/2DX/2DY: the whole call, arguments included, e.g.
     "tab3(x)", "dtab3(x)" or "M_lin1(M_t3_x, M_t3_z, 4, x)", choosing by
     e->kind and e->table and printing a[0] (and a[1]) by calling back into
     the same printer: expr_print, expr_print_c or cse_print_c with the same
     name and ctx (cse_emit_needed has already declared their temporaries).
   name may be NULL: v3, pre(v3), time, table3(..), table3_d(..),
   table3_dx(..), table3_dy(..).
   Readable text: numbers as integers or the shortest of %.15g/%.16g/%.17g
   that reads back, brackets only where precedence needs them
   (|| < && < relations < + - < * / < unary - ! < ^), "if c then a else b",
   relations and logic as in C; deterministic, for golden dumps.
   C text (real "double" or "float"): see expr.c's printing section. */
typedef void (*ExprNamer)(void *ctx, FILE *f, const Expr *e);
void expr_print(FILE *f, const Expr *e, ExprNamer name, void *ctx);  /* readable infix, for dumps */
void expr_print_c(FILE *f, const Expr *e, ExprNamer name, void *ctx, const char *real); /* C99 */

/* Common-subexpression emission: nodes used more than once among the roots
   (and not trivial: numbers, variables, time, pre() and their negations) are
   given temporaries named t<id>. Temporaries are hoisted out of if branches
   (evaluated unconditionally) and stay valid until cse_reset_scope, so reset
   whenever a variable they may read changes (new function, Newton iteration). */
typedef struct CseSet CseSet;
CseSet *cse_new(Arena *a);
void cse_add_root(CseSet *s, Expr *e);            /* count uses below e */
/* Emit "const <real> tN = ...;" lines (indent given) for shared nodes needed
   by e that are not yet emitted, then the caller prints e with cse_print_c. */
void cse_emit_needed(CseSet *s, FILE *f, const Expr *e, ExprNamer name, void *ctx,
                     const char *indent, const char *real);
void cse_print_c(CseSet *s, FILE *f, const Expr *e, ExprNamer name, void *ctx, const char *real);
void cse_reset_scope(CseSet *s);                  /* forget emitted temporaries (new C block) */
/* on: temporaries declared from now on are named t_<hex>, from a hash of
   what they compute (not node ids), so an unrelated model edit does not
   rename them; off: t<id> again. */
void cse_set_stable(CseSet *s, int on);
/* A C block nested in the current one: the temporaries emitted so far stay
   visible in it, the ones it emits are forgotten at cse_leave (give it what
   cse_enter returned); one level is remembered (an inner cse_reset_scope
   keeps the enclosing block's temporaries visible). */
int cse_enter(CseSet *s);
void cse_leave(CseSet *s, int saved);
/* Held relations (numerics.md §6): held(ctx, e) gives the slot k of a
   relation whose value the C code reads as d->rel_k instead of computing
   it, or -1; NULL (the default) computes every relation. Counting and
   temporaries skip a held relation's operands. */
typedef int (*ExprHeld)(void *ctx, const Expr *e);
void cse_set_held(CseSet *s, ExprHeld held, void *ctx);
/* Divisions printed as products: recip(ctx, c) gives the C text of 1/c (a
   derived parameter) for a denominator c, or NULL to print a / c; a / c
   then prints as a*(that). NULL (the default) prints every division. */
typedef const char *(*ExprRecip)(void *ctx, const Expr *c);
void cse_set_recip(CseSet *s, ExprRecip recip, void *ctx);

/* --------------------------------------------------------------- flatten.c */

typedef enum {                                    /* ORDER VK */
    VK_STATE,        /* integrated; known during the sort */
    VK_DER,          /* der(x): an unknown; .state names its state */
    VK_ALG,          /* algebraic unknown (ports, vars, outputs) */
    VK_PARAM,        /* tunable parameter */
    VK_DPARAM,       /* parameter defined from other parameters: computed at init */
    VK_INPUT,        /* from CSV at run time or its default expression */
    VK_DISCRETE      /* changes only at events */
} VarKind;

enum { ANN_NONE = 0, ANN_REDUCE, ANN_IMPLICIT, ANN_EXPLICIT };

typedef struct FlatVar {
    const char *name;                             /* model path, "piston.x" */
    VarKind kind;
    Unit unit;
    int has_unit;
    Expr *start;                                  /* state/discrete start, param value, input default */
    Span span;                                    /* declaration */
    int partner;                                  /* STATE <-> DER index, -1 otherwise */
    int is_output;                                /* listed as a model output */
    int annot;                                    /* ANN_* */
    int alias_of;                                 /* -1, or var it was replaced by (alias elimination) */
    double alias_sign;                            /* this = alias_sign * alias_of */
    double atol;                                  /* @atol of a state, 0: default */
    double nominal;                               /* @nominal of a state or output (the verification's scale), 0: none */
    int start_given;                              /* start set by a modifier or in the model itself */
    Span start_span;                              /* the start value's expression */
    int index_role;                               /* IX_*: what index reduction made of it */
    const char *type_name;                        /* "Integer", an enumeration's name, or NULL: Real */
    int no_start;                                 /* state declared without a start value: an initial equation must determine it (start 0 is Newton's guess) */
    int has_bounds;                               /* parameter with @min/@max/@positive: lo <= value <= hi */
    double lo, hi;                                /* @positive is lo = the least positive double */
} FlatVar;

typedef struct FlatEq {
    Expr *lhs, *rhs;                              /* lhs = rhs */
    Span span;
    int removed;                                  /* dropped by alias elimination */
} FlatEq;

typedef struct FlatAction {                       /* one statement of a when or every body */
    int is_reinit;
    int var;                                      /* discrete var or state */
    Expr *value;
    Span span;
} FlatAction;

typedef struct FlatWhen {
    Expr *cond;                                   /* fires when it becomes true */
    double period;                                /* > 0: an 'every' block instead (its value at compile time) */
    int period_var;                               /* an every block's parameter period: its var, else -1 */
    FlatAction *acts;
    int nacts;
    Span span;
} FlatWhen;

typedef struct FlatTable {
    int dims;                                     /* 1 or 2 */
    int nx, ny;
    double *x, *y;                                /* breakpoints, strictly increasing */
    double *z;                                    /* nx values (1-D) or nx*ny row-major (2-D) */
    Span span;
    const char *origin;                           /* "inline" or the CSV path */
} FlatTable;

typedef struct FlatOutput {
    const char *name;
    int var;                                      /* the ALG var holding it */
} FlatOutput;

typedef struct FlatSystem {
    const char *model;                            /* model (top component) name */
    const char *file;                             /* main source path */
    Span span;                                    /* the model's name in its declaration */
    Arena *arena;
    ExprPool *pool;
    FlatVar *vars;   int nvars, capvars;
    FlatEq *eqs;     int neqs, capeqs;
    FlatWhen *whens; int nwhens, capwhens;
    FlatTable *tables; int ntables, captables;
    FlatOutput *outputs; int noutputs, capoutputs;
    FlatEq *ieqs;    int nieqs, capieqs;          /* initial equations: hold at t0 only */
    int *recip;      int nrecip;                  /* per var: the derived var holding 1/var, or -1
                                                     (sched_hoist_params; the event code's divisions) */
} FlatSystem;

/* sema.c: names, types, units over the AST of the main file and imports;
   returns the top model node or NULL. Reports through diag. */
typedef struct Program Program;
/* include: the -I directories searched for imports after the importing file's own */
Program *sema_check(Arena *a, Node *file, const char *path, const char *const *include, int ninclude);
/* flatten.c */
FlatSystem *flat_build(Arena *a, Program *prog);
int flat_add_var(FlatSystem *fs, const char *name, VarKind k, Span s);
void flat_dump(FILE *f, const FlatSystem *fs);
void flat_name_var(void *fs, FILE *f, const Expr *e);   /* ExprNamer printing model paths */

/* alias.c: remove a = b and a = -b equations between unknowns */
void alias_eliminate(FlatSystem *fs);

/* ---------------------------------------------------------------- index.c */

/* What index reduction made of a variable (FlatVar.index_role). */
enum { IX_NONE, IX_KEPT, IX_DROPPED, IX_DUMMY };

typedef struct IndexResult {
    int reduced;                                  /* 1: equations were differentiated */
    int *eqs, neqs;                               /* the equations added (FlatSystem.eqs indices) */
    int *src;                                     /* per added equation: the one it is d/dt of */
    int *level;                                   /* per added equation: times differentiated */
    int *vars, nvars;                             /* the derivative unknowns added */
} IndexResult;

/* Pantelides's algorithm, then dummy derivatives (Mattsson-Soderlind): where
   constraints between states keep equations and unknowns from pairing up,
   differentiate them and make some states algebraic. Leaves fs as it is when
   the system pairs up already or is singular for another reason (sched_build
   then reports it). Errors through diag. */
IndexResult *index_reduce(FlatSystem *fs);
void index_dump(FILE *f, const FlatSystem *fs, const IndexResult *r);
/* The states kept and dropped, one line, or nothing without index reduction. */
void index_summary(FILE *f, const FlatSystem *fs);
struct Schedule;
/* The start values given for dropped states against what the constraints
   make of the kept states' start values (at t = 0, default parameters). */
void index_check_starts(const struct Schedule *s);

/* ------------------------------------------------------------------ blt.c */

/* Incidence of the sort: equation i mentions unknowns adj[i][0..deg[i]-1]. */
typedef struct BltGraph {
    int neq, nvar;
    int **adj;
    int *deg;
} BltGraph;

typedef struct BltBlock {
    int n;                                        /* size */
    int *eqs;                                     /* equations of the block */
    int *vars;                                    /* unknowns, vars[k] matched to eqs[k] */
} BltBlock;

typedef struct BltResult {
    int *match_eq;                                /* per var: matched equation or -1 */
    int *match_var;                               /* per equation: matched var or -1 */
    int nblocks;
    BltBlock *blocks;                             /* in evaluation order */
} BltResult;

/* Maximum matching (augmenting paths) then Tarjan's strongly connected
   components of the dependency graph; blocks come out in evaluation order.
   Returns the number of unmatched equations + unmatched vars (0: success).
   neq and nvar may differ. On failure match_eq/match_var are still filled
   (-1: unmatched) and nblocks is 0. Everything in out lives in a; repeated
   unknowns in a row are ignored; the result does not depend on row order. */
int blt_sort(Arena *a, const BltGraph *g, BltResult *out);
/* The unmatched equations and unknowns of r, ascending, in arrays from a. */
void blt_unmatched(Arena *a, const BltGraph *g, const BltResult *r,
                   int **eqs, int *neq, int **vars, int *nvar);

/* Dulmage-Mendelsohn explanation of a structurally singular system, from the
   maximum matching of blt_sort. Independent of which maximum matching it was. */
typedef struct BltDiagnosis {
    int *over_eqs, nover_eqs;                     /* equations some maximum matching leaves unmatched */
    int *over_vars, nover_vars;                   /* the unknowns they mention: nover_eqs - nover_vars extra equations */
    int *under_vars, nunder_vars;                 /* unknowns some maximum matching leaves unmatched */
    int *under_eqs, nunder_eqs;                   /* the equations mentioning them: nunder_vars - nunder_eqs missing */
} BltDiagnosis;
/* All arrays ascending, from a; all empty when blt_sort returned 0. */
void blt_diagnose(Arena *a, const BltGraph *g, const BltResult *r, BltDiagnosis *out);

/* -------------------------------------------------------------- schedule */

typedef enum { SK_ASSIGN, SK_NEWTON } StepKind;

typedef struct SchedStep {                        /* one BLT block turned into code */
    StepKind kind;
    int n;
    int *vars;                                    /* unknowns solved */
    int *eqs;
    Expr **value;                                 /* SK_ASSIGN: vars[0] = value[0] */
    Expr **resid;                                 /* SK_NEWTON: residuals, n */
    Expr **jac;                                   /* SK_NEWTON: n*n row-major d resid_i / d var_j */
} SchedStep;

typedef struct Schedule {
    FlatSystem *fs;
    SchedStep *steps;
    int nsteps;
    int nstates;
    int *states;                                  /* VK_STATE var indices, in state order */
    Expr **der;                                   /* per state: derivative, in terms of states/params/inputs */
    Expr **jac;                                   /* nstates*nstates row-major d der_i / d x_j, or NULL
                                                     (also NULL above SCHED_JAC_DENSE_MAX states: jac_val) */
    int has_newton;                               /* some block needs Newton: no symbolic jac yet */
    /* The same Jacobian over its structural nonzeros (d der_i / d x_j where
       der_i reads x_j and the derivative is not the number 0), compressed
       sparse column as SUNDIALS' CSC matrices: column j holds
       jac_val[k], row jac_row[k], for k in jac_colptr[j] .. jac_colptr[j+1]-1,
       rows ascending. Set whenever the symbolic Jacobian is (jac_colptr NULL
       otherwise). */
    size_t jac_nnz;
    size_t *jac_colptr;                           /* nstates + 1 */
    int *jac_row;
    Expr **jac_val;
    Expr **value_of;                              /* per var: explicit value in knowns, or NULL */
    int nroots;
    Expr **roots;                                 /* zero-crossing functions */
    /* the initial system (sched_init_system): ninit initial equations, each
       releasing one state from its start value; init_resid in terms of
       states and knowns when init_jac is set (no Newton block), else in
       terms of the variables NAME_solve computes (finite differences) */
    int ninit;
    int *init_state;                              /* released state (var index), per initial equation */
    int *init_eq;                                 /* index into fs->ieqs, in the same order */
    Expr **init_resid;
    Expr **init_jac;                              /* ninit*ninit row-major d resid_i / d state_j, or NULL */
} Schedule;

Schedule *sched_build(FlatSystem *fs);            /* NULL after reporting errors */
/* The dense s->jac is kept up to this many states (its n*n pointers); above
   it only the sparse form (jac_colptr, jac_row, jac_val) exists. */
#define SCHED_JAC_DENSE_MAX 1024
/* e reads a state, unknown, input or time (changes between events) */
int sched_continuous(const FlatSystem *fs, const Expr *e);
/* The system NAME_step integrates: states with group[i] == GROUP_REDUCED
   (full->states order) replaced by their quasi-steady equations. */
Schedule *sched_build_rt(FlatSystem *fs, const Schedule *full, const int *group);
/* Replace parameter-only subexpressions of both schedules by derived
   parameters (new VK_DPARAM vars of full->fs), so calls don't recompute them. */
void sched_hoist_params(Schedule *full, Schedule *rt);
void sched_dump_blt(FILE *f, const Schedule *s);

/* ---------------------------------------------------------------- stiff.c */

/* Real-time partition of the states for a fixed step h (DESIGN.md §3). */
enum { GROUP_EXPLICIT, GROUP_IMPLICIT, GROUP_REDUCED };

typedef struct StiffState {
    int var;                                      /* VK_STATE var index */
    double tau;                                   /* fastest time constant it takes part in, s (min over points) */
    int group;                                    /* GROUP_* */
    const char *reason;                           /* one line, for spool report */
    int singular;                                 /* annotated @reduce, quasi-steady equation singular at singular_t */
    double singular_t;
} StiffState;

typedef struct StiffResult {
    int n;                                        /* = Schedule.nstates, same order */
    StiffState *st;
    int npoints;                                  /* operating points analysed */
    double t_first, t_last;                       /* the span they sample, s */
    double h;                                     /* the step classified for */
    double h_explicit;                            /* largest stable explicit-Euler step of the full model, s;
                                                     0: none (an undamped or growing oscillation), inf: any */
    double t_unstable;                            /* h_explicit 0: the first point that makes it so */
    double *J;                                    /* the sampled Jacobians, npoints of n*n column-major */
    int nsteps;                                   /* CVODE steps the reduced set was checked at (0: none) */
    int rr_n;                                     /* after stiff_fold_check: states in the reduced set R */
    double rr_det_min;                            /* and the smallest |det J_RR| over those steps */
} StiffResult;

/* Classify the states of s for step h from Jacobians sampled along a
   reference run (file written by a simulator's --jacobians option).
   Annotations @reduce/@implicit/@explicit override. 0 ok, 1 after an error. */
int stiff_analyse(Arena *a, const Schedule *s, const char *samples_path, double h, StiffResult *out);
/* The reduced states of out checked at every CVODE step of the reference
   run (a --jacobians-steps file): where J_RR's eigenvalues are not all fast
   (h*|lambda| >= 5) and decaying, a fold, the state leaves the reduced
   group. 0 ok, 1 after an error. */
int stiff_fold_check(Arena *a, const Schedule *s, const char *steps_path, StiffResult *out);
/* The bound of NAME_step's validity indicator for the reduced states of
   group (EmitOptions.rr_bound): RR_MARGIN times the smallest |det J_RR|
   stiff_fold_check saw, when group reduces that set and it has 1 to
   RR_MAX states; else 0, no indicator. */
#define RR_MARGIN 0.5
#define RR_MAX 8                                  /* cofactors up to 3 states, a straight-line LU above */
double stiff_rr_bound(const StiffResult *r, const int *group);
void stiff_report(FILE *f, const Schedule *s, const StiffResult *r);
/* Eigenvalues lr[k] + i*li[k] of the n x n column-major J and participation
   factors P[i + k*n] of state i in mode k (each mode's column sums to 1);
   the arrays hold n, n and n*n. R, if not NULL (n*n): |r_ik|, the modulus of
   state i's component of mode k's unit right eigenvector. 0 ok, 1 after an
   error (LAPACK failed). */
int stiff_modes(int n, const double *J, double *lr, double *li, double *P, double *R);
/* The groups of r for EmitOptions.group, after refusing every annotated
   @reduce whose quasi-steady equation is singular (made implicit, the reason
   in r's table; with warn also on stderr). Allocated in a. */
int *stiff_groups(Arena *a, const FlatSystem *fs, StiffResult *r, int warn);
/* The LU without pivoting that NAME_step does, at every sampled point (the
   reduced system's Jacobian: a Schur complement where states are reduced):
   for each block of the plan p and each of its matrices I - c*J_bb, the
   plan's factor program executed on the sampled entries it stores. lo[b],
   hi[b]: the smallest and largest |pivot| over the points (scale-free:
   compare with 1); ops[b]: the operations one factorisation executed.
   Returns the points used. */
struct RtPlan;                                    /* rtplan.c */
int stiff_pivot_check(const StiffResult *r, const struct RtPlan *p, double *lo, double *hi, int *ops);

/* ----------------------------------------------------------------- emit.c */

enum { NEWTON_ITERS = 12 };                       /* Newton blocks: fixed count, same cost every call */
enum { EVENT_ITERS = 20 };                        /* NAME_event: passes of the event iteration at most */

typedef struct RtPlan RtPlan;
typedef struct EmitOptions {
    const char *outdir;
    double step;                                  /* fixed step h for NAME_step, seconds */
    const int *group;                             /* per state (Schedule order): GROUP_*, or NULL: no NAME_step */
    const Schedule *rt;                           /* sched_build_rt of the same groups, with group */
    int scheme;                                   /* SCHEME_*: the integration formula of NAME_step */
    const RtPlan *plan;                           /* rtplan_build of the above, with group */
    double rr_bound;                              /* > 0: NAME_step's validity indicator of the reduced
                                                     set, (-1)^m det J_RR >= rr_bound (emit_step_status) */
} EmitOptions;

/* NAME_step's formula: ROS2 (two stages, second order, L-stable; Heun on the
   explicit states), or linearly implicit Euler (one stage, first order; explicit
   Euler on the explicit states). A real-time system that keeps a Newton block
   has no symbolic Jacobian and always gets the one-stage formula. */
enum { SCHEME_ROS2, SCHEME_EULER };
/* The formula emit_model writes for NAME_step under o: SCHEME_*. */
int emit_step_scheme(const EmitOptions *o);

int emit_model(const Schedule *s, const EmitOptions *o);   /* 0 ok */

typedef struct OpCount {
    long add, mul, div, sqrt, transc, cmp;        /* transc: pow, exp, log, trigonometric */
} OpCount;
/* The static operation count of the NAME_step that emit_model would write. */
int emit_step_opcount(const Schedule *s, const EmitOptions *o, OpCount *out);

/* -------------------------------------------------------------- rtplan.c */

/* The real-time plan: what NAME_step computes, decided once (rtplan_build
   after sched_build_rt); emit.c prints it, stiff_pivot_check executes its
   LU, the operation count counts what is printed. Indices i, j, k in an
   RtLuOp are members of the block (0..n-1). ORDER RT_OP */
enum { RT_PIVOT, RT_UNIT, RT_SCALE, RT_UPDATE, RT_FORWARD, RT_BACK, RT_DIAG };
typedef struct RtLuOp {
    int kind;                                     /* RT_*: see rtplan.c's lu_program */
    int i, j, k;
} RtLuOp;
typedef struct RtBlock {                          /* one diagonal block of the implicit states */
    int n;
    int *member;                                  /* rt state index of each member, ascending */
    char *sym;                                    /* n*n row-major: J_ij structurally nonzero */
    char *nz;                                     /* n*n row-major: A_ij stored (fill included) */
    int *order;                                   /* order[s]: the member pivoted at elimination step s */
    int *pos;                                     /* pos[i]: the step that pivots member i */
    char *one;                                    /* one[i]: its pivot is exactly 1 (J_ii = 0, never updated) */
    int nstored;                                  /* entries stored: nz less the unit pivots */
    RtLuOp *factor;                               /* the LU, in order: RT_PIVOT/UNIT, SCALE, UPDATE */
    int nfactor;
    RtLuOp *solve;                                /* A z = v: RT_FORWARD, then RT_BACK and RT_DIAG */
    int nsolve;
} RtBlock;
struct RtPlan {
    const Schedule *rt;                           /* the reduced system it was built for */
    const int *group_of;                          /* and the groups (EmitOptions.group) */
    int nfull;                                    /* states of the full schedule */
    int symbolic;                                 /* from rt->jac; else forward sensitivities (a Newton block) */
    int scheme;                                   /* SCHEME_* the step takes */
    double h, gamma;                              /* the step, s; ROS2's gamma (1 + 1/sqrt(2)) or 1 */
    int nmat;                                     /* matrices I - c[m]*J per block: 2 for ROS2, else 1 */
    double c[2];                                  /* gamma*h (ROS2), then h */
    int n;                                        /* states of rt, in its order */
    int *group;                                   /* per rt state: GROUP_EXPLICIT or GROUP_IMPLICIT */
    int *full;                                    /* per rt state: its index in the full schedule */
    int *blk, *mem;                               /* per rt state: block (-1: explicit), index in it */
    int *imp;                                     /* per rt state: index among the implicit ones, or -1 */
    int *impl, ni;                                /* the implicit states' vars, rt order */
    Span *span;                                   /* per rt state: the equation of its derivative */
    int nb;
    RtBlock *b;
    char *dep;                                    /* sensitivity step: var v depends on implicit k */
    int ndepvars;
};
/* The plan for o (group, rt, step, scheme) over the full schedule s, or NULL
   without a real-time system. Allocated in a. */
RtPlan *rtplan_build(Arena *a, const Schedule *s, const EmitOptions *o);
/* o->plan, checked to be the plan of o's groups, rt and step; NULL without
   a real-time system. */
const RtPlan *rtplan_of(const EmitOptions *o);
/* Sensitivity step: var depends on implicit state k (0 for vars added later). */
int rtplan_dep(const RtPlan *p, int var, int k);
/* Execute block b's factor program on A (row-major n*n, stored entries
   set) with q (n) for the inverse pivots; |pivot| folded into lo and hi.
   Returns the operations executed. */
int rtplan_factor(const RtBlock *b, double *A, double *q, double *lo, double *hi);

/* -------------------------------------------------------------- verify.c */

/* The generated step against CVODE over the reference horizon (docs/numerics.md §9). */
typedef struct VerifyResult {
    int n;                                        /* signals: the states, then the outputs */
    int nstates;
    const char **name;
    double *nrmse;                                /* per signal: RMSE / scale (inf: not finite) */
    double *rmse, *scale;                         /* per signal: the RMSE and what it was divided by */
    double *nominal, *atol;                       /* per signal: the floors of the scale, 0 where none */
    char *by;                                     /* per signal: the scale is the reference's 'r'ange, 'm'agnitude, 'n'ominal or 'a'tol */
    int judged;                                   /* signals judged[..n-1] are held to the limit: the outputs (all if none) */
    int worst;                                    /* the judged signal of the largest, -1: none */
    int rows;                                     /* instants compared */
    int failed;                                   /* the step's run failed (exit status != 0) */
    double stop, sample;                          /* the span 0..stop, every sample s */
} VerifyResult;
/* r's signals: the states and outputs of s (nrmse unset). */
void verify_signals(Arena *a, const Schedule *s, VerifyResult *r);
/* NRMSE of every signal of r, run against ref, on their common instants
   (the last row of an instant). 0 ok, 1 after an error (reported). */
int verify_compare(const char *ref_path, const char *run_path, VerifyResult *r);
typedef struct Verification {
    double tol;                                   /* the limit on every signal's NRMSE (--verify-tol; 0.01) */
    int strict;                                   /* --verify-tol given: above it, no code is written */
    VerifyResult main;                            /* the step as compiled */
    int nalt;                                     /* above the limit: the same with one group made implicit */
    int alt_from[2];                              /* GROUP_EXPLICIT, GROUP_REDUCED: the group made implicit */
    VerifyResult alt[2];
} Verification;
/* Verify the step of eo (its groups and rt schedule) against CVODE from 0
   to horizon, with input (NULL: the input defaults); above v->tol also with
   each of the explicit and reduced groups made implicit. 0 ok, 1 after an
   error (reported). */
int verify_step(Arena *a, FlatSystem *fs, const Schedule *s, const EmitOptions *eo, const char *path, double horizon,
                const char *input, Verification *v);
int verify_exceeds(const Verification *v);        /* the step failed, or a signal is above v->tol */
/* One line (full: and a line per signal, for spool report; else prefixed
   "spool: " for a warning on stderr), then the attribution runs. */
void verify_print(FILE *f, Arena *a, const Verification *v, double step, int full);

/* ------------------------------------------------------------- options.c */

/* The spool command line, for main.c. */
typedef enum { CMD_NONE, CMD_CHECK, CMD_COMPILE, CMD_RUN, CMD_REPORT, CMD_FMU, CMD_RT, CMD_DIFF, CMD_PLOT, CMD_GOLDEN,
               CMD__COUNT } Command;  /* ORDER CMD; the commands that take two files last */
extern const char *const opt_command_names[];       /* ORDER CMD */
enum { DUMP_AST = 1, DUMP_FLAT = 2, DUMP_BLT = 4, DUMP_ALIAS = 8, DUMP_INDEX = 16 };

typedef struct Args {
    Command cmd;
    const char *file;                             /* the model file */
    const char *outdir;                           /* compile, rt: -o DIR */
    const char *model;                            /* --model: accepted, not used yet */
    double step;                                  /* --step in seconds; default 1 ms */
    double horizon;                               /* report: --horizon of the reference run, default 0.5 s */
    int step_given;                               /* --step on the command line: compile emits NAME_step */
    const char *input;                            /* report: --input CSV of the reference run, or NULL */
    int scheme;                                   /* --scheme: SCHEME_* of NAME_step */
    double verify_tol;                            /* --verify-tol: the step's NRMSE limit (default 0.01) */
    int verify_strict;                            /* --verify-tol given: refuse above it */
    int no_verify;                                /* --no-verify */
    int dump;                                     /* check: DUMP_* bits */
    int solver_rt;                                /* run --solver rt: the generated step is needed */
    char **sim;                                   /* run: options for the simulator (spool_main) */
    int nsim;
    const char **include;                         /* -I DIR, in order */
    int ninclude, capinclude;
    /* diff, plot, golden (compare/): file is REF, RUN or the model */
    const char *file2;                            /* diff: RUN; plot: REF (or NULL); golden: the golden CSV */
    const char *tolfile;                          /* --tol FILE */
    double abs, rel, time_tol, nrmse;             /* --abs, --rel, --time-tol, --nrmse (a fraction) */
    unsigned tol_given;                           /* which of them were given: TOL_* bits of compare.h */
    const char *signals;                          /* --signals a,b,... (globs) */
    const char *report;                           /* --report DIR */
    int report_all;                               /* --report-all: passing signals too */
    const char *output;                           /* plot: -o FILE.svg; fmu: -o NAME.fmu */
    int update;                                   /* golden --update */
} Args;
/* Fill o from argv. Returns -1 to go on with the pipeline, or the exit
   status: 0 after --help or --version, 1 after a mistake (reported). */
int opt_parse(Arena *a, Args *o, int argc, char **argv);

/* -------------------------------------------------------------- report.c */

/* What spool report prints after stiff_report (main.c's pipeline). */
/* Each reduced state's replacement: the quasi-steady equation, solved or Newton. */
void report_reduced(const Schedule *s, const EmitOptions *eo);
/* The formula of NAME_step and its static operation count. */
void report_opcount(const Schedule *s, const EmitOptions *eo);
/* The step's fixed pivot order at the sampled points (stiff_pivot_check): with
   print, a line per block; otherwise a warning on stderr where it is unsafe. */
void report_pivots(Arena *a, const Schedule *s, const StiffResult *sr, const EmitOptions *eo, int print);

/* --------------------------------------------------------------- driver.c */

/* Files and processes around the pipeline, for main.c. Errors are reported
   through diag ("spool: error: ...") and counted. */

/* A duration: plain seconds or a number with a time unit ("2", "2s", "1ms",
   "0.1ms", "100us", "1e-3", "1min"). 1 and *seconds set, or 0 if malformed. */
int driver_parse_duration(const char *text, double *seconds);
/* Seconds as the shortest %g text that reads back as the same double. */
const char *driver_seconds(Arena *a, double x);
/* spool compile: create o->outdir if missing and emit into it. 0 ok. */
int driver_compile(const Schedule *s, const EmitOptions *o);
/* spool run: emit s into a fresh temporary directory, build a simulator from
   it with the system C compiler, run it with the simulator options
   args[0..nargs-1] (spool_main's), remove the directory. Returns the
   simulator's exit status, or 1 after an error of spool's own. eo gives
   the step and, for --solver rt, the real-time partition (outdir unused). */
int driver_build_and_run(const Schedule *s, const EmitOptions *eo, char **args, int nargs);
/* spool rt: build the real-time runner (NAME_main.c calling spool_rt_main) as
   run builds its simulator; with outdir, into outdir with NAME_rt.h (the
   packet layout, written by the runner's --header) and do not run it; else
   in a temporary directory, run with the runner options args[0..nargs-1]. */
int driver_rt(const Schedule *s, const EmitOptions *eo, const char *outdir, char **args, int nargs);
int driver_signalled(void);                        /* the SIGINT/SIGTERM/SIGHUP that stopped a child, or 0 */
/* spool report, spool compile --step: build a simulator of s as spool run
   does, run it under CVODE (rtol 1e-8) from 0 to horizon with inputs from
   input_csv (NULL: the model's defaults), sampling the Jacobian at horizon/50
   intervals, and classify the states for step with stiff_analyse into out
   (whose strings live in a). model_path names the model in messages.
   0 ok, 1 after an error. */
int driver_stiffness(Arena *a, const Schedule *s, const char *model_path, double step, double horizon,
                     const char *input_csv, StiffResult *out);
/* The verification's runs (verify.c): emit s with eo's step into dir, run it
   under CVODE (rtol 1e-8) into dir/reference.csv and with the step into
   dir/step.csv, from 0 over the whole steps within horizon, on out's grid
   (set here: out->stop, out->sample). 0 ok (out->failed if the step's run
   failed), 1 after an error. */
int driver_verify_runs(Arena *a, const Schedule *s, const EmitOptions *eo, const char *model_path, const char *dir,
                       double horizon, const char *input_csv, VerifyResult *out);
char *driver_tempdir(Arena *a);                   /* mkdtemp under $TMPDIR or /tmp; NULL after an error */
int driver_remove_tree(const char *path);         /* rm -r, not following links: 0 ok */
/* The NULL-terminated argv (argv[0] the C compiler) run with its messages in
   dir/cc.log, shown only when it fails; stop signals are passed on to it. 0 ok. */
int driver_cc_run(Arena *a, const char *dir, char **argv);

/* ----------------------------------------------------------------- fmu.c */

/* spool fmu: the FMI 2.0 co-simulation FMU of s and its real-time step
   (eo->group and eo->rt set) at path: modelDescription.xml, sources/ and
   binaries/linux64/NAME.so, zipped into a temporary file beside path and
   renamed onto it at the end, so an error leaves no partial FMU. 0 ok. */
int fmu_export(const Schedule *s, const EmitOptions *eo, const char *path);

#endif
