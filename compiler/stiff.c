/*
** stiff.c: the real-time partition of the states (DESIGN.md §3, docs/numerics.md §8).
** Eigenvalues and participation factors of sampled Jacobians put each state in explicit | implicit | reduced.
*/
#include "spoolc.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/*
** The thresholds, for the step h and a mode of eigenvalue lambda:
**
**   P_PART       a state takes part in mode k when its participation factor
**                p_ik >= 0.1 (and always in its own most participating mode,
**                so a state spread thinly over many modes is not left without any);
**   R_MOVE       a state is moved by mode k when its component of the mode's
**                right eigenvector, in units of the state's largest magnitude
**                along the reference run, is at least 0.1 of the largest such
**                component: a mode that moves a state counts for that state's
**                fastest time constant even where its participation is small
**                (HIRES: the fast mode (1, -1) in (y7, y8) has p = 0.02 in y7),
**                so a fast subspace is never split between the explicit and
**                the implicit group;
**   EXPLICIT_MAX explicit when h*|lambda| <= 0.5 in every mode it takes part in, at
**                every point: explicit Euler's local error (h*lambda)^2/2 is at most
**                1/8 of the mode per step, and a real or well-damped mode is well
**                inside its stability disc |1 + h*lambda| <= 1 (an undamped
**                oscillation is outside it at any h; h_explicit reports that, and
**                RK4, stable on the imaginary axis to h*|lambda| = 2.8, covers it);
**   REDUCE_MIN   a reduced candidate when h*|lambda| >= 5 in every mode it takes part
**                in: the mode decays by e^-5 (< 1 %) within one step, so treating it
**                as settled (der(x) = 0) costs less than the step's own error;
**   COND_MAX     the quasi-steady equations of the reduced set R are well posed when
**                J_RR, equilibrated (rows, then columns, scaled to a largest entry of
**                1, so the choice of units does not matter), has a condition number
**                below 1e8 at every point: a Newton solve then keeps at least half of
**                the double's 16 digits;
**   ZERO_ABS, ZERO_REL  an eigenvalue with |lambda| < 1e-12 /s, or below 1e-13 times
**                the point's ||J||_1 (the rounding of the eigenvalue solver), is an
**                integrator: lambda = 0, tau = inf.
** Everything between explicit and reduced is implicit: stiff, not reducible.
*/
#define P_PART 0.1
#define R_MOVE 0.1
#define EXPLICIT_MAX 0.5
#define REDUCE_MIN 5.0
#define COND_MAX 1e8
#define ZERO_ABS 1e-12
#define ZERO_REL 1e-13

/*
** LAPACK, called the Fortran 77 way: every argument by reference, matrices
** column-major, and after the listed arguments one hidden length per
** CHARACTER argument (size_t since gfortran 8, which builds Debian's
** reference LAPACK). Declared here so no LAPACKE header is needed.
*/
extern void dgeev_(const char *jobvl, const char *jobvr, const int *n, double *a, const int *lda,
                   double *wr, double *wi, double *vl, const int *ldvl, double *vr, const int *ldvr,
                   double *work, const int *lwork, int *info, size_t ljobvl, size_t ljobvr);
extern void dgesvd_(const char *jobu, const char *jobvt, const int *m, const int *n, double *a,
                    const int *lda, double *s, double *u, const int *ldu, double *vt, const int *ldvt,
                    double *work, const int *lwork, int *info, size_t ljobu, size_t ljobvt);
extern void dgesv_(const int *n, const int *nrhs, double *a, const int *lda, int *ipiv, double *b,
                   const int *ldb, int *info);

/* ------------------------------------------------------------- modes */

/*
** Eigenvalues lr[k] + i*li[k] of the n x n column-major J, and the
** participation factor of state i in mode k, P[i + k*n]:
**
**   p_ik = |l_ik r_ik| / sum_i |l_ik r_ik|
**
** with r_k the right and l_k the left eigenvector (l_k^T J = lambda_k l_k^T).
** Normalising l_k so that l_k^T r_k = 1 scales every product of mode k by the
** same factor, which the division cancels: it is implicit here, and a nearly
** defective mode (l^T r near 0) does no harm. dgeev returns a complex pair
** lambda, conj(lambda) as two columns re, im of the first one's vector (the
** second's is the conjugate); its left vectors u satisfy u^H J = lambda u^H,
** so l = conj(u), and |l_i r_i| = |u_i| |r_i| for both members of the pair.
** With R not NULL, also R[i + k*n] = |r_ik|, the modulus of state i's
** component of mode k's right eigenvector (dgeev's are of unit length).
** Returns 0, or 1 if LAPACK failed (reported).
*/
int stiff_modes(int n, const double *J, double *lr, double *li, double *P, double *R)
{
    double *a, *vl, *vr, *work, wq;
    int i, k, info = 0, lwork = -1;
    size_t nn = (size_t)n * (size_t)n;

    if (n <= 0)
        return 0;
    a = xmalloc(3 * nn * sizeof *a);
    vl = a + nn;
    vr = vl + nn;
    mem_copy(a, J, nn * sizeof *a);
    dgeev_("V", "V", &n, a, &n, lr, li, vl, &n, vr, &n, &wq, &lwork, &info, 1, 1);
    lwork = info == 0 ? (int)wq : 4 * n;
    if (lwork < 4 * n)
        lwork = 4 * n;
    work = xmalloc((size_t)lwork * sizeof *work);
    info = 0;
    dgeev_("V", "V", &n, a, &n, lr, li, vl, &n, vr, &n, work, &lwork, &info, 1, 1);
    free(work);
    if (info != 0) {
        diag_plain_error("LAPACK dgeev failed (info %d) on a %d x %d Jacobian", info, n, n);
        free(a);
        return 1;
    }
    for (k = 0; k < n; k++) {
        const int pair = li[k] != 0 && k + 1 < n;  /* k, k+1: re, im columns */
        double *pk = P + (size_t)k * n, sum = 0;
        for (i = 0; i < n; i++) {
            double r = vr[i + (size_t)k * n], l = vl[i + (size_t)k * n];
            double rm = pair ? hypot(r, vr[i + (size_t)(k + 1) * n]) : fabs(r);
            if (R) {
                R[i + (size_t)k * n] = rm;
                if (pair)
                    R[i + (size_t)(k + 1) * n] = rm;
            }
            if (pair)
                pk[i] = hypot(l, vl[i + (size_t)(k + 1) * n]) * rm;
            else
                pk[i] = fabs(l * r);
            sum += pk[i];
        }
        if (!(sum > 0)) {
            /* l and r without common support (an exactly defective mode,
               a Jordan block): weigh by both vectors, each of unit length */
            sum = 0;
            for (i = 0; i < n; i++) {
                double r = vr[i + (size_t)k * n], l = vl[i + (size_t)k * n];
                double r2 = pair ? vr[i + (size_t)(k + 1) * n] : 0, l2 = pair ? vl[i + (size_t)(k + 1) * n] : 0;
                pk[i] = r * r + r2 * r2 + l * l + l2 * l2;
                sum += pk[i];
            }
        }
        for (i = 0; i < n; i++)
            pk[i] = sum > 0 ? pk[i] / sum : 1.0 / n;
        if (pair) {
            mem_copy(pk + n, pk, (size_t)n * sizeof *pk);
            k++;
        }
    }
    free(a);
    return 0;
}

