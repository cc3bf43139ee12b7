/*
** test_blt.c: unit tests of blt.c, matching and block-lower-triangular ordering.
** Small hand-made systems, randomized property checks against brute force, and big chains.
*/
#include "spoolc.h"
#include "check.h"

#include <stdlib.h>
#include <time.h>

/* A graph from a flat list of rows, each row ended by -1:
   {0, -1, 0, 1, -1} is  eq0(v0), eq1(v0, v1). Rows are copied into a. */
static BltGraph graph_rows(Arena *a, int neq, int nvar, const int *rows)
{
    BltGraph g;
    int e, k = 0;
    g.neq = neq;
    g.nvar = nvar;
    g.adj = arena_alloc(a, ((size_t)neq + 1) * sizeof *g.adj);
    g.deg = arena_alloc(a, ((size_t)neq + 1) * sizeof *g.deg);
    for (e = 0; e < neq; e++) {
        int lo = k;
        while (rows[k] != -1)
            k++;
        g.deg[e] = k - lo;
        g.adj[e] = arena_alloc(a, ((size_t)g.deg[e] + 1) * sizeof **g.adj);
        memcpy(g.adj[e], rows + lo, (size_t)g.deg[e] * sizeof **g.adj);
        k++;
    }
    return g;
}

/* An empty graph with room for deg_max unknowns per row, filled by the caller. */
static BltGraph graph_alloc(Arena *a, int neq, int nvar, int deg_max)
{
    BltGraph g;
    int e, *flat = arena_alloc(a, ((size_t)neq * (size_t)deg_max + 1) * sizeof *flat);
    g.neq = neq;
    g.nvar = nvar;
    g.adj = arena_alloc(a, ((size_t)neq + 1) * sizeof *g.adj);
    g.deg = arena_alloc(a, ((size_t)neq + 1) * sizeof *g.deg);
    for (e = 0; e < neq; e++)
        g.adj[e] = flat + (size_t)e * (size_t)deg_max;
    return g;
}

static int mentions(const BltGraph *g, int e, int v)
{
    int k;
    for (k = 0; k < g->deg[e]; k++)
        if (g->adj[e][k] == v)
            return 1;
    return 0;
}

/* Checks the invariants of a successful sort and returns the number broken:
   matching is a perfect matching on incidences, every equation and unknown
   sits in exactly one block, vars[k] is the partner of eqs[k], equations
   inside a block ascend, and everything an equation mentions is solved in
   its own block or an earlier one. */
static int blt_invariants(const BltGraph *g, const BltResult *r)
{
    int bad = 0, b, k, e, v;
    int *eq_block = xmalloc(((size_t)g->neq + 1) * sizeof *eq_block);
    int *var_block = xmalloc(((size_t)g->nvar + 1) * sizeof *var_block);
    for (e = 0; e < g->neq; e++)
        eq_block[e] = -1;
    for (v = 0; v < g->nvar; v++)
        var_block[v] = -1;
    for (e = 0; e < g->neq; e++) {
        v = r->match_var[e];
        bad += v < 0 || v >= g->nvar || r->match_eq[v] != e || !mentions(g, e, v);
    }
    for (b = 0; b < r->nblocks; b++) {
        const BltBlock *blk = &r->blocks[b];
        bad += blk->n < 1;
        for (k = 0; k < blk->n; k++) {
            e = blk->eqs[k];
            v = blk->vars[k];
            bad += e < 0 || e >= g->neq || v < 0 || v >= g->nvar;
            if (bad)
                goto done;
            bad += eq_block[e] != -1 || var_block[v] != -1;
            eq_block[e] = var_block[v] = b;
            bad += r->match_var[e] != v;
            bad += k > 0 && blk->eqs[k - 1] >= e;
        }
    }
    for (e = 0; e < g->neq; e++)
        bad += eq_block[e] < 0;
    for (v = 0; v < g->nvar; v++)
        bad += var_block[v] < 0;
    if (bad)
        goto done;
    for (e = 0; e < g->neq; e++)
        for (k = 0; k < g->deg[e]; k++)
            bad += var_block[g->adj[e][k]] > eq_block[e];
done:
    free(eq_block);
    free(var_block);
    return bad;
}

