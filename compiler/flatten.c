/*
** flatten.c: instantiate the top model into one flat system of variables and
** equations over the expression DAG, checking names, units and the Integer and
** enumeration types on the way; extends, arrays and for loops are expanded here.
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
    int elem[2];                                  /* its connection element + 1, inside [0] and outside [1] */
} Port;

typedef struct Sym {
    const char *name;                             /* "x", or "x[2]" for an array element */
    SymKind kind;
    Node *decl;
    int var;                                      /* flat var, for value symbols */
    Port *port;
    Inst *inst;
    int elem, nelem;                              /* element elem (1-based) of an array of nelem; 0, 0: scalar */
} Sym;

typedef struct Arr {                              /* an array member of an instance: elements name[1..n] */
    const char *name;
    int n;
    Node *decl;
} Arr;

struct Inst {
    const char *path;                             /* "" for the top model */
    Node *comp;
    Inst *parent;
    Node *inst_node;                              /* NK_INSTANCE in the parent, or NULL */
    int elem, nelem;                              /* element elem (1-based) of an instance array of nelem, or 0, 0 */
    NodeList *members;                            /* comp's members with what it extends (members_of) */
    Sym *syms;
    int nsyms, capsyms;
    int *symtab, capsymtab;                       /* hash of syms by name: index + 1, 0 empty, at most half full */
    Arr *arrs;
    int narrs, caparrs;
};

