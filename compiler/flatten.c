/*
** flatten.c: instantiate the top model into one flat system of variables and
** equations over the expression DAG, checking names and units on the way.
*/
#define _POSIX_C_SOURCE 200809L
#include "spoolc.h"
#include "sema_int.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct Inst Inst;

typedef enum { SYM_PARAM, SYM_STATE, SYM_VAR, SYM_INPUT, SYM_OUTPUT, SYM_DISCRETE, SYM_PORT, SYM_INST } SymKind;

typedef struct Port {
    const char *path;
    Node *conn;                                   /* NK_CONNECTOR */
    int *vars;                                    /* per connector variable */
    int id;
    int used_inside;                              /* connected from the parent */
} Port;

typedef struct Sym {
    const char *name;
    SymKind kind;
    Node *decl;
    int var;                                      /* flat var, for value symbols */
    Port *port;
    Inst *inst;
} Sym;

struct Inst {
    const char *path;                             /* "" for the top model */
    Node *comp;
    Inst *parent;
    Node *inst_node;                              /* NK_INSTANCE in the parent, or NULL */
    Sym *syms;
    int nsyms, capsyms;
};

/* A typed expression: the DAG node and what is known of its unit. */
typedef struct TE {
    Expr *e;
    UnitKnow k;
    Dim d;
} TE;

typedef struct FScope {                           /* a user function's formals bound to arguments */
    Node *fn;
    TE *args;
    struct FScope *outer;
} FScope;

typedef struct Elem {                             /* connection-set element: a port seen from one side */
    Port *port;
    int outside;                                  /* 1: the component's own port seen from inside */
    int parent;                                   /* union-find */
    Span span;                                    /* connect statement that added it */
} Elem;

typedef struct Ctx {
    Arena *a;
    Program *prog;
    FlatSystem *fs;
    ExprPool *pool;
    Inst **insts;  int ninsts, capinsts;
    Port **ports;  int nports, capports;
    Elem *elems;   int nelems, capelems;
    Span *reported; int nreported, capreported;
    int fn_depth;
    int depth;                                    /* conv() nesting: bounded, every later pass recurses too */
    int too_deep;                                 /* the depth limit was reported */
} Ctx;

/* ------------------------------------------------------------ helpers */

/* Report once per source span: components instantiated many times would
   otherwise repeat the same diagnostic for every instance. */
static int ferr(Ctx *cx, Span s, const char *fmt, ...) PRINTF_LIKE(3, 4);
static int ferr(Ctx *cx, Span s, const char *fmt, ...)
{
    char buf[1024];
    va_list ap;
    int i;
    for (i = 0; i < cx->nreported; i++)
        if (cx->reported[i].file == s.file && cx->reported[i].lo == s.lo && cx->reported[i].hi == s.hi)
            return 0;
    cx->reported = arena_grow(cx->a, cx->reported, &cx->capreported, cx->nreported + 1, sizeof *cx->reported);
    cx->reported[cx->nreported++] = s;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    diag_error(s, "%s", buf);
    return 1;
}

static const char *ustr(Ctx *cx, TE t)
{
    char buf[128];
    if (t.k != UK_KNOWN)
        return "(none)";
    return arena_strdup(cx->a, dim_str(t.d, buf, sizeof buf));
}

static TE te(Expr *e, UnitKnow k, Dim d)
{
    TE t;
    t.e = e;
    t.k = k;
    t.d = d;
    return t;
}

static Dim dim_one(void)
{
    Dim d;
    memset(&d, 0, sizeof d);
    return d;
}

static TE te_lit(Expr *e)
{
    return te(e, UK_LITERAL, dim_one());
}

static const char *join(Ctx *cx, const char *prefix, const char *name)
{
    return prefix[0] ? arena_printf(cx->a, "%s.%s", prefix, name) : name;
}

int flat_add_var(FlatSystem *fs, const char *name, VarKind k, Span s)
{
    FlatVar *v;
    fs->vars = arena_grow(fs->arena, fs->vars, &fs->capvars, fs->nvars + 1, sizeof *fs->vars);
    v = &fs->vars[fs->nvars];
    memset(v, 0, sizeof *v);
    v->name = name;
    v->kind = k;
    v->span = s;
    v->partner = -1;
    v->alias_of = -1;
    v->alias_sign = 1;
    return fs->nvars++;
}

static void add_eq(Ctx *cx, Expr *lhs, Expr *rhs, Span s)
{
    FlatSystem *fs = cx->fs;
    FlatEq *q;
    fs->eqs = arena_grow(cx->a, fs->eqs, &fs->capeqs, fs->neqs + 1, sizeof *fs->eqs);
    q = &fs->eqs[fs->neqs++];
    memset(q, 0, sizeof *q);
    q->lhs = lhs;
    q->rhs = rhs;
    q->span = s;
}

static Sym *add_sym(Ctx *cx, Inst *in, const char *name, SymKind k, Node *decl)
{
    Sym *s;
    in->syms = arena_grow(cx->a, in->syms, &in->capsyms, in->nsyms + 1, sizeof *in->syms);
    s = &in->syms[in->nsyms++];
    memset(s, 0, sizeof *s);
    s->name = name;
    s->kind = k;
    s->decl = decl;
    s->var = -1;
    return s;
}

static Sym *find_sym(Inst *in, const char *name, size_t len)
{
    int i;
    for (i = 0; i < in->nsyms; i++)
        if (strlen(in->syms[i].name) == len && memcmp(in->syms[i].name, name, len) == 0)
            return &in->syms[i];
    return NULL;
}

static void set_unit(FlatVar *v, Node *decl)
{
    if (decl && decl->has_unit) {
        v->unit = decl->unit;
        v->has_unit = 1;
    }
}

/* ------------------------------------------------------ instantiation */

static void instance_annotations(Ctx *cx, Inst *child, Node *m);

