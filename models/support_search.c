/*
 * The exact Ferrari-Canny margin of a primitive-wrench set in R^6 by an expanding-polytope
 * support search (models/form_closure.py, ``_compiled_search``), with an incremental hull of
 * its own instead of one qhull hull per step.
 *
 * The subset hull starts as a simplex of 7 affinely independent points (greedy: each the
 * point farthest from the affine hull of those before), takes the ``start`` points (a warm
 * start) and then, each step, the support point of the whole set along the normal of the
 * subset hull's facet closest to the origin, until that facet is a supporting hyperplane of
 * the whole set (within ``support_tol``): then eps = its distance, exactly as the Python
 * search decides it. A point joins the hull beneath-beyond: the facets it sees (a connected
 * set, found from the facet it is beyond) are replaced by the cone from the point over their
 * horizon. Facets are simplices (6 vertices); coplanar neighbours are kept apart, which leaves
 * every facet distance exact.
 *
 * Every numerical doubt returns HJ_TROUBLE, and the caller decides with qhull instead: a
 * facet whose vertices are nearly affinely dependent, a point not beyond the facet it should
 * be beyond, a horizon that does not close, and, before any margin is returned, a check that
 * the hull is closed (every ridge shared by two live facets, both ways) and that every facet
 * has every subset point beneath it (within ``verify_tol``). A closed surface of supporting
 * facets is the whole boundary of the hull, so the smallest facet distance is the subset's
 * eps.
 *
 * Points are the rows of P (k x 6, row-major). Indices are 0-based.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define DIM 6

enum {
    HJ_SUPPORT = 0,   /* eps exact: the closest facet supports the whole set */
    HJ_BOUND = 1,     /* the subset's eps exceeds ``above``: a lower bound */
    HJ_SEPARATED = 2, /* the origin is not interior to the whole hull */
    HJ_FLAT = 3,      /* the points are affinely flat */
    HJ_TROUBLE = -1,  /* a numerical doubt: decide another way */
    HJ_NO_MEMORY = -2,
    HJ_NO_END = -3    /* the iteration cap was reached */
};

typedef struct {
    int v[DIM];     /* vertex indices into P */
    int nb[DIM];    /* nb[i]: the facet across the ridge opposite v[i] */
    double n[DIM];  /* unit outward normal */
    double off;     /* n . x on the facet (its signed distance from the origin) */
    int alive;
    int seen;       /* stamp of the last visibility search that reached this facet */
    int visible;    /* in that search */
    double height;  /* n . p - off of that search's point p */
} Facet;

typedef struct {
    const double *P;
    int k;
    Facet *f;
    int nf, cap;
    double c[DIM]; /* an interior point: the initial simplex's centroid */
    int stamp;
    int *in_subset; /* k flags */
    int *subset;
    int n_subset;
    int *stack, *made; /* work lists of facet indices, capacity ``cap`` */
    double degenerate_tol;
    double plane_tol;
} Hull;

static inline double dot(const double *a, const double *b) {
    double s = 0.0;
    for (int i = 0; i < DIM; i++) s += a[i] * b[i];
    return s;
}

static inline const double *row(const Hull *h, int j) { return h->P + (size_t)j * DIM; }

/* The plane of facet F's vertices, its normal pointing away from the interior point: the
 * null vector of the 5 x 6 matrix of edge vectors x_m - x_0 by Gaussian elimination with
 * complete pivoting. Returns 0, or -1 when the vertices are nearly affinely dependent (a
 * pivot below degenerate_tol times the largest entry) or the plane nearly passes through the
 * interior point. */