/* A typed expression: the DAG node and what is known of its unit. */
typedef struct TE {
    Expr *e;
    UnitKnow k;
    Dim d;
    Node *ty;                                     /* NULL: Real; &Ctx.int_type: Integer; an NK_ENUM */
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
    Node **mc_comp;  NodeList **mc_list; int nmc, capmc, capmc2;   /* members_of's cache */
    int ext_depth;
    const char **loop_name; double *loop_val; int nloop, caploop, caploop2;  /* for variables in scope */
    Node **vtype;    int capvtype;                /* per var: TE.ty of its declaration */
    Node int_type;                                /* the type Integer (TE.ty) */
    double loop_mult;                             /* passes of the enclosing for loops (1 outside) */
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
    t.ty = NULL;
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

static unsigned sym_hash(const char *name, size_t len)
{
    unsigned h = 2166136261u;
    size_t i;
    for (i = 0; i < len; i++)
        h = (h ^ (unsigned char)name[i]) * 16777619u;
    return h;
}

/* slot of name in in->symtab: its first symbol, or the empty slot to take */
static int sym_slot(const Inst *in, const char *name, size_t len)
{
    int at = (int)(sym_hash(name, len) & (unsigned)(in->capsymtab - 1)), k;
    while ((k = in->symtab[at]) != 0) {
        const char *n = in->syms[k - 1].name;
        if (strncmp(n, name, len) == 0 && n[len] == '\0')
            return at;
        at = (at + 1) & (in->capsymtab - 1);
    }
    return at;
}

/* enter symbol i (an index into in->syms); the first of a name stays */
static void sym_enter(Inst *in, int i)
{
    const char *name = in->syms[i].name;
    int at = sym_slot(in, name, strlen(name));
    if (!in->symtab[at])
        in->symtab[at] = i + 1;
}

static Sym *add_sym(Ctx *cx, Inst *in, const char *name, SymKind k, Node *decl)
{
    Sym *s;
    int i;
    in->syms = arena_grow(cx->a, in->syms, &in->capsyms, in->nsyms + 1, sizeof *in->syms);
    s = &in->syms[in->nsyms++];
    memset(s, 0, sizeof *s);
    s->name = name;
    s->kind = k;
    s->decl = decl;
    s->var = -1;
    /* the lookup table: rebuilt twice as large when it would be half full */
    if (2 * in->nsyms > in->capsymtab) {
        in->capsymtab = in->capsymtab ? 2 * in->capsymtab : 16;
        in->symtab = arena_alloc(cx->a, sizeof *in->symtab * (size_t)in->capsymtab);
        for (i = 0; i < in->nsyms; i++)
            sym_enter(in, i);
    } else {
        sym_enter(in, in->nsyms - 1);
    }
    return s;
}

static Sym *find_sym(Inst *in, const char *name, size_t len)
{
    int k;
    if (!in->symtab)
        return NULL;
    k = in->symtab[sym_slot(in, name, len)];
    return k ? &in->syms[k - 1] : NULL;
}

static void set_unit(FlatVar *v, Node *decl)
{
    if (decl && decl->has_unit) {
        v->unit = decl->unit;
        v->has_unit = 1;
    }
}

/* ------------------------------------------------------ instantiation */

/* Members that declare a name (a for loop's name is its variable's). */
static int declares(const Node *m)
{
    return m->name && m->kind != NK_EQUATION && m->kind != NK_CONNECT && m->kind != NK_WHEN && m->kind != NK_EVERY &&
           m->kind != NK_FOR && m->kind != NK_EXTENDS;
}

static int takes_modifier(const Node *m)
{
    return m->kind == NK_PARAM || m->kind == NK_STATE || m->kind == NK_DISCRETE;
}

static Node *find_mod_in(const NodeList *mods, const char *name)
{
    int i;
    for (i = 0; i < mods->n; i++)
        if (strcmp(mods->v[i]->name, name) == 0)
            return mods->v[i];
    return NULL;
}

/* Rule (extends): "extends Base(k = v);" puts Base's members, their defaults
   replaced by the modifiers, where it stands; a later declaration of an
   inherited name, of the same kind, replaces the inherited one (a new
   default, unit or start value). Memoised per component; sema rejected cycles. */
static NodeList *members_of(Ctx *cx, Node *comp)
{
    NodeList *out;
    char *inherited = NULL;
    int capinh = 0, i, j, k, ninh = 0;            /* ninh: entries of out still inherited */
    for (i = 0; i < cx->nmc; i++)
        if (cx->mc_comp[i] == comp)
            return cx->mc_list[i];
    out = arena_alloc(cx->a, sizeof *out);
    if (cx->ext_depth > 64)
        return out;
    cx->ext_depth++;
    for (i = 0; i < comp->list.n; i++) {
        Node *m = comp->list.v[i];
        if (m->kind == NK_EXTENDS) {
            Node *base = sema_lookup(cx->prog, m->str);
            NodeList *bl;
            if (!base || base->kind != NK_COMPONENT)
                continue;                         /* reported by sema */
            bl = members_of(cx, base);
            for (j = 0; j < m->list.n; j++) {
                Node *mod = m->list.v[j];
                for (k = 0; k < bl->n; k++)
                    if (takes_modifier(bl->v[k]) && strcmp(bl->v[k]->name, mod->name) == 0)
                        break;
                if (k == bl->n && ferr(cx, mod->name_span, "'%s' has no parameter '%s'", base->name, mod->name))
                    diag_note(base->name_span, "'%s' is declared here", base->name);
            }
            for (k = 0; k < bl->n; k++) {
                Node *bm = bl->v[k];
                Node *mod = takes_modifier(bm) ? find_mod_in(&m->list, bm->name) : NULL;
                if (mod) {
                    Node *c = arena_alloc(cx->a, sizeof *c);
                    *c = *bm;
                    c->a = mod->a;
                    bm = c;
                }
                ast_push(cx->a, out, bm);
                inherited = arena_grow(cx->a, inherited, &capinh, out->n, 1);
                inherited[out->n - 1] = 1;
                ninh++;
            }
            continue;
        }
        if (declares(m) && ninh > 0) {           /* an override of an inherited member? (none: no scan) */
            for (j = 0; j < out->n; j++)
                if (inherited[j] && declares(out->v[j]) && strcmp(out->v[j]->name, m->name) == 0)
                    break;
            if (j < out->n) {
                if (out->v[j]->kind != m->kind) {
                    if (ferr(cx, m->name_span, "'%s' redeclares an inherited %s as a %s; an override keeps the kind",
                             m->name, ast_kind_name(out->v[j]->kind), ast_kind_name(m->kind)))
                        diag_note(out->v[j]->name_span, "the inherited '%s' is declared here", m->name);
                } else {
                    out->v[j] = m;
                    inherited[j] = 0;
                    ninh--;
                }
                continue;
            }
        }
        ast_push(cx->a, out, m);
        inherited = arena_grow(cx->a, inherited, &capinh, out->n, 1);
        inherited[out->n - 1] = 0;
    }
    cx->ext_depth--;
    cx->mc_comp = arena_grow(cx->a, cx->mc_comp, &cx->capmc, cx->nmc + 1, sizeof *cx->mc_comp);
    cx->mc_list = arena_grow(cx->a, cx->mc_list, &cx->capmc2, cx->nmc + 1, sizeof *cx->mc_list);
    cx->mc_comp[cx->nmc] = comp;
    cx->mc_list[cx->nmc++] = out;
    return out;
}

/* The declaration of name among in's members, or NULL. */
static Node *find_decl(Inst *in, const char *name)
{
    int i;
    for (i = 0; i < in->members->n; i++)
        if (declares(in->members->v[i]) && strcmp(in->members->v[i]->name, name) == 0)
            return in->members->v[i];
    return NULL;
}

static Arr *find_arr(Inst *in, const char *name, size_t len)
{
    int i;
    for (i = 0; i < in->narrs; i++)
        if (strlen(in->arrs[i].name) == len && memcmp(in->arrs[i].name, name, len) == 0)
            return &in->arrs[i];
    return NULL;
}

/* The modifier of parameter name given where instance in was declared, or NULL. */
static Node *find_modifier(Inst *in, const char *name)
{
    if (!in->inst_node)
        return NULL;
    return find_mod_in(&in->inst_node->list, name);
}

/* Rule (constants of the structure): array sizes, for ranges and indices are
   evaluated on the syntax tree, before any value is bound: numbers, for
   variables, and parameters of the instance (their modifier, else their
   default), combined with + - * / ^. 1 and *out, or 0 when not constant. */
static int ceval(Ctx *cx, Inst *in, Node *n, double *out, int depth)
{
    double a, b;
    int i;
    if (!in || depth > 64)
        return 0;
    switch (n->kind) {
    case NK_NUM:
        *out = n->num;
        return 1;
    case NK_UNARY:
        if (n->op != OP_NEG || !ceval(cx, in, n->a, &a, depth + 1))
            return 0;
        *out = -a;
        return 1;
    case NK_BINARY:
        if (!ceval(cx, in, n->a, &a, depth + 1) || !ceval(cx, in, n->b, &b, depth + 1))
            return 0;
        switch (n->op) {
        case OP_ADD: *out = a + b; return 1;
        case OP_SUB: *out = a - b; return 1;
        case OP_MUL: *out = a * b; return 1;
        case OP_DIV: *out = a / b; return 1;
        case OP_POW: *out = pow(a, b); return 1;
        default: return 0;
        }
    case NK_REF: {
        Node *m, *mod;
        if (n->list.n || strchr(n->name, '.'))
            return 0;
        for (i = cx->nloop - 1; i >= 0; i--)
            if (strcmp(cx->loop_name[i], n->name) == 0) {
                *out = cx->loop_val[i];
                return 1;
            }
        m = find_decl(in, n->name);
        if (!m || m->kind != NK_PARAM || m->c)
            return 0;
        if ((mod = find_modifier(in, n->name)) != NULL) {
            Node *v = mod->a;
            if (v->kind == NK_ARRAY && in->elem > 0 && v->list.n == in->nelem)
                v = v->list.v[in->elem - 1];
            return ceval(cx, in->parent, v, out, depth + 1);
        }
        return m->a && ceval(cx, in, m->a, out, depth + 1);
    }
    default:
        return 0;
    }
}

static int is_int(double v)
{
    return v == floor(v) && fabs(v) < 1e9;
}

static void instance_annotations(Ctx *cx, Inst *child, Node *m);
static Inst *instantiate(Ctx *cx, Node *comp, const char *path, Inst *parent, Node *inst_node, int elem, int nelem);

static void set_type(Ctx *cx, int var, Node *m)
{
    Node *ty;
    FlatVar *v = &cx->fs->vars[var];
    if (m->has_unit || !m->str)
        return;
    ty = strcmp(m->str, "Integer") == 0 ? &cx->int_type : sema_lookup(cx->prog, m->str);
    if (!ty)
        return;                                   /* reported by sema */
    cx->vtype = arena_grow(cx->a, cx->vtype, &cx->capvtype, var + 1, sizeof *cx->vtype);
    cx->vtype[var] = ty;
    v->unit = unit_one();
    v->has_unit = 1;
    v->type_name = ty == &cx->int_type ? "Integer" : ty->name;
}

/* One member of in, named lname ("x", or "x[2]": element elem of nelem). */
static void inst_member(Ctx *cx, Inst *in, Node *m, const char *lname, int elem, int nelem)
{
    FlatSystem *fs = cx->fs;
    const char *full = join(cx, in->path, lname);
    int top = in->parent == NULL;
    Sym *s = NULL;
    int v, j;
    switch (m->kind) {
    case NK_PARAM:
        s = add_sym(cx, in, lname, SYM_PARAM, m);
        s->var = flat_add_var(fs, full, VK_PARAM, m->name_span);
        set_unit(&fs->vars[s->var], m);
        set_type(cx, s->var, m);
        break;
    case NK_STATE:
        s = add_sym(cx, in, lname, SYM_STATE, m);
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
            else if (strcmp(an->name, "atol") != 0 && strcmp(an->name, "nominal") != 0)
                ferr(cx, an->name_span,
                     "unknown annotation '@%s'; known: @reduce, @implicit, @explicit, @atol(value), @nominal(value)", an->name);
        }
        break;
    case NK_VAR:
        s = add_sym(cx, in, lname, SYM_VAR, m);
        s->var = flat_add_var(fs, full, VK_ALG, m->name_span);
        set_unit(&fs->vars[s->var], m);
        break;
    case NK_INPUT:
        s = add_sym(cx, in, lname, SYM_INPUT, m);
        s->var = flat_add_var(fs, full, top ? VK_INPUT : VK_ALG, m->name_span);
        set_unit(&fs->vars[s->var], m);
        break;
    case NK_OUTPUT:
        s = add_sym(cx, in, lname, SYM_OUTPUT, m);
        s->var = flat_add_var(fs, full, VK_ALG, m->name_span);
        set_unit(&fs->vars[s->var], m);
        set_type(cx, s->var, m);
        if (top) {
            FlatOutput *o;
            fs->outputs = arena_grow(cx->a, fs->outputs, &fs->capoutputs, fs->noutputs + 1, sizeof *fs->outputs);
            o = &fs->outputs[fs->noutputs++];
            o->name = full;
            o->var = s->var;
            fs->vars[s->var].is_output = 1;
        }
        for (j = 0; j < m->annots.n; j++)
            if (strcmp(m->annots.v[j]->name, "nominal") != 0)
                ferr(cx, m->annots.v[j]->name_span, "unknown annotation '@%s' on an output; known: @nominal(value)",
                     m->annots.v[j]->name);
        break;
    case NK_DISCRETE:
        s = add_sym(cx, in, lname, SYM_DISCRETE, m);
        s->var = flat_add_var(fs, full, VK_DISCRETE, m->name_span);
        set_unit(&fs->vars[s->var], m);
        set_type(cx, s->var, m);
        break;
    case NK_PORT: {
        Node *conn = sema_lookup(cx->prog, m->str);
        Port *p;
        if (!conn || conn->kind != NK_CONNECTOR)
            break;                                /* reported by sema */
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
        s = add_sym(cx, in, lname, SYM_PORT, m);
        s->port = p;
        break;
    }
    case NK_INSTANCE: {
        Node *t = sema_lookup(cx->prog, m->str);
        if (!t || t->kind != NK_COMPONENT)
            break;                                /* reported by sema */
        s = add_sym(cx, in, lname, SYM_INST, m);
        s->inst = instantiate(cx, t, full, in, m, elem, nelem);
        instance_annotations(cx, s->inst, m);
        break;
    }
    default:
        break;
    }
    if (s) {
        s->elem = elem;
        s->nelem = nelem;
    }
}