/* Create the variables of component comp at path, and of everything inside it. */
static Inst *instantiate(Ctx *cx, Node *comp, const char *path, Inst *parent, Node *inst_node)
{
    FlatSystem *fs = cx->fs;
    Inst *in = arena_alloc(cx->a, sizeof *in);
    int top = parent == NULL;
    int i, j;
    in->path = path;
    in->comp = comp;
    in->parent = parent;
    in->inst_node = inst_node;
    cx->insts = arena_grow(cx->a, cx->insts, &cx->capinsts, cx->ninsts + 1, sizeof *cx->insts);
    cx->insts[cx->ninsts++] = in;

    for (i = 0; i < comp->list.n; i++) {
        Node *m = comp->list.v[i];
        const char *full = m->name ? join(cx, path, m->name) : NULL;
        Sym *s;
        int v;
        if (m->kind != NK_STATE && m->kind != NK_INSTANCE && m->annots.n > 0)
            ferr(cx, m->annots.v[0]->span, "annotations apply to states and instances, not to a %s",
                 ast_kind_name(m->kind));
        switch (m->kind) {
        case NK_PARAM:
            s = add_sym(cx, in, m->name, SYM_PARAM, m);
            s->var = flat_add_var(fs, full, VK_PARAM, m->name_span);
            set_unit(&fs->vars[s->var], m);
            break;
        case NK_STATE:
            s = add_sym(cx, in, m->name, SYM_STATE, m);
            s->var = flat_add_var(fs, full, VK_STATE, m->name_span);
            set_unit(&fs->vars[s->var], m);
            v = flat_add_var(fs, arena_printf(cx->a, "der(%s)", full), VK_DER, m->name_span);
            fs->vars[v].partner = s->var;
            fs->vars[s->var].partner = v;
            if (fs->vars[s->var].has_unit) {
                Unit per_s = unit_one();
                per_s.dim.e[DIM_S] = -1;
                fs->vars[v].unit = unit_mul(fs->vars[s->var].unit, per_s);
                fs->vars[v].has_unit = 1;
            }
            for (j = 0; j < m->annots.n; j++) {
                Node *an = m->annots.v[j];
                if (strcmp(an->name, "reduce") == 0)
                    fs->vars[s->var].annot = ANN_REDUCE;
                else if (strcmp(an->name, "implicit") == 0)
                    fs->vars[s->var].annot = ANN_IMPLICIT;
                else if (strcmp(an->name, "explicit") == 0)
                    fs->vars[s->var].annot = ANN_EXPLICIT;
                else if (strcmp(an->name, "atol") != 0)
                    ferr(cx, an->name_span, "unknown annotation '@%s'; known: @reduce, @implicit, @explicit, @atol(value)", an->name);
            }
            break;
        case NK_VAR:
            s = add_sym(cx, in, m->name, SYM_VAR, m);
            s->var = flat_add_var(fs, full, VK_ALG, m->name_span);
            set_unit(&fs->vars[s->var], m);
            break;
        case NK_INPUT:
            s = add_sym(cx, in, m->name, SYM_INPUT, m);
            s->var = flat_add_var(fs, full, top ? VK_INPUT : VK_ALG, m->name_span);
            set_unit(&fs->vars[s->var], m);
            break;
        case NK_OUTPUT:
            s = add_sym(cx, in, m->name, SYM_OUTPUT, m);
            s->var = flat_add_var(fs, full, VK_ALG, m->name_span);
            set_unit(&fs->vars[s->var], m);
            if (top) {
                FlatOutput *o;
                fs->outputs = arena_grow(cx->a, fs->outputs, &fs->capoutputs, fs->noutputs + 1, sizeof *fs->outputs);
                o = &fs->outputs[fs->noutputs++];
                o->name = full;
                o->var = s->var;
                fs->vars[s->var].is_output = 1;
            }
            break;
        case NK_DISCRETE:
            s = add_sym(cx, in, m->name, SYM_DISCRETE, m);
            s->var = flat_add_var(fs, full, VK_DISCRETE, m->name_span);
            set_unit(&fs->vars[s->var], m);
            break;
        case NK_PORT: {
            Node *conn = sema_lookup(cx->prog, m->str);
            Port *p;
            if (!conn || conn->kind != NK_CONNECTOR)
                break;                            /* reported by sema */
            p = arena_alloc(cx->a, sizeof *p);
            p->path = full;
            p->conn = conn;
            p->id = cx->nports;
            p->vars = arena_alloc(cx->a, sizeof(int) * (size_t)(conn->list.n + 1));
            for (j = 0; j < conn->list.n; j++) {
                Node *cv = conn->list.v[j];
                p->vars[j] = flat_add_var(fs, join(cx, full, cv->name), VK_ALG, m->name_span);
                set_unit(&fs->vars[p->vars[j]], cv);
            }
            cx->ports = arena_grow(cx->a, cx->ports, &cx->capports, cx->nports + 1, sizeof *cx->ports);
            cx->ports[cx->nports++] = p;
            s = add_sym(cx, in, m->name, SYM_PORT, m);
            s->port = p;
            break;
        }
        case NK_INSTANCE: {
            Node *t = sema_lookup(cx->prog, m->str);
            if (!t || t->kind != NK_COMPONENT)
                break;                            /* reported by sema */
            s = add_sym(cx, in, m->name, SYM_INST, m);
            s->inst = instantiate(cx, t, full, in, m);
            instance_annotations(cx, s->inst, m);
            break;
        }
        default:
            break;
        }
    }
    return in;
}

/* ------------------------------------------------------ name lookup */

typedef struct Ref {
    Sym *sym;                                     /* value symbol, port or instance reached */
    Inst *owner;                                  /* instance holding sym */
    int var;                                      /* flat var for a value, or a port's variable */
    int depth;                                    /* path segments walked through instances */
} Ref;

/* Resolve a dotted path in instance scope: "x", "a.q", "pump.out.p". */
static int resolve(Ctx *cx, Inst *in, const char *path, Span s, Ref *out, int report)
{
    const char *seg = path;
    Inst *cur = in;
    memset(out, 0, sizeof *out);
    out->var = -1;
    for (;;) {
        const char *dot = strchr(seg, '.');
        size_t len = dot ? (size_t)(dot - seg) : strlen(seg);
        Sym *sym = find_sym(cur, seg, len);
        if (!sym) {
            if (report) {
                if (cur == in)
                    ferr(cx, s, "unknown name '%.*s'", (int)len, seg);
                else
                    ferr(cx, s, "'%s' has no member '%.*s'", cur->path, (int)len, seg);
            }
            return 0;
        }
        out->sym = sym;
        out->owner = cur;
        if (!dot) {
            out->var = sym->var;
            return 1;
        }
        seg = dot + 1;
        if (sym->kind == SYM_INST) {
            cur = sym->inst;
            out->depth++;
            continue;
        }
        if (sym->kind == SYM_PORT) {
            Node *conn = sym->port->conn;
            const char *d2 = strchr(seg, '.');
            int j;
            if (!d2)
                for (j = 0; j < conn->list.n; j++)
                    if (strcmp(conn->list.v[j]->name, seg) == 0) {
                        out->var = sym->port->vars[j];
                        return 2;                  /* a port variable */
                    }
            if (report)
                ferr(cx, s, "connector '%s' has no variable '%s'", conn->name, seg);
            return 0;
        }
        if (report)
            ferr(cx, s, "'%s' is a value, it has no members", sym->name);
        return 0;
    }
}

/* "Valve prv @reduce(L, v);": the user's numerics choice for states of one
   instance, as @reduce on their declarations would be for every instance. */
static void instance_annotations(Ctx *cx, Inst *child, Node *m)
{
    int i, j;
    for (i = 0; i < m->annots.n; i++) {
        Node *an = m->annots.v[i];
        int kind = strcmp(an->name, "reduce") == 0 ? ANN_REDUCE : strcmp(an->name, "implicit") == 0 ? ANN_IMPLICIT
                 : strcmp(an->name, "explicit") == 0 ? ANN_EXPLICIT : ANN_NONE;
        if (kind == ANN_NONE) {
            ferr(cx, an->name_span, "unknown annotation '@%s' on an instance; known: @reduce(...), @implicit(...), @explicit(...)",
                 an->name);
            continue;
        }
        if (an->list.n == 0)
            ferr(cx, an->span, "@%s on an instance names its states: @%s(x, v)", an->name, an->name);
        for (j = 0; j < an->list.n; j++) {
            Node *ref = an->list.v[j];
            Ref r;
            if (ref->kind != NK_REF) {
                ferr(cx, ref->span, "@%s takes state names", an->name);
                continue;
            }
            if (!resolve(cx, child, ref->name, ref->span, &r, 1))
                continue;
            if (r.var < 0 || cx->fs->vars[r.var].kind != VK_STATE) {
                ferr(cx, ref->span, "'%s' is not a state of '%s'", ref->name, child->path);
                continue;
            }
            cx->fs->vars[r.var].annot = kind;
        }
    }
}

/* ------------------------------------------------------ units */

/* a +, -, comparison, equation or branch pair: both sides share one unit;
   sides[0] and sides[1] name them in the message */
static TE unify_sides(Ctx *cx, TE a, TE b, Span s, const char *what, const char *const sides[2])
{
    if (a.k == UK_KNOWN && b.k == UK_KNOWN) {
        if (!dim_eq(a.d, b.d))
            ferr(cx, s, "unit mismatch%s%s: %s is %s, %s is %s", what[0] ? " in " : "", what, sides[0], ustr(cx, a),
                 sides[1], ustr(cx, b));
        return a;
    }
    if (a.k == UK_KNOWN)
        return a;
    if (b.k == UK_KNOWN)
        return b;
    return a.k == UK_FREE ? a : b;
}

static TE unify(Ctx *cx, TE a, TE b, Span s, const char *what)
{
    static const char *const sides[2] = {"left side", "right side"};
    return unify_sides(cx, a, b, s, what, sides);
}

static TE te_mul(TE a, TE b, Expr *e, int div)
{
    if (a.k == UK_FREE || b.k == UK_FREE)
        return te(e, UK_FREE, dim_one());
    if (a.k == UK_KNOWN && b.k == UK_KNOWN)
        return te(e, UK_KNOWN, div ? dim_div(a.d, b.d) : dim_mul(a.d, b.d));
    if (a.k == UK_KNOWN)
        return te(e, UK_KNOWN, a.d);
    if (b.k == UK_KNOWN)
        return te(e, UK_KNOWN, div ? dim_div(dim_one(), b.d) : b.d);
    return te_lit(e);
}

static int need_dimensionless(Ctx *cx, TE a, Span s, const char *what)
{
    if (a.k == UK_KNOWN && !dim_is_one(a.d)) {
        ferr(cx, s, "%s needs a dimensionless argument, got %s", what, ustr(cx, a));
        return 0;
    }
    return 1;
}

static TE known(Expr *e, Dim d)
{
    return te(e, UK_KNOWN, d);
}