static int plane(Hull *h, Facet *F) {
    double A[DIM - 1][DIM];
    int column[DIM]; /* column[s]: the pivot column of step s; column[DIM - 1] the free one */
    const double *x0 = row(h, F->v[0]);
    double largest = 0.0;
    for (int m = 0; m < DIM - 1; m++) {
        const double *xm = row(h, F->v[m + 1]);
        for (int i = 0; i < DIM; i++) {
            A[m][i] = xm[i] - x0[i];
            if (fabs(A[m][i]) > largest) largest = fabs(A[m][i]);
        }
    }
    for (int i = 0; i < DIM; i++) column[i] = i;
    for (int s = 0; s < DIM - 1; s++) {
        int pr = s, pc = s;
        double best = -1.0;
        for (int r = s; r < DIM - 1; r++)
            for (int c = s; c < DIM; c++)
                if (fabs(A[r][column[c]]) > best) best = fabs(A[r][column[c]]), pr = r, pc = c;
        if (!(best > h->degenerate_tol * largest)) return -1;
        if (pr != s)
            for (int i = 0; i < DIM; i++) {
                double t = A[s][i];
                A[s][i] = A[pr][i];
                A[pr][i] = t;
            }
        int t = column[s];
        column[s] = column[pc];
        column[pc] = t;
        const double pivot = A[s][column[s]];
        for (int r = s + 1; r < DIM - 1; r++) {
            const double factor = A[r][column[s]] / pivot;
            for (int c = s; c < DIM; c++) A[r][column[c]] -= factor * A[s][column[c]];
        }
    }
    /* back substitution with the free column's entry 1 */
    double n[DIM];
    n[column[DIM - 1]] = 1.0;
    for (int s = DIM - 2; s >= 0; s--) {
        double sum = 0.0;
        for (int c = s + 1; c < DIM; c++) sum += A[s][column[c]] * n[column[c]];
        n[column[s]] = -sum / A[s][column[s]];
    }
    double r = sqrt(dot(n, n)), towards = 0.0, distance = 0.0;
    for (int i = 0; i < DIM; i++) {
        n[i] /= r;
        towards += n[i] * (x0[i] - h->c[i]);
        distance += (x0[i] - h->c[i]) * (x0[i] - h->c[i]);
    }
    if (!(fabs(towards) > h->degenerate_tol * sqrt(distance))) return -1;
    const double sign = towards > 0.0 ? 1.0 : -1.0;
    double off = 0.0;
    for (int i = 0; i < DIM; i++) F->n[i] = sign * n[i];
    for (int m = 0; m < DIM; m++) off += dot(F->n, row(h, F->v[m]));
    F->off = off / DIM;
    return 0;
}

/* The plane of a new facet N through the ridge that visible facet F shares with G, both at
 * their heights above the new point: the hyperplanes through a ridge form a pencil, and the
 * one through the point is -b n_F + a n_G (a > vis_tol >= b: a positive combination but
 * for b's rounding, outward).
 * Where that plane misses one of N's vertices by more than plane_tol (rounding carried over
 * from earlier facets), it is computed afresh from the vertices. */
static int pencil(Hull *h, Facet *N, const Facet *F, const Facet *G) {
    const double a = F->height, b = G->height;
    double n[DIM];
    for (int i = 0; i < DIM; i++) n[i] = -b * F->n[i] + a * G->n[i];
    const double r = sqrt(dot(n, n));
    if (!(r > 0.0)) return plane(h, N);
    for (int i = 0; i < DIM; i++) N->n[i] = n[i] / r;
    double value[DIM], off = 0.0;
    for (int m = 0; m < DIM; m++) {
        value[m] = dot(N->n, row(h, N->v[m]));
        off += value[m];
    }
    N->off = off / DIM;
    for (int m = 0; m < DIM; m++)
        if (!(fabs(value[m] - N->off) <= h->plane_tol)) return plane(h, N);
    return 0;
}

static int grow(Hull *h, int needed) {
    if (h->nf + needed <= h->cap) return 0;
    int cap = h->cap;
    while (h->nf + needed > cap) cap *= 2;
    Facet *f = realloc(h->f, (size_t)cap * sizeof(Facet));
    if (!f) return -1;
    h->f = f;
    int *stack = realloc(h->stack, (size_t)cap * sizeof(int));
    if (!stack) return -1;
    h->stack = stack;
    int *made = realloc(h->made, (size_t)cap * sizeof(int));
    if (!made) return -1;
    h->made = made;
    h->cap = cap;
    return 0;
}

static void join(Hull *h, int j) {
    h->in_subset[j] = 1;
    h->subset[h->n_subset++] = j;
}

/* A facet's vertices in increasing order, each with the neighbour opposite it: then the
 * vertices of every ridge and subridge come out sorted. */
static void sort_facet(Facet *F) {
    for (int i = 1; i < DIM; i++)
        for (int m = i; m > 0 && F->v[m - 1] > F->v[m]; m--) {
            int t = F->v[m];
            F->v[m] = F->v[m - 1];
            F->v[m - 1] = t;
            t = F->nb[m];
            F->nb[m] = F->nb[m - 1];
            F->nb[m - 1] = t;
        }
}

