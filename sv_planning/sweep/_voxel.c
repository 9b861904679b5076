/*
 * Conservative voxel occupancy of convex shapes, and its union along a motion.
 *
 * The world is cut into cubes [iD, (i+1)D) x [jD, (j+1)D) x [kD, (k+1)D).  A cube
 * with centre c and half side h = D/2 intersects a convex shape S exactly when c
 * lies in the Minkowski sum S + [-h, h]^3.  For every column (i, j) that set
 * meets the vertical line through the column's centre in one interval of z, so
 * a shape is rasterised column by column: one interval per column, no per-cube
 * test.
 *
 * Two kinds of shape are handled:
 *
 *  - spheres, in closed form: the z-extent of a ball over the square
 *    [cx - h, cx + h] x [cy - h, cy + h] is cz +- sqrt(r^2 - d^2), with d the
 *    distance from the centre's (x, y) to the square, then widened by h;
 *
 *  - convex polytopes, through the facets of P + B (B the axis-aligned cube):
 *      1. each facet n.x <= d of P, moved out by h |n|_1;
 *      2. the six faces of B, moved out to P's extent along +-x, +-y, +-z;
 *      3. for each edge e of P and axis a with the faces of e on opposite
 *         sides of a (a silhouette edge seen along a), the plane spanned by e
 *         and a, moved out by h |m|_1, m = e x a.
 *    Every facet of P + B is one of these, so intersecting the half-spaces is
 *    exact: there is no tolerance in the occupancy test.
 *
 * The union over the N + 1 poses of a motion is a bitmap over the motion's
 * bounding box, one bit per cube, packed 64 cubes of a column per word.  Bits
 * are counted as they are set, so the volume costs no extra pass, and a part whose
 * placement is unchanged since the previous pose is skipped.
 *
 * Geometry arrives as flat buffers (see sweep/shapes.py, pack_parts, for the packing).  The
 * module uses only the CPython buffer protocol, so it builds without numpy's
 * headers, and it releases the GIL while it works.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

enum { KIND_POLYTOPE = 0, KIND_SPHERE = 1 };

typedef struct {
    int32_t n_geoms;
    const int32_t *kind;      /* (G,)                                    */
    const double *radius;     /* (G,) sphere radius                       */
    const int32_t *vert_off;  /* (G+1,) into verts                        */
    const double *verts;      /* (V, 3) local vertices                    */
    const int32_t *face_off;  /* (G+1,) into faces                        */
    const double *faces;      /* (F, 4) local unit normal, offset         */
    const int32_t *edge_off;  /* (G+1,) into edges                        */
    const int32_t *edges;     /* (E, 4) vertex a, vertex b, face 1, face 2 (local to the geometry) */
} Geometry;

typedef struct {
    /* scratch, sized for the largest geometry */
    double *wverts;  /* (Vmax, 3) */
    double *wnorm;   /* (Fmax, 3) */
    double *up;      /* half-spaces bounding z from above: A, B, C with z <= A - B cx - C cy */
    double *down;    /* from below: z >= A - B cx - C cy */
    double *flat;    /* vertical: B cx + C cy <= A */
    double *row_a;   /* per row of columns: A - B cx of the up, then the down half-spaces */
    double *row_c;   /* their C */
    size_t cap;      /* half-spaces each list can hold */
} Scratch;

typedef struct {
    int64_t i0, j0, k0;   /* index of the grid's first cube */
    int64_t ni, nj, nk;   /* cubes per axis */
    int64_t words;        /* 64-bit words per column */
    uint64_t *bits;       /* ni * nj * words */
    size_t cap;           /* allocated words */
} Grid;

static inline double dmin(double a, double b) { return a < b ? a : b; }
static inline double dmax(double a, double b) { return a > b ? a : b; }