static TE var_te(Ctx *cx, int v)
{
    FlatVar *fv = &cx->fs->vars[v];
    Expr *e = expr_var(cx->pool, v);
    return fv->has_unit ? known(e, fv->unit.dim) : te(e, UK_FREE, dim_one());
}

/* ------------------------------------------------------ tables */

static int add_table(Ctx *cx, FlatTable *t)
{
    FlatSystem *fs = cx->fs;
    fs->tables = arena_grow(cx->a, fs->tables, &fs->captables, fs->ntables + 1, sizeof *fs->tables);
    fs->tables[fs->ntables] = *t;
    return fs->ntables++;
}

static int increasing(const double *v, int n)
{
    int i;
    for (i = 1; i < n; i++)
        if (!(v[i] > v[i - 1]))
            return i;
    return 0;
}

/* Numbers of one CSV line; returns count, -1 on a bad cell (*bad: its offset). */
static int csv_numbers(const char *line, int len, double *out, int max, int *bad)
{
    int n = 0, i = 0;
    while (i <= len) {
        int j = i;
        char buf[64];
        char *end;
        size_t w;
        while (j < len && line[j] != ',')
            j++;
        while (i < j && (line[i] == ' ' || line[i] == '\t'))
            i++;
        w = (size_t)(j - i);
        while (w > 0 && (line[i + w - 1] == ' ' || line[i + w - 1] == '\t' || line[i + w - 1] == '\r'))
            w--;
        if (w == 0 || w >= sizeof buf) {
            *bad = i;
            return -1;
        }
        memcpy(buf, line + i, w);
        buf[w] = '\0';
        errno = 0;
        if (n < max)
            out[n] = strtod(buf, &end);
        else
            (void)strtod(buf, &end);
        if (*end != '\0' || errno == ERANGE) {
            *bad = i;
            return -1;
        }
        n++;
        i = j + 1;
    }
    return n;
}

/* Load a CSV table: rows of numbers; a first line that is not numeric is a header.
   dims 1: two columns x,y.  dims 2: first row "corner,y1,y2..", then "x,z1,z2..". */
static int load_csv_table(Ctx *cx, const char *name, Span use, int dims, FlatTable *t)
{
    /* relative to the file that holds the table() call, like imports */
    const char *dir = use.file >= 0 ? diag_file(use.file)->path : cx->fs->file;
    const char *slash = strrchr(dir, '/');
    char *path = name[0] == '/' || !slash ? arena_strdup(cx->a, name)
                                          : arena_printf(cx->a, "%.*s/%s", (int)(slash - dir), dir, name);
    FILE *f = fopen(path, "rb");
    char *text;
    long sz;
    int file, pos, lineno = 0, nrows = 0, ncols = -1, capv = 0, nv = 0;
    double *vals = NULL, row[4096];
    Span at;
    memset(t, 0, sizeof *t);
    if (!f) {
        ferr(cx, use, "cannot open table file '%s': %s", path, strerror(errno));
        return 0;
    }
    if (fseek(f, 0, SEEK_END) != 0 || (sz = ftell(f)) < 0 || fseek(f, 0, SEEK_SET) != 0 || sz > 64L * 1024 * 1024) {
        fclose(f);
        ferr(cx, use, "cannot read table file '%s'", path);
        return 0;
    }
    text = arena_alloc(cx->a, (size_t)sz + 1);
    if (fread(text, 1, (size_t)sz, f) != (size_t)sz) {
        fclose(f);
        ferr(cx, use, "cannot read table file '%s'", path);
        return 0;
    }
    fclose(f);
    file = diag_add_file(path, text, (int)sz);
    at.file = file;
    for (pos = 0; pos < sz;) {
        int end = pos, n, bad = 0;
        while (end < sz && text[end] != '\n')
            end++;
        lineno++;
        if (end > pos && !(end - pos == 1 && text[pos] == '\r')) {
            n = csv_numbers(text + pos, end - pos, row, 4096, &bad);
            if (n < 0 && dims == 2 && nrows == 0 && bad == 0) {
                /* the y-breakpoint row of a 2-D table may label its corner ("x\y,0,10,20") */
                const char *comma = memchr(text + pos, ',', (size_t)(end - pos));
                if (comma) {
                    int off = (int)(comma + 1 - (text + pos));
                    n = csv_numbers(comma + 1, end - pos - off, row + 1, 4095, &bad);
                    if (n >= 0) {
                        row[0] = 0;
                        n++;
                    } else
                        bad += off;
                }
            }
            if (n < 0 && nrows == 0 && lineno == 1 && dims == 1) {
                /* header line */
            } else if (n < 0) {
                at.lo = pos + bad;
                at.hi = at.lo + 1;
                diag_error(at, "table file: not a number");
                diag_note(use, "table read here");
                return 0;
            } else {
                if (n > 4096) {
                    at.lo = pos;
                    at.hi = end;
                    diag_error(at, "table file: too many columns");
                    diag_note(use, "table read here");
                    return 0;
                }
                if (ncols < 0)
                    ncols = n;
                else if (n != ncols) {
                    at.lo = pos;
                    at.hi = end;
                    diag_error(at, "table file: %d values on this line, %d on the first", n, ncols);
                    diag_note(use, "table read here");
                    return 0;
                }
                vals = arena_grow(cx->a, vals, &capv, nv + n, sizeof *vals);
                memcpy(vals + nv, row, sizeof(double) * (size_t)n);
                nv += n;
                nrows++;
            }
        }
        pos = end + 1;
    }
    at.lo = at.hi = 0;
    t->span = use;
    t->origin = path;
    t->dims = dims;
    if (dims == 1) {
        int i;
        if (ncols != 2 || nrows < 2) {
            diag_error(at, "table file: a 1-D table needs two columns (x, y) and at least two rows");
            diag_note(use, "table read here");
            return 0;
        }
        t->nx = nrows;
        t->x = arena_alloc(cx->a, sizeof(double) * (size_t)nrows);
        t->z = arena_alloc(cx->a, sizeof(double) * (size_t)nrows);
        for (i = 0; i < nrows; i++) {
            t->x[i] = vals[2 * i];
            t->z[i] = vals[2 * i + 1];
        }
    } else {
        int i, j;
        if (ncols < 3 || nrows < 3) {
            diag_error(at, "table file: a 2-D table needs a row of y breakpoints and at least two rows and columns of values");
            diag_note(use, "table read here");
            return 0;
        }
        t->nx = nrows - 1;
        t->ny = ncols - 1;
        t->x = arena_alloc(cx->a, sizeof(double) * (size_t)t->nx);
        t->y = arena_alloc(cx->a, sizeof(double) * (size_t)t->ny);
        t->z = arena_alloc(cx->a, sizeof(double) * (size_t)(t->nx * t->ny));
        for (j = 0; j < t->ny; j++)
            t->y[j] = vals[1 + j];
        for (i = 0; i < t->nx; i++) {
            t->x[i] = vals[(i + 1) * ncols];
            for (j = 0; j < t->ny; j++)
                t->z[i * t->ny + j] = vals[(i + 1) * ncols + 1 + j];
        }
    }
    if (increasing(t->x, t->nx) || (dims == 2 && increasing(t->y, t->ny))) {
        diag_error(at, "table file: breakpoints must be strictly increasing");
        diag_note(use, "table read here");
        return 0;
    }
    return 1;
}

static TE conv(Ctx *cx, Inst *in, FScope *fsc, Node *n);

/* The constant numbers of a matrix literal, row-major; all rows equal length. */
static double *matrix_values(Ctx *cx, Inst *in, Node *m, int *nrows, int *ncols, TE *unit_of)
{
    double *v;
    int i, j, k = 0;
    *nrows = m->list.n;
    *ncols = m->list.n ? m->list.v[0]->list.n : 0;
    v = arena_alloc(cx->a, sizeof(double) * (size_t)(*nrows * *ncols + 1));
    unit_of->k = UK_LITERAL;
    unit_of->d = dim_one();
    for (i = 0; i < m->list.n; i++) {
        Node *row = m->list.v[i];
        if (row->list.n != *ncols) {
            ferr(cx, row->span, "matrix rows differ in length: %d values here, %d in the first row", row->list.n, *ncols);
            return NULL;
        }
        for (j = 0; j < row->list.n; j++) {
            TE t = conv(cx, in, NULL, row->list.v[j]);
            double val;
            if (!expr_const_value(t.e, &val)) {
                ferr(cx, row->list.v[j]->span, "table data must be constant numbers");
                return NULL;
            }
            if (t.k == UK_KNOWN) {
                if (unit_of->k == UK_KNOWN && !dim_eq(unit_of->d, t.d))
                    ferr(cx, row->list.v[j]->span, "unit mismatch in table data: %s here, %s before", ustr(cx, t), ustr(cx, *unit_of));
                *unit_of = t;
            }
            v[k++] = val;
        }
    }
    return v;
}

