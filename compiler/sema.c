/*
** sema.c: load imports, build the table of top-level declarations, and check
** what can be checked before instantiation (duplicates, unknown types, cycles).
*/
#define _XOPEN_SOURCE 700
#include "spoolc.h"
#include "sema_int.h"

#include <limits.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

Node *sema_lookup(const Program *p, const char *name)
{
    int i;
    for (i = 0; i < p->ndecls; i++)
        if (strcmp(p->decls[i]->name, name) == 0)
            return p->decls[i];
    return NULL;
}

static const char *decl_what(const Node *n)
{
    switch (n->kind) {
    case NK_CONNECTOR: return "connector";
    case NK_FUNCTION: return "function";
    case NK_COMPONENT: return n->flag ? "model" : "component";
    case NK_ENUM: return "enumeration type";
    default: return "declaration";
    }
}

static char *dir_of(Arena *a, const char *path)
{
    const char *slash = strrchr(path, '/');
    if (!slash)
        return arena_strdup(a, ".");
    return arena_strndup(a, path, (size_t)(slash - path));
}

/* Lexically simplify "a/b/../c" and "a/./c" so printed paths stay short and
   do not depend on how the import was spelt. */
static char *normalize_path(Arena *a, const char *path)
{
    size_t n = strlen(path);
    char *out = arena_alloc(a, n + 1);
    size_t starts[256];
    int depth = 0;
    size_t k = 0, i = 0;
    int absolute = path[0] == '/';
    if (absolute)
        out[k++] = '/';
    while (i < n) {
        size_t j = i;
        while (j < n && path[j] != '/')
            j++;
        if (j == i || (j - i == 1 && path[i] == '.')) {
            /* empty or "." segment */
        } else if (j - i == 2 && path[i] == '.' && path[i + 1] == '.' && depth > 0 &&
                   !(k - starts[depth - 1] == 2 && out[starts[depth - 1]] == '.' && out[starts[depth - 1] + 1] == '.')) {
            k = starts[--depth];
            if (k > (size_t)absolute)
                k--;                              /* drop the '/' before the removed segment */
        } else {
            if (k > (size_t)absolute)
                out[k++] = '/';
            if (depth < 256)
                starts[depth++] = k;
            mem_copy(out + k, path + i, j - i);
            k += j - i;
        }
        i = j + 1;
    }
    if (k == 0)
        out[k++] = '.';
    out[k] = '\0';
    return out;
}

/* Resolve an import: beside the importing file first, then each -I dir. */
static char *resolve_import(const Program *p, Arena *a, const char *from, const char *name)
{
    char *cand;
    int i;
    if (name[0] == '/')
        return arena_strdup(a, name);
    /* access, not fopen: opening a FIFO to probe it would wait for a writer */
    cand = normalize_path(a, arena_printf(a, "%s/%s", dir_of(a, from), name));
    if (access(cand, R_OK) == 0)
        return cand;
    for (i = 0; i < p->ninclude; i++) {
        char *c2 = normalize_path(a, arena_printf(a, "%s/%s", p->include[i], name));
        if (access(c2, R_OK) == 0)
            return c2;
    }
    return cand;                                  /* reported by parse_file */
}

static void add_file(Program *p, Node *file, const char *path, int depth);

static int already_loaded(Program *p, const char *path)
{
    char buf[PATH_MAX];
    const char *key = realpath(path, buf) ? buf : path;
    int i;
    for (i = 0; i < p->nloaded; i++)
        if (strcmp(p->loaded[i], key) == 0)
            return 1;
    p->loaded = arena_grow(p->arena, p->loaded, &p->caploaded, p->nloaded + 1, sizeof *p->loaded);
    p->loaded[p->nloaded++] = arena_strdup(p->arena, key);
    return 0;
}