/* Blocks must be exactly the strongly connected components: two equations
   share a block iff each reaches the other in the dependency graph
   (transitive closure by Warshall, small n only). Returns mismatches. */
static int blt_blocks_are_sccs(const BltGraph *g, const BltResult *r)
{
    int n = g->neq, i, j, k, bad = 0;
    char *reach = xmalloc((size_t)n * (size_t)n + 1);
    int *block = xmalloc(((size_t)n + 1) * sizeof *block);
    memset(reach, 0, (size_t)n * (size_t)n + 1);
    for (i = 0; i < n; i++) {
        reach[i * n + i] = 1;
        for (k = 0; k < g->deg[i]; k++)
            reach[i * n + r->match_eq[g->adj[i][k]]] = 1;
    }
    for (k = 0; k < n; k++)
        for (i = 0; i < n; i++)
            if (reach[i * n + k])
                for (j = 0; j < n; j++)
                    if (reach[k * n + j])
                        reach[i * n + j] = 1;
    for (i = 0; i < r->nblocks; i++)
        for (k = 0; k < r->blocks[i].n; k++)
            block[r->blocks[i].eqs[k]] = i;
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++)
            bad += (reach[i * n + j] && reach[j * n + i]) != (block[i] == block[j]);
    free(reach);
    free(block);
    return bad;
}

/* ------------------------------------------------------------ small systems */

/* A triangular system written out of order, where the greedy pass takes the
   wrong unknown for eq0:  eq1: v1;  eq2: v1,v3;  eq3: v3,v0;  eq0: v2,v0. */
static void test_chain(void)
{
    Arena *a = arena_new();
    static const int rows[] = {2, 0, -1, 1, -1, 1, 3, -1, 3, 0, -1};
    BltGraph g = graph_rows(a, 4, 4, rows);
    BltResult r;
    static const int want_eq[] = {1, 2, 3, 0}, want_var[] = {1, 3, 0, 2};
    int b;
    ASSERT(0, blt_sort(a, &g, &r));
    ASSERT(4, r.nblocks);
    for (b = 0; b < 4 && b < r.nblocks; b++) {
        ASSERT(1, r.blocks[b].n);
        ASSERT(want_eq[b], r.blocks[b].eqs[0]);
        ASSERT(want_var[b], r.blocks[b].vars[0]);
    }
    ASSERT(0, blt_invariants(&g, &r));
    arena_free(a);
}

/* Two equations in two unknowns: one block of 2. */
static void test_loop2(void)
{
    Arena *a = arena_new();
    static const int rows[] = {0, 1, -1, 1, 0, -1};
    BltGraph g = graph_rows(a, 2, 2, rows);
    BltResult r;
    ASSERT(0, blt_sort(a, &g, &r));
    ASSERT(1, r.nblocks);
    ASSERT(2, r.blocks[0].n);
    ASSERT(0, r.blocks[0].eqs[0]);
    ASSERT(1, r.blocks[0].eqs[1]);
    ASSERT(0, r.blocks[0].vars[0]);
    ASSERT(1, r.blocks[0].vars[1]);
    ASSERT(0, blt_invariants(&g, &r));
    arena_free(a);
}

/* A loop of three (v0 <- v2 <- v1 <- v0) between a known input and a consumer:
   eq0: v4;  eq1: v0,v2,v4;  eq2: v1,v0;  eq3: v2,v1;  eq4: v3,v0. */