/* table(xs, ys, x) | table("file.csv", x) | table2(xs, ys, zs, x, y) | table2("file.csv", x, y) */
static TE conv_table(Ctx *cx, Inst *in, FScope *fsc, Node *n, int dims)
{
    FlatTable t;
    TE ux = te_lit(NULL), uy = te_lit(NULL), uz = te_lit(NULL), x, y;
    int nargs = n->list.n, narg_data;
    Node **a = n->list.v;
    Expr *zero = expr_num(cx->pool, 0);
    memset(&t, 0, sizeof t);
    if (nargs >= 1 && a[0]->kind == NK_STR) {
        narg_data = 1;
        if (nargs != 1 + dims) {
            ferr(cx, n->span, "%s(\"file.csv\", ...) takes %d arguments, got %d", n->name, 1 + dims, nargs);
            return te(zero, UK_FREE, dim_one());
        }
        if (!load_csv_table(cx, a[0]->str, a[0]->span, dims, &t))
            return te(zero, UK_FREE, dim_one());
        uz.k = UK_FREE;
        ux.k = UK_FREE;
        uy.k = UK_FREE;
    } else {
        int r, c, r2, c2;
        double *xs, *ys, *zs;
        narg_data = dims == 1 ? 2 : 3;
        if (nargs != narg_data + dims) {
            ferr(cx, n->span, "%s takes %d arguments (%s), got %d", n->name, narg_data + dims,
                 dims == 1 ? "breakpoints, values, x" : "x breakpoints, y breakpoints, values, x, y", nargs);
            return te(zero, UK_FREE, dim_one());
        }
        for (r = 0; r < narg_data; r++)
            if (a[r]->kind != NK_MATRIX) {
                ferr(cx, a[r]->span, "table data must be a bracketed list such as [0, 1, 2]");
                return te(zero, UK_FREE, dim_one());
            }
        if (!(xs = matrix_values(cx, in, a[0], &r, &c, &ux)))
            return te(zero, UK_FREE, dim_one());
        if (r != 1) {
            ferr(cx, a[0]->span, "breakpoints must be one row");
            return te(zero, UK_FREE, dim_one());
        }
        t.nx = c;
        t.x = xs;
        if (dims == 1) {
            if (!(zs = matrix_values(cx, in, a[1], &r2, &c2, &uz)))
                return te(zero, UK_FREE, dim_one());
            if (r2 != 1 || c2 != c) {
                ferr(cx, a[1]->span, "a 1-D table needs as many values as breakpoints (%d), got %d", c, r2 * c2);
                return te(zero, UK_FREE, dim_one());
            }
        } else {
            if (!(ys = matrix_values(cx, in, a[1], &r2, &c2, &uy)))
                return te(zero, UK_FREE, dim_one());
            if (r2 != 1) {
                ferr(cx, a[1]->span, "breakpoints must be one row");
                return te(zero, UK_FREE, dim_one());
            }
            t.ny = c2;
            t.y = ys;
            if (!(zs = matrix_values(cx, in, a[2], &r, &c, &uz)))
                return te(zero, UK_FREE, dim_one());
            if (r != t.nx || c != t.ny) {
                ferr(cx, a[2]->span, "values must be %d rows of %d (x by y breakpoints), got %d rows of %d", t.nx, t.ny, r, c);
                return te(zero, UK_FREE, dim_one());
            }
        }
        t.z = zs;
        t.dims = dims;
        t.span = n->span;
        t.origin = "inline";
        if (t.nx < 2 || (dims == 2 && t.ny < 2)) {
            ferr(cx, a[0]->span, "a table needs at least two breakpoints");
            return te(zero, UK_FREE, dim_one());
        }
        if (increasing(t.x, t.nx) || (dims == 2 && increasing(t.y, t.ny))) {
            ferr(cx, n->span, "table breakpoints must be strictly increasing");
            return te(zero, UK_FREE, dim_one());
        }
    }
    x = conv(cx, in, fsc, a[narg_data]);
    unify(cx, ux, x, a[narg_data]->span, "table argument");
    if (dims == 2) {
        y = conv(cx, in, fsc, a[narg_data + 1]);
        unify(cx, uy, y, a[narg_data + 1]->span, "table argument");
        return te(expr_table(cx->pool, EX_TABLE2, add_table(cx, &t), x.e, y.e), uz.k, uz.d);
    }
    return te(expr_table(cx->pool, EX_TABLE1, add_table(cx, &t), x.e, NULL), uz.k, uz.d);
}

/* ------------------------------------------------------ expressions */

static TE conv_call(Ctx *cx, Inst *in, FScope *fsc, Node *n)
{
    Expr *zero = expr_num(cx->pool, 0);
    int nargs = n->list.n, want, fn, i;
    Node *fdecl;
    TE args[3];

    if (strcmp(n->name, "der") == 0 || strcmp(n->name, "pre") == 0) {
        Ref r;
        int is_der = n->name[0] == 'd';
        if (nargs != 1 || n->list.v[0]->kind != NK_REF) {
            ferr(cx, n->span, "%s() takes one variable name", n->name);
            return te(zero, UK_FREE, dim_one());
        }
        if (fsc) {
            ferr(cx, n->span, "%s() cannot be used inside a function", n->name);
            return te(zero, UK_FREE, dim_one());
        }
        if (!resolve(cx, in, n->list.v[0]->name, n->list.v[0]->span, &r, 1) || r.var < 0)
            return te(zero, UK_FREE, dim_one());
        if (is_der) {
            FlatVar *v = &cx->fs->vars[r.var];
            if (v->kind != VK_STATE) {
                ferr(cx, n->list.v[0]->span, "der() of '%s', which is not a state", n->list.v[0]->name);
                if (r.sym && r.sym->decl)
                    diag_note(r.sym->decl->name_span, "'%s' is declared here; declare it with 'state' to integrate it",
                              n->list.v[0]->name);
                return te(zero, UK_FREE, dim_one());
            }
            return var_te(cx, v->partner);
        }
        if (cx->fs->vars[r.var].kind != VK_DISCRETE) {
            ferr(cx, n->list.v[0]->span, "pre() of '%s', which is not a discrete variable", n->list.v[0]->name);
            return te(zero, UK_FREE, dim_one());
        }
        {
            TE t = var_te(cx, r.var);
            t.e = expr_pre(cx->pool, r.var);
            return t;
        }
    }
    if (strcmp(n->name, "table") == 0)
        return conv_table(cx, in, fsc, n, 1);
    if (strcmp(n->name, "table2") == 0)
        return conv_table(cx, in, fsc, n, 2);
    if (strcmp(n->name, "pow") == 0) {
        Node b;
        if (nargs != 2) {
            ferr(cx, n->span, "wrong number of arguments to 'pow': expected 2, got %d", nargs);
            return te(zero, UK_FREE, dim_one());
        }
        memset(&b, 0, sizeof b);
        b.kind = NK_BINARY;
        b.op = OP_POW;
        b.a = n->list.v[0];
        b.b = n->list.v[1];
        b.span = n->span;
        return conv(cx, in, fsc, &b);
    }
    fn = expr_fn_lookup(n->name, &want);
    if (fn >= 0) {
        if (nargs != want) {
            ferr(cx, n->span, "wrong number of arguments to '%s': expected %d, got %d", n->name, want, nargs);
            return te(zero, UK_FREE, dim_one());
        }
        for (i = 0; i < nargs; i++)
            args[i] = conv(cx, in, fsc, n->list.v[i]);
        {
            Expr *ea[3];
            Expr *e;
            for (i = 0; i < nargs; i++)
                ea[i] = args[i].e;
            e = expr_call(cx->pool, (BuiltinFn)fn, nargs, ea);
            switch (fn) {
            case FN_SQRT:
                if (args[0].k == UK_KNOWN)
                    return known(e, dim_pow(args[0].d, 0.5));
                return te(e, args[0].k, dim_one());
            case FN_ABS:
                return te(e, args[0].k, args[0].d);
            case FN_SIGN:
                return te_lit(e);
            case FN_MIN:
            case FN_MAX: {
                TE u = unify(cx, args[0], args[1], n->span, n->name);
                return te(e, u.k, u.d);
            }
            case FN_ATAN2: {
                TE u = unify(cx, args[0], args[1], n->span, "atan2");
                return u.k == UK_FREE ? te(e, UK_FREE, dim_one()) : known(e, dim_one());
            }
            default:
                if (!need_dimensionless(cx, args[0], n->list.v[0]->span, n->name))
                    return te(e, UK_FREE, dim_one());
                return args[0].k == UK_KNOWN ? known(e, dim_one()) : te(e, args[0].k, dim_one());
            }
        }
    }
    fdecl = sema_lookup(cx->prog, n->name);
    if (!fdecl) {
        ferr(cx, n->name_span, "unknown function '%s'", n->name);
        return te(zero, UK_FREE, dim_one());
    }
    if (fdecl->kind != NK_FUNCTION) {
        ferr(cx, n->name_span, "'%s' is a %s, not a function", n->name,
             fdecl->kind == NK_CONNECTOR ? "connector" : "component");
        return te(zero, UK_FREE, dim_one());
    }
    if (nargs != fdecl->list.n) {
        ferr(cx, n->span, "wrong number of arguments to '%s': expected %d, got %d", n->name, fdecl->list.n, nargs);
        diag_note(fdecl->name_span, "'%s' is declared here", n->name);
        return te(zero, UK_FREE, dim_one());
    }
    if (cx->fn_depth > 32) {
        ferr(cx, n->span, "function calls nested too deeply (is '%s' recursive?)", n->name);
        return te(zero, UK_FREE, dim_one());
    }
    {
        FScope sc;
        TE *bound = arena_alloc(cx->a, sizeof(TE) * (size_t)(nargs + 1));
        TE body;
        for (i = 0; i < nargs; i++) {
            Node *formal = fdecl->list.v[i];
            TE arg = conv(cx, in, fsc, n->list.v[i]);
            if (formal->has_unit) {
                TE fu = known(arg.e, formal->unit.dim);
                if (arg.k == UK_KNOWN && !dim_eq(arg.d, fu.d))
                    ferr(cx, n->list.v[i]->span, "unit mismatch in argument '%s' of '%s': expected %s, got %s",
                         formal->name, n->name, ustr(cx, fu), ustr(cx, arg));
                bound[i] = fu;
            } else {
                bound[i] = arg;
            }
        }
        sc.fn = fdecl;
        sc.args = bound;
        sc.outer = fsc;
        cx->fn_depth++;
        body = conv(cx, in, &sc, fdecl->a);
        cx->fn_depth--;
        if (fdecl->has_unit) {
            TE fu = known(body.e, fdecl->unit.dim);
            if (body.k == UK_KNOWN && !dim_eq(body.d, fu.d))
                ferr(cx, fdecl->a->span, "unit mismatch: function '%s' is declared to return %s, its body has unit %s",
                     fdecl->name, ustr(cx, fu), ustr(cx, body));
            return fu;
        }
        return body;
    }
}

