/*
 * The broad phase of collision checking: which geometry pairs may touch, for many
 * configurations at once.
 *
 * For each configuration q the kernel replays the kinematic chain (as robots/kinematics.py
 * does: oMi = oM_parent(i) . M_i . exp(q_i S_i)), places every body (each robot collision
 * geometry on its joint, each obstacle fixed to the world) and tests every candidate pair
 * of bodies with bounding volumes that contain the geometry:
 *
 *  - a body is an oriented box (its geometry's local axis-aligned bounding box, carried by
 *    the geometry's placement) or a sphere (centre and radius, for sphere geometries);
 *  - first the two bodies' world axis-aligned boxes are compared (six comparisons), then,
 *    if they overlap, the exact test of the two volumes: the separating-axis test of two
 *    oriented boxes (15 axes), the distance from a sphere's centre to a box, or the
 *    distance between two centres.
 *
 * Every half extent and radius is widened by a small margin (given by the caller), so a
 * pair whose geometries touch, even up to the rounding of a different evaluation order of
 * the same placements, is always reported; a pair not reported cannot collide. The narrow
 * phase (Coal, through Pinocchio) runs on the reported pairs only.
 *
 * Model data arrive as two flat buffers (see planning/broadphase.py for the packing): one
 * of int32, one of float64. The module uses only the CPython buffer protocol, so it builds
 * without numpy's headers, and it releases the GIL while it works.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* int32 header: n_joints, n_bodies, n_pairs, dof, then per joint (parent, revolute,
   coordinate), per body (joint, sphere), per pair (a, b).
   float64: per joint R (9, row-major), t (3), axis (3); per body R (9), t (3),
   centre (3), half (3), radius (1). */
enum { JI = 3, JF = 15, BI = 2, BF = 19 };

typedef struct {
    int32_t n_joints, n_bodies, n_pairs, dof;
    const int32_t *joint_i, *body_i, *pair;
    const double *joint_f, *body_f;
} Model;

static int model_check(const Py_buffer *ib, const Py_buffer *fb, Model *m) {
    const int32_t *iv = ib->buf;
    if (ib->len < 4 * (Py_ssize_t)sizeof(int32_t)) return -1;
    m->n_joints = iv[0];
    m->n_bodies = iv[1];
    m->n_pairs = iv[2];
    m->dof = iv[3];
    if (m->n_joints < 0 || m->n_bodies < 0 || m->n_pairs < 0 || m->dof < 0) return -1;
    Py_ssize_t ni = 4 + (Py_ssize_t)m->n_joints * JI + (Py_ssize_t)m->n_bodies * BI
                    + (Py_ssize_t)m->n_pairs * 2;
    Py_ssize_t nf = (Py_ssize_t)m->n_joints * JF + (Py_ssize_t)m->n_bodies * BF;
    if (ib->len != ni * (Py_ssize_t)sizeof(int32_t) || fb->len != nf * (Py_ssize_t)sizeof(double))
        return -1;
    m->joint_i = iv + 4;
    m->body_i = m->joint_i + m->n_joints * JI;
    m->pair = m->body_i + m->n_bodies * BI;
    m->joint_f = fb->buf;
    m->body_f = m->joint_f + m->n_joints * JF;
    for (int j = 0; j < m->n_joints; j++) {
        int parent = m->joint_i[j * JI], coord = m->joint_i[j * JI + 2];
        if (parent < 0 || parent > j || coord < 0 || coord >= m->dof) return -1;
    }
    for (int b = 0; b < m->n_bodies; b++) {
        int joint = m->body_i[b * BI];
        if (joint < 0 || joint > m->n_joints) return -1;
    }
    for (int k = 0; k < 2 * m->n_pairs; k++)
        if (m->pair[k] < 0 || m->pair[k] >= m->n_bodies) return -1;
    return 0;
}