/* Axis-aligned extent of a posed geometry (before widening by h). */
static void geom_extent(const Geometry *g, int gi, const double *T, double lo[3], double hi[3]) {
    const double *R = T, *t = T + 9;
    if (g->kind[gi] == KIND_SPHERE) {
        double r = g->radius[gi];
        for (int a = 0; a < 3; ++a) { lo[a] = t[a] - r; hi[a] = t[a] + r; }
        return;
    }
    for (int a = 0; a < 3; ++a) { lo[a] = INFINITY; hi[a] = -INFINITY; }
    for (int32_t v = g->vert_off[gi]; v < g->vert_off[gi + 1]; ++v) {
        const double *p = g->verts + 3 * v;
        for (int a = 0; a < 3; ++a) {
            double w = R[3 * a] * p[0] + R[3 * a + 1] * p[1] + R[3 * a + 2] * p[2] + t[a];
            lo[a] = dmin(lo[a], w);
            hi[a] = dmax(hi[a], w);
        }
    }
}

static inline int64_t ifloor(double x) {
    int64_t k = (int64_t)x;
    return k - (x < (double)k);
}
static inline int64_t iceil(double x) {
    int64_t k = (int64_t)x;
    return k + (x > (double)k);
}
/* First and last cube whose centre (k + 1/2) D lies in [lo, ...] and [..., hi]. */
static inline int64_t first_cube(double lo, double D) { return iceil(lo / D - 0.5); }
static inline int64_t last_cube(double hi, double D) { return ifloor(hi / D - 0.5); }

/* Set bits k0..k1 (grid-relative, inclusive) of one column; return how many were new. */
static inline int64_t set_run(uint64_t *col, int64_t k0, int64_t k1) {
    int64_t added = 0;
    int64_t w0 = k0 >> 6, w1 = k1 >> 6;
    for (int64_t w = w0; w <= w1; ++w) {
        int lo = (w == w0) ? (int)(k0 & 63) : 0;
        int hi = (w == w1) ? (int)(k1 & 63) : 63;
        uint64_t mask = (hi == 63 ? ~0ULL : ((1ULL << (hi + 1)) - 1ULL)) & (~0ULL << lo);
        uint64_t fresh = mask & ~col[w];
        added += __builtin_popcountll(fresh);
        col[w] |= mask;
    }
    return added;
}

/* Mark the run [z_lo, z_hi] (world z, already widened) of column (i, j). */
static inline int64_t mark(Grid *grid, int64_t i, int64_t j, double z_lo, double z_hi, double D,
                           int64_t *touched) {
    int64_t k0 = first_cube(z_lo, D), k1 = last_cube(z_hi, D);
    if (k0 < grid->k0) k0 = grid->k0;
    if (k1 > grid->k0 + grid->nk - 1) k1 = grid->k0 + grid->nk - 1;
    if (k1 < k0) return 0;
    *touched += k1 - k0 + 1;
    uint64_t *col = grid->bits + ((i - grid->i0) * grid->nj + (j - grid->j0)) * grid->words;
    return set_run(col, k0 - grid->k0, k1 - grid->k0);
}

static int64_t raster_sphere(const Geometry *g, int gi, const double *T, double D, Grid *grid,
                             int64_t *touched) {
    const double h = 0.5 * D, r = g->radius[gi], r2 = r * r;
    const double *c = T + 9;
    int64_t added = 0;
    int64_t ia = first_cube(c[0] - r - h, D), ib = last_cube(c[0] + r + h, D);
    int64_t ja = first_cube(c[1] - r - h, D), jb = last_cube(c[1] + r + h, D);
    for (int64_t i = ia; i <= ib; ++i) {
        double cx = (i + 0.5) * D;
        double dx = fabs(cx - c[0]) - h;
        dx = dx > 0 ? dx : 0;
        for (int64_t j = ja; j <= jb; ++j) {
            double cy = (j + 0.5) * D;
            double dy = fabs(cy - c[1]) - h;
            dy = dy > 0 ? dy : 0;
            double d2 = dx * dx + dy * dy;
            if (d2 > r2) continue;
            double s = sqrt(r2 - d2);
            added += mark(grid, i, j, c[2] - s - h, c[2] + s + h, D, touched);
        }
    }
    return added;
}

static int grow(void **p, size_t bytes) {
    void *q = realloc(*p, bytes);
    if (!q) return -1;
    *p = q;
    return 0;
}