static void test_loop3(void)
{
    Arena *a = arena_new();
    static const int rows[] = {4, -1, 0, 2, 4, -1, 1, 0, -1, 2, 1, -1, 3, 0, -1};
    BltGraph g = graph_rows(a, 5, 5, rows);
    BltResult r;
    ASSERT(0, blt_sort(a, &g, &r));
    ASSERT(3, r.nblocks);
    ASSERT(1, r.blocks[0].n);
    ASSERT(0, r.blocks[0].eqs[0]);
    ASSERT(4, r.blocks[0].vars[0]);
    ASSERT(3, r.blocks[1].n);
    ASSERT(1, r.blocks[1].eqs[0]);
    ASSERT(2, r.blocks[1].eqs[1]);
    ASSERT(3, r.blocks[1].eqs[2]);
    ASSERT(1, r.blocks[2].n);
    ASSERT(4, r.blocks[2].eqs[0]);
    ASSERT(3, r.blocks[2].vars[0]);
    ASSERT(0, blt_invariants(&g, &r));
    ASSERT(0, blt_blocks_are_sccs(&g, &r));
    arena_free(a);
}

/* Two independent loops and an equation reading both; then two loops where
   the one listed first depends on the other. */
static void test_two_loops(void)
{
    Arena *a = arena_new();
    static const int indep[] = {0, 1, -1, 0, 1, -1, 2, 3, -1, 3, 2, -1, 4, 1, 3, -1};
    static const int chained[] = {2, 3, 0, -1, 3, 2, -1, 0, 1, -1, 1, 0, -1};
    BltGraph g = graph_rows(a, 5, 5, indep);
    BltResult r;
    ASSERT(0, blt_sort(a, &g, &r));
    ASSERT(3, r.nblocks);
    ASSERT(2, r.blocks[0].n);
    ASSERT(0, r.blocks[0].eqs[0]);
    ASSERT(2, r.blocks[1].n);
    ASSERT(2, r.blocks[1].eqs[0]);
    ASSERT(1, r.blocks[2].n);
    ASSERT(4, r.blocks[2].eqs[0]);
    ASSERT(0, blt_invariants(&g, &r));
    ASSERT(0, blt_blocks_are_sccs(&g, &r));

    g = graph_rows(a, 4, 4, chained);
    ASSERT(0, blt_sort(a, &g, &r));
    ASSERT(2, r.nblocks);
    ASSERT(2, r.blocks[0].eqs[0]);                /* loop in v0,v1 first */
    ASSERT(3, r.blocks[0].eqs[1]);
    ASSERT(0, r.blocks[1].eqs[0]);
    ASSERT(1, r.blocks[1].eqs[1]);
    ASSERT(0, blt_invariants(&g, &r));
    arena_free(a);
}

/* Greedy takes v0 for eq0, so eq1 (only v0) needs an augmenting path; the
   second system needs a path through two matched pairs beyond the lookahead. */
static void test_augment(void)
{
    Arena *a = arena_new();
    static const int short_path[] = {0, 1, -1, 0, -1};
    static const int long_path[] = {0, 1, -1, 1, 2, -1, 0, -1};
    BltGraph g = graph_rows(a, 2, 2, short_path);
    BltResult r;
    ASSERT(0, blt_sort(a, &g, &r));
    ASSERT(1, r.match_var[0]);
    ASSERT(0, r.match_var[1]);
    ASSERT(2, r.nblocks);
    ASSERT(1, r.blocks[0].eqs[0]);
    ASSERT(0, r.blocks[1].eqs[0]);

    g = graph_rows(a, 3, 3, long_path);
    ASSERT(0, blt_sort(a, &g, &r));
    ASSERT(1, r.match_var[0]);
    ASSERT(2, r.match_var[1]);
    ASSERT(0, r.match_var[2]);
    ASSERT(3, r.nblocks);
    ASSERT(2, r.blocks[0].eqs[0]);
    ASSERT(0, r.blocks[1].eqs[0]);
    ASSERT(1, r.blocks[2].eqs[0]);
    ASSERT(0, blt_invariants(&g, &r));
    arena_free(a);
}