/* ------------------------------------------------------------- samples */

/* The points of a --jacobians file: t[p] and J at p, n*n column-major. */
typedef struct Samples {
    int n, npoints, cap;
    double *t;
    double *x;                                    /* the states at each point, n per point */
    double *J;
} Samples;

/* The whole file as one NUL-terminated string (xmalloc'd), or NULL. */
static char *read_text(const char *path)
{
    FILE *f = fopen(path, "rb");
    char *buf = NULL;
    size_t len = 0, cap = 0, got;

    if (!f)
        return NULL;
    for (;;) {
        if (cap - len < 65536) {
            cap = cap ? 2 * cap : 65536;
            buf = xrealloc(buf, cap + 1);
        }
        got = fread(buf + len, 1, cap - len, f);
        len += got;
        if (got == 0)
            break;
    }
    if (ferror(f)) {
        fclose(f);
        free(buf);
        errno = EIO;
        return NULL;
    }
    fclose(f);
    buf[len] = '\0';
    return buf;
}

/* Check the two header lines against the states of s; 0 ok, 1 after an error. */
static int samples_header(const char *path, char *l1, char *l2, const Schedule *s)
{
    const FlatSystem *fs = s->fs;
    char *p, *end;
    long n;
    int i;

    if (!l1 || strncmp(l1, "# spool jacobians n=", 20) != 0) {
        diag_plain_error("%s:1: not a Jacobian file (expected '# spool jacobians n=N')", path);
        return 1;
    }
    n = strtol(l1 + 20, &end, 10);
    if (end == l1 + 20 || *end != '\0' || n != s->nstates) {
        diag_plain_error("%s:1: Jacobians of %s states, but model %s has %d", path, l1 + 20, fs->model,
                         s->nstates);
        return 1;
    }
    if (!l2 || strncmp(l2, "# states", 8) != 0) {
        diag_plain_error("%s:2: expected '# states' and the state names", path);
        return 1;
    }
    p = l2 + 8;
    for (i = 0; i < s->nstates; i++) {
        const char *name = fs->vars[s->states[i]].name;
        size_t len = strlen(name);
        while (*p == ' ')
            p++;
        if (strncmp(p, name, len) != 0 || (p[len] != ' ' && p[len] != '\0')) {
            diag_plain_error("%s:2: state %d is '%.*s', but model %s's state %d is '%s'", path, i + 1,
                             (int)strcspn(p, " "), p, fs->model, i + 1, name);
            return 1;
        }
        p += len;
    }
    while (*p == ' ')
        p++;
    if (*p) {
        diag_plain_error("%s:2: more states than model %s has", path, fs->model);
        return 1;
    }
    return 0;
}