/* The model's buffers checked and unpacked into m; -1 and a ValueError if malformed. */
static int model_unpack(const Py_buffer *ib, const Py_buffer *fb, Model *m) {
    if (model_check(ib, fb, m) == 0) return 0;
    PyErr_SetString(PyExc_ValueError, "malformed broad-phase model buffers");
    return -1;
}

/* c = a b for row-major 3 x 3 matrices */
static inline void mul3(const double *a, const double *b, double *c) {
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            c[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
}

/* y = a v */
static inline void mulv3(const double *a, const double *v, double *y) {
    for (int i = 0; i < 3; i++) y[i] = a[3 * i] * v[0] + a[3 * i + 1] * v[1] + a[3 * i + 2] * v[2];
}

/* Rotation about the unit axis k by theta: I + sin K + (1 - cos) K^2 */
static void axis_rotation(const double *k, double theta, double *r) {
    double s = sin(theta), c1 = 1.0 - cos(theta);
    double x = k[0], y = k[1], z = k[2];
    r[0] = 1.0 - c1 * (y * y + z * z);
    r[1] = -s * z + c1 * x * y;
    r[2] = s * y + c1 * x * z;
    r[3] = s * z + c1 * x * y;
    r[4] = 1.0 - c1 * (x * x + z * z);
    r[5] = -s * x + c1 * y * z;
    r[6] = -s * y + c1 * x * z;
    r[7] = s * x + c1 * y * z;
    r[8] = 1.0 - c1 * (x * x + y * y);
}

/* World placement of every joint frame (index 0 is the world) for one configuration. */
static void joint_frames(const Model *m, const double *q, double *jr, double *jt) {
    static const double eye[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    memcpy(jr, eye, sizeof eye);
    jt[0] = jt[1] = jt[2] = 0.0;
    for (int j = 0; j < m->n_joints; j++) {
        const int32_t *ji = m->joint_i + j * JI;
        const double *jf = m->joint_f + j * JF;
        const double *pr = jr + 9 * ji[0], *pt = jt + 3 * ji[0];
        double *r = jr + 9 * (j + 1), *t = jt + 3 * (j + 1);
        double placed[9], off[3];
        mul3(pr, jf, placed);
        mulv3(pr, jf + 9, off);
        for (int i = 0; i < 3; i++) t[i] = pt[i] + off[i];
        double value = q[ji[2]];
        if (ji[1]) {
            double turn[9];
            axis_rotation(jf + 12, value, turn);
            mul3(placed, turn, r);
        } else {
            memcpy(r, placed, sizeof placed);
            double ax[3];
            mulv3(r, jf + 12, ax);
            for (int i = 0; i < 3; i++) t[i] += ax[i] * value;
        }
    }
}

/* World oriented box (axes = columns of r, centre c, half extents h, already widened) or
   sphere (c, radius h[0]) of each body, and its world axis-aligned half extents e. */
typedef struct {
    double r[9], c[3], h[3], e[3];
    int sphere;
} Body;

static void place_bodies(const Model *m, const double *jr, const double *jt, double margin,
                         Body *out) {
    for (int b = 0; b < m->n_bodies; b++) {
        const int32_t *bi = m->body_i + b * BI;
        const double *bf = m->body_f + b * BF;
        const double *pr = jr + 9 * bi[0], *pt = jt + 3 * bi[0];
        Body *o = out + b;
        double mount_t[3], local_c[3];
        mul3(pr, bf, o->r);
        mulv3(pr, bf + 9, mount_t);
        mulv3(o->r, bf + 12, local_c);
        for (int i = 0; i < 3; i++) o->c[i] = pt[i] + mount_t[i] + local_c[i];
        o->sphere = bi[1];
        if (o->sphere) {
            double rad = bf[18] + margin;
            o->h[0] = o->h[1] = o->h[2] = rad;
            o->e[0] = o->e[1] = o->e[2] = rad;
        } else {
            for (int i = 0; i < 3; i++) o->h[i] = bf[15 + i] + margin;
            for (int i = 0; i < 3; i++)
                o->e[i] = fabs(o->r[3 * i]) * o->h[0] + fabs(o->r[3 * i + 1]) * o->h[1]
                          + fabs(o->r[3 * i + 2]) * o->h[2];
        }
    }
}

/* Separating-axis test of two oriented boxes (Gottschalk, Lin, Manocha 1996): 1 if they
   overlap. The products of parallel axes get a small epsilon, so that a separating axis
   found from nearly parallel edges (a cross product close to zero) is not trusted. */
static int obb_overlap(const Body *a, const Body *b) {
    const double eps = 1e-9;
    double R[3][3], AR[3][3], t[3], d[3];
    for (int i = 0; i < 3; i++) d[i] = b->c[i] - a->c[i];
    for (int i = 0; i < 3; i++) {
        /* a's axis i is column i of a->r */
        t[i] = a->r[i] * d[0] + a->r[3 + i] * d[1] + a->r[6 + i] * d[2];
        for (int j = 0; j < 3; j++) {
            R[i][j] = a->r[i] * b->r[j] + a->r[3 + i] * b->r[3 + j] + a->r[6 + i] * b->r[6 + j];
            AR[i][j] = fabs(R[i][j]) + eps;
        }
    }
    const double *ha = a->h, *hb = b->h;
    for (int i = 0; i < 3; i++)
        if (fabs(t[i]) > ha[i] + hb[0] * AR[i][0] + hb[1] * AR[i][1] + hb[2] * AR[i][2]) return 0;
    for (int j = 0; j < 3; j++) {
        double tj = t[0] * R[0][j] + t[1] * R[1][j] + t[2] * R[2][j];
        if (fabs(tj) > hb[j] + ha[0] * AR[0][j] + ha[1] * AR[1][j] + ha[2] * AR[2][j]) return 0;
    }
    for (int i = 0; i < 3; i++) {
        int i1 = (i + 1) % 3, i2 = (i + 2) % 3;
        for (int j = 0; j < 3; j++) {
            int j1 = (j + 1) % 3, j2 = (j + 2) % 3;
            double ra = ha[i1] * AR[i2][j] + ha[i2] * AR[i1][j];
            double rb = hb[j1] * AR[i][j2] + hb[j2] * AR[i][j1];
            double tl = t[i2] * R[i1][j] - t[i1] * R[i2][j];
            if (fabs(tl) > ra + rb) return 0;
        }
    }
    return 1;
}

/* 1 if the sphere s meets the oriented box b */
static int sphere_box_overlap(const Body *s, const Body *b) {
    double d[3], dist2 = 0.0;
    for (int i = 0; i < 3; i++) d[i] = s->c[i] - b->c[i];
    for (int i = 0; i < 3; i++) {
        double u = b->r[i] * d[0] + b->r[3 + i] * d[1] + b->r[6 + i] * d[2];
        double out = fabs(u) - b->h[i];
        if (out > 0.0) dist2 += out * out;
    }
    return dist2 <= s->h[0] * s->h[0];
}

static int pair_overlap(const Body *a, const Body *b) {
    for (int i = 0; i < 3; i++)
        if (fabs(a->c[i] - b->c[i]) > a->e[i] + b->e[i]) return 0;
    if (a->sphere && b->sphere) {
        double d2 = 0.0, rr = a->h[0] + b->h[0];
        for (int i = 0; i < 3; i++) d2 += (a->c[i] - b->c[i]) * (a->c[i] - b->c[i]);
        return d2 <= rr * rr;
    }
    if (a->sphere) return sphere_box_overlap(a, b);
    if (b->sphere) return sphere_box_overlap(b, a);
    return obb_overlap(a, b);
}

/* Scratch for one state: joint rotations jr (9 per frame), translations jt (3 per frame)
   and the placed bodies. */
typedef struct {
    double *jr, *jt;
    Body *bodies;
} Scratch;

/* 0, or -1 and a MemoryError. */
static int scratch_alloc(const Model *m, Scratch *s) {
    const size_t frames = (size_t)m->n_joints + 1;
    s->jr = malloc(sizeof(double) * 12 * frames);
    s->bodies = malloc(sizeof(Body) * (m->n_bodies ? m->n_bodies : 1));
    if (!s->jr || !s->bodies) {
        free(s->jr);
        free(s->bodies);
        PyErr_NoMemory();
        return -1;
    }
    s->jt = s->jr + 9 * frames;
    return 0;
}

static void scratch_free(Scratch *s) {
    free(s->jr);
    free(s->bodies);
}

/*
 * candidates(ints, floats, q, n, margin, flags) -> total
 *   q: (n, dof) float64; flags: (n, n_pairs) uint8, written: 1 where the pair's bounding
 *   volumes overlap. Returns the number of flags set.
 */
static PyObject *py_candidates(PyObject *self, PyObject *args) {
    (void)self;
    Py_buffer ib, fb, qb, out;
    Py_ssize_t n;
    double margin;
    if (!PyArg_ParseTuple(args, "y*y*y*ndw*", &ib, &fb, &qb, &n, &margin, &out)) return NULL;
    PyObject *result = NULL;
    Model m;
    if (model_unpack(&ib, &fb, &m) < 0) goto done;
    if (n < 0 || qb.len != n * m.dof * (Py_ssize_t)sizeof(double)
        || out.len != n * (Py_ssize_t)m.n_pairs || !(margin >= 0.0)) {
        PyErr_SetString(PyExc_ValueError, "configurations or flags have the wrong size");
        goto done;
    }
    Scratch w;
    if (scratch_alloc(&m, &w) < 0) goto done;
    double *jr = w.jr, *jt = w.jt;
    Body *bodies = w.bodies;
    long long total = 0;
    const double *q = qb.buf;
    uint8_t *flags = out.buf;
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t s = 0; s < n; s++) {
        joint_frames(&m, q + s * m.dof, jr, jt);
        place_bodies(&m, jr, jt, margin, bodies);
        uint8_t *f = flags + s * m.n_pairs;
        for (int k = 0; k < m.n_pairs; k++) {
            f[k] = (uint8_t)pair_overlap(bodies + m.pair[2 * k], bodies + m.pair[2 * k + 1]);
            total += f[k];
        }
    }
    Py_END_ALLOW_THREADS
    scratch_free(&w);
    result = PyLong_FromLongLong(total);
done:
    PyBuffer_Release(&ib);
    PyBuffer_Release(&fb);
    PyBuffer_Release(&qb);
    PyBuffer_Release(&out);
    return result;
}

/*
 * candidate_lists(ints, floats, q, n, margin, counts, pairs) -> states with candidates
 *   q: (n, dof) float64; counts: (n,) int32, written: how many pairs of each state may
 *   touch; pairs: (n, n_pairs) int32, row s starts with those pairs' indices. Returns how
 *   many states have any.
 */
static PyObject *py_lists(PyObject *self, PyObject *args) {
    (void)self;
    Py_buffer ib, fb, qb, cb, pb;
    Py_ssize_t n;
    double margin;
    if (!PyArg_ParseTuple(args, "y*y*y*ndw*w*", &ib, &fb, &qb, &n, &margin, &cb, &pb)) return NULL;
    PyObject *result = NULL;
    Model m;
    if (model_unpack(&ib, &fb, &m) < 0) goto done;
    if (n < 0 || qb.len != n * m.dof * (Py_ssize_t)sizeof(double)
        || cb.len != n * (Py_ssize_t)sizeof(int32_t)
        || pb.len != n * (Py_ssize_t)m.n_pairs * (Py_ssize_t)sizeof(int32_t) || !(margin >= 0.0)) {
        PyErr_SetString(PyExc_ValueError, "configurations, counts or pairs have the wrong size");
        goto done;
    }
    Scratch w;
    if (scratch_alloc(&m, &w) < 0) goto done;
    double *jr = w.jr, *jt = w.jt;
    Body *bodies = w.bodies;
    long long busy = 0;
    const double *q = qb.buf;
    int32_t *counts = cb.buf, *pairs = pb.buf;
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t s = 0; s < n; s++) {
        joint_frames(&m, q + s * m.dof, jr, jt);
        place_bodies(&m, jr, jt, margin, bodies);
        int32_t *row = pairs + s * m.n_pairs, count = 0;
        for (int k = 0; k < m.n_pairs; k++)
            if (pair_overlap(bodies + m.pair[2 * k], bodies + m.pair[2 * k + 1])) row[count++] = k;
        counts[s] = count;
        busy += count > 0;
    }
    Py_END_ALLOW_THREADS
    scratch_free(&w);
    result = PyLong_FromLongLong(busy);
done:
    PyBuffer_Release(&ib);
    PyBuffer_Release(&fb);
    PyBuffer_Release(&qb);
    PyBuffer_Release(&cb);
    PyBuffer_Release(&pb);
    return result;
}