static void add_decl(Program *p, Node *d)
{
    Node *old = sema_lookup(p, d->name);
    if (old) {
        diag_error(d->name_span, "duplicate %s '%s'", decl_what(d), d->name);
        diag_note(old->name_span, "previous %s '%s' is here", decl_what(old), old->name);
        return;
    }
    p->decls = arena_grow(p->arena, p->decls, &p->capdecls, p->ndecls + 1, sizeof *p->decls);
    p->decls[p->ndecls++] = d;
}

static void add_file(Program *p, Node *file, const char *path, int depth)
{
    int i;
    for (i = 0; i < file->list.n; i++) {
        Node *it = file->list.v[i];
        if (it->kind == NK_IMPORT) {
            char *ip = resolve_import(p, p->arena, path, it->str);
            Node *sub;
            if (depth > 32) {
                diag_error(it->span, "imports nested too deeply");
                continue;
            }
            if (already_loaded(p, ip))
                continue;
            sub = parse_file(p->arena, ip, it->span);
            if (sub)
                add_file(p, sub, ip, depth + 1);
        } else {
            add_decl(p, it);
        }
    }
}

/* Members that declare a name (a for loop's name is its variable's). */
static int declares(const Node *m)
{
    return m->name && m->kind != NK_EQUATION && m->kind != NK_CONNECT && m->kind != NK_WHEN && m->kind != NK_EVERY &&
           m->kind != NK_FOR && m->kind != NK_EXTENDS;
}

static unsigned name_hash(const char *s)
{
    unsigned h = 2166136261u;
    for (; *s; s++)
        h = (h ^ (unsigned char)*s) * 16777619u;
    return h;
}

/* Member names are unique within a component; types named exist. The
   first declaration of each name is found in a hash table (open
   addressing, at most half full), so a component of n members costs n. */
static void check_component(Program *p, Node *c)
{
    int i;
    size_t cap = 16, at;
    Node **first;
    while (cap < 2 * (size_t)c->list.n)
        cap *= 2;
    first = arena_alloc(p->arena, cap * sizeof *first);
    for (i = 0; i < c->list.n; i++) {
        Node *m = c->list.v[i];
        if (m->kind == NK_EXTENDS) {
            Node *t = sema_lookup(p, m->str);
            if (!t)
                diag_error(m->unit_span, "unknown component type '%s'", m->str);
            else if (t->kind != NK_COMPONENT)
                diag_error(m->unit_span, "'%s' is a %s, not a component", m->str, decl_what(t));
            continue;
        }
        if (!declares(m))
            continue;
        /* a type in place of a unit: Integer or an enumeration (parser.y's decl) */
        if (!m->has_unit && m->str && (m->kind == NK_PARAM || m->kind == NK_DISCRETE || m->kind == NK_OUTPUT)) {
            Node *t = sema_lookup(p, m->str);
            if (strcmp(m->str, "Integer") != 0 && (!t || t->kind != NK_ENUM))
                diag_error(m->unit_span, "unknown unit '%s'", m->str);
        }
        for (at = name_hash(m->name) & (cap - 1); first[at]; at = (at + 1) & (cap - 1))
            if (strcmp(first[at]->name, m->name) == 0)
                break;
        if (first[at]) {
            Node *o = first[at];
            diag_error(m->name_span, "duplicate name '%s' in %s '%s'", m->name, decl_what(c), c->name);
            diag_note(o->name_span, "previous declaration of '%s' is here", o->name);
        } else {
            first[at] = m;
        }
        if (m->kind == NK_INSTANCE) {
            Node *t = sema_lookup(p, m->str);
            if (!t)
                diag_error(m->unit_span, "unknown component type '%s'", m->str);
            else if (t->kind != NK_COMPONENT)
                diag_error(m->unit_span, "'%s' is a %s, not a component", m->str, decl_what(t));
        } else if (m->kind == NK_PORT) {
            Node *t = sema_lookup(p, m->str);
            if (!t)
                diag_error(m->unit_span, "unknown connector type '%s'", m->str);
            else if (t->kind != NK_CONNECTOR)
                diag_error(m->unit_span, "'%s' is a %s, not a connector", m->str, decl_what(t));
        }
    }
}