/* Rule (arrays): "T x[n]" declares the scalars x[1] .. x[n], n a constant
   positive integer (ceval); each is a member of its own, named so in the
   flat system ("c[2].n"). */
static void inst_array(Ctx *cx, Inst *in, Node *m)
{
    double n;
    int k;
    if (!ceval(cx, in, m->c, &n, 0) || !is_int(n) || n < 1 || n > 100000) {
        ferr(cx, m->c->span, "the size of array '%s' must be a positive integer constant: numbers and parameters "
                             "with constant values", m->name);
        return;
    }
    in->arrs = arena_grow(cx->a, in->arrs, &in->caparrs, in->narrs + 1, sizeof *in->arrs);
    in->arrs[in->narrs].name = m->name;
    in->arrs[in->narrs].n = (int)n;
    in->arrs[in->narrs].decl = m;
    in->narrs++;
    for (k = 1; k <= (int)n; k++)
        inst_member(cx, in, m, arena_printf(cx->a, "%s[%d]", m->name, k), k, (int)n);
}

/* Create the variables of component comp at path, and of everything inside it. */
static Inst *instantiate(Ctx *cx, Node *comp, const char *path, Inst *parent, Node *inst_node, int elem, int nelem)
{
    Inst *in = arena_alloc(cx->a, sizeof *in);
    int i;
    in->path = path;
    in->comp = comp;
    in->parent = parent;
    in->inst_node = inst_node;
    in->elem = elem;
    in->nelem = nelem;
    in->members = members_of(cx, comp);
    cx->insts = arena_grow(cx->a, cx->insts, &cx->capinsts, cx->ninsts + 1, sizeof *cx->insts);
    cx->insts[cx->ninsts++] = in;

    for (i = 0; i < in->members->n; i++) {
        Node *m = in->members->v[i];
        if (m->kind != NK_STATE && m->kind != NK_INSTANCE && m->kind != NK_PARAM && m->kind != NK_OUTPUT && m->annots.n > 0)
            ferr(cx, m->annots.v[0]->span, "annotations apply to states, outputs and instances, not to a %s",
                 ast_kind_name(m->kind));
        if (m->c && declares(m))
            inst_array(cx, in, m);
        else
            inst_member(cx, in, m, m->name, 0, 0);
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
            const char *br = memchr(seg, '[', len);
            Arr *arr = find_arr(cur, seg, br ? (size_t)(br - seg) : len);
            if (report && arr && br)
                ferr(cx, s, "index %.*s is out of range: '%s' has elements 1 to %d", (int)(len - (size_t)(br - seg) - 2),
                     br + 1, arr->name, arr->n);
            else if (report && arr)
                ferr(cx, s, "'%s' is an array of %d; name one element: %s[1] to %s[%d]", arr->name, arr->n, arr->name,
                     arr->name, arr->n);
            else if (report) {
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

/* The path a reference names with its indices evaluated (ceval): "c[].n"
   with the index i = 2 is "c[2].n". NULL after an error. */
static const char *ref_path(Ctx *cx, Inst *in, Node *ref)
{
    const char *p = ref->name, *out = "";
    int k = 0;
    if (ref->list.n == 0)
        return ref->name;
    while (*p) {
        const char *br = strstr(p, "[]");
        double v;
        Node *ix;
        if (!br) {
            out = arena_printf(cx->a, "%s%s", out, p);
            break;
        }
        ix = ref->list.v[k++];
        if (!ceval(cx, in, ix, &v, 0) || !is_int(v)) {
            ferr(cx, ix->span, "an array index must be a constant integer: a number, a parameter with a constant value "
                               "or a for variable");
            return NULL;
        }
        out = arena_printf(cx->a, "%s%.*s[%d]", out, (int)(br - p), p, (int)v);
        p = br + 2;
    }
    return out;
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
            const char *path;
            if (ref->kind != NK_REF) {
                ferr(cx, ref->span, "@%s takes state names", an->name);
                continue;
            }
            if (!(path = ref_path(cx, child, ref)) || !resolve(cx, child, path, ref->span, &r, 1))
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
    TE t = fv->has_unit ? known(e, fv->unit.dim) : te(e, UK_FREE, dim_one());
    t.ty = v < cx->capvtype ? cx->vtype[v] : NULL;
    return t;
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
        mem_copy(buf, line + i, w);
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
    FILE *f = parse_open_regular(path);         /* a FIFO is refused, not waited on */
    char *text;
    long sz;
    int file, pos, lineno = 0, nrows = 0, ncols = -1, capv = 0, nv = 0;
    double *vals = NULL, row[4096];
    Span at;
    memset(t, 0, sizeof *t);
    if (!f && errno == EINVAL) {
        ferr(cx, use, "cannot read table file '%s': not a regular file", path);
        return 0;
    }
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
                mem_copy(vals + nv, row, sizeof(double) * (size_t)n);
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

static const char *ty_name(Ctx *cx, TE t)
{
    if (!t.ty)
        return "a Real value";
    if (t.ty == &cx->int_type)
        return "an Integer value";
    return arena_printf(cx->a, "a %s value", t.ty->name);
}

/* + - * of two Integers is an Integer; anything else Real */
static Node *int_of(Ctx *cx, TE a, TE b)
{
    return a.ty == &cx->int_type && b.ty == &cx->int_type ? &cx->int_type : NULL;
}

static void not_enum(Ctx *cx, TE a, Span s)
{
    if (a.ty && a.ty != &cx->int_type)
        ferr(cx, s, "arithmetic on %s; enumeration values are only compared (==, !=, <, ...) and assigned",
             ty_name(cx, a));
}

/* Enumeration literals are the numbers 1, 2, ... in declaration order. */
static TE enum_literal(Ctx *cx, Node *en, const char *lit, Span s)
{
    TE t;
    int i;
    for (i = 0; i < en->list.n; i++)
        if (strcmp(en->list.v[i]->name, lit) == 0)
            break;
    if (i == en->list.n) {
        char buf[512];
        int k, o = 0;
        buf[0] = '\0';
        for (k = 0; k < en->list.n && o < (int)sizeof buf - 64; k++)
            o += snprintf(buf + o, sizeof buf - (size_t)o, "%s%s", k ? ", " : "", en->list.v[k]->name);
        if (ferr(cx, s, "'%s' has no literal '%s'; its literals are %s", en->name, lit, buf))
            diag_note(en->name_span, "'%s' is declared here", en->name);
        i = 0;
    }
    t = te_lit(expr_num(cx->pool, i + 1));
    t.ty = en;
    return t;
}

/* Check a value for a variable of type ty (NULL: Real takes any number). */
static void check_type(Ctx *cx, Node *ty, TE val, Span s, const char *what, const char *name)
{
    if (!ty || val.ty == ty)
        return;
    if (ty == &cx->int_type)
        ferr(cx, s, "%s '%s' is an Integer and its value is %s; an Integer takes whole numbers, Integer variables "
                    "and +, -, *, min, max, abs of them", what, name, ty_name(cx, val));
    else
        ferr(cx, s, "%s '%s' is a %s and its value is %s; write a literal such as %s.%s", what, name, ty->name,
             ty_name(cx, val), ty->name, ty->list.n ? ty->list.v[0]->name : "?");
}

static TE conv(Ctx *cx, Inst *in, FScope *fsc, Node *n);

/* sum(x): the sum of the elements of the array x (a path to it: sum(pack.n)) */
static TE conv_sum(Ctx *cx, Inst *in, FScope *fsc, Node *n)
{
    Node *ref = n->list.n == 1 ? n->list.v[0] : NULL;
    Inst *owner = in;
    const char *name, *dot;
    Arr *arr;
    TE acc;
    int k;
    (void)fsc;
    if (!ref || ref->kind != NK_REF || ref->list.n) {
        ferr(cx, n->span, "sum() takes the name of an array: sum(x)");
        return te(expr_num(cx->pool, 0), UK_FREE, dim_one());
    }
    name = ref->name;
    dot = strrchr(name, '.');
    if (dot) {
        Ref r;
        const char *pre = arena_strndup(cx->a, name, (size_t)(dot - name));
        if (!resolve(cx, in, pre, ref->span, &r, 1))
            return te(expr_num(cx->pool, 0), UK_FREE, dim_one());
        if (r.sym->kind != SYM_INST) {
            ferr(cx, n->span, "sum() takes the name of an array: sum(x)");
            return te(expr_num(cx->pool, 0), UK_FREE, dim_one());
        }
        owner = r.sym->inst;
        name = dot + 1;
    }
    arr = find_arr(owner, name, strlen(name));
    if (!arr) {
        ferr(cx, n->span, "sum() takes the name of an array: sum(x)");
        return te(expr_num(cx->pool, 0), UK_FREE, dim_one());
    }
    for (k = 1; k <= arr->n; k++) {
        Node el;
        TE t;
        memset(&el, 0, sizeof el);
        el.kind = NK_REF;
        el.span = ref->span;
        el.name = arena_printf(cx->a, "%s[%d]", ref->name, k);
        t = conv(cx, in, NULL, &el);
        if (k == 1)
            acc = t;
        else {
            TE u = unify(cx, acc, t, n->span, "");
            Node *ty = int_of(cx, acc, t);
            acc = te(expr_add(cx->pool, acc.e, t.e), u.k, u.d);
            acc.ty = ty;
        }
    }
    return acc;
}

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
        {
            const char *path = ref_path(cx, in, n->list.v[0]);
            if (!path || !resolve(cx, in, path, n->list.v[0]->span, &r, 1) || r.var < 0)
                return te(zero, UK_FREE, dim_one());
        }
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
            TE t = var_te(cx, r.var);            /* keeps the variable's type */
            t.e = expr_pre(cx->pool, r.var);
            return t;
        }
    }
    if (strcmp(n->name, "sum") == 0)
        return conv_sum(cx, in, fsc, n);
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
            case FN_ABS: {
                TE t = te(e, args[0].k, args[0].d);
                t.ty = args[0].ty == &cx->int_type ? args[0].ty : NULL;
                return t;
            }
            case FN_SIGN:
                return te_lit(e);
            case FN_MIN:
            case FN_MAX: {
                TE u = unify(cx, args[0], args[1], n->span, n->name);
                TE t = te(e, u.k, u.d);
                t.ty = int_of(cx, args[0], args[1]);
                return t;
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
    case NK_NUM: {
        TE t;
        if (n->has_unit)
            return known(expr_num(cx->pool, n->num), n->unit.dim);
        t = te_lit(expr_num(cx->pool, n->num));
        if (is_int(n->num))
            t.ty = &cx->int_type;
        return t;
    }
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
        if (!n->list.n)
            for (i = cx->nloop - 1; i >= 0; i--)
                if (strcmp(cx->loop_name[i], n->name) == 0) {
                    TE t = te_lit(expr_num(cx->pool, cx->loop_val[i]));
                    t.ty = &cx->int_type;
                    return t;
                }
        {
            const char *dot = strchr(n->name, '.');
            Node *en = dot && !n->list.n ? sema_lookup(cx->prog, arena_strndup(cx->a, n->name, (size_t)(dot - n->name))) : NULL;
            if (en && en->kind == NK_ENUM && !find_sym(in, en->name, strlen(en->name)))
                return enum_literal(cx, en, dot + 1, n->span);
        }
        {
            const char *path = ref_path(cx, in, n);
            if (!path || !resolve(cx, in, path, n->span, &r, 1))
                return te(zero, UK_FREE, dim_one());
        }
        if (r.var < 0) {
            ferr(cx, n->span, "'%s' is a %s, not a value", n->name, r.sym->kind == SYM_PORT ? "port" : "component instance");
            return te(zero, UK_FREE, dim_one());
        }
        return var_te(cx, r.var);
    }
    case NK_UNARY: {
        TE a = conv(cx, in, fsc, n->a);
        if (n->op == OP_NEG) {
            TE t = te(expr_neg(cx->pool, a.e), a.k, a.d);
            not_enum(cx, a, n->span);
            t.ty = a.ty == &cx->int_type ? a.ty : NULL;
            return t;
        }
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
        if (n->op != OP_AND && n->op != OP_OR && !(n->op >= OP_LT && n->op <= OP_NE)) {
            not_enum(cx, a, n->a->span);
            not_enum(cx, b, n->b->span);
        }
        switch (n->op) {
        case OP_ADD:
        case OP_SUB: {
            TE u = unify(cx, a, b, n->span, "");
            TE t = te(e, u.k, u.d);
            t.ty = int_of(cx, a, b);
            return t;
        }
        case OP_MUL: {
            TE t = te_mul(a, b, e, 0);
            t.ty = int_of(cx, a, b);
            return t;
        }
        case OP_DIV:
            return te_mul(a, b, e, 1);
        case OP_AND:
        case OP_OR:
            return te_lit(e);
        default:                                  /* relations */
            if ((a.ty && a.ty != &cx->int_type) || (b.ty && b.ty != &cx->int_type)) {
                if (a.ty != b.ty)
                    ferr(cx, n->span, "comparison of %s with %s; an enumeration value compares only with values of "
                                      "its own type", ty_name(cx, a), ty_name(cx, b));
            } else
                unify(cx, a, b, n->span, "comparison");
            return te_lit(e);
        }
    }
    case NK_IF: {
        TE c = conv(cx, in, fsc, n->a), t = conv(cx, in, fsc, n->b), f = conv(cx, in, fsc, n->c);
        static const char *const branches[2] = {"then branch", "else branch"};
        TE u = unify_sides(cx, t, f, span_join(n->b->span, n->c->span), "if branches", branches);
        TE r = te(expr_if(cx->pool, c.e, t.e, f.e), u.k, u.d);
        r.ty = t.ty == f.ty ? t.ty : NULL;
        if (t.ty != f.ty && ((t.ty && t.ty != &cx->int_type) || (f.ty && f.ty != &cx->int_type)))
            ferr(cx, span_join(n->b->span, n->c->span), "the branches of an if are %s and %s; an enumeration value "
                 "mixes only with values of its own type", ty_name(cx, t), ty_name(cx, f));
        if (t.ty != f.ty)                         /* reported once: the enumeration branch's type stands */
            r.ty = t.ty && t.ty != &cx->int_type ? t.ty : f.ty && f.ty != &cx->int_type ? f.ty : NULL;
        return r;
    }
    case NK_CALL:
        return conv_call(cx, in, fsc, n);
    case NK_STR:
        ferr(cx, n->span, "a string is only allowed as the file of table() or table2()");
        return te(zero, UK_FREE, dim_one());
    case NK_MATRIX:
        ferr(cx, n->span, "a bracketed list is only allowed as table data");
        return te(zero, UK_FREE, dim_one());
    case NK_ARRAY:
        ferr(cx, n->span, "a list {...} is only allowed as the value of an array, or in a modifier of an array "
                          "of instances (one value per element)");
        return te(zero, UK_FREE, dim_one());
    default:
        INTERNAL("conv: unexpected node %s", ast_kind_name(n->kind));
    }
}