static ExprKind binary_kind(int op)
{
    switch (op) {
    case OP_ADD: return EX_ADD;
    case OP_SUB: return EX_SUB;
    case OP_MUL: return EX_MUL;
    case OP_DIV: return EX_DIV;
    case OP_POW: return EX_POW;
    case OP_LT: return EX_LT;
    case OP_LE: return EX_LE;
    case OP_GT: return EX_GT;
    case OP_GE: return EX_GE;
    case OP_EQ: return EX_EQ;
    case OP_NE: return EX_NE;
    case OP_AND: return EX_AND;
    case OP_OR: return EX_OR;
    default: INTERNAL("bad operator %d", op);
    }
}

/* Convert an expression in instance (or function) scope, checking units. */
static TE conv_node(Ctx *cx, Inst *in, FScope *fsc, Node *n);

enum { MAX_EXPR_DEPTH = 1000 };

static TE conv(Ctx *cx, Inst *in, FScope *fsc, Node *n)
{
    TE t;
    if (cx->depth >= MAX_EXPR_DEPTH) {
        if (!cx->too_deep++)                      /* once: every sibling at the limit would repeat it */
            ferr(cx, n->span, "expression nested too deeply (more than %d levels); split it with intermediate variables",
             MAX_EXPR_DEPTH);
        return te(expr_num(cx->pool, 0), UK_FREE, dim_one());
    }
    cx->depth++;
    t = conv_node(cx, in, fsc, n);
    cx->depth--;
    return t;
}

static TE conv_node(Ctx *cx, Inst *in, FScope *fsc, Node *n)
{
    Expr *zero = expr_num(cx->pool, 0);
    switch (n->kind) {
    case NK_NUM:
        if (n->has_unit)
            return known(expr_num(cx->pool, n->num), n->unit.dim);
        return te_lit(expr_num(cx->pool, n->num));
    case NK_TIME: {
        Dim d = dim_one();
        if (fsc) {
            ferr(cx, n->span, "'time' cannot be used inside a function; pass it as an argument");
            return te(zero, UK_FREE, dim_one());
        }
        d.e[DIM_S] = 1;
        return known(expr_time(cx->pool), d);
    }
    case NK_REF: {
        Ref r;
        int i;
        if (fsc) {
            for (i = 0; i < fsc->fn->list.n; i++)
                if (strcmp(fsc->fn->list.v[i]->name, n->name) == 0)
                    return fsc->args[i];
            ferr(cx, n->span, "unknown name '%s' in function '%s'", n->name, fsc->fn->name);
            return te(zero, UK_FREE, dim_one());
        }
        if (strcmp(n->name, "pi") == 0 && !find_sym(in, "pi", 2))
            return te_lit(expr_num(cx->pool, 3.14159265358979323846));
        if (!resolve(cx, in, n->name, n->span, &r, 1))
            return te(zero, UK_FREE, dim_one());
        if (r.var < 0) {
            ferr(cx, n->span, "'%s' is a %s, not a value", n->name, r.sym->kind == SYM_PORT ? "port" : "component instance");
            return te(zero, UK_FREE, dim_one());
        }
        return var_te(cx, r.var);
    }
    case NK_UNARY: {
        TE a = conv(cx, in, fsc, n->a);
        if (n->op == OP_NEG)
            return te(expr_neg(cx->pool, a.e), a.k, a.d);
        return te_lit(expr_unary(cx->pool, EX_NOT, a.e));
    }
    case NK_BINARY: {
        TE a = conv(cx, in, fsc, n->a), b = conv(cx, in, fsc, n->b);
        Expr *e;
        double c;
        if (n->op == OP_POW) {
            e = expr_binary(cx->pool, EX_POW, a.e, b.e);
            need_dimensionless(cx, b, n->b->span, "an exponent");
            if (a.k == UK_KNOWN && !dim_is_one(a.d)) {
                if (!expr_const_value(b.e, &c)) {
                    ferr(cx, n->b->span, "the exponent of a quantity with unit %s must be a constant", ustr(cx, a));
                    return te(e, UK_FREE, dim_one());
                }
                return known(e, dim_pow(a.d, c));
            }
            return te(e, a.k, a.d);
        }
        e = expr_binary(cx->pool, binary_kind(n->op), a.e, b.e);
        switch (n->op) {
        case OP_ADD:
        case OP_SUB: {
            TE u = unify(cx, a, b, n->span, "");
            return te(e, u.k, u.d);
        }
        case OP_MUL:
            return te_mul(a, b, e, 0);
        case OP_DIV:
            return te_mul(a, b, e, 1);
        case OP_AND:
        case OP_OR:
            return te_lit(e);
        default:                                  /* relations */
            unify(cx, a, b, n->span, "comparison");
            return te_lit(e);
        }
    }
    case NK_IF: {
        TE c = conv(cx, in, fsc, n->a), t = conv(cx, in, fsc, n->b), f = conv(cx, in, fsc, n->c);
        static const char *const branches[2] = {"then branch", "else branch"};
        TE u = unify_sides(cx, t, f, span_join(n->b->span, n->c->span), "if branches", branches);
        (void)c;
        return te(expr_if(cx->pool, c.e, t.e, f.e), u.k, u.d);
    }
    case NK_CALL:
        return conv_call(cx, in, fsc, n);
    case NK_STR:
        ferr(cx, n->span, "a string is only allowed as the file of table() or table2()");
        return te(zero, UK_FREE, dim_one());
    case NK_MATRIX:
        ferr(cx, n->span, "a bracketed list is only allowed as table data");
        return te(zero, UK_FREE, dim_one());
    default:
        INTERNAL("conv: unexpected node %s", ast_kind_name(n->kind));
    }
}

