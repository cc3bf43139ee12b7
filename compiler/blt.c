/*
** blt.c: structural analysis of the flat system.
** Matches equations to unknowns, then orders them into block-lower-triangular form.
*/
#include "spoolc.h"

#include <stdlib.h>
#include <string.h>

/*
** Every pass here is iterative with explicit stacks sized by the graph, so a
** 200000-equation chain costs memory, not C stack. Scratch arrays come from
** xmalloc and are freed before returning; results live in the caller's arena.
*/

/* Incidence in compressed rows, each row sorted and free of duplicates, so
   results do not depend on the order the caller listed unknowns in. */
typedef struct Csr {
    int nrow, ncol;
    int *off;                                     /* row r is col[off[r] .. off[r+1]-1] */
    int *col;
} Csr;

static int cmp_int(const void *pa, const void *pb)
{
    int a = *(const int *)pa, b = *(const int *)pb;
    return (a > b) - (a < b);
}

/* Rows of g, each sorted ascending with repeats dropped; aborts on an
   unknown index outside 0..nvar-1. */
static void csr_from_graph(const BltGraph *g, Csr *c)
{
    int e, k, n, end, total = 0;
    for (e = 0; e < g->neq; e++) {
        if (g->deg[e] < 0 || g->deg[e] > 0x3fffffff - total)
            INTERNAL("equation %d: bad degree %d", e, g->deg[e]);
        total += g->deg[e];
    }
    c->nrow = g->neq;
    c->ncol = g->nvar;
    c->off = xmalloc(((size_t)g->neq + 1) * sizeof *c->off);
    c->col = xmalloc((size_t)total * sizeof *c->col);
    n = 0;
    for (e = 0; e < g->neq; e++) {
        int lo = n;
        c->off[e] = lo;
        for (k = 0; k < g->deg[e]; k++) {
            int v = g->adj[e][k];
            if (v < 0 || v >= g->nvar)
                INTERNAL("equation %d mentions unknown %d of %d", e, v, g->nvar);
            c->col[n++] = v;
        }
        sort_n(c->col + lo, (size_t)(n - lo), sizeof *c->col, cmp_int);
        end = n;
        for (k = n = lo; k < end; k++)            /* drop repeats */
            if (k == lo || c->col[k] != c->col[n - 1])
                c->col[n++] = c->col[k];
    }
    c->off[g->neq] = n;
}

/* The transpose: row v lists the equations mentioning unknown v, ascending. */
static void csr_transpose(const Csr *c, Csr *t)
{
    int e, k, v, *fill;
    t->nrow = c->ncol;
    t->ncol = c->nrow;
    t->off = xmalloc(((size_t)c->ncol + 1) * sizeof *t->off);
    t->col = xmalloc((size_t)c->off[c->nrow] * sizeof *t->col);
    fill = xmalloc(((size_t)c->ncol + 1) * sizeof *fill);
    memset(fill, 0, ((size_t)c->ncol + 1) * sizeof *fill);
    for (k = 0; k < c->off[c->nrow]; k++)
        fill[c->col[k] + 1]++;
    for (v = 0; v < c->ncol; v++)
        fill[v + 1] += fill[v];
    mem_copy(t->off, fill, ((size_t)c->ncol + 1) * sizeof *t->off);
    for (e = 0; e < c->nrow; e++)             /* rows visited in order: columns come out sorted */
        for (k = c->off[e]; k < c->off[e + 1]; k++)
            t->col[fill[c->col[k]]++] = e;
    free(fill);
}

static void csr_free(Csr *c)
{
    free(c->off);
    free(c->col);
}