/* Two equations on the one unknown v0, and v1 in no equation. */
static void test_singular(void)
{
    Arena *a = arena_new();
    static const int rows[] = {0, -1, 0, -1};
    BltGraph g = graph_rows(a, 2, 2, rows);
    BltResult r;
    BltDiagnosis d;
    int *ue, *uv, nue, nuv;
    ASSERT(2, blt_sort(a, &g, &r));
    ASSERT(0, r.nblocks);
    ASSERT(0, r.match_var[0]);
    ASSERT(-1, r.match_var[1]);
    ASSERT(0, r.match_eq[0]);
    ASSERT(-1, r.match_eq[1]);
    blt_unmatched(a, &g, &r, &ue, &nue, &uv, &nuv);
    ASSERT(1, nue);
    ASSERT(1, ue[0]);
    ASSERT(1, nuv);
    ASSERT(1, uv[0]);
    blt_diagnose(a, &g, &r, &d);
    ASSERT(2, d.nover_eqs);                       /* both equations compete for v0 */
    ASSERT(0, d.over_eqs[0]);
    ASSERT(1, d.over_eqs[1]);
    ASSERT(1, d.nover_vars);
    ASSERT(0, d.over_vars[0]);
    ASSERT(1, d.nunder_vars);
    ASSERT(1, d.under_vars[0]);
    ASSERT(0, d.nunder_eqs);
    arena_free(a);
}

/* The conflict sits behind a chain: eq0: v0; eq1, eq2: v0,v1 (one too many);
   eq3: v2,v3 (one too few). */
static void test_singular_deep(void)
{
    Arena *a = arena_new();
    static const int rows[] = {0, -1, 0, 1, -1, 1, 0, -1, 2, 3, -1};
    BltGraph g = graph_rows(a, 4, 4, rows);
    BltResult r;
    BltDiagnosis d;
    int *ue, *uv, nue, nuv;
    ASSERT(2, blt_sort(a, &g, &r));
    blt_unmatched(a, &g, &r, &ue, &nue, &uv, &nuv);
    ASSERT(1, nue);
    ASSERT(2, ue[0]);
    ASSERT(1, nuv);
    ASSERT(3, uv[0]);
    blt_diagnose(a, &g, &r, &d);
    ASSERT(3, d.nover_eqs);
    ASSERT(0, d.over_eqs[0]);
    ASSERT(1, d.over_eqs[1]);
    ASSERT(2, d.over_eqs[2]);
    ASSERT(2, d.nover_vars);
    ASSERT(0, d.over_vars[0]);
    ASSERT(1, d.over_vars[1]);
    ASSERT(2, d.nunder_vars);
    ASSERT(2, d.under_vars[0]);
    ASSERT(3, d.under_vars[1]);
    ASSERT(1, d.nunder_eqs);
    ASSERT(3, d.under_eqs[0]);
    arena_free(a);
}

/* More equations than unknowns and the reverse; a nonsingular system has
   an empty diagnosis. */
static void test_counts_differ(void)
{
    Arena *a = arena_new();
    static const int over[] = {0, -1, 1, -1, 0, 1, -1};
    static const int under[] = {0, 1, 2, -1, 2, -1};
    BltGraph g = graph_rows(a, 3, 2, over);
    BltResult r;
    BltDiagnosis d;
    int *ue, *uv, nue, nuv;
    ASSERT(1, blt_sort(a, &g, &r));
    ASSERT(0, r.nblocks);
    blt_unmatched(a, &g, &r, &ue, &nue, &uv, &nuv);
    ASSERT(1, nue);
    ASSERT(2, ue[0]);
    ASSERT(0, nuv);
    blt_diagnose(a, &g, &r, &d);
    ASSERT(3, d.nover_eqs);
    ASSERT(2, d.nover_vars);
    ASSERT(0, d.nunder_vars);

    g = graph_rows(a, 2, 3, under);
    ASSERT(1, blt_sort(a, &g, &r));
    blt_unmatched(a, &g, &r, &ue, &nue, &uv, &nuv);
    ASSERT(0, nue);
    ASSERT(1, nuv);
    ASSERT(1, uv[0]);
    blt_diagnose(a, &g, &r, &d);
    ASSERT(0, d.nover_eqs);
    ASSERT(2, d.nunder_vars);                     /* v0 or v1, not v2: eq1 fixes it */
    ASSERT(0, d.under_vars[0]);
    ASSERT(1, d.under_vars[1]);
    ASSERT(1, d.nunder_eqs);
    ASSERT(0, d.under_eqs[0]);

    g = graph_rows(a, 2, 2, (const int[]){0, 1, -1, 1, -1});
    ASSERT(0, blt_sort(a, &g, &r));
    blt_diagnose(a, &g, &r, &d);
    ASSERT(0, d.nover_eqs + d.nover_vars + d.nunder_eqs + d.nunder_vars);
    arena_free(a);
}

