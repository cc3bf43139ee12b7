/*
** ast.c: syntax tree construction and the --dump-ast printer.
** Nodes live in the compilation arena and are never freed one by one.
*/
#include "spoolc.h"

#include <string.h>

static const char *const kind_names[NK__COUNT] = {   /* ORDER NK */
    "file", "import", "connector", "connvar", "function", "formal", "component",
    "parameter", "port", "input", "output", "state", "var", "discrete", "instance",
    "modifier", "equation", "connect", "when", "every", "assign", "reinit", "annot", "initial",
    "num", "ref", "time", "unary", "binary", "if", "call", "table", "matrix", "row", "str",
    "enum", "extends", "for", "array"
};

const char *ast_kind_name(NodeKind k)
{
    return k >= 0 && k < NK__COUNT ? kind_names[k] : "?";
}

const char *op_name(int op)
{
    static const char *const names[] = {             /* ORDER OP */
        "?", "+", "-", "*", "/", "^", "<", "<=", ">", ">=", "==", "!=", "and", "or", "not", "-"
    };
    return op > 0 && op <= OP_NEG ? names[op] : "?";
}

Node *ast_new(Arena *a, NodeKind k, Span s)
{
    Node *n = arena_alloc(a, sizeof *n);
    n->kind = k;
    n->span = s;
    n->name_span = s;
    return n;
}

void ast_push(Arena *a, NodeList *l, Node *n)
{
    l->v = arena_grow(a, l->v, &l->cap, l->n + 1, sizeof *l->v);
    l->v[l->n++] = n;
}

static void dump_list(FILE *f, const NodeList *l, int depth)
{
    int i;
    for (i = 0; i < l->n; i++)
        ast_dump(f, l->v[i], depth);
}

/* One line per node: kind, its own fields, line:col; children indented. */
void ast_dump(FILE *f, const Node *n, int depth)
{
    int line, col;
    char buf[128];
    if (!n)
        return;
    if (depth > 1000) {                           /* flatten rejects such nesting; don't overflow the stack here */
        fprintf(f, "%*s...\n", depth * 2, "");
        return;
    }
    diag_line_col(n->span, &line, &col);
    fprintf(f, "%*s%s", depth * 2, "", ast_kind_name(n->kind));
    if (n->kind == NK_BINARY || n->kind == NK_UNARY)
        fprintf(f, " %s", op_name(n->op));
    if (n->str && n->kind != NK_STR)
        fprintf(f, " %s", n->str);
    if (n->name)
        fprintf(f, " %s", n->name);
    if (n->kind == NK_STR)
        fprintf(f, " \"%s\"", n->str ? n->str : "");
    if (n->kind == NK_NUM)
        fprintf(f, " %.10g", n->num);
    if (n->kind == NK_CONN_VAR)
        fprintf(f, " %s", n->flag == 2 ? "flow" : "potential");
    if (n->kind == NK_COMPONENT && n->flag)
        fprintf(f, " (model)");
    if (n->has_unit)
        fprintf(f, " [%s]", dim_str(n->unit.dim, buf, sizeof buf));
    fprintf(f, " @%d:%d\n", line, col);
    ast_dump(f, n->a, depth + 1);
    ast_dump(f, n->b, depth + 1);
    ast_dump(f, n->c, depth + 1);
    dump_list(f, &n->list, depth + 1);
    dump_list(f, &n->annots, depth + 1);
}