/* ------------------------------------------------------ declarations */

/* The modifier of parameter name given where instance in was declared, or NULL. */
static Node *find_modifier(Inst *in, const char *name)
{
    int i;
    if (!in->inst_node)
        return NULL;
    for (i = 0; i < in->inst_node->list.n; i++)
        if (strcmp(in->inst_node->list.v[i]->name, name) == 0)
            return in->inst_node->list.v[i];
    return NULL;
}

static void check_modifiers(Ctx *cx, Inst *in)
{
    int i;
    if (!in->inst_node)
        return;
    for (i = 0; i < in->inst_node->list.n; i++) {
        Node *mod = in->inst_node->list.v[i];
        Sym *s = find_sym(in, mod->name, strlen(mod->name));
        int j;
        if (!s || (s->kind != SYM_PARAM && s->kind != SYM_STATE && s->kind != SYM_DISCRETE)) {
            if (ferr(cx, mod->name_span, "'%s' has no parameter '%s'", in->comp->name, mod->name)) {
                if (s)
                    diag_note(s->decl->name_span, "'%s' is not a parameter, state or discrete variable", mod->name);
                else
                    diag_note(in->comp->name_span, "'%s' is declared here", in->comp->name);
            }
        }
        for (j = 0; j < i; j++)
            if (strcmp(in->inst_node->list.v[j]->name, mod->name) == 0) {
                ferr(cx, mod->name_span, "'%s' is modified twice", mod->name);
                break;
            }
    }
}

/* The value of a parameter or start of a state: modifier (parent scope) or default. */
static void bind_value(Ctx *cx, Inst *in, Sym *s, const char *what)
{
    FlatVar *v = &cx->fs->vars[s->var];
    Node *mod = find_modifier(in, s->name);
    Node *val = mod ? mod->a : s->decl->a;
    Inst *scope = mod ? in->parent : in;
    TE t;
    if (!val)
        return;
    t = conv(cx, scope, NULL, val);
    if (v->has_unit && t.k == UK_KNOWN && !dim_eq(v->unit.dim, t.d)) {
        TE du = known(NULL, v->unit.dim);
        if (ferr(cx, val->span, "unit mismatch: %s '%s' has unit %s, its %s has unit %s", what, s->name, ustr(cx, du),
                 mod ? "modifier" : "value", ustr(cx, t)))
            diag_note(s->decl->name_span, "'%s' declared here", s->name);
    }
    v->start = t.e;
}

static int find_var_action(Ctx *cx, Inst *in, Node *ref, int want_state, int *var)
{
    Ref r;
    FlatVar *v;
    if (!resolve(cx, in, ref->name, ref->span, &r, 1) || r.var < 0)
        return 0;
    v = &cx->fs->vars[r.var];
    if (want_state && v->kind != VK_STATE) {
        ferr(cx, ref->span, "reinit() of '%s', which is not a state", ref->name);
        return 0;
    }
    if (!want_state && v->kind != VK_DISCRETE) {
        ferr(cx, ref->span, "'%s' is not a discrete variable; only discrete variables are assigned in when and every blocks"
                            " (use reinit() for states)", ref->name);
        return 0;
    }
    *var = r.var;
    return 1;
}

static void conv_when(Ctx *cx, Inst *in, Node *m)
{
    FlatSystem *fs = cx->fs;
    FlatWhen w;
    int i;
    memset(&w, 0, sizeof w);
    w.span = m->span;
    if (m->kind == NK_EVERY) {
        TE p = conv(cx, in, NULL, m->a);
        Dim sec = dim_one();
        sec.e[DIM_S] = 1;
        if (p.k == UK_KNOWN && !dim_eq(p.d, sec))
            ferr(cx, m->a->span, "the period of 'every' must be a time, got %s", ustr(cx, p));
        if (!expr_const_value(p.e, &w.period) || !(w.period > 0)) {
            ferr(cx, m->a->span, "the period of 'every' must be a positive constant");
            w.period = 1;
        }
    } else {
        w.cond = conv(cx, in, NULL, m->a).e;
    }
    w.acts = arena_alloc(cx->a, sizeof *w.acts * (size_t)(m->list.n + 1));
    for (i = 0; i < m->list.n; i++) {
        Node *st = m->list.v[i];
        FlatAction *act = &w.acts[w.nacts];
        int var;
        TE val;
        if (!find_var_action(cx, in, st->a, st->kind == NK_REINIT, &var))
            continue;
        val = conv(cx, in, NULL, st->b);
        {
            TE target = var_te(cx, var);
            unify(cx, target, val, st->span, st->kind == NK_REINIT ? "reinit" : "assignment");
        }
        act->is_reinit = st->kind == NK_REINIT;
        act->var = var;
        act->value = val.e;
        act->span = st->span;
        w.nacts++;
    }
    fs->whens = arena_grow(cx->a, fs->whens, &fs->capwhens, fs->nwhens + 1, sizeof *fs->whens);
    fs->whens[fs->nwhens++] = w;
}

/* connect(a, b, ...): each reference is a port of this component (outside)
   or of one inside it (inside). */
static void conv_connect(Ctx *cx, Inst *in, Node *m)
{
    int i, first = -1;
    Node *conn0 = NULL;
    const char *name0 = NULL;
    if (m->list.n < 2) {
        ferr(cx, m->span, "connect() needs at least two ports");
        return;
    }
    for (i = 0; i < m->list.n; i++) {
        Node *ref = m->list.v[i];
        Ref r;
        Elem *e;
        int k, id;
        if (!resolve(cx, in, ref->name, ref->span, &r, 1))
            continue;
        if (!r.sym || r.sym->kind != SYM_PORT || r.var >= 0) {
            ferr(cx, ref->span, "'%s' is not a port", ref->name);
            continue;
        }
        if (conn0 && r.sym->port->conn != conn0) {
            if (ferr(cx, ref->span, "connect of incompatible connectors: '%s' is %s, '%s' is %s", name0, conn0->name,
                     ref->name, r.sym->port->conn->name))
                diag_note(r.sym->decl->name_span, "'%s' declared here", ref->name);
            continue;
        }
        if (!conn0) {
            conn0 = r.sym->port->conn;
            name0 = ref->name;
        }
        /* the element for (port, side): reuse if it exists */
        id = -1;
        for (k = 0; k < cx->nelems; k++)
            if (cx->elems[k].port == r.sym->port && cx->elems[k].outside == (r.depth == 0)) {
                id = k;
                break;
            }
        if (id < 0) {
            cx->elems = arena_grow(cx->a, cx->elems, &cx->capelems, cx->nelems + 1, sizeof *cx->elems);
            e = &cx->elems[cx->nelems];
            e->port = r.sym->port;
            e->outside = r.depth == 0;
            e->parent = cx->nelems;
            e->span = m->span;
            id = cx->nelems++;
            if (!e->outside)
                e->port->used_inside = 1;
        }
        if (first < 0)
            first = id;
        else {                                    /* union */
            int ra = first, rb = id;
            while (cx->elems[ra].parent != ra)
                ra = cx->elems[ra].parent;
            while (cx->elems[rb].parent != rb)
                rb = cx->elems[rb].parent;
            if (ra != rb)
                cx->elems[rb].parent = ra;
        }
    }
}

/* initial equation { l = r; ... } -> fs->ieqs, unit-checked as equations
   are; they hold at t0 only (sched_init_system pairs each with a state). */
static void conv_initial(Ctx *cx, Inst *in, Node *m)
{
    FlatSystem *fs = cx->fs;
    int i;
    for (i = 0; i < m->list.n; i++) {
        Node *q = m->list.v[i];
        TE l = conv(cx, in, NULL, q->a), r = conv(cx, in, NULL, q->b);
        FlatEq *e;
        unify(cx, l, r, q->span, "");
        fs->ieqs = arena_grow(cx->a, fs->ieqs, &fs->capieqs, fs->nieqs + 1, sizeof *fs->ieqs);
        e = &fs->ieqs[fs->nieqs++];
        memset(e, 0, sizeof *e);
        e->lhs = l.e;
        e->rhs = r.e;
        e->span = q->span;
    }
}