/*
** Read path into sm. Lines: "t x_1..x_n J_11 J_21 ... J_nn". A point whose
** numbers are not all finite is skipped with a warning (the analysis needs
** every entry). 0 ok, 1 after an error.
*/
static int samples_read(Arena *a, const char *path, const Schedule *s, Samples *sm)
{
    const int n = s->nstates;
    const long want = 1 + n + (long)n * n;
    char *text = read_text(path), *line, *next, *l1 = NULL, *l2 = NULL;
    double *row;
    int lineno = 0, rc = 1;

    memset(sm, 0, sizeof *sm);
    sm->n = n;
    if (!text) {
        diag_plain_error("cannot read '%s': %s", path, strerror(errno));
        return 1;
    }
    row = arena_alloc(a, (size_t)want * sizeof *row);
    for (line = text; line && *line; line = next) {
        char *p, *end;
        long k = 0;
        int finite = 1;

        next = strchr(line, '\n');
        if (next)
            *next++ = '\0';
        lineno++;
        if (lineno == 1) {
            l1 = line;
            continue;
        }
        if (lineno == 2) {
            l2 = line;
            if (samples_header(path, l1, l2, s) != 0)
                goto done;
            continue;
        }
        p = line;
        for (;;) {
            double v = strtod(p, &end);
            if (end == p)
                break;
            if (k < want)
                row[k] = v;
            k++;
            finite = finite && isfinite(v);
            p = end;
        }
        while (*p == ' ' || *p == '\t' || *p == '\r')
            p++;
        if (*p || k != want) {
            if (k == 0 && !*p)
                continue;                         /* blank line */
            diag_plain_error("%s:%d: expected %ld numbers (t, %d states, %ld Jacobian entries), found %s",
                             path, lineno, want, n, want - 1 - n,
                             *p ? arena_printf(a, "'%.20s'", p) : arena_printf(a, "%ld", k));
            goto done;
        }
        if (!finite) {
            fprintf(stderr, "spool: warning: %s:%d: not every number is finite at t = %.10g; point skipped\n",
                    path, lineno, row[0]);
            continue;
        }
        if (sm->npoints == sm->cap) {
            int oldcap = sm->cap, xcap = sm->cap;
            sm->t = arena_grow(a, sm->t, &oldcap, sm->npoints + 1, sizeof *sm->t);
            sm->x = arena_grow(a, sm->x, &xcap, sm->npoints + 1, (size_t)n * sizeof *sm->x);
            sm->J = arena_grow(a, sm->J, &sm->cap, sm->npoints + 1, (size_t)n * (size_t)n * sizeof *sm->J);
        }
        sm->t[sm->npoints] = row[0];
        mem_copy(sm->x + (size_t)sm->npoints * (size_t)n, row + 1, (size_t)n * sizeof *row);
        mem_copy(sm->J + (size_t)sm->npoints * (size_t)n * (size_t)n, row + 1 + n, (size_t)n * (size_t)n * sizeof *row);
        sm->npoints++;
    }
    if (lineno < 2 && samples_header(path, l1, l2, s) != 0)
        goto done;
    if (sm->npoints == 0) {
        diag_plain_error("%s: no operating points to analyse", path);
        goto done;
    }
    rc = 0;
done:
    free(text);
    return rc;
}

/* ------------------------------------------------------------- the reduced set */

static const char *const annot_name[] = {"", "@reduce", "@implicit", "@explicit"};   /* ORDER ANN */

/* Largest |entry| of B's row (is_col 0) or column (1) a, m x m column-major. */
static double line_max(const double *B, int m, int a, int is_col)
{
    double mx = 0;
    int b;
    for (b = 0; b < m; b++) {
        double v = fabs(is_col ? B[b + (size_t)a * m] : B[a + (size_t)b * m]);
        if (v > mx)
            mx = v;
    }
    return mx;
}

/*
** Condition number of B (m x m, overwritten) after equilibration: rows,
** then columns, divided by their largest |entry| (none is zero: the caller
** has taken out vanishing rows and columns). *weak gets, per row/column a,
** |u_a|^2 + |v_a|^2 of the singular vectors of the smallest singular value:
** how much a takes part in the near-singular direction.
*/
static double equilibrated_cond(double *B, int m, double *weak)
{
    double *sv = xmalloc(((size_t)m + 2 * (size_t)m * (size_t)m) * sizeof *sv), *u = sv + m, *vt = u + (size_t)m * m;
    double *work, wq, cond;
    int a, b, info = 0, lwork = -1;

    for (a = 0; a < m; a++) {
        double r = line_max(B, m, a, 0);
        for (b = 0; b < m; b++)
            B[a + (size_t)b * m] /= r;
    }
    for (b = 0; b < m; b++) {
        double c = line_max(B, m, b, 1);
        for (a = 0; a < m; a++)
            B[a + (size_t)b * m] /= c;
    }
    dgesvd_("A", "A", &m, &m, B, &m, sv, u, &m, vt, &m, &wq, &lwork, &info, 1, 1);
    lwork = info == 0 ? (int)wq : 5 * m;
    if (lwork < 5 * m)
        lwork = 5 * m;
    work = xmalloc((size_t)lwork * sizeof *work);
    info = 0;
    dgesvd_("A", "A", &m, &m, B, &m, sv, u, &m, vt, &m, work, &lwork, &info, 1, 1);
    free(work);
    if (info != 0) {
        cond = INFINITY;                          /* no convergence: take it as singular */
        for (a = 0; a < m; a++)
            weak[a] = 1;
    } else {
        cond = sv[m - 1] > 0 ? sv[0] / sv[m - 1] : INFINITY;
        for (a = 0; a < m; a++) {
            double ua = u[a + (size_t)(m - 1) * m], va = vt[(m - 1) + (size_t)a * m];
            weak[a] = ua * ua + va * va;
        }
    }
    free(sv);
    return cond;
}