/* No equations, no unknowns; an equation mentioning nothing; an unknown
   nobody mentions. */
static void test_empty(void)
{
    Arena *a = arena_new();
    BltGraph g = {0, 0, NULL, NULL};
    BltResult r;
    BltDiagnosis d;
    int *ue, *uv, nue, nuv;
    ASSERT(0, blt_sort(a, &g, &r));
    ASSERT(0, r.nblocks);
    blt_unmatched(a, &g, &r, &ue, &nue, &uv, &nuv);
    ASSERT(0, nue + nuv);
    blt_diagnose(a, &g, &r, &d);
    ASSERT(0, d.nover_eqs + d.nunder_vars);

    g = graph_rows(a, 1, 0, (const int[]){-1});
    ASSERT(1, blt_sort(a, &g, &r));
    ASSERT(-1, r.match_var[0]);
    blt_diagnose(a, &g, &r, &d);
    ASSERT(1, d.nover_eqs);
    ASSERT(0, d.nover_vars);

    g = graph_rows(a, 0, 1, (const int[]){-1});
    ASSERT(1, blt_sort(a, &g, &r));
    ASSERT(-1, r.match_eq[0]);
    arena_free(a);
}

/* Repeated unknowns in a row are ignored and row order does not matter. */
static void test_row_order(void)
{
    Arena *a = arena_new();
    static const int sorted[] = {0, 1, -1, 0, 1, 2, -1, 2, 3, -1, 3, 1, -1};
    static const int messy[] = {1, 0, 1, -1, 2, 2, 0, 1, -1, 3, 2, 3, -1, 1, 3, 1, -1};
    BltGraph g1 = graph_rows(a, 4, 4, sorted), g2 = graph_rows(a, 4, 4, messy);
    BltResult r1, r2;
    int b, k, same = 1;
    ASSERT(0, blt_sort(a, &g1, &r1));
    ASSERT(0, blt_sort(a, &g2, &r2));
    ASSERT(r1.nblocks, r2.nblocks);
    for (b = 0; b < r1.nblocks && b < r2.nblocks; b++) {
        same &= r1.blocks[b].n == r2.blocks[b].n;
        for (k = 0; same && k < r1.blocks[b].n; k++)
            same &= r1.blocks[b].eqs[k] == r2.blocks[b].eqs[k] &&
                    r1.blocks[b].vars[k] == r2.blocks[b].vars[k];
    }
    ASSERT(1, same);
    ASSERT(0, blt_invariants(&g2, &r2));
    arena_free(a);
}

/* ------------------------------------------------------ randomized checks */

static unsigned long rng_state = 12345;

static int rng(int n)                             /* uniform-ish in 0..n-1, reproducible */
{
    rng_state = rng_state * 6364136223846793005UL + 1442695040888963407UL;
    return (int)((rng_state >> 33) % (unsigned long)n);
}

static void shuffle(int *p, int n)
{
    int i;
    for (i = n - 1; i > 0; i--) {
        int j = rng(i + 1), t = p[i];
        p[i] = p[j];
        p[j] = t;
    }
}