/*
** Maximum bipartite matching, equations to unknowns.
**
** 1. Greedy: each equation in index order takes its lowest unmatched unknown.
** 2. For each equation still unmatched, a depth-first search for an augmenting
**    path  e0 - v1 = e1 - v2 = e2 ... ek - v  (v free, '=' a matched pair),
**    then flip it so e0..ek are all matched and v becomes matched (Duff's
**    MC21 scheme). Two devices keep the total cost near O(edges):
**    - lookahead: cheap[e] is a cursor over e's row that only moves forward;
**      an unknown once matched stays matched, so the free unknowns of e are
**      found in one sweep over all searches (the greedy pass is this sweep);
**    - dead unknowns: when a search fails, every unknown it reached is
**      matched and every equation matched to one of them was explored
**      completely, so the set is closed under alternating steps and no later
**      augmenting path can pass through it. Those unknowns are skipped for good.
** Ties go to the lower unknown index (rows are sorted), so output is determined
** by the input graph alone. Returns the number of matched pairs.
*/
static int blt_match(const Csr *c, int *match_var, int *match_eq)
{
    int neq = c->nrow, nvar = c->ncol, e, r, nmatched = 0;
    int *cheap = xmalloc(((size_t)neq + 1) * sizeof *cheap);   /* lookahead cursor per equation */
    int *iter = xmalloc(((size_t)neq + 1) * sizeof *iter);     /* DFS cursor per equation */
    int *stack = xmalloc(((size_t)neq + 1) * sizeof *stack);   /* equations on the current path */
    int *seen = xmalloc(((size_t)nvar + 1) * sizeof *seen);    /* root of last search; -2: dead */
    int *visited = xmalloc(((size_t)nvar + 1) * sizeof *visited);
    enum { DEAD = -2 };

    for (e = 0; e < neq; e++)
        match_var[e] = -1;
    for (r = 0; r < nvar; r++) {
        match_eq[r] = -1;
        seen[r] = -1;
    }

    /* greedy: the first free unknown of each row */
    for (e = 0; e < neq; e++) {
        cheap[e] = c->off[e];
        while (cheap[e] < c->off[e + 1]) {
            int v = c->col[cheap[e]++];
            if (match_eq[v] < 0) {
                match_eq[v] = e;
                match_var[e] = v;
                nmatched++;
                break;
            }
        }
    }

    /* augmenting paths from each unmatched equation */
    for (r = 0; r < neq; r++) {
        int top = 0, nvisited = 0, found = -1;
        if (match_var[r] >= 0)
            continue;
        stack[0] = r;
        iter[r] = c->off[r];
        while (top >= 0 && found < 0) {
            int x = stack[top], pushed = 0;
            while (cheap[x] < c->off[x + 1]) {            /* lookahead */
                int v = c->col[cheap[x]++];
                if (match_eq[v] < 0) {
                    found = v;
                    break;
                }
            }
            if (found >= 0)
                break;
            while (iter[x] < c->off[x + 1]) {              /* descend through a matched unknown */
                int v = c->col[iter[x]++];
                if (seen[v] == r || seen[v] == DEAD)
                    continue;
                if (match_eq[v] < 0)                   /* the lookahead sweeps every free one */
                    INTERNAL("augmenting search met free unknown %d", v);
                seen[v] = r;
                visited[nvisited++] = v;
                stack[++top] = match_eq[v];
                iter[match_eq[v]] = c->off[match_eq[v]];
                pushed = 1;
                break;
            }
            if (!pushed)
                top--;
        }
        if (found >= 0) {
            /* flip the path: each equation on the stack takes the unknown
               below it, handing its old partner to the equation beneath */
            int v = found;
            for (; top >= 0; top--) {
                int x = stack[top], old = match_var[x];
                match_var[x] = v;
                match_eq[v] = x;
                v = old;
            }
            nmatched++;
        } else {
            while (nvisited > 0)
                seen[visited[--nvisited]] = DEAD;
        }
    }

    free(cheap);
    free(iter);
    free(stack);
    free(seen);
    free(visited);
    return nmatched;
}