static int scratch_reserve(Scratch *s, size_t halfspaces) {
    if (halfspaces <= s->cap) return 0;
    size_t cap = halfspaces * 2;
    if (grow((void **)&s->up, 3 * cap * sizeof(double)) || grow((void **)&s->down, 3 * cap * sizeof(double)) ||
        grow((void **)&s->flat, 3 * cap * sizeof(double)) ||
        grow((void **)&s->row_a, 2 * cap * sizeof(double)) || grow((void **)&s->row_c, 2 * cap * sizeof(double)))
        return -1;
    s->cap = cap;
    return 0;
}

/* Sort the half-space m.x <= off into the up / down / flat lists. */
static inline void push_halfspace(Scratch *s, size_t *nu, size_t *nd, size_t *nf,
                                  double mx, double my, double mz, double off) {
    const double eps = 1e-12 * (fabs(mx) + fabs(my) + fabs(mz));
    if (mz > eps) {
        double *q = s->up + 3 * (*nu)++;
        q[0] = off / mz; q[1] = mx / mz; q[2] = my / mz;
    } else if (mz < -eps) {
        double *q = s->down + 3 * (*nd)++;
        q[0] = off / mz; q[1] = mx / mz; q[2] = my / mz;
    } else {
        double *q = s->flat + 3 * (*nf)++;
        q[0] = off; q[1] = mx; q[2] = my;
    }
}

/* min over half-spaces of a_k - c_k cy; four running minima keep the pipeline full. The
   lower bounds are stored negated, so the same routine finds the highest of them. */
static inline double lowest(const double *a, const double *c, size_t n, double cy) {
    double m0 = INFINITY, m1 = INFINITY, m2 = INFINITY, m3 = INFINITY;
    size_t k = 0;
    for (; k + 4 <= n; k += 4) {
        m0 = dmin(m0, a[k] - c[k] * cy);
        m1 = dmin(m1, a[k + 1] - c[k + 1] * cy);
        m2 = dmin(m2, a[k + 2] - c[k + 2] * cy);
        m3 = dmin(m3, a[k + 3] - c[k + 3] * cy);
    }
    for (; k < n; ++k) m0 = dmin(m0, a[k] - c[k] * cy);
    return dmin(dmin(m0, m1), dmin(m2, m3));
}

/* Column range [*a, *b] of cubes whose centres lie in [lo, hi], clipped to [ia, ib]. */
static inline void column_range(double lo, double hi, double D, int64_t ia, int64_t ib, int64_t *a, int64_t *b) {
    *a = lo == -INFINITY ? ia : first_cube(lo, D);
    *b = hi == INFINITY ? ib : last_cube(hi, D);
    if (*a < ia) *a = ia;
    if (*b > ib) *b = ib;
}