/*
** R (inR[i] set): the reduced candidates and the states annotated @reduce.
** Their quasi-steady equations der(x_R) = 0 are solved for x_R with the
** Jacobian J_RR; it must be nonsingular, equilibrated condition below
** COND_MAX, at every point. Where it is not, take out of R what makes it so:
** first every candidate whose row or column of J_RR vanishes there (a
** chamber pressure behind a closed valve), else the candidate most involved
** in the near-null direction of the SVD, one at a time, re-checking every
** point from the first (taking a state out can make another point
** singular). A taken-out candidate becomes implicit. Annotated states stay,
** with a warning in their reason when J_RR is singular because of them.
*/
static void reduced_set(Arena *a, const Schedule *s, const Samples *sm, int *inR, StiffState *st)
{
    const FlatSystem *fs = s->fs;
    const int n = sm->n;
    int *R = arena_alloc(a, (size_t)(n + 1) * sizeof *R);
    double *B = arena_alloc(a, ((size_t)n * n + 1) * sizeof *B), *weak = arena_alloc(a, (size_t)(n + 1) * sizeof *weak);
    int *vanish = arena_alloc(a, (size_t)(n + 1) * sizeof *vanish);
    int *warned = arena_alloc(a, (size_t)(n + 1) * sizeof *warned);
    int changed = 1;

    while (changed) {
        int m = 0, pt, i;
        changed = 0;
        for (i = 0; i < n; i++)
            if (inR[i])
                R[m++] = i;
        for (pt = 0; pt < sm->npoints && m > 0 && !changed; pt++) {
            const double *J = sm->J + (size_t)pt * n * n;
            double t = sm->t[pt], cond = INFINITY;
            int x, y, nvanish = 0, dropped = 0, best = -1;

            for (x = 0; x < m; x++)
                for (y = 0; y < m; y++)
                    B[x + (size_t)y * m] = J[R[x] + (size_t)R[y] * n];
            for (x = 0; x < m; x++) {
                vanish[x] = line_max(B, m, x, 0) == 0 || line_max(B, m, x, 1) == 0;
                nvanish += vanish[x];
            }
            if (!nvanish) {
                cond = equilibrated_cond(B, m, weak);
                if (cond < COND_MAX)
                    continue;
                for (x = 0; x < m; x++)               /* near-ties go to the first, whatever the rounding */
                    if (fs->vars[s->states[R[x]]].annot != ANN_REDUCE &&
                        (best < 0 || weak[x] > weak[best] * (1 + 1e-9)))
                        best = x;
                for (x = 0; x < m; x++)
                    vanish[x] = x == best;
            }
            for (x = 0; x < m; x++) {
                StiffState *q = &st[R[x]];
                if (!vanish[x])
                    continue;
                if (fs->vars[s->states[R[x]]].annot == ANN_REDUCE) {
                    if (!warned[R[x]]) {
                        q->reason = arena_printf(a, "annotated @reduce (warning: quasi-steady equation "
                                                 "singular at t = %.6g s)", t);
                        q->singular = 1;
                        q->singular_t = t;
                        warned[R[x]] = 1;
                    }
                    continue;
                }
                inR[R[x]] = 0;
                q->group = GROUP_IMPLICIT;
                q->reason = isfinite(cond)
                    ? arena_printf(a, "quasi-steady equation singular at t = %.6g s (condition number %.2g)", t, cond)
                    : arena_printf(a, "quasi-steady equation singular at t = %.6g s", t);
                dropped = 1;
            }
            if (!dropped && best < 0 && !nvanish) {
                /* singular only through annotated states: say so on all of them */
                for (x = 0; x < m; x++)
                    if (!warned[R[x]]) {
                        st[R[x]].reason = arena_printf(a, "annotated @reduce (warning: quasi-steady equation "
                                                       "singular at t = %.6g s)", t);
                        st[R[x]].singular = 1;
                        st[R[x]].singular_t = t;
                        warned[R[x]] = 1;
                    }
            }
            changed = dropped;
        }
    }
}

/* ------------------------------------------------------------- analysis */