/*
** Tarjan's strongly connected components, iterative, on the dependency graph
** of a perfect matching: equation e, solved for match_var[e], depends on
** match_eq[u] for every other unknown u it mentions. Tarjan completes a
** component only after every component it can reach, i.e. after everything it
** depends on, so the order of completion is the evaluation order.
** Roots are tried in equation order and successors in unknown order; within a
** block the equations are sorted by index.
*/
static void blt_components(Arena *a, const Csr *c, const int *match_var, const int *match_eq,
                           BltResult *out)
{
    int n = c->nrow, e, counter = 0, nblocks = 0, nplaced = 0, b;
    int *index = xmalloc(((size_t)n + 1) * sizeof *index);    /* DFS number, -1: not yet */
    int *low = xmalloc(((size_t)n + 1) * sizeof *low);        /* lowest DFS number reachable */
    int *iter = xmalloc(((size_t)n + 1) * sizeof *iter);      /* successor cursor */
    char *onstack = xmalloc((size_t)n + 1);
    int *call = xmalloc(((size_t)n + 1) * sizeof *call);      /* the DFS path */
    int *comp = xmalloc(((size_t)n + 1) * sizeof *comp);      /* Tarjan's stack of open nodes */
    int *size = xmalloc(((size_t)n + 1) * sizeof *size);      /* block sizes, in completion order */
    int *eqs = arena_alloc(a, ((size_t)n + 1) * sizeof *eqs);
    int *vars = arena_alloc(a, ((size_t)n + 1) * sizeof *vars);
    int ncomp = 0;

    for (e = 0; e < n; e++) {
        index[e] = -1;
        onstack[e] = 0;
    }
    for (e = 0; e < n; e++) {
        int top = 0;
        if (index[e] >= 0)
            continue;
        call[0] = e;
        index[e] = low[e] = counter++;
        iter[e] = c->off[e];
        comp[ncomp++] = e;
        onstack[e] = 1;
        while (top >= 0) {
            int x = call[top], descended = 0;
            while (iter[x] < c->off[x + 1]) {
                int u = c->col[iter[x]++], w;
                if (u == match_var[x])
                    continue;
                w = match_eq[u];
                if (index[w] < 0) {
                    index[w] = low[w] = counter++;
                    iter[w] = c->off[w];
                    comp[ncomp++] = w;
                    onstack[w] = 1;
                    call[++top] = w;
                    descended = 1;
                    break;
                }
                if (onstack[w] && index[w] < low[x])
                    low[x] = index[w];
            }
            if (descended)
                continue;
            if (low[x] == index[x]) {                     /* x roots a component: emit it */
                int lo = nplaced;
                do {
                    int y = comp[--ncomp];
                    onstack[y] = 0;
                    eqs[nplaced++] = y;
                } while (eqs[nplaced - 1] != x);
                sort_n(eqs + lo, (size_t)(nplaced - lo), sizeof *eqs, cmp_int);
                size[nblocks++] = nplaced - lo;
            }
            if (--top >= 0 && low[x] < low[call[top]])
                low[call[top]] = low[x];
        }
    }

    out->nblocks = nblocks;
    out->blocks = arena_alloc(a, ((size_t)nblocks + 1) * sizeof *out->blocks);
    for (b = 0, nplaced = 0; b < nblocks; b++) {
        BltBlock *blk = &out->blocks[b];
        int k;
        blk->n = size[b];
        blk->eqs = eqs + nplaced;
        blk->vars = vars + nplaced;
        for (k = 0; k < blk->n; k++)
            blk->vars[k] = match_var[blk->eqs[k]];
        nplaced += blk->n;
    }

    free(index);
    free(low);
    free(iter);
    free(onstack);
    free(call);
    free(comp);
    free(size);
}

/* Matching, then components if the matching is perfect. */
int blt_sort(Arena *a, const BltGraph *g, BltResult *out)
{
    Csr c;
    int nmatched, missing;

    csr_from_graph(g, &c);
    out->match_eq = arena_alloc(a, ((size_t)g->nvar + 1) * sizeof *out->match_eq);
    out->match_var = arena_alloc(a, ((size_t)g->neq + 1) * sizeof *out->match_var);
    out->nblocks = 0;
    out->blocks = NULL;
    nmatched = blt_match(&c, out->match_var, out->match_eq);
    missing = (g->neq - nmatched) + (g->nvar - nmatched);
    if (missing == 0)
        blt_components(a, &c, out->match_var, out->match_eq, out);
    csr_free(&c);
    return missing;
}

/* The equations with match_var == -1 and the unknowns with match_eq == -1,
   ascending. */