static int64_t raster_polytope(const Geometry *g, int gi, const double *T, double D, Grid *grid,
                               Scratch *s, int64_t *touched) {
    const double h = 0.5 * D;
    const double *R = T, *t = T + 9;
    const int32_t v0 = g->vert_off[gi], nv = g->vert_off[gi + 1] - v0;
    const int32_t f0 = g->face_off[gi], nfaces = g->face_off[gi + 1] - f0;
    const int32_t e0 = g->edge_off[gi], nedges = g->edge_off[gi + 1] - e0;
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};

    for (int32_t v = 0; v < nv; ++v) {
        const double *p = g->verts + 3 * (v0 + v);
        double *w = s->wverts + 3 * v;
        for (int a = 0; a < 3; ++a) {
            w[a] = R[3 * a] * p[0] + R[3 * a + 1] * p[1] + R[3 * a + 2] * p[2] + t[a];
            lo[a] = dmin(lo[a], w[a]);
            hi[a] = dmax(hi[a], w[a]);
        }
    }
    for (int32_t f = 0; f < nfaces; ++f) {
        const double *q = g->faces + 4 * (f0 + f);
        double *n = s->wnorm + 3 * f;
        for (int a = 0; a < 3; ++a) n[a] = R[3 * a] * q[0] + R[3 * a + 1] * q[1] + R[3 * a + 2] * q[2];
    }
    size_t nu = 0, nd = 0, nf = 0;
    /* 1. P's own facets, widened by the cube's support h |n|_1. */
    for (int32_t f = 0; f < nfaces; ++f) {
        const double *q = g->faces + 4 * (f0 + f);
        const double *n = s->wnorm + 3 * f;
        double off = q[3] + n[0] * t[0] + n[1] * t[1] + n[2] * t[2]
                     + h * (fabs(n[0]) + fabs(n[1]) + fabs(n[2]));
        push_halfspace(s, &nu, &nd, &nf, n[0], n[1], n[2], off);
    }
    /* 2. The cube's faces, at P's extent (z goes to the column's first bounds below). */
    push_halfspace(s, &nu, &nd, &nf, 1, 0, 0, hi[0] + h);
    push_halfspace(s, &nu, &nd, &nf, -1, 0, 0, -(lo[0] - h));
    push_halfspace(s, &nu, &nd, &nf, 0, 1, 0, hi[1] + h);
    push_halfspace(s, &nu, &nd, &nf, 0, -1, 0, -(lo[1] - h));
    /* 3. Silhouette edges of P along each axis, swept along that axis. Those along z are
       vertical and bound the shadow of P + B; the others bound z. */
    for (int32_t e = 0; e < nedges; ++e) {
        const int32_t *q = g->edges + 4 * (e0 + e);
        const double *a = s->wverts + 3 * q[0], *b = s->wverts + 3 * q[1];
        const double *n1 = s->wnorm + 3 * q[2], *n2 = s->wnorm + 3 * q[3];
        double d[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
        for (int ax = 0; ax < 3; ++ax) {
            if (!(n1[ax] * n2[ax] < 0)) continue;
            double m[3];
            /* m = d x e_ax */
            if (ax == 0) { m[0] = 0; m[1] = d[2]; m[2] = -d[1]; }
            else if (ax == 1) { m[0] = -d[2]; m[1] = 0; m[2] = d[0]; }
            else { m[0] = d[1]; m[1] = -d[0]; m[2] = 0; }
            /* of +-m, the one inside the edge's normal cone, which is symmetric about n1 + n2 */
            if (m[0] * (n1[0] + n2[0]) + m[1] * (n1[1] + n2[1]) + m[2] * (n1[2] + n2[2]) < 0) {
                m[0] = -m[0]; m[1] = -m[1]; m[2] = -m[2];
            }
            double off = m[0] * a[0] + m[1] * a[1] + m[2] * a[2]
                         + h * (fabs(m[0]) + fabs(m[1]) + fabs(m[2]));
            push_halfspace(s, &nu, &nd, &nf, m[0], m[1], m[2], off);
        }
    }

    const double ztop = hi[2] + h, zbot = lo[2] - h;
    int64_t added = 0;
    const int64_t ia = first_cube(lo[0] - h, D), ib = last_cube(hi[0] + h, D);
    const int64_t ja = first_cube(lo[1] - h, D), jb = last_cube(hi[1] + h, D);
    if (ib < ia || jb < ja) return 0;

    for (int64_t i = ia; i <= ib; ++i) {
        const double cx = (i + 0.5) * D;
        /* The shadow of P + B on this row of columns is one interval of y, cut by every
           vertical plane B cx + C cy <= A. */
        double y_lo = -INFINITY, y_hi = INFINITY;
        int empty = 0;
        for (size_t k = 0; k < nf; ++k) {
            const double *q = s->flat + 3 * k;
            const double rest = q[0] - q[1] * cx, tiny = 1e-12 * (fabs(q[1]) + fabs(q[2]));
            if (q[2] > tiny) y_hi = dmin(y_hi, rest / q[2]);
            else if (q[2] < -tiny) y_lo = dmax(y_lo, rest / q[2]);
            else if (rest < 0) { empty = 1; break; }
        }
        if (empty || y_lo > y_hi) continue;
        int64_t j0, j1;
        column_range(y_lo, y_hi, D, ja, jb, &j0, &j1);
        /* along the row only cy varies: fold cx into each plane once */
        double *ua = s->row_a, *uc = s->row_c, *da = s->row_a + nu, *dc = s->row_c + nu;
        for (size_t k = 0; k < nu; ++k) {
            ua[k] = s->up[3 * k] - s->up[3 * k + 1] * cx;
            uc[k] = s->up[3 * k + 2];
        }
        for (size_t k = 0; k < nd; ++k) {  /* negated: z >= A - B cx - C cy  <=>  -z <= ... */
            da[k] = -(s->down[3 * k] - s->down[3 * k + 1] * cx);
            dc[k] = -s->down[3 * k + 2];
        }
        for (int64_t j = j0; j <= j1; ++j) {
            const double cy = (j + 0.5) * D;
            double z_hi = ztop, z_lo = zbot;
            z_hi = dmin(z_hi, lowest(ua, uc, nu, cy));
            z_lo = dmax(z_lo, -lowest(da, dc, nd, cy));
            if (z_lo <= z_hi) added += mark(grid, i, j, z_lo, z_hi, D, touched);
        }
    }
    return added;
}