int stiff_analyse(Arena *a, const Schedule *s, const char *samples_path, double h, StiffResult *out)
{
    const FlatSystem *fs = s->fs;
    const int n = s->nstates;
    Samples sm;
    double *lr, *li, *P, *R, *scale, *fast, *slow, *pmax;
    int *inR, pt, i, k;

    memset(out, 0, sizeof *out);
    out->n = n;
    out->h = h;
    out->h_explicit = INFINITY;
    out->st = arena_alloc(a, (size_t)(n + 1) * sizeof *out->st);
    if (samples_read(a, samples_path, s, &sm) != 0)
        return 1;
    out->npoints = sm.npoints;
    out->J = sm.J;
    out->t_first = sm.t[0];
    out->t_last = sm.t[sm.npoints - 1];

    lr = arena_alloc(a, (size_t)(n + 1) * sizeof *lr);
    li = arena_alloc(a, (size_t)(n + 1) * sizeof *li);
    P = arena_alloc(a, ((size_t)n * n + 1) * sizeof *P);
    R = arena_alloc(a, ((size_t)n * n + 1) * sizeof *R);
    scale = arena_alloc(a, (size_t)(n + 1) * sizeof *scale);   /* per state: largest |x| along the run, else 1 */
    fast = arena_alloc(a, (size_t)(n + 1) * sizeof *fast);   /* per state: max |lambda| of its modes */
    slow = arena_alloc(a, (size_t)(n + 1) * sizeof *slow);   /* per state: min |lambda| of its modes */
    pmax = arena_alloc(a, (size_t)(n + 1) * sizeof *pmax);
    inR = arena_alloc(a, (size_t)(n + 1) * sizeof *inR);
    for (i = 0; i < n; i++) {
        slow[i] = INFINITY;
        scale[i] = 0;
        for (pt = 0; pt < sm.npoints; pt++)
            scale[i] = fmax(scale[i], fabs(sm.x[(size_t)pt * n + i]));
        if (!(scale[i] > 0) || !isfinite(scale[i]))
            scale[i] = 1;                         /* zero all along: its own unit */
    }

    for (pt = 0; pt < sm.npoints; pt++) {
        const double *J = sm.J + (size_t)pt * n * n;
        double norm = 0;
        int j;

        if (stiff_modes(n, J, lr, li, P, R) != 0)
            return 1;
        for (k = 0; k < n; k++) {                 /* R: the right vectors in the states' scales, largest 1 */
            double *rk = R + (size_t)k * n, big = 0;
            for (i = 0; i < n; i++)
                big = fmax(big, rk[i] /= scale[i]);
            for (i = 0; i < n; i++)
                rk[i] = big > 0 ? rk[i] / big : 0;
        }
        for (j = 0; j < n; j++) {                 /* ||J||_1: largest column sum */
            double c = 0;
            for (i = 0; i < n; i++)
                c += fabs(J[i + (size_t)j * n]);
            if (c > norm)
                norm = c;
        }
        for (i = 0; i < n; i++) {
            pmax[i] = 0;
            for (k = 0; k < n; k++)
                if (P[i + (size_t)k * n] > pmax[i])
                    pmax[i] = P[i + (size_t)k * n];
        }
        for (k = 0; k < n; k++) {
            double mag = hypot(lr[k], li[k]);
            if (mag < ZERO_ABS || mag < ZERO_REL * norm)
                mag = 0;                          /* an integrator */
            /* explicit Euler: |1 + h*lambda| <= 1  <=>  h <= 2*(-Re lambda)/|lambda|^2 */
            if (mag > 0 && lr[k] < 0) {
                double hk = 2 * -lr[k] / (mag * mag);
                if (hk < out->h_explicit)
                    out->h_explicit = hk;
            } else if (mag > 0 && li[k] != 0 && out->h_explicit > 0) {
                out->h_explicit = 0;              /* growing or undamped oscillation: unstable for every h */
                out->t_unstable = sm.t[pt];
            }
            for (i = 0; i < n; i++) {
                double p = P[i + (size_t)k * n];
                if (R[i + (size_t)k * n] >= R_MOVE && mag > fast[i])
                    fast[i] = mag;                /* moved by it: not explicit if it is fast */
                if (p < P_PART && p < pmax[i])
                    continue;
                if (mag > fast[i])
                    fast[i] = mag;
                if (mag < slow[i])
                    slow[i] = mag;
            }
        }
    }

    for (i = 0; i < n; i++) {
        StiffState *q = &out->st[i];
        int annot = fs->vars[s->states[i]].annot;
        double hi = h * fast[i], lo = h * slow[i];

        q->var = s->states[i];
        q->tau = fast[i] > 0 ? 1 / fast[i] : INFINITY;
        if (annot == ANN_REDUCE || annot == ANN_IMPLICIT || annot == ANN_EXPLICIT) {
            q->group = annot == ANN_REDUCE ? GROUP_REDUCED : annot == ANN_IMPLICIT ? GROUP_IMPLICIT : GROUP_EXPLICIT;
            q->reason = arena_printf(a, "annotated %s", annot_name[annot]);
            inR[i] = annot == ANN_REDUCE;
        } else if (hi <= EXPLICIT_MAX) {
            q->group = GROUP_EXPLICIT;
            q->reason = fast[i] == 0 ? "integrator: it takes part only in modes with lambda = 0"
                      : arena_printf(a, "slow: h*|lambda| <= %.3g (explicit limit %g)", hi, EXPLICIT_MAX);
        } else if (lo >= REDUCE_MIN) {
            q->group = GROUP_REDUCED;
            q->reason = arena_printf(a, "fast: h*|lambda| >= %.3g (reduction limit %g), quasi-steady equation well-posed",
                                     lo, REDUCE_MIN);
            inR[i] = 1;
        } else {
            const char *from = arena_printf(a, "%.3g", lo), *to = arena_printf(a, "%.3g", hi);
            q->group = GROUP_IMPLICIT;
            q->reason = strcmp(from, to) == 0
                ? arena_printf(a, "stiff: h*|lambda| = %s (explicit needs <= %g, reduced >= %g)", to,
                               EXPLICIT_MAX, REDUCE_MIN)
                : arena_printf(a, "stiff: h*|lambda| from %s to %s (explicit needs <= %g, reduced >= %g)", from, to,
                               EXPLICIT_MAX, REDUCE_MIN);
        }
    }
    reduced_set(a, s, &sm, inR, out->st);
    return 0;
}

/* ------------------------------------------------------------- folds */

/*
** The reduced set over the whole reference trajectory (every internal CVODE
** step, a --jacobians-steps file), not only the sampled points: a quasi-
** steady manifold that folds (VDPOL: J_RR = (1 - y1^2)/eps -> 0 at |y1| = 1)
** is crossed between two samples, and a condition number cannot see a fold
** of a 1 x 1 block. At every step the eigenvalues of J_RR (the quasi-steady
** subsystem with the other states frozen) must all satisfy
**   h*|lambda| >= REDUCE_MIN  the same bound as a reduced candidate's modes:
**                             the manifold attracts within one step (e^-5).
**                             An eigenvalue of J_RR passes through 0 at a
**                             fold, so this fails before J_RR is singular,
**                             a factor REDUCE_MIN/(h*|lambda|) earlier the
**                             smaller the step;
**   Re(lambda) < 0            an attracting manifold (the far side of a
**                             fold repels: the jump itself).
** Where one does not, the reduced state most involved in the offending
** mode (largest participation in J_RR's mode) becomes implicit with the
** reason, and every point is checked again from the first; then reduced_set
** checks J_RR's condition at every step too. Annotated @reduce states stay,
** with a warning in their reason. Returns 0, or 1 after an error reading
** the file.
*/
/* The determinant of the m x m column-major B (overwritten): Gaussian
   elimination with partial pivoting. */