/* ------------------------------------------------------ declarations */


static void check_modifiers(Ctx *cx, Inst *in)
{
    int i;
    if (!in->inst_node)
        return;
    for (i = 0; i < in->inst_node->list.n; i++) {
        Node *mod = in->inst_node->list.v[i];
        Node *d = find_decl(in, mod->name);
        int j;
        if (!d || !takes_modifier(d)) {
            if (ferr(cx, mod->name_span, "'%s' has no parameter '%s'", in->comp->name, mod->name)) {
                if (d)
                    diag_note(d->name_span, "'%s' is not a parameter, state or discrete variable", mod->name);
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

/* Element s->elem of a list given to the array s belongs to (the list itself
   for a scalar; conv refuses it there), or NULL after a wrong count. */
static Node *elem_value(Ctx *cx, Sym *s, Node *val, const char *what)
{
    if (val->kind != NK_ARRAY || s->elem == 0)
        return val;
    if (val->list.n != s->nelem) {
        ferr(cx, val->span, "wrong number of values: '%s' has %d elements, its %s gives %d", s->decl->name, s->nelem,
             what, val->list.n);
        return NULL;
    }
    return val->list.v[s->elem - 1];
}

/* The value of a parameter or start of a state: modifier (parent scope) or default. */
static void bind_value(Ctx *cx, Inst *in, Sym *s, const char *what)
{
    FlatVar *v = &cx->fs->vars[s->var];
    Node *mod = find_modifier(in, s->decl->name);
    Node *val = mod ? mod->a : s->decl->a;
    Inst *scope = mod ? in->parent : in;
    TE t;
    if (!val)
        return;
    /* Rule (per-element values): a list in the modifier of an instance array
       gives element k its k-th value; a list as an array's value (or its
       modifier) gives its element k the k-th; a single value serves all. */
    if (mod && val->kind == NK_ARRAY && in->elem > 0) {
        if (val->list.n != in->nelem) {
            ferr(cx, val->span, "wrong number of values: '%s' has %d elements, the modifier of '%s' gives %d",
                 in->inst_node->name, in->nelem, s->decl->name, val->list.n);
            v->start = expr_num(cx->pool, 0);    /* reported: no "has no value" after it */
            return;
        }
        val = val->list.v[in->elem - 1];
    }
    if (!(val = elem_value(cx, s, val, mod ? "modifier" : "value"))) {
        v->start = expr_num(cx->pool, 0);        /* reported: no "has no value" after it */
        return;
    }
    t = conv(cx, scope, NULL, val);
    if (s->var < cx->capvtype && cx->vtype[s->var])
        check_type(cx, cx->vtype[s->var], t, val->span, what, s->name);
    if (v->has_unit && t.k == UK_KNOWN && !dim_eq(v->unit.dim, t.d)) {
        TE du = known(NULL, v->unit.dim);
        if (ferr(cx, val->span, "unit mismatch: %s '%s' has unit %s, its %s has unit %s", what, s->name, ustr(cx, du),
                 mod ? "modifier" : "value", ustr(cx, t)))
            diag_note(s->decl->name_span, "'%s' declared here", s->name);
    }
    v->start = t.e;
    v->start_given = mod != NULL || !in->parent;  /* not a component's default */
    v->start_span = val->span;
}

static int find_var_action(Ctx *cx, Inst *in, Node *ref, int want_state, int *var)
{
    Ref r;
    FlatVar *v;
    const char *path = ref_path(cx, in, ref);
    if (!path || !resolve(cx, in, path, ref->span, &r, 1) || r.var < 0)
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

/* The value of a parameter expression from the values bound so far
   (defaults and modifiers, parameters of parameters followed): 1 and *out, or 0. */
static int param_value(Ctx *cx, Expr *e, double *out)
{
    FlatSystem *fs = cx->fs;
    int round, i;
    for (round = 0; round < 16; round++) {
        Expr **map;
        if (expr_const_value(e, out))
            return 1;
        map = arena_alloc(cx->a, sizeof *map * (size_t)(fs->nvars + 1));
        for (i = 0; i < fs->nvars; i++)
            if (fs->vars[i].kind == VK_PARAM && fs->vars[i].start)
                map[i] = fs->vars[i].start;
        e = expr_subst_map(cx->pool, e, map, fs->nvars);
    }
    return 0;
}

static void conv_when(Ctx *cx, Inst *in, Node *m)
{
    FlatSystem *fs = cx->fs;
    FlatWhen w;
    int i;
    memset(&w, 0, sizeof w);
    w.span = m->span;
    w.period_var = -1;
    if (m->kind == NK_EVERY) {
        TE p = conv(cx, in, NULL, m->a);
        Dim sec = dim_one();
        int ok;
        sec.e[DIM_S] = 1;
        if (p.k == UK_KNOWN && !dim_eq(p.d, sec))
            ferr(cx, m->a->span, "the period of 'every' must be a time, got %s", ustr(cx, p));
        /* Rule (every Ts): a constant, or one parameter whose value the
           generated code reads once at init (--set changes it) */
        ok = expr_const_value(p.e, &w.period);
        if (!ok && p.e->kind == EX_VAR && cx->fs->vars[p.e->var].kind == VK_PARAM) {
            ok = param_value(cx, p.e, &w.period);
            w.period_var = p.e->var;
        }
        if (!ok || !(w.period > 0)) {
            ferr(cx, m->a->span, "the period of 'every' must be a positive constant or a parameter with a positive value");
            w.period = 1;
            w.period_var = -1;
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
            check_type(cx, target.ty, val, st->b->span, "discrete variable", cx->fs->vars[var].name);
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
        const char *path = ref_path(cx, in, ref);
        if (!path || !resolve(cx, in, path, ref->span, &r, 1))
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
        k = r.depth == 0;
        id = r.sym->port->elem[k] - 1;
        if (id < 0) {
            cx->elems = arena_grow(cx->a, cx->elems, &cx->capelems, cx->nelems + 1, sizeof *cx->elems);
            e = &cx->elems[cx->nelems];
            e->port = r.sym->port;
            e->outside = r.depth == 0;
            e->parent = cx->nelems;
            e->span = m->span;
            id = cx->nelems++;
            e->port->elem[k] = id + 1;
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

static void conv_member(Ctx *cx, Inst *in, Node *m);
static void conv_initial(Ctx *cx, Inst *in, Node *m);

/* Rule (for): "for i in a:b { ... }" converts its body once for each
   integer i from a to b (none if b < a), i a constant there; a and b are
   constant integers (ceval), which may use enclosing for variables. */
static void conv_for(Ctx *cx, Inst *in, Node *m)
{
    double lo, hi, k, saved;
    int i;
    if (!ceval(cx, in, m->a, &lo, 0) || !ceval(cx, in, m->b, &hi, 0) || !is_int(lo) || !is_int(hi)) {
        ferr(cx, span_join(m->a->span, m->b->span), "the range of a for loop must be constant integers: numbers, "
             "parameters with constant values or enclosing for variables");
        return;
    }
    if ((hi - lo + 1) * cx->loop_mult > 100000) { /* each pass converts the body: bound the work */
        ferr(cx, span_join(m->a->span, m->b->span), "a for loop runs at most 100000 times, nested loops counted "
             "together; this one would run %.0f", (hi - lo + 1) * cx->loop_mult);
        return;
    }
    cx->loop_name = arena_grow(cx->a, cx->loop_name, &cx->caploop, cx->nloop + 1, sizeof *cx->loop_name);
    cx->loop_val = arena_grow(cx->a, cx->loop_val, &cx->caploop2, cx->nloop + 1, sizeof *cx->loop_val);
    cx->loop_name[cx->nloop] = m->name;
    cx->nloop++;
    saved = cx->loop_mult;
    cx->loop_mult *= hi >= lo ? hi - lo + 1 : 1;
    for (k = lo; k <= hi; k++) {
        cx->loop_val[cx->nloop - 1] = k;
        for (i = 0; i < m->list.n; i++)
            conv_member(cx, in, m->list.v[i]);
    }
    cx->loop_mult = saved;
    cx->nloop--;
}

static void conv_member(Ctx *cx, Inst *in, Node *m)
{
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
    case NK_FOR:
        conv_for(cx, in, m);
        break;
    case NK_INITIAL:
        conv_initial(cx, in, m);
        break;
    default:
        break;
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


/* The text of a parameter's bounds, "> 0", ">= 1e-06, <= 1", for messages. */
static const char *bounds_text(Ctx *cx, const FlatVar *v)
{
    const char *lo = v->lo == nextafter(0.0, 1.0) ? "> 0" : v->lo > -HUGE_VAL ? arena_printf(cx->a, ">= %g", v->lo) : NULL;
    const char *hi = v->hi < HUGE_VAL ? arena_printf(cx->a, "<= %g", v->hi) : NULL;
    return lo && hi ? arena_printf(cx->a, "%s and %s", lo, hi) : lo ? lo : hi ? hi : "";
}

/* @nominal(VALUE) of a state or output: the scale, in its unit, that the
   step's verification measures its error against when the reference run's
   range is smaller (numerics.md, the verification). */
static void nominal_annotation(Ctx *cx, Inst *in, Sym *s)
{
    int j;
    for (j = 0; j < s->decl->annots.n; j++) {
        Node *an = s->decl->annots.v[j];
        double x;
        TE t;
        if (strcmp(an->name, "nominal") != 0)
            continue;
        if (an->list.n != 1) {
            ferr(cx, an->span, "@nominal takes one positive constant");
            continue;
        }
        t = conv(cx, in, NULL, an->list.v[0]);
        {
            static const char *const sides[2] = {"the variable", "its @nominal"};
            unify_sides(cx, var_te(cx, s->var), t, an->span, "", sides);
        }
        if (!expr_const_value(t.e, &x) || !(x > 0) || !isfinite(x))
            ferr(cx, an->span, "@nominal takes one positive constant");
        else
            cx->fs->vars[s->var].nominal = x;
    }
}

/*
** Rule: a parameter may declare bounds: @min(X) (value >= X), @max(X)
** (value <= X), @positive (value > 0), X a constant in SI units or with a
** unit (1 bar). A value known here (the default or a modifier) outside them
** is an error at that value; the runtime checks every parameter again after
** --set and the derived parameters (run.c).
*/
static void param_bounds(Ctx *cx, Inst *in, Sym *s, FlatVar *v)
{
    int j;
    double c;
    v->lo = -HUGE_VAL;
    v->hi = HUGE_VAL;
    for (j = 0; j < s->decl->annots.n; j++) {
        Node *an = s->decl->annots.v[j];
        double b;
        int is_min = strcmp(an->name, "min") == 0, is_max = strcmp(an->name, "max") == 0;
        if (strcmp(an->name, "positive") == 0 && an->list.n == 0) {
            v->lo = v->lo > nextafter(0.0, 1.0) ? v->lo : nextafter(0.0, 1.0);
        } else if (is_min || is_max) {
            if (an->list.n != 1 || !expr_const_value(conv(cx, in, NULL, an->list.v[0]).e, &b) || !isfinite(b)) {
                ferr(cx, an->span, "@%s takes one constant", an->name);
                continue;
            }
            if (is_min && b > v->lo)
                v->lo = b;
            if (is_max && b < v->hi)
                v->hi = b;
        } else {
            ferr(cx, an->name_span, "unknown annotation '@%s' on a parameter; known: @min(value), @max(value), @positive",
                 an->name);
            continue;
        }
        v->has_bounds = 1;
    }
    if (!v->has_bounds)
        return;
    if (v->lo > v->hi) {
        ferr(cx, s->decl->annots.v[0]->span, "the bounds of parameter '%s' leave no value (%s)", s->name,
             bounds_text(cx, v));
        return;
    }
    if (v->start && expr_const_value(v->start, &c) && !(c >= v->lo && c <= v->hi)) {
        ferr(cx, v->start_span.file >= 0 ? v->start_span : s->decl->name_span,
             "parameter '%s' = %g is outside its bounds: it must be %s", v->name, c, bounds_text(cx, v));
        diag_note(s->decl->annots.v[0]->span, "bounds declared here");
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
            param_bounds(cx, in, s, v);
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
            nominal_annotation(cx, in, s);
            break;
        case SYM_DISCRETE:
            bind_value(cx, in, s, "discrete variable");
            if (!v->start)
                ferr(cx, s->decl->name_span, "discrete variable '%s' has no start value", s->name);
            break;
        case SYM_INPUT:
            if (s->decl->a && in->parent && in->comp->flag) {
                /* a model used as a component: its inputs are the parent's to define, the default is not used */
            } else if (s->decl->a) {
                if (in->parent) {
                    ferr(cx, s->decl->a->span, "only the model's inputs have defaults; "
                                               "give '%s' a value with an equation in the enclosing component", s->name);
                } else {
                    Node *val = elem_value(cx, s, s->decl->a, "default");
                    TE t = val ? conv(cx, in, NULL, val) : te(expr_num(cx->pool, 0), UK_FREE, dim_one());
                    if (val && v->has_unit && t.k == UK_KNOWN && !dim_eq(v->unit.dim, t.d)) {
                        TE du = known(NULL, v->unit.dim);
                        ferr(cx, val->span, "unit mismatch: input '%s' has unit %s, its default has unit %s",
                             s->name, ustr(cx, du), ustr(cx, t));
                    }
                    v->start = t.e;
                }
            }
            break;
        case SYM_OUTPUT:
            if (s->decl->a && elem_value(cx, s, s->decl->a, "value")) {
                Node *val = elem_value(cx, s, s->decl->a, "value");
                TE t = conv(cx, in, NULL, val);
                TE lhs = var_te(cx, s->var);
                unify(cx, lhs, t, s->decl->span, "");
                check_type(cx, lhs.ty, t, s->decl->a->span, "output", s->name);
                add_eq(cx, lhs.e, t.e, s->decl->span);
            }
            nominal_annotation(cx, in, s);
            break;
        default:
            break;
        }
    }
    for (i = 0; i < in->members->n; i++)
        conv_member(cx, in, in->members->v[i]);
}

/* Connection sets -> equal potentials and flow sums (inside +, outside -).
   A port nobody connects from outside has zero flow. */
static void connection_equations(Ctx *cx)
{
    int i, j, k;
    int *root = arena_alloc(cx->a, sizeof(int) * (size_t)(cx->nelems + 1));
    int *done = arena_alloc(cx->a, sizeof(int) * (size_t)(cx->nelems + 1));
    int *first = arena_alloc(cx->a, sizeof(int) * (size_t)(cx->nelems + 1));  /* per root: its first element + 1 */
    int *next = arena_alloc(cx->a, sizeof(int) * (size_t)(cx->nelems + 1));   /* the set's next element + 1 */
    for (i = 0; i < cx->nelems; i++) {
        int r = i;
        while (cx->elems[r].parent != r)
            r = cx->elems[r].parent;
        root[i] = r;
    }
    for (i = cx->nelems - 1; i >= 0; i--) {       /* each set's elements in ascending order */
        next[i] = first[root[i]];
        first[root[i]] = i + 1;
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
            for (j = first[i] - 1; j >= 0; j = next[j] - 1) {
                Elem *e = &cx->elems[j];
                int v = e->port->vars[k];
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
    cx.loop_mult = 1;
    cx.prog = prog;
    cx.fs = fs;
    cx.pool = fs->pool;
    instantiate(&cx, prog->top, "", NULL, NULL, 0, 0);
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
        if (v->type_name)
            fprintf(f, " : %s", v->type_name);
        else if (v->has_unit)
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
            if (w->period > 0 && w->period_var >= 0)
                fprintf(f, "  every %s (%g s at compile time)\n", fs->vars[w->period_var].name, w->period);
            else if (w->period > 0)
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