/* Lower-triangular systems with loops behind a hidden permutation: the
   equation at position i is q[i] and its own unknown p[i]; it also reads
   unknowns from earlier positions, and now and then one from a later
   position, which closes a loop. Rows are shuffled. */
static void test_random_triangular(void)
{
    int iter, failures = 0, sizes_ok = 1;
    for (iter = 0; iter < 3000; iter++) {
        Arena *a = arena_new();
        int n = 1 + rng(40), i, k, loops = rng(3) > 0;
        int *p = arena_alloc(a, (size_t)n * sizeof *p), *q = arena_alloc(a, (size_t)n * sizeof *q);
        BltGraph g = graph_alloc(a, n, n, 8);
        BltResult r;
        for (i = 0; i < n; i++)
            p[i] = q[i] = i;
        shuffle(p, n);
        shuffle(q, n);
        for (i = 0; i < n; i++) {
            int e = q[i], d = 0;
            g.adj[e][d++] = p[i];
            for (k = 0; k < 5; k++)
                if (i > 0 && rng(2))
                    g.adj[e][d++] = p[rng(i)];
            if (loops && i + 1 < n && rng(6) == 0)
                g.adj[e][d++] = p[i + 1 + rng(n - i - 1 < 4 ? n - i - 1 : 4)];
            shuffle(g.adj[e], d);
            g.deg[e] = d;
        }
        failures += blt_sort(a, &g, &r) != 0;
        failures += blt_invariants(&g, &r) != 0;
        failures += blt_blocks_are_sccs(&g, &r) != 0;
        if (!loops)
            sizes_ok &= r.nblocks == n;
        arena_free(a);
    }
    ASSERT(0, failures);
    ASSERT(1, sizes_ok);
}

/* Reference maximum matching for small graphs: Kuhn's recursive augmenting
   paths over a dense incidence matrix. skip_eq/skip_var remove one vertex. */
enum { REF_MAX = 16 };
typedef struct RefGraph {
    int neq, nvar;
    char inc[REF_MAX][REF_MAX];
    int skip_eq, skip_var;
    int mate[REF_MAX];                            /* per var: equation */
    char seen[REF_MAX];
} RefGraph;

static int ref_augment(RefGraph *rg, int e)
{
    int v;
    for (v = 0; v < rg->nvar; v++) {
        if (!rg->inc[e][v] || v == rg->skip_var || rg->seen[v])
            continue;
        rg->seen[v] = 1;
        if (rg->mate[v] < 0 || ref_augment(rg, rg->mate[v])) {
            rg->mate[v] = e;
            return 1;
        }
    }
    return 0;
}

static int ref_matching(RefGraph *rg, int skip_eq, int skip_var)
{
    int e, size = 0;
    rg->skip_eq = skip_eq;
    rg->skip_var = skip_var;
    memset(rg->mate, -1, sizeof rg->mate);
    for (e = 0; e < rg->neq; e++) {
        if (e == skip_eq)
            continue;
        memset(rg->seen, 0, sizeof rg->seen);
        size += ref_augment(rg, e);
    }
    return size;
}

/* Random bipartite graphs, often singular: the matching must be maximum (same
   size as the reference) and valid, and the diagnosis must agree with its
   definition: an equation is over-determined iff dropping it keeps the
   maximum matching size; likewise for unknowns; over_vars and under_eqs are
   the neighbours of those sets. */