static double det_small(double *B, int m)
{
    double det = 1;
    int k, i, j;
    for (k = 0; k < m; k++) {
        int p = k;
        for (i = k + 1; i < m; i++)
            if (fabs(B[i + (size_t)k * m]) > fabs(B[p + (size_t)k * m]))
                p = i;
        if (B[p + (size_t)k * m] == 0)
            return 0;
        if (p != k) {
            for (j = 0; j < m; j++) {
                double t = B[k + (size_t)j * m];
                B[k + (size_t)j * m] = B[p + (size_t)j * m];
                B[p + (size_t)j * m] = t;
            }
            det = -det;
        }
        det *= B[k + (size_t)k * m];
        for (i = k + 1; i < m; i++) {
            double l = B[i + (size_t)k * m] / B[k + (size_t)k * m];
            for (j = k + 1; j < m; j++)
                B[i + (size_t)j * m] -= l * B[k + (size_t)j * m];
        }
    }
    return det;
}

int stiff_fold_check(Arena *a, const Schedule *s, const char *steps_path, StiffResult *out)
{
    const FlatSystem *fs = s->fs;
    const int n = s->nstates;
    const double h = out->h;
    Samples sm;
    int *inR = arena_alloc(a, (size_t)(n + 1) * sizeof *inR), *R = arena_alloc(a, (size_t)(n + 1) * sizeof *R);
    double *B = arena_alloc(a, ((size_t)n * n + 1) * sizeof *B);
    double *lr = arena_alloc(a, (size_t)(n + 1) * sizeof *lr), *li = arena_alloc(a, (size_t)(n + 1) * sizeof *li);
    double *P = arena_alloc(a, ((size_t)n * n + 1) * sizeof *P);
    int *warned = arena_alloc(a, (size_t)(n + 1) * sizeof *warned);
    int i, changed = 1;

    for (i = 0; i < n; i++)
        inR[i] = out->st[i].group == GROUP_REDUCED;
    if (samples_read(a, steps_path, s, &sm) != 0)
        return 1;
    out->nsteps = sm.npoints;
    while (changed) {
        int m = 0, pt;
        changed = 0;
        for (i = 0; i < n; i++)
            if (inR[i])
                R[m++] = i;
        for (pt = 0; pt < sm.npoints && m > 0 && !changed; pt++) {
            const double *J = sm.J + (size_t)pt * n * n;
            int x, y, k, bad = -1, best = -1;
            for (x = 0; x < m; x++)
                for (y = 0; y < m; y++)
                    B[x + (size_t)y * m] = J[R[x] + (size_t)R[y] * n];
            if (stiff_modes(m, B, lr, li, P, NULL) != 0)
                continue;                         /* LAPACK failed: reduced_set's SVD judges this point */
            for (k = 0; k < m; k++)
                if (h * hypot(lr[k], li[k]) < REDUCE_MIN || lr[k] >= 0) {
                    if (bad < 0 || hypot(lr[k], li[k]) < hypot(lr[bad], li[bad]))
                        bad = k;
                }
            if (bad < 0)
                continue;
            for (x = 0; x < m; x++)               /* near-ties go to the first */
                if (fs->vars[s->states[R[x]]].annot != ANN_REDUCE &&
                    (best < 0 || P[x + (size_t)bad * m] > P[best + (size_t)bad * m] * (1 + 1e-9)))
                    best = x;
            {
                const char *why = lr[bad] >= 0
                    ? arena_printf(a, "repelling: Re(lambda) = %.3g /s of its Jacobian J_RR", lr[bad])
                    : arena_printf(a, "h*|lambda| = %.3g of its Jacobian J_RR (limit %g)", h * hypot(lr[bad], li[bad]),
                                   REDUCE_MIN);
                if (best < 0) {                   /* only annotated states: keep them, say so once */
                    for (x = 0; x < m; x++)
                        if (!warned[R[x]]) {
                            out->st[R[x]].reason = arena_printf(a, "annotated @reduce (warning: quasi-steady equation "
                                                                "near a fold at t = %.6g s, %s)", sm.t[pt], why);
                            warned[R[x]] = 1;
                        }
                    continue;
                }
                inR[R[best]] = 0;
                out->st[R[best]].group = GROUP_IMPLICIT;
                out->st[R[best]].reason = arena_printf(a, "fast, but its quasi-steady equation is near a fold at "
                                                       "t = %.6g s (%s)", sm.t[pt], why);
                changed = 1;
            }
        }
    }
    reduced_set(a, s, &sm, inR, out->st);
    /* the run-time indicator's bound (emit_step_status): the smallest
       |det J_RR| of the reduced set along the trajectory */
    {
        int m = 0, pt, x, y;
        for (i = 0; i < n; i++)
            if (inR[i])
                R[m++] = i;
        out->rr_det_min = INFINITY;
        out->rr_n = m;
        for (pt = 0; pt < sm.npoints && m > 0; pt++) {
            const double *J = sm.J + (size_t)pt * n * n;
            double det;
            for (x = 0; x < m; x++)
                for (y = 0; y < m; y++)
                    B[x + (size_t)y * m] = J[R[x] + (size_t)R[y] * n];
            det = det_small(B, m);
            if (fabs(det) < out->rr_det_min)
                out->rr_det_min = fabs(det);
        }
    }
    return 0;
}