/* The initial simplex: 7 points, each the farthest from the affine hull of those before
 * (the first: the farthest from the centroid of all; distances by modified Gram-Schmidt on
 * every point's residual). Returns 0, HJ_FLAT or an error. */
static int simplex(Hull *h, double flat_tol) {
    const int k = h->k;
    double mean[DIM] = {0};
    for (int j = 0; j < k; j++)
        for (int i = 0; i < DIM; i++) mean[i] += row(h, j)[i] / k;
    int chosen[DIM + 1];
    double best = -1.0, scale = 0.0;
    for (int j = 0; j < k; j++) {
        double e[DIM];
        for (int i = 0; i < DIM; i++) e[i] = row(h, j)[i] - mean[i];
        double s = dot(e, e);
        if (s > best) best = s, chosen[0] = j;
    }
    double *residual = malloc((size_t)k * DIM * sizeof(double));
    if (!residual) return HJ_NO_MEMORY;
    const double *x0 = row(h, chosen[0]);
    for (int j = 0; j < k; j++) {
        double *e = residual + (size_t)j * DIM;
        for (int i = 0; i < DIM; i++) e[i] = row(h, j)[i] - x0[i];
        double s = sqrt(dot(e, e));
        if (s > scale) scale = s;
    }
    for (int m = 0; m < DIM; m++) {
        int pick = -1;
        double far = -1.0;
        for (int j = 0; j < k; j++) {
            double s = dot(residual + (size_t)j * DIM, residual + (size_t)j * DIM);
            if (s > far) far = s, pick = j;
        }
        far = sqrt(far);
        if (!(far > flat_tol * scale)) {
            free(residual);
            return HJ_FLAT;
        }
        double b[DIM];
        for (int i = 0; i < DIM; i++) b[i] = residual[(size_t)pick * DIM + i] / far;
        for (int j = 0; j < k; j++) {
            double *e = residual + (size_t)j * DIM;
            double a = dot(e, b);
            for (int i = 0; i < DIM; i++) e[i] -= a * b[i];
        }
        chosen[m + 1] = pick;
    }
    free(residual);
    for (int i = 0; i < DIM; i++) h->c[i] = 0.0;
    for (int m = 0; m <= DIM; m++) {
        join(h, chosen[m]);
        for (int i = 0; i < DIM; i++) h->c[i] += row(h, chosen[m])[i] / (DIM + 1);
    }
    /* facet m leaves out chosen[m]; across the ridge opposite chosen[s] lies facet s */
    for (int m = 0; m <= DIM; m++) {
        Facet *F = &h->f[h->nf++];
        int slot = 0;
        for (int s = 0; s <= DIM; s++) {
            if (s == m) continue;
            F->v[slot] = chosen[s];
            F->nb[slot] = s;
            slot++;
        }
        sort_facet(F);
        F->alive = 1;
        F->seen = 0;
        F->visible = 0;
        if (plane(h, F)) return HJ_TROUBLE;
    }
    return 0;
}

typedef struct {
    unsigned long long key; /* a new facet's ridge through the new point: its 4 other
                              * vertices, sorted, 16 bits each */
    int facet, slot;
} Subridge;

/* Pair the new facets' subridges through a hash table of ``size`` (a power of two, at least
 * twice n) slots: each key must occur exactly twice; the two facets become neighbours.
 * Returns 0, or HJ_TROUBLE when a key occurs once or more than twice. */
static int pair_subridges(Hull *h, const Subridge *sub, int n, int *table, int size) {
    for (int t = 0; t < size; t++) table[t] = -1;
    int pairs = 0;
    for (int t = 0; t < n; t++) {
        unsigned long long mix = sub[t].key * 0x9E3779B97F4A7C15ULL;
        int at = (int)(mix >> 40) & (size - 1);
        for (;;) {
            const int u = table[at];
            if (u == -1) {
                table[at] = t;
                break;
            }
            if (u >= 0 && sub[u].key == sub[t].key) {
                h->f[sub[u].facet].nb[sub[u].slot] = sub[t].facet;
                h->f[sub[t].facet].nb[sub[t].slot] = sub[u].facet;
                table[at] = -2 - u; /* paired: a third occurrence finds no partner */
                pairs++;
                break;
            }
            if (u < -1 && sub[-2 - u].key == sub[t].key) return HJ_TROUBLE;
            at = (at + 1) & (size - 1);
        }
    }
    return 2 * pairs == n ? 0 : HJ_TROUBLE;
}