static void check_enum(Node *e)
{
    int i, j;
    for (i = 0; i < e->list.n; i++)
        for (j = 0; j < i; j++)
            if (strcmp(e->list.v[i]->name, e->list.v[j]->name) == 0) {
                diag_error(e->list.v[i]->span, "duplicate literal '%s' in enumeration '%s'", e->list.v[i]->name, e->name);
                break;
            }
}

static void check_function(Node *f)
{
    int i, j;
    for (i = 0; i < f->list.n; i++)
        for (j = 0; j < i; j++)
            if (strcmp(f->list.v[i]->name, f->list.v[j]->name) == 0) {
                diag_error(f->list.v[i]->name_span, "duplicate argument '%s' of function '%s'",
                           f->list.v[i]->name, f->name);
                break;
            }
    if (expr_fn_lookup(f->name, &i) >= 0 || strcmp(f->name, "der") == 0 || strcmp(f->name, "pre") == 0 ||
        strcmp(f->name, "table") == 0 || strcmp(f->name, "table2") == 0 || strcmp(f->name, "pow") == 0 ||
        strcmp(f->name, "sum") == 0)
        diag_error(f->name_span, "function '%s' would hide the built-in of that name", f->name);
}

/* A component may not contain (or, with extends_only, extend) itself,
   directly or through others: its instances and extends, or extends alone. */
static int member_cycle(Program *p, Node *c, Node **stack, int depth, int extends_only)
{
    int i, k;
    for (k = 0; k < depth; k++)
        if (stack[k] == c) {
            diag_error(c->name_span, "component '%s' %s itself", c->name, extends_only ? "extends" : "contains");
            for (i = k + 1; i < depth; i++)
                diag_note(stack[i]->name_span, "through '%s'", stack[i]->name);
            return 1;
        }
    if (depth >= 64)
        return 0;
    stack[depth] = c;
    for (i = 0; i < c->list.n; i++) {
        Node *m = c->list.v[i];
        Node *t;
        if ((m->kind != NK_EXTENDS && (extends_only || m->kind != NK_INSTANCE)) || !(t = sema_lookup(p, m->str)) ||
            t->kind != NK_COMPONENT)
            continue;
        if (member_cycle(p, t, stack, depth + 1, extends_only))
            return 1;
    }
    return 0;
}

Program *sema_check(Arena *a, Node *file, const char *path, const char *const *include, int ninclude)
{
    Program *p = arena_alloc(a, sizeof *p);
    Node *stack[64];
    int i;
    p->arena = a;
    p->main_path = path;
    p->include = include;
    p->ninclude = ninclude;
    already_loaded(p, path);
    add_file(p, file, path, 0);
    for (i = 0; i < p->ndecls; i++) {
        Node *d = p->decls[i];
        if (d->kind == NK_COMPONENT)
            check_component(p, d);
        else if (d->kind == NK_FUNCTION)
            check_function(d);
        else if (d->kind == NK_ENUM)
            check_enum(d);
    }
    for (i = 0; i < p->ndecls; i++)
        if (p->decls[i]->kind == NK_COMPONENT && member_cycle(p, p->decls[i], stack, 0, 1))
            break;
    if (i == p->ndecls)                           /* an extends cycle would be reported twice */
        for (i = 0; i < p->ndecls; i++)
            if (p->decls[i]->kind == NK_COMPONENT && member_cycle(p, p->decls[i], stack, 0, 0))
                break;
    /* the top model: the last 'model' of the main file */
    for (i = 0; i < file->list.n; i++) {
        Node *it = file->list.v[i];
        if (it->kind == NK_COMPONENT && it->flag)
            p->top = it;
    }
    if (!p->top && !diag_errors()) {
        Span s;
        s.file = file->span.file;
        s.lo = s.hi = 0;
        diag_error(s, "no 'model' in '%s'; the main file must declare the model to build", path);
    }
    return p;
}