/* Size the grid to the bounding box of all poses and clear it. */
static int grid_prepare(Grid *grid, const Geometry *g, const double *T, int64_t n_poses, double D) {
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (int64_t p = 0; p < n_poses; ++p) {
        for (int gi = 0; gi < g->n_geoms; ++gi) {
            double l[3], u[3];
            geom_extent(g, gi, T + 12 * (p * g->n_geoms + gi), l, u);
            for (int a = 0; a < 3; ++a) { lo[a] = dmin(lo[a], l[a]); hi[a] = dmax(hi[a], u[a]); }
        }
    }
    const double h = 0.5 * D;
    grid->i0 = first_cube(lo[0] - h, D) - 1;
    grid->j0 = first_cube(lo[1] - h, D) - 1;
    grid->k0 = first_cube(lo[2] - h, D) - 1;
    grid->ni = last_cube(hi[0] + h, D) + 2 - grid->i0;
    grid->nj = last_cube(hi[1] + h, D) + 2 - grid->j0;
    grid->nk = last_cube(hi[2] + h, D) + 2 - grid->k0;
    grid->words = (grid->nk + 63) / 64;
    size_t need = (size_t)(grid->ni * grid->nj * grid->words);
    if (need > grid->cap) {
        uint64_t *b = realloc(grid->bits, need * sizeof(uint64_t));
        if (!b) return -1;
        grid->bits = b;
        grid->cap = need;
    }
    memset(grid->bits, 0, need * sizeof(uint64_t));
    return 0;
}

/* Rasterise all poses of one motion into the grid; returns the number of occupied cubes. */
static int64_t sweep_one(const Geometry *g, const double *T, int64_t n_poses, double D, Grid *grid,
                         Scratch *s, int64_t *touched, int *err) {
    if (grid_prepare(grid, g, T, n_poses, D) < 0) { *err = 1; return 0; }
    int64_t count = 0;
    for (int64_t p = 0; p < n_poses; ++p) {
        for (int gi = 0; gi < g->n_geoms; ++gi) {
            const double *Tg = T + 12 * (p * g->n_geoms + gi);
            /* a part that has not moved since the last pose adds no cube (the base, or links
               before the first joint that moves) */
            if (p > 0 && memcmp(Tg, Tg - 12 * g->n_geoms, 12 * sizeof(double)) == 0) continue;
            if (g->kind[gi] == KIND_SPHERE) count += raster_sphere(g, gi, Tg, D, grid, touched);
            else count += raster_polytope(g, gi, Tg, D, grid, s, touched);
        }
    }
    return count;
}