/* Point j joins the hull; ``seed`` is a facet it is beyond by more than vis_tol. */
static int insert(Hull *h, int j, int seed, double vis_tol) {
    const double *p = row(h, j);
    if (!(dot(h->f[seed].n, p) - h->f[seed].off > vis_tol)) return HJ_TROUBLE;
    int stamp = ++h->stamp;
    int top = 0, n_visible = 0;
    /* the visible facets, a connected set, by a search from the seed; ``made`` lists them */
    h->stack[top++] = seed;
    h->f[seed].seen = stamp;
    h->f[seed].visible = 1;
    h->f[seed].height = dot(h->f[seed].n, p) - h->f[seed].off;
    while (top) {
        int a = h->stack[--top];
        h->made[n_visible++] = a;
        for (int i = 0; i < DIM; i++) {
            int b = h->f[a].nb[i];
            Facet *G = &h->f[b];
            if (G->seen == stamp) continue;
            G->seen = stamp;
            G->height = dot(G->n, p) - G->off;
            G->visible = G->height > vis_tol;
            if (G->visible) h->stack[top++] = b;
        }
    }
    /* one new facet per horizon ridge: a visible facet's vertices with the one opposite the
     * ridge replaced by j */
    int n_horizon = 0;
    for (int t = 0; t < n_visible; t++) {
        const Facet *F = &h->f[h->made[t]];
        for (int i = 0; i < DIM; i++) {
            const Facet *G = &h->f[F->nb[i]];
            if (!(G->seen == stamp && G->visible)) n_horizon++;
        }
    }
    if (grow(h, n_horizon)) return HJ_NO_MEMORY;
    int size = 16;
    while (size < 2 * n_horizon * (DIM - 1)) size *= 2;
    int *visible = malloc((size_t)n_visible * sizeof(int));
    Subridge *sub = malloc((size_t)n_horizon * (DIM - 1) * sizeof(Subridge));
    int *table = malloc((size_t)size * sizeof(int));
    if (!visible || !sub || !table) {
        free(visible);
        free(sub);
        free(table);
        return HJ_NO_MEMORY;
    }
    memcpy(visible, h->made, (size_t)n_visible * sizeof(int));
    int first = h->nf, n_sub = 0, status = 0;
    for (int t = 0; t < n_visible && !status; t++) {
        int a = visible[t];
        for (int i = 0; i < DIM; i++) {
            int b = h->f[a].nb[i];
            Facet *G = &h->f[b];
            if (G->seen == stamp && G->visible) continue;
            int g = h->nf++;
            Facet *N = &h->f[g];
            memcpy(N->v, h->f[a].v, sizeof N->v);
            N->v[i] = j;
            for (int s = 0; s < DIM; s++) N->nb[s] = -1;
            N->nb[i] = b;
            sort_facet(N);
            int at = 0; /* where j is now */
            while (N->v[at] != j) at++;
            N->alive = 1;
            N->seen = 0;
            N->visible = 0;
            int back = 0;
            for (int s = 0; s < DIM; s++)
                if (G->nb[s] == a) G->nb[s] = g, back++;
            if (back != 1 || pencil(h, N, &h->f[a], G)) {
                status = HJ_TROUBLE;
                break;
            }
            for (int s = 0; s < DIM; s++) {
                if (s == at) continue;
                Subridge *r = &sub[n_sub++];
                r->key = 0;
                for (int u = 0; u < DIM; u++)
                    if (u != at && u != s) r->key = (r->key << 16) | (unsigned long long)N->v[u];
                r->facet = g;
                r->slot = s;
            }
        }
    }
    if (!status) {
        /* new facets sharing a ridge through j: equal subridges, in pairs */
        status = pair_subridges(h, sub, n_sub, table, size);
    }
    for (int g = first; g < h->nf && !status; g++)
        for (int s = 0; s < DIM; s++)
            if (h->f[g].nb[s] < 0) status = HJ_TROUBLE;
    for (int t = 0; t < n_visible; t++) h->f[visible[t]].alive = 0;
    free(visible);
    free(sub);
    free(table);
    if (!status) join(h, j);
    return status;
}

/* Closed (every ridge shared, both ways, by live facets) and supporting (every subset point
 * beneath every facet within verify_tol): then the facets are the subset hull's boundary. */