/*
** RR_MARGIN: the step reports that it left the verified region when
** (-1)^m det J_RR falls below half its smallest value along the reference
** trajectory: for one reduced state, its quasi-steady mode twice as slow as
** anywhere the fold check and the verification saw it (there h*|lambda| >= 5,
** so at the bound still >= 2.5, a decay of e^-2.5 per step), or of the sign
** of a repelling manifold (a fold crossed). A product of eigenvalues, it
** measures one slowing mode only while the others stay put: RR_MAX 8 keeps
** it to small sets, for which it is a few multiplications (cofactors up to 3
** states, a straight-line LU of 4 to 8: 140 multiply-adds at 8). A larger
** set gets no indicator, and a note says so (the report a line too).
*/
double stiff_rr_bound(const StiffResult *r, const int *group)
{
    int i, m = 0;
    if (group && r->nsteps > 0 && r->rr_n > RR_MAX)
        diag_note(NO_SPAN, "the %d reduced states are more than %d: the step has no run-time validity indicator "
                  "for them (status bit 1 never reports their quasi-steady equations; docs/numerics.md §8)",
                  r->rr_n, RR_MAX);
    if (!group)
        return 0;
    for (i = 0; i < r->n; i++)
        m += group[i] == GROUP_REDUCED;
    if (m == 0 || r->rr_n > RR_MAX)
        return 0;
    /* a reduced set without its bound is said, not left silent */
    if (r->nsteps == 0 || m != r->rr_n) {
        diag_note(NO_SPAN, "the %d reduced state%s %s not the set the reference run checked%s: the step has no "
                  "run-time validity indicator for them (docs/numerics.md §8)", m, m == 1 ? "" : "s",
                  m == 1 ? "is" : "are", r->nsteps == 0 ? " (no reference run)" : "");
        return 0;
    }
    if (!(r->rr_det_min > 0) || !isfinite(r->rr_det_min)) {
        diag_note(NO_SPAN, "(-1)^m det J_RR of the %d reduced state%s was not positive and finite along the reference "
                  "run (smallest %g): the step has no run-time validity indicator for them (docs/numerics.md §8)",
                  m, m == 1 ? "" : "s", r->rr_det_min);
        return 0;
    }
    return RR_MARGIN * r->rr_det_min;
}

/* ------------------------------------------------------------- report */

static const char *const group_name[] = {"explicit", "implicit", "reduced"};   /* ORDER GROUP */

static const char *tau_text(Arena *a, double tau)
{
    return isinf(tau) ? "inf" : arena_printf(a, "%.3g", tau);
}

void stiff_report(FILE *f, const Schedule *s, const StiffResult *r)
{
    const FlatSystem *fs = s->fs;
    Arena *a = arena_new();
    const char **unit = arena_alloc(a, (size_t)(r->n + 1) * sizeof *unit);
    const char **tau = arena_alloc(a, (size_t)(r->n + 1) * sizeof *tau);
    int wname = 5, wunit = 4, wtau = 7, count[3] = {0, 0, 0}, i;
    char buf[128];

    for (i = 0; i < r->n; i++) {
        const FlatVar *v = &fs->vars[r->st[i].var];
        int len = (int)strlen(v->name);
        unit[i] = v->has_unit ? arena_strdup(a, dim_str(v->unit.dim, buf, sizeof buf)) : "-";
        tau[i] = tau_text(a, r->st[i].tau);
        if (len > wname)
            wname = len;
        if ((int)strlen(unit[i]) > wunit)
            wunit = (int)strlen(unit[i]);
        if ((int)strlen(tau[i]) > wtau)
            wtau = (int)strlen(tau[i]);
        count[r->st[i].group]++;
    }
    fprintf(f, "model %s: %d state%s, step %g s\n", fs->model, r->n, r->n == 1 ? "" : "s", r->h);
    if (r->n > 0) {
        fprintf(f, "  %-*s  %-*s  %-*s  %-8s  %s\n", wname, "state", wunit, "unit", wtau, "tau (s)", "group", "reason");
        for (i = 0; i < r->n; i++)
            fprintf(f, "  %-*s  %-*s  %-*s  %-8s  %s\n", wname, fs->vars[r->st[i].var].name, wunit, unit[i],
                    wtau, tau[i], group_name[r->st[i].group], r->st[i].reason);
    }
    fprintf(f, "groups: %d explicit, %d implicit, %d reduced\n", count[GROUP_EXPLICIT], count[GROUP_IMPLICIT],
            count[GROUP_REDUCED]);
    if (r->h_explicit == 0)
        fprintf(f, "largest stable explicit-Euler step: none (at t = %g s an oscillating mode has "
                   "Re(lambda) >= 0: explicit Euler grows it at every step)\n", r->t_unstable);
    else if (isinf(r->h_explicit))
        fprintf(f, "largest stable explicit-Euler step: any (no decaying mode)\n");
    else
        fprintf(f, "largest stable explicit-Euler step: %.3g s\n", r->h_explicit);
    fprintf(f, "operating points: %d, t = %g to %g s\n", r->npoints, r->t_first, r->t_last);
    if (r->nsteps > 0)
        fprintf(f, "reduced states checked at every CVODE step of the reference run: %d steps (fold check)\n",
                r->nsteps);
    if (r->nsteps > 0 && r->rr_n > RR_MAX)
        fprintf(f, "run-time validity indicator: none (%d reduced states, more than %d)\n", r->rr_n, RR_MAX);
    else if (r->nsteps > 0 && r->rr_n > 0 && r->rr_det_min > 0 && isfinite(r->rr_det_min))
        fprintf(f, "run-time validity indicator: (-1)^%d det J_RR of the %d reduced states >= %.6g (%g times its "
                "smallest value along the reference run)\n", r->rr_n, r->rr_n, RR_MARGIN * r->rr_det_min, RR_MARGIN);
    arena_free(a);
}