/* A state without a start value needs an initial equation: without any in
   the model that is the old error at once; with some, sched_init_system
   checks that one determines it, and 0 is Newton's first guess. */
static void check_no_start(Ctx *cx)
{
    FlatSystem *fs = cx->fs;
    int i;
    for (i = 0; i < fs->nvars; i++) {
        FlatVar *v = &fs->vars[i];
        if (v->kind != VK_STATE || !v->no_start)
            continue;
        if (fs->nieqs == 0) {
            const char *dot = strrchr(v->name, '.');
            ferr(cx, v->span, "state '%s' has no start value", dot ? dot + 1 : v->name);
        } else
            v->start = expr_num(fs->pool, 0);
    }
}

static void conv_instance(Ctx *cx, Inst *in)
{
    FlatSystem *fs = cx->fs;
    int i;
    check_modifiers(cx, in);
    for (i = 0; i < in->nsyms; i++) {
        Sym *s = &in->syms[i];
        FlatVar *v = s->var >= 0 ? &fs->vars[s->var] : NULL;
        switch (s->kind) {
        case SYM_PARAM:
            bind_value(cx, in, s, "parameter");
            if (!v->start && ferr(cx, s->decl->name_span, "parameter '%s' has no value", s->name) && in->inst_node)
                diag_note(in->inst_node->name_span, "give it one with a modifier: %s %s(%s = ...)", in->comp->name,
                          in->inst_node->name, s->name);
            break;
        case SYM_STATE:
            bind_value(cx, in, s, "state");
            if (!v->start)
                v->no_start = 1;                  /* an error unless initial equations exist: flat_build */
            {
                int j;
                for (j = 0; j < s->decl->annots.n; j++) {
                    Node *an = s->decl->annots.v[j];
                    double tol;
                    if (strcmp(an->name, "atol") != 0)
                        continue;
                    if (an->list.n != 1 || !expr_const_value(conv(cx, in, NULL, an->list.v[0]).e, &tol) || !(tol > 0))
                        ferr(cx, an->span, "@atol takes one positive constant");
                    else
                        v->atol = tol;
                }
            }
            break;
        case SYM_DISCRETE:
            bind_value(cx, in, s, "discrete variable");
            if (!v->start)
                ferr(cx, s->decl->name_span, "discrete variable '%s' has no start value", s->name);
            break;
        case SYM_INPUT:
            if (s->decl->a) {
                if (in->parent) {
                    ferr(cx, s->decl->a->span, "only the model's inputs have defaults; "
                                               "give '%s' a value with an equation in the enclosing component", s->name);
                } else {
                    TE t = conv(cx, in, NULL, s->decl->a);
                    if (v->has_unit && t.k == UK_KNOWN && !dim_eq(v->unit.dim, t.d)) {
                        TE du = known(NULL, v->unit.dim);
                        ferr(cx, s->decl->a->span, "unit mismatch: input '%s' has unit %s, its default has unit %s",
                             s->name, ustr(cx, du), ustr(cx, t));
                    }
                    v->start = t.e;
                }
            }
            break;
        case SYM_OUTPUT:
            if (s->decl->a) {
                TE t = conv(cx, in, NULL, s->decl->a);
                TE lhs = var_te(cx, s->var);
                unify(cx, lhs, t, s->decl->span, "");
                add_eq(cx, lhs.e, t.e, s->decl->span);
            }
            break;
        default:
            break;
        }
    }
    for (i = 0; i < in->comp->list.n; i++) {
        Node *m = in->comp->list.v[i];
        switch (m->kind) {
        case NK_EQUATION: {
            TE l = conv(cx, in, NULL, m->a), r = conv(cx, in, NULL, m->b);
            unify(cx, l, r, m->span, "");
            add_eq(cx, l.e, r.e, m->span);
            break;
        }
        case NK_CONNECT:
            conv_connect(cx, in, m);
            break;
        case NK_WHEN:
        case NK_EVERY:
            conv_when(cx, in, m);
            break;
        case NK_INITIAL:
            conv_initial(cx, in, m);
            break;
        default:
            break;
        }
    }
}

/* Connection sets -> equal potentials and flow sums (inside +, outside -).
   A port nobody connects from outside has zero flow. */
static void connection_equations(Ctx *cx)
{
    int i, j, k;
    int *root = arena_alloc(cx->a, sizeof(int) * (size_t)(cx->nelems + 1));
    int *done = arena_alloc(cx->a, sizeof(int) * (size_t)(cx->nelems + 1));
    for (i = 0; i < cx->nelems; i++) {
        int r = i;
        while (cx->elems[r].parent != r)
            r = cx->elems[r].parent;
        root[i] = r;
    }
    for (i = 0; i < cx->nelems; i++) {
        Node *conn;
        if (done[i] || root[i] != i)
            continue;
        conn = cx->elems[i].port->conn;
        for (k = 0; k < conn->list.n; k++) {
            int is_flow = conn->list.v[k]->flag == 2;
            Expr *sum = NULL;
            int first_var = -1;
            for (j = 0; j < cx->nelems; j++) {
                Elem *e = &cx->elems[j];
                int v;
                if (root[j] != i)
                    continue;
                v = e->port->vars[k];
                if (is_flow) {
                    Expr *term = expr_var(cx->pool, v);
                    if (e->outside)
                        term = expr_neg(cx->pool, term);
                    sum = sum ? expr_add(cx->pool, sum, term) : term;
                } else if (first_var < 0) {
                    first_var = v;
                } else {
                    add_eq(cx, expr_var(cx->pool, first_var), expr_var(cx->pool, v), cx->elems[j].span);
                }
            }
            if (is_flow)
                add_eq(cx, sum, expr_num(cx->pool, 0), cx->elems[i].span);
        }
        done[i] = 1;
    }
    for (i = 0; i < cx->nports; i++) {
        Port *p = cx->ports[i];
        if (p->used_inside)
            continue;
        for (k = 0; k < p->conn->list.n; k++)
            if (p->conn->list.v[k]->flag == 2)
                add_eq(cx, expr_var(cx->pool, p->vars[k]), expr_num(cx->pool, 0), cx->fs->vars[p->vars[k]].span);
    }
}

/* Parameters defined from other parameters are computed at init; they may
   not depend on anything that changes, nor on themselves. */
typedef struct DepCtx {
    FlatSystem *fs;
    int allow_inputs;                             /* start values may use inputs */
    int bad;
    int first_bad;
} DepCtx;

static void dep_check(void *ctx, int var)
{
    DepCtx *d = ctx;
    VarKind k = d->fs->vars[var].kind;
    if (k != VK_PARAM && k != VK_DPARAM && !(d->allow_inputs && k == VK_INPUT) && !d->bad) {
        d->bad = 1;
        d->first_bad = var;
    }
}

typedef struct CycCtx {
    FlatSystem *fs;
    int *color;
    int *stack;
    int depth;
    int found;
} CycCtx;

static void cyc_visit(CycCtx *c, int v);

static void cyc_edge(void *ctx, int var)
{
    CycCtx *c = ctx;
    if (!c->found && (c->fs->vars[var].kind == VK_PARAM || c->fs->vars[var].kind == VK_DPARAM))
        cyc_visit(c, var);
}

static void cyc_visit(CycCtx *c, int v)
{
    FlatSystem *fs = c->fs;
    int i;
    if (c->color[v] == 2 || c->found)
        return;
    if (c->color[v] == 1) {
        /* v is on the stack: report the cycle once */
        int from = 0;
        for (i = 0; i < c->depth; i++)
            if (c->stack[i] == v)
                from = i;
        diag_error(fs->vars[v].span, "cyclic parameter definition: '%s' depends on itself", fs->vars[v].name);
        for (i = from + 1; i < c->depth; i++)
            diag_note(fs->vars[c->stack[i]].span, "through '%s'", fs->vars[c->stack[i]].name);
        c->found = 1;
        return;
    }
    if (c->depth > 10000)
        return;
    c->color[v] = 1;
    c->stack[c->depth++] = v;
    if (fs->vars[v].start)
        expr_each_var(fs->vars[v].start, cyc_edge, c);
    c->depth--;
    c->color[v] = 2;
}