static void test_random_matching(void)
{
    int iter, wrong_size = 0, wrong_match = 0, wrong_diag = 0;
    for (iter = 0; iter < 3000; iter++) {
        Arena *a = arena_new();
        RefGraph rg;
        int neq = rng(REF_MAX), nvar = rng(REF_MAX), density = 1 + rng(4), e, v, k, best, nm;
        BltGraph g = graph_alloc(a, neq, nvar, REF_MAX);
        BltResult r;
        BltDiagnosis d;
        char over_eq[REF_MAX] = {0}, over_var[REF_MAX] = {0};
        char under_eq[REF_MAX] = {0}, under_var[REF_MAX] = {0};
        memset(&rg, 0, sizeof rg);
        rg.neq = neq;
        rg.nvar = nvar;
        for (e = 0; e < neq; e++) {
            g.deg[e] = 0;
            for (v = 0; v < nvar; v++)
                if (rng(8) < density) {
                    rg.inc[e][v] = 1;
                    g.adj[e][g.deg[e]++] = v;
                }
            shuffle(g.adj[e], g.deg[e]);
        }
        best = ref_matching(&rg, -1, -1);
        nm = neq + nvar - blt_sort(a, &g, &r);
        wrong_size += nm != 2 * best;
        for (e = 0, k = 0; e < neq; e++) {
            v = r.match_var[e];
            if (v >= 0) {
                k++;
                wrong_match += v >= nvar || r.match_eq[v] != e || !rg.inc[e][v];
            }
        }
        for (v = 0; v < nvar; v++)
            wrong_match += r.match_eq[v] >= 0 && r.match_var[r.match_eq[v]] != v;
        wrong_match += k != best;
        if (best == neq && best == nvar)
            wrong_match += blt_invariants(&g, &r) != 0;
        else
            wrong_match += r.nblocks != 0;

        blt_diagnose(a, &g, &r, &d);
        for (k = 0; k < d.nover_eqs; k++)
            over_eq[d.over_eqs[k]] = 1;
        for (k = 0; k < d.nover_vars; k++)
            over_var[d.over_vars[k]] = 1;
        for (k = 0; k < d.nunder_eqs; k++)
            under_eq[d.under_eqs[k]] = 1;
        for (k = 0; k < d.nunder_vars; k++)
            under_var[d.under_vars[k]] = 1;
        for (e = 0; e < neq; e++) {
            int nb = 0;
            wrong_diag += over_eq[e] != (ref_matching(&rg, e, -1) == best);
            for (v = 0; v < nvar; v++)
                nb |= rg.inc[e][v] && under_var[v];
            wrong_diag += under_eq[e] != nb;
        }
        for (v = 0; v < nvar; v++) {
            int nb = 0;
            wrong_diag += under_var[v] != (ref_matching(&rg, -1, v) == best);
            for (e = 0; e < neq; e++)
                nb |= rg.inc[e][v] && over_eq[e];
            wrong_diag += over_var[v] != nb;
        }
        wrong_diag += d.nover_eqs - d.nover_vars != neq - best;
        wrong_diag += d.nunder_vars - d.nunder_eqs != nvar - best;
        arena_free(a);
    }
    ASSERT(0, wrong_size);
    ASSERT(0, wrong_match);
    ASSERT(0, wrong_diag);
}

/* -------------------------------------------------------------- big systems */

enum { BIG = 200000 };

static double seconds_since(clock_t t0)
{
    return (double)(clock() - t0) / CLOCKS_PER_SEC;
}

/* Chains and a cycle of 200000 equations: the DFS of Tarjan and the
   augmenting path are each 200000 deep, which would overflow a recursive
   implementation. Near-linear time: a quadratic pass would take minutes. */