static int scratch_init(Scratch *s, const Geometry *g) {
    int32_t vmax = 0, fmax = 0, emax = 0;
    for (int gi = 0; gi < g->n_geoms; ++gi) {
        int32_t nv = g->vert_off[gi + 1] - g->vert_off[gi];
        int32_t nf = g->face_off[gi + 1] - g->face_off[gi];
        int32_t ne = g->edge_off[gi + 1] - g->edge_off[gi];
        if (nv > vmax) vmax = nv;
        if (nf > fmax) fmax = nf;
        if (ne > emax) emax = ne;
    }
    memset(s, 0, sizeof(*s));
    s->wverts = malloc((size_t)(vmax + 1) * 3 * sizeof(double));
    s->wnorm = malloc((size_t)(fmax + 1) * 3 * sizeof(double));
    if (!s->wverts || !s->wnorm) return -1;
    /* at most F + 6 + 3E half-spaces in any one list */
    return scratch_reserve(s, (size_t)fmax + 6 + 3 * (size_t)emax + 1);
}

static void scratch_free(Scratch *s) {
    free(s->wverts); free(s->wnorm); free(s->up); free(s->down); free(s->flat);
    free(s->row_a); free(s->row_c);
}

/* ---- Python glue ------------------------------------------------------------------------- */

typedef struct {
    Py_buffer kind, radius, vert_off, verts, face_off, faces, edge_off, edges;
} GeomBuffers;

static void release_geom(GeomBuffers *b) {
    Py_buffer *all[] = {&b->kind, &b->radius, &b->vert_off, &b->verts,
                        &b->face_off, &b->faces, &b->edge_off, &b->edges};
    for (size_t i = 0; i < sizeof(all) / sizeof(all[0]); ++i)
        if (all[i]->obj) PyBuffer_Release(all[i]);
}

static int unpack_geom(PyObject *tuple, GeomBuffers *b, Geometry *g) {
    memset(b, 0, sizeof(*b));
    if (!PyArg_ParseTuple(tuple, "y*y*y*y*y*y*y*y*;geometry must be an 8-tuple of buffers",
                          &b->kind, &b->radius, &b->vert_off, &b->verts,
                          &b->face_off, &b->faces, &b->edge_off, &b->edges))
        return -1;
    g->n_geoms = (int32_t)(b->kind.len / sizeof(int32_t));
    if ((Py_ssize_t)(g->n_geoms * sizeof(double)) != b->radius.len ||
        (Py_ssize_t)((g->n_geoms + 1) * sizeof(int32_t)) != b->vert_off.len ||
        (Py_ssize_t)((g->n_geoms + 1) * sizeof(int32_t)) != b->face_off.len ||
        (Py_ssize_t)((g->n_geoms + 1) * sizeof(int32_t)) != b->edge_off.len) {
        PyErr_SetString(PyExc_ValueError, "inconsistent geometry buffers");
        release_geom(b);
        return -1;
    }
    g->kind = b->kind.buf; g->radius = b->radius.buf;
    g->vert_off = b->vert_off.buf; g->verts = b->verts.buf;
    g->face_off = b->face_off.buf; g->faces = b->faces.buf;
    g->edge_off = b->edge_off.buf; g->edges = b->edges.buf;
    return 0;
}

/*
 * sweep_counts(geometry, placements, n_motions, n_poses, resolution, counts, touched)
 *   placements: float64 (n_motions, n_poses, G, 12), rows [R (row-major) | t]
 *   counts, touched: writable int64 (n_motions,): occupied cubes; cube runs written
 */