/* Does e read time? A DAG walk; these value expressions are small. */
static int mentions_time(Ctx *cx, const Expr *e, const Expr ***seen, int *n, int *cap)
{
    int i;
    if (e->kind == EX_TIME)
        return 1;
    for (i = 0; i < *n; i++)
        if ((*seen)[i] == e)
            return 0;
    *seen = arena_grow(cx->a, *seen, cap, *n + 1, sizeof **seen);
    (*seen)[(*n)++] = e;
    for (i = 0; i < e->nargs; i++)
        if (mentions_time(cx, e->a[i], seen, n, cap))
            return 1;
    return 0;
}

/* Parameter values may read parameters only; start values also inputs and
   time (they are computed once, before any variable has a value). */
static void check_value_deps(Ctx *cx, FlatVar *v, int is_start)
{
    DepCtx d;
    const Expr **seen = NULL;
    int n = 0, cap = 0;
    d.fs = cx->fs;
    d.allow_inputs = is_start;
    d.bad = 0;
    d.first_bad = -1;
    expr_each_var(v->start, dep_check, &d);
    if (d.bad)
        ferr(cx, v->span, "the %s of %s'%s' depends on '%s', which is not a parameter%s", is_start ? "start value" : "value",
             is_start ? "" : "parameter ", v->name, cx->fs->vars[d.first_bad].name, is_start ? " or an input" : "");
    else if (!is_start && mentions_time(cx, v->start, &seen, &n, &cap))
        ferr(cx, v->span, "the value of parameter '%s' depends on time; parameters are constant during a run", v->name);
}

static void classify_params(Ctx *cx)
{
    FlatSystem *fs = cx->fs;
    CycCtx c;
    int i;
    for (i = 0; i < fs->nvars; i++) {
        FlatVar *v = &fs->vars[i];
        double val;
        if (!v->start || expr_const_value(v->start, &val))
            continue;
        if (v->kind == VK_STATE || v->kind == VK_DISCRETE)
            check_value_deps(cx, v, 1);
        if (v->kind != VK_PARAM)
            continue;
        check_value_deps(cx, v, 0);
        v->kind = VK_DPARAM;
    }
    memset(&c, 0, sizeof c);
    c.fs = fs;
    c.color = arena_alloc(cx->a, sizeof(int) * (size_t)(fs->nvars + 1));
    c.stack = arena_alloc(cx->a, sizeof(int) * (size_t)(fs->nvars + 1));
    for (i = 0; i < fs->nvars && !c.found; i++)
        if (fs->vars[i].kind == VK_DPARAM)
            cyc_visit(&c, i);
}

FlatSystem *flat_build(Arena *a, Program *prog)
{
    Ctx cx;
    FlatSystem *fs;
    int i;
    if (!prog || !prog->top)
        return NULL;
    memset(&cx, 0, sizeof cx);
    fs = arena_alloc(a, sizeof *fs);
    fs->arena = a;
    fs->pool = expr_pool_new(a);
    fs->model = prog->top->name;
    fs->file = prog->main_path;
    fs->span = prog->top->name_span;
    cx.a = a;
    cx.prog = prog;
    cx.fs = fs;
    cx.pool = fs->pool;
    instantiate(&cx, prog->top, "", NULL, NULL);
    for (i = 0; i < cx.ninsts; i++)
        conv_instance(&cx, cx.insts[i]);
    connection_equations(&cx);
    check_no_start(&cx);
    classify_params(&cx);
    return fs;
}

/* ------------------------------------------------------ dump */

void flat_name_var(void *ctx, FILE *f, const Expr *e)
{
    const FlatSystem *fs = ctx;
    switch (e->kind) {
    case EX_VAR:
        fputs(fs->vars[e->var].name, f);
        break;
    case EX_PRE:
        fprintf(f, "pre(%s)", fs->vars[e->var].name);
        break;
    case EX_TIME:
        fputs("time", f);
        break;
    case EX_TABLE1:
    case EX_TABLE2:
    case EX_TABLE1D:
    case EX_TABLE2DX:
    case EX_TABLE2DY: {
        static const char *const pre[] = { "table", "dtable", "table", "dxtable", "dytable" };
        int i;
        fprintf(f, "%s%d(", pre[e->kind - EX_TABLE1], e->table);
        for (i = 0; i < e->nargs; i++) {
            if (i)
                fputs(", ", f);
            expr_print(f, e->a[i], flat_name_var, ctx);
        }
        fputc(')', f);
        break;
    }
    default:
        fputs("?", f);
        break;
    }
}

static const char *kind_word(VarKind k)
{
    static const char *const w[] = { "state", "der", "var", "parameter", "parameter (derived)", "input", "discrete" };  /* ORDER VK */
    return w[k];
}

void flat_dump(FILE *f, const FlatSystem *fs)
{
    int i, j;
    char buf[128];
    fprintf(f, "model %s\n", fs->model);
    for (i = 0, j = 0; i < fs->nvars; i++)
        j += fs->vars[i].alias_of < 0;
    fprintf(f, "variables %d\n", j);
    for (i = 0; i < fs->nvars; i++) {
        const FlatVar *v = &fs->vars[i];
        if (v->alias_of >= 0)
            continue;
        fprintf(f, "  %-10s %s", kind_word(v->kind), v->name);
        if (v->has_unit)
            fprintf(f, " [%s]", dim_str(v->unit.dim, buf, sizeof buf));
        if (v->start) {
            fputs(" = ", f);
            expr_print(f, v->start, flat_name_var, (void *)fs);
        }
        if (v->is_output)
            fputs("  (output)", f);
        fputc('\n', f);
    }
    for (i = 0, j = 0; i < fs->nvars; i++)
        j += fs->vars[i].alias_of >= 0;
    if (j) {
        fprintf(f, "aliases %d\n", j);
        for (i = 0; i < fs->nvars; i++)
            if (fs->vars[i].alias_of >= 0)
                fprintf(f, "  %s = %s%s%s\n", fs->vars[i].name, fs->vars[i].alias_sign < 0 ? "-" : "",
                        fs->vars[fs->vars[i].alias_of].name, fs->vars[i].is_output ? "  (output)" : "");
    }
    for (i = 0, j = 0; i < fs->neqs; i++)
        j += !fs->eqs[i].removed;
    fprintf(f, "equations %d\n", j);
    for (i = 0; i < fs->neqs; i++) {
        const FlatEq *q = &fs->eqs[i];
        int line, col;
        if (q->removed)
            continue;
        diag_line_col(q->span, &line, &col);
        fputs("  ", f);
        expr_print(f, q->lhs, flat_name_var, (void *)fs);
        fputs(" = ", f);
        expr_print(f, q->rhs, flat_name_var, (void *)fs);
        fprintf(f, "    // %s:%d\n", q->span.file >= 0 ? diag_file(q->span.file)->path : "?", line);
    }
    if (fs->nieqs) {
        fprintf(f, "initial equations %d\n", fs->nieqs);
        for (i = 0; i < fs->nieqs; i++) {
            const FlatEq *q = &fs->ieqs[i];
            int line, col;
            diag_line_col(q->span, &line, &col);
            fputs("  ", f);
            expr_print(f, q->lhs, flat_name_var, (void *)fs);
            fputs(" = ", f);
            expr_print(f, q->rhs, flat_name_var, (void *)fs);
            fprintf(f, "    // %s:%d\n", q->span.file >= 0 ? diag_file(q->span.file)->path : "?", line);
        }
    }
    if (fs->nwhens) {
        fprintf(f, "events %d\n", fs->nwhens);
        for (i = 0; i < fs->nwhens; i++) {
            const FlatWhen *w = &fs->whens[i];
            if (w->period > 0)
                fprintf(f, "  every %g s\n", w->period);
            else {
                fputs("  when ", f);
                expr_print(f, w->cond, flat_name_var, (void *)fs);
                fputc('\n', f);
            }
            for (j = 0; j < w->nacts; j++) {
                fprintf(f, "    %s%s := ", w->acts[j].is_reinit ? "reinit " : "", fs->vars[w->acts[j].var].name);
                expr_print(f, w->acts[j].value, flat_name_var, (void *)fs);
                fputc('\n', f);
            }
        }
    }
    if (fs->ntables) {
        fprintf(f, "tables %d\n", fs->ntables);
        for (i = 0; i < fs->ntables; i++) {
            const FlatTable *t = &fs->tables[i];
            fprintf(f, "  table%d: %d-D, %d x %d, from %s\n", i, t->dims, t->nx, t->dims == 2 ? t->ny : 1,
                    strcmp(t->origin, "inline") == 0 ? "inline data" : "CSV");
        }
    }
}