void blt_unmatched(Arena *a, const BltGraph *g, const BltResult *r,
                   int **eqs, int *neq, int **vars, int *nvar)
{
    int i, n;
    *eqs = arena_alloc(a, ((size_t)g->neq + 1) * sizeof **eqs);
    for (i = 0, n = 0; i < g->neq; i++)
        if (r->match_var[i] < 0)
            (*eqs)[n++] = i;
    *neq = n;
    *vars = arena_alloc(a, ((size_t)g->nvar + 1) * sizeof **vars);
    for (i = 0, n = 0; i < g->nvar; i++)
        if (r->match_eq[i] < 0)
            (*vars)[n++] = i;
    *nvar = n;
}

/* Indices i < n with mark[i] set, ascending, into a fresh arena array. */
static int *collect_marked(Arena *a, const char *mark, int n, int *count)
{
    int i, k = 0, *p = arena_alloc(a, ((size_t)n + 1) * sizeof *p);
    for (i = 0; i < n; i++)
        if (mark[i])
            p[k++] = i;
    *count = k;
    return p;
}

/* Dulmage-Mendelsohn reach on g (rows -> columns): from every row whose
   row_mate is -1, along alternating paths (a column, then the row matched
   to it in col_mate). Marks the rows and columns reached (cleared first). */
static void dm_reach(const Csr *g, const int *row_mate, const int *col_mate, int nrow, int ncol, char *row_mark,
                     char *col_mark, int *queue)
{
    int head = 0, tail = 0, i, k;
    memset(row_mark, 0, (size_t)nrow + 1);
    memset(col_mark, 0, (size_t)ncol + 1);
    for (i = 0; i < nrow; i++)
        if (row_mate[i] < 0) {
            row_mark[i] = 1;
            queue[tail++] = i;
        }
    while (head < tail) {
        int row = queue[head++];
        for (k = g->off[row]; k < g->off[row + 1]; k++) {
            int col = g->col[k], mate = col_mate[col];
            col_mark[col] = 1;
            if (mate >= 0 && !row_mark[mate]) {
                row_mark[mate] = 1;
                queue[tail++] = mate;
            }
        }
    }
}

/*
** Dulmage-Mendelsohn coarse decomposition from a maximum matching.
**
** Over-determined part: the equations reachable from an unmatched equation by
** alternating paths  e -(any edge)- v =(matched)= e' ..., and the unknowns
** they mention. These are exactly the equations that some maximum matching
** leaves unmatched, so unlike the unmatched list alone the set does not depend
** on which equation the matcher happened to drop.
** Under-determined part: symmetrically, the unknowns reachable from an
** unmatched unknown by  v -(any edge)- e =(matched)= v' ..., and the equations
** mentioning them.
** Both searches are breadth-first with an explicit queue.
*/
void blt_diagnose(Arena *a, const BltGraph *g, const BltResult *r, BltDiagnosis *out)
{
    Csr c, t;
    int neq = g->neq, nvar = g->nvar;
    char *eq_mark = xmalloc((size_t)neq + 1);
    char *var_mark = xmalloc((size_t)nvar + 1);
    int *queue = xmalloc(((size_t)(neq > nvar ? neq : nvar) + 1) * sizeof *queue);

    csr_from_graph(g, &c);
    csr_transpose(&c, &t);

    /* over-determined: from the unmatched equations, alternating paths */
    dm_reach(&c, r->match_var, r->match_eq, neq, nvar, eq_mark, var_mark, queue);
    out->over_eqs = collect_marked(a, eq_mark, neq, &out->nover_eqs);
    out->over_vars = collect_marked(a, var_mark, nvar, &out->nover_vars);

    /* under-determined: the same from the unmatched unknowns, on the transpose */
    dm_reach(&t, r->match_eq, r->match_var, nvar, neq, var_mark, eq_mark, queue);
    out->under_eqs = collect_marked(a, eq_mark, neq, &out->nunder_eqs);
    out->under_vars = collect_marked(a, var_mark, nvar, &out->nunder_vars);

    csr_free(&c);
    csr_free(&t);
    free(eq_mark);
    free(var_mark);
    free(queue);
}