static PyObject *py_sweep_counts(PyObject *self, PyObject *args) {
    PyObject *geom_tuple;
    Py_buffer place, counts, touched;
    Py_ssize_t n_motions, n_poses;
    double D;
    if (!PyArg_ParseTuple(args, "Oy*nndw*w*", &geom_tuple, &place, &n_motions, &n_poses, &D,
                          &counts, &touched))
        return NULL;
    GeomBuffers gb;
    Geometry g;
    PyObject *result = NULL;
    if (unpack_geom(geom_tuple, &gb, &g) < 0) goto done_buffers;
    if (place.len != (Py_ssize_t)(n_motions * n_poses * g.n_geoms * 12 * sizeof(double)) ||
        counts.len != (Py_ssize_t)(n_motions * sizeof(int64_t)) ||
        touched.len != (Py_ssize_t)(n_motions * sizeof(int64_t)) || !(D > 0)) {
        PyErr_SetString(PyExc_ValueError, "placements or outputs have the wrong size");
        goto done_geom;
    }
    int err = 0;
    Scratch s;
    Grid grid = {0};
    Py_BEGIN_ALLOW_THREADS
    if (scratch_init(&s, &g) < 0) err = 1;
    const double *T = place.buf;
    int64_t *out = counts.buf, *tch = touched.buf;
    for (Py_ssize_t m = 0; m < n_motions && !err; ++m) {
        tch[m] = 0;
        out[m] = sweep_one(&g, T + (size_t)m * n_poses * g.n_geoms * 12, n_poses, D, &grid, &s,
                           &tch[m], &err);
    }
    scratch_free(&s);
    free(grid.bits);
    Py_END_ALLOW_THREADS
    if (err) { PyErr_NoMemory(); goto done_geom; }
    result = Py_NewRef(Py_None);
done_geom:
    release_geom(&gb);
done_buffers:
    PyBuffer_Release(&place);
    PyBuffer_Release(&counts);
    PyBuffer_Release(&touched);
    return result;
}

/*
 * sweep_grid(geometry, placements, n_poses, resolution) -> (origin (i0, j0, k0), shape (ni, nj, nk), words, bytes)
 *   The bitmap of one motion: for column (i, j), word w, bit b is cube (i0 + i, j0 + j, k0 + 64 w + b).
 */
static PyObject *py_sweep_grid(PyObject *self, PyObject *args) {
    PyObject *geom_tuple;
    Py_buffer place;
    Py_ssize_t n_poses;
    double D;
    if (!PyArg_ParseTuple(args, "Oy*nd", &geom_tuple, &place, &n_poses, &D)) return NULL;
    GeomBuffers gb;
    Geometry g;
    PyObject *result = NULL;
    if (unpack_geom(geom_tuple, &gb, &g) < 0) goto done_buffers;
    if (place.len != (Py_ssize_t)(n_poses * g.n_geoms * 12 * sizeof(double)) || !(D > 0)) {
        PyErr_SetString(PyExc_ValueError, "placements have the wrong size");
        goto done_geom;
    }
    int err = 0;
    int64_t touched = 0, count = 0;
    Scratch s;
    Grid grid = {0};
    Py_BEGIN_ALLOW_THREADS
    if (scratch_init(&s, &g) < 0) err = 1;
    else count = sweep_one(&g, place.buf, n_poses, D, &grid, &s, &touched, &err);
    scratch_free(&s);
    Py_END_ALLOW_THREADS
    if (err) { free(grid.bits); PyErr_NoMemory(); goto done_geom; }
    PyObject *bytes = PyBytes_FromStringAndSize((const char *)grid.bits,
                                                (Py_ssize_t)(grid.ni * grid.nj * grid.words * 8));
    free(grid.bits);
    if (!bytes) goto done_geom;
    result = Py_BuildValue("(LLL)(LLL)LNL", (long long)grid.i0, (long long)grid.j0, (long long)grid.k0,
                           (long long)grid.ni, (long long)grid.nj, (long long)grid.nk,
                           (long long)grid.words, bytes, (long long)count);
done_geom:
    release_geom(&gb);
done_buffers:
    PyBuffer_Release(&place);
    return result;
}

#ifndef SV_MODULE
#define SV_MODULE _voxel
#endif
#include "_native.h"

static PyMethodDef methods[] = {
    {"cpu_level", py_cpu_level, METH_NOARGS, "The CPU's x86-64 level: 1, 3, 4 (0: not x86-64)."},
    {"sweep_counts", py_sweep_counts, METH_VARARGS, "Occupied-cube counts of many motions."},
    {"sweep_grid", py_sweep_grid, METH_VARARGS, "Occupancy bitmap of one motion."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, SV_STR(SV_MODULE),
                                    "Column rasteriser for swept-volume labels.", -1, methods};

PyMODINIT_FUNC SV_CAT(PyInit_, SV_MODULE)(void) { return PyModule_Create(&module); }