static void test_big(void)
{
    Arena *a = arena_new();
    BltGraph g = graph_alloc(a, BIG, BIG, 2);
    BltResult r;
    clock_t t0 = clock();
    int i, ok;
    double t;

    /* forward chain: eq i reads v[i-1] */
    for (i = 0; i < BIG; i++) {
        g.deg[i] = 0;
        g.adj[i][g.deg[i]++] = i;
        if (i > 0)
            g.adj[i][g.deg[i]++] = i - 1;
    }
    ASSERT(0, blt_sort(a, &g, &r));
    ASSERT(BIG, r.nblocks);
    for (i = 0, ok = 1; i < r.nblocks; i++)
        ok &= r.blocks[i].n == 1 && r.blocks[i].eqs[0] == i && r.blocks[i].vars[0] == i;
    ASSERT(1, ok);

    /* backward chain: eq i reads v[i+1], so the first root's DFS is the whole chain */
    for (i = 0; i < BIG; i++) {
        g.deg[i] = 0;
        g.adj[i][g.deg[i]++] = i;
        if (i + 1 < BIG)
            g.adj[i][g.deg[i]++] = i + 1;
    }
    ASSERT(0, blt_sort(a, &g, &r));
    ASSERT(BIG, r.nblocks);
    for (i = 0, ok = 1; i < r.nblocks; i++)
        ok &= r.blocks[i].n == 1 && r.blocks[i].eqs[0] == BIG - 1 - i;
    ASSERT(1, ok);
    ASSERT(0, blt_invariants(&g, &r));

    /* one cycle through all: a single block */
    for (i = 0; i < BIG; i++) {
        g.deg[i] = 2;
        g.adj[i][0] = i;
        g.adj[i][1] = (i + 1) % BIG;
    }
    ASSERT(0, blt_sort(a, &g, &r));
    ASSERT(1, r.nblocks);
    ASSERT(BIG, r.blocks[0].n);
    ASSERT(0, blt_invariants(&g, &r));

    /* greedy gives eq i v[i]; the last equation reads only v0, which forces
       one augmenting path through every pair: eq i ends up with v[i+1] */
    for (i = 0; i < BIG; i++) {
        g.deg[i] = 0;
        if (i + 1 < BIG) {
            g.adj[i][g.deg[i]++] = i;
            g.adj[i][g.deg[i]++] = i + 1;
        } else {
            g.adj[i][g.deg[i]++] = 0;
        }
    }
    ASSERT(0, blt_sort(a, &g, &r));
    ASSERT(0, r.match_var[BIG - 1]);
    for (i = 0, ok = 1; i + 1 < BIG; i++)
        ok &= r.match_var[i] == i + 1;
    ASSERT(1, ok);
    ASSERT(BIG, r.nblocks);
    ASSERT(BIG - 1, r.blocks[0].eqs[0]);
    ASSERT(0, blt_invariants(&g, &r));

    t = seconds_since(t0);
    printf("big systems: %.3f s\n", t);
    ASSERT(1, t < 10.0);
    arena_free(a);
}

/* Half the equations all read v0, which sits at the head of a chain of the
   other half: every failing search explores the same closed set. Without
   remembering dead unknowns this is 100000 x 100000 steps. */
static void test_big_singular(void)
{
    Arena *a = arena_new();
    int m = BIG / 2, i, *ue, *uv, nue, nuv;
    BltGraph g = graph_alloc(a, BIG, m, 2);
    BltResult r;
    BltDiagnosis d;
    clock_t t0 = clock();
    double t;
    for (i = 0; i < BIG; i++) {
        g.deg[i] = 0;
        if (i < m) {
            g.adj[i][g.deg[i]++] = i;
            if (i + 1 < m)
                g.adj[i][g.deg[i]++] = i + 1;
        } else {
            g.adj[i][g.deg[i]++] = 0;
        }
    }
    ASSERT(BIG - m, blt_sort(a, &g, &r));
    ASSERT(0, r.nblocks);
    blt_unmatched(a, &g, &r, &ue, &nue, &uv, &nuv);
    ASSERT(BIG - m, nue);
    ASSERT(m, ue[0]);
    ASSERT(0, nuv);
    blt_diagnose(a, &g, &r, &d);
    ASSERT(BIG, d.nover_eqs);
    ASSERT(m, d.nover_vars);
    ASSERT(0, d.nunder_vars);
    t = seconds_since(t0);
    printf("big singular system: %.3f s\n", t);
    ASSERT(1, t < 10.0);
    arena_free(a);
}

int main(void)
{
    test_chain();
    test_loop2();
    test_loop3();
    test_two_loops();
    test_augment();
    test_singular();
    test_singular_deep();
    test_counts_differ();
    test_empty();
    test_row_order();
    test_random_triangular();
    test_random_matching();
    test_big();
    test_big_singular();
    return CHECK_DONE();
}