/*
 * first_candidates(ints, floats, q, margin, pairs) -> count
 *   One configuration q (dof,): writes the indices of the pairs whose bounding volumes
 *   overlap into pairs (int32, n_pairs) and returns how many there are.
 */
static PyObject *py_first(PyObject *self, PyObject *args) {
    (void)self;
    Py_buffer ib, fb, qb, out;
    double margin;
    if (!PyArg_ParseTuple(args, "y*y*y*dw*", &ib, &fb, &qb, &margin, &out)) return NULL;
    PyObject *result = NULL;
    Model m;
    if (model_unpack(&ib, &fb, &m) < 0) goto done;
    if (qb.len != m.dof * (Py_ssize_t)sizeof(double)
        || out.len != (Py_ssize_t)m.n_pairs * (Py_ssize_t)sizeof(int32_t) || !(margin >= 0.0)) {
        PyErr_SetString(PyExc_ValueError, "configuration or pair buffer has the wrong size");
        goto done;
    }
    /* small models on the stack: this is the per-state call of planning */
    double jbuf[12 * 64];
    Body bbuf[256];
    Scratch w = {jbuf, jbuf + 9 * ((size_t)m.n_joints + 1), bbuf};
    const int heap = m.n_joints + 1 > 64 || m.n_bodies > 256;
    if (heap && scratch_alloc(&m, &w) < 0) goto done;
    double *jr = w.jr, *jt = w.jt;
    Body *bodies = w.bodies;
    joint_frames(&m, qb.buf, jr, jt);
    place_bodies(&m, jr, jt, margin, bodies);
    int32_t *idx = out.buf;
    long count = 0;
    for (int k = 0; k < m.n_pairs; k++)
        if (pair_overlap(bodies + m.pair[2 * k], bodies + m.pair[2 * k + 1])) idx[count++] = k;
    if (heap) scratch_free(&w);
    result = PyLong_FromLong(count);
done:
    PyBuffer_Release(&ib);
    PyBuffer_Release(&fb);
    PyBuffer_Release(&qb);
    PyBuffer_Release(&out);
    return result;
}

#ifndef SV_MODULE
#define SV_MODULE _collide
#endif
#include "_native.h"

static PyMethodDef methods[] = {
    {"cpu_level", py_cpu_level, METH_NOARGS, "The CPU's x86-64 level: 1, 3, 4 (0: not x86-64)."},
    {"candidates", py_candidates, METH_VARARGS, "Broad-phase flags of many configurations."},
    {"candidate_lists", py_lists, METH_VARARGS, "Broad-phase pair lists of many configurations."},
    {"first_candidates", py_first, METH_VARARGS, "Broad-phase pair indices of one configuration."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, SV_STR(SV_MODULE),
                                    "Broad phase of collision checking.", -1, methods};

PyMODINIT_FUNC SV_CAT(PyInit_, SV_MODULE)(void) { return PyModule_Create(&module); }