/* ------------------------------------------------------ static pivots */

/*
** The step's LU takes its pivots on the diagonal in an order fixed at
** compile time (the plan, rtplan.c). At every sampled point: the Jacobian
** of the real-time system on the integrated states (with reduced states R,
** the Schur complement J_II - J_IR J_RR^-1 J_RI of the sampled full
** Jacobian), then for each block and each matrix I - c*J_bb of the plan the
** plan's factor program, the one NAME_step prints, on the entries it stores
** (J_ij where J is structurally nonzero, the fill starting at 0). Its
** pivots do not change when the states are rescaled (a diagonal
** similarity), so they compare with 1, the identity's: the smallest over
** the points is lo[b], the largest hi[b]. A point whose J_RR is singular is
** skipped. Returns the points used.
*/
int stiff_pivot_check(const StiffResult *r, const RtPlan *p, double *lo, double *hi, int *ops)
{
    const int n = r->n;
    const int *group = p->group_of;
    Arena *a = arena_new();
    int *iI = arena_alloc(a, sizeof(int) * (size_t)(n + 1)), *iR = arena_alloc(a, sizeof(int) * (size_t)(n + 1));
    int *ipiv = arena_alloc(a, sizeof(int) * (size_t)(n + 1));
    double *Jrt = arena_alloc(a, sizeof(double) * ((size_t)n * (size_t)n + 1));
    double *JRR = arena_alloc(a, sizeof(double) * ((size_t)n * (size_t)n + 1));
    double *X = arena_alloc(a, sizeof(double) * ((size_t)n * (size_t)n + 1));
    double *A = arena_alloc(a, sizeof(double) * ((size_t)n * (size_t)n + 1));
    double *q = arena_alloc(a, sizeof(double) * (size_t)(n + 1));
    int nI = 0, nR = 0, pt, used = 0, b, i, j, k, c;
    if (p->nfull != n)
        INTERNAL("stiff_pivot_check: a plan of %d states for %d", p->nfull, n);
    for (i = 0; i < n; i++) {
        if (group[i] == GROUP_REDUCED)
            iR[nR++] = i;
        else
            iI[nI++] = i;
    }
    for (b = 0; b < p->nb; b++) {
        lo[b] = INFINITY;
        hi[b] = 0;
        ops[b] = 0;
    }
    for (pt = 0; pt < r->npoints; pt++) {
        const double *J = r->J + (size_t)pt * (size_t)n * (size_t)n;     /* column-major: J[i + j*n] */
        int info = 0;
        /* Jrt (full-state indices, n x n, only I rows and columns used) */
        for (i = 0; i < nI; i++)
            for (j = 0; j < nI; j++)
                Jrt[iI[i] + (size_t)iI[j] * n] = J[iI[i] + (size_t)iI[j] * n];
        if (nR > 0) {
            for (i = 0; i < nR; i++) {
                for (j = 0; j < nR; j++)
                    JRR[i + (size_t)j * nR] = J[iR[i] + (size_t)iR[j] * n];
                for (j = 0; j < nI; j++)
                    X[i + (size_t)j * nR] = J[iR[i] + (size_t)iI[j] * n];
            }
            dgesv_(&nR, &nI, JRR, &nR, ipiv, X, &nR, &info);
            if (info != 0)
                continue;
            for (i = 0; i < nI; i++)
                for (j = 0; j < nI; j++) {
                    double acc = 0;
                    for (k = 0; k < nR; k++)
                        acc += J[iI[i] + (size_t)iR[k] * n] * X[k + (size_t)j * nR];
                    Jrt[iI[i] + (size_t)iI[j] * n] -= acc;
                }
        }
        used++;
        for (b = 0; b < p->nb; b++) {
            const RtBlock *bl = &p->b[b];
            const int m = bl->n;
            for (c = 0; c < p->nmat; c++) {
                for (i = 0; i < m; i++)
                    for (j = 0; j < m; j++) {
                        int fi = p->full[bl->member[i]], fj = p->full[bl->member[j]];
                        A[(size_t)i * m + j] = (i == j) - (bl->sym[(size_t)i * m + j] ? p->c[c] * Jrt[fi + (size_t)fj * n] : 0);
                    }
                ops[b] = rtplan_factor(bl, A, q, &lo[b], &hi[b]);
            }
        }
    }
    arena_free(a);
    return used;
}

/* The groups of sr as the emitter takes them (EmitOptions.group). An
   annotated reduction whose quasi-steady equation is singular somewhere would
   divide by zero in the step: it is refused, the state integrated implicitly,
   with the reason in sr's table and, with warn, a warning on stderr. */
int *stiff_groups(Arena *a, const FlatSystem *fs, StiffResult *sr, int warn)
{
    int *g = arena_alloc(a, sizeof(int) * (size_t)(sr->n + 1)), i;
    for (i = 0; i < sr->n; i++) {
        StiffState *st = &sr->st[i];
        if (st->group == GROUP_REDUCED && st->singular) {
            const char *why = arena_printf(a, "quasi-steady equation singular at t = %.6g s", st->singular_t);
            st->group = GROUP_IMPLICIT;
            st->reason = arena_printf(a, "annotated @reduce, refused: %s", why);
            if (warn)
                fprintf(stderr, "spool: warning: @reduce of '%s' refused: %s; it is integrated implicitly\n",
                        fs->vars[st->var].name, why);
        }
        g[i] = st->group;
    }
    return g;
}