static int verified(const Hull *h, double verify_tol) {
    for (int a = 0; a < h->nf; a++) {
        const Facet *F = &h->f[a];
        if (!F->alive) continue;
        for (int i = 0; i < DIM; i++) {
            const Facet *G = &h->f[F->nb[i]];
            if (!G->alive) return 0;
            int back = 0, shared = 0;
            for (int s = 0; s < DIM; s++) {
                back += G->nb[s] == a;
                for (int u = 0; u < DIM; u++) shared += G->v[s] == F->v[u];
            }
            if (back != 1 || shared != DIM - 1) return 0;
        }
        for (int t = 0; t < h->n_subset; t++)
            if (!(dot(F->n, row(h, h->subset[t])) - F->off <= verify_tol)) return 0;
    }
    return 1;
}

/* The live facet closest to the origin (smallest offset; negative: the origin beyond it). */
static int closest(const Hull *h) {
    int best = -1;
    for (int a = 0; a < h->nf; a++)
        if (h->f[a].alive && (best < 0 || h->f[a].off < h->f[best].off)) best = a;
    return best;
}

/* The live facet that point j is farthest beyond, and by how much (in *beyond). */
static int farthest_beyond(const Hull *h, int j, double *beyond) {
    int best = -1;
    *beyond = -INFINITY;
    for (int a = 0; a < h->nf; a++) {
        if (!h->f[a].alive) continue;
        double s = dot(h->f[a].n, row(h, j)) - h->f[a].off;
        if (s > *beyond) *beyond = s, best = a;
    }
    return best;
}

/*
 * tols: flat (relative), degenerate (relative), visible, support, margin, verify, plane
 * (absolute).
 * Returns an HJ_ code; on HJ_SUPPORT and HJ_BOUND *eps is the margin (or its bound); on every
 * code but the errors, subset[0 .. *n_subset) are the points of the subset hull (k entries).
 */
int hj_support_search(const double *P, int k, const int *start, int n_start, double above,
                      const double *tols, int max_iterations, double *eps, int *subset,
                      int *n_subset) {
    Hull h = {0};
    h.P = P;
    h.k = k;
    h.cap = 64;
    h.degenerate_tol = tols[1];
    h.plane_tol = tols[6];
    h.f = malloc((size_t)h.cap * sizeof(Facet));
    h.stack = malloc((size_t)h.cap * sizeof(int));
    h.made = malloc((size_t)h.cap * sizeof(int));
    h.in_subset = calloc((size_t)(k > 0 ? k : 1), sizeof(int));
    h.subset = subset;
    const double vis_tol = tols[2], support_tol = tols[3], margin_tol = tols[4];
    const double verify_tol = tols[5];
    int status = HJ_NO_END;
    *n_subset = 0;
    if (!h.f || !h.stack || !h.made || !h.in_subset) {
        status = HJ_NO_MEMORY;
        goto done;
    }
    if (k < DIM + 1) {
        status = HJ_FLAT;
        goto done;
    }
    if (k > 65535) { /* subridge keys hold 16-bit indices */
        status = HJ_TROUBLE;
        goto done;
    }
    status = simplex(&h, tols[0]);
    if (status) goto done;
    for (int t = 0; t < n_start && !status; t++) {
        int j = start[t];
        if (j < 0 || j >= k || h.in_subset[j]) continue;
        double beyond;
        int seed = farthest_beyond(&h, j, &beyond);
        if (beyond > vis_tol) status = insert(&h, j, seed, vis_tol);
    }
    if (status) goto done;
    status = HJ_NO_END;
    for (int it = 0; it < max_iterations; it++) {
        int a = closest(&h);
        const double d = h.f[a].off;
        double values_max = -INFINITY;
        int j = -1;
        for (int q = 0; q < k; q++) {
            double s = dot(h.f[a].n, row(&h, q));
            if (s > values_max) values_max = s, j = q;
        }
        const double top = values_max;
        if (d <= margin_tol) {
            if (top <= margin_tol) {
                status = HJ_SEPARATED;
                break;
            }
        } else if (top - d <= support_tol || d > above) {
            status = verified(&h, verify_tol) ? (top - d <= support_tol ? HJ_SUPPORT : HJ_BOUND)
                                              : HJ_TROUBLE;
            *eps = d;
            break;
        }
        if (h.in_subset[j]) {
            status = HJ_TROUBLE; /* beyond its own hull: rounding */
            break;
        }
        status = insert(&h, j, a, vis_tol);
        if (status) break;
        status = HJ_NO_END;
    }
done:
    *n_subset = h.n_subset;
    free(h.f);
    free(h.stack);
    free(h.made);
    free(h.in_subset);
    return status;
}
