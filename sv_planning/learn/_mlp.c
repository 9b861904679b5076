/*
 * Forward pass of a ReLU MLP for a few rows at a time.
 *
 * numpy spends about a microsecond per operation whatever the size, so a handful of rows
 * through a few layers costs tens of microseconds in overhead alone; these loops do the
 * arithmetic in one call. Large batches still go through numpy's BLAS.
 *
 * For so few rows a layer costs what it takes to stream its weights through the core, so
 * the loops read as few bytes as they can:
 * - the first layer's weights are float32 (they fold in the input normalisation), the
 *   others are float16 (half the bytes; a paper-size network's 2.6 MB of float32 weights do
 *   not fit a 2 MB L2 cache, its 1.3 MB of float16 weights do), accumulated in float32;
 * - rows go through in groups of GROUP, and an input that is zero in every row of the group
 *   (a ReLU leaves about half of them at zero) is skipped, weight row and all;
 * - each block of VW * VB outputs accumulates in registers while the weight rows stream
 *   past once.
 * Skipping a zero changes no bit of the result: the sums run over the inputs in order.
 *
 * Unlike the labeler's kernel, this file is built with -ffp-contract=fast: each
 * multiply-add is one fused instruction where the CPU has FMA (a quarter to a third less
 * time); the results differ from an FMA-less build in the last bits of float32.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stdint.h>
#include <stdlib.h>
#include <math.h>
#include <string.h>
#if defined(__AVX512F__) || defined(__F16C__) || defined(__AVX2__)
#include <immintrin.h>
#endif
#ifndef SV_MODULE
#define SV_MODULE _mlp
#endif
#include "_native.h"

/* Vectors of VW floats, the machine's widest, and VB of them per block of outputs:
   GROUP * VB accumulators and VB loaded weight vectors must fit the registers (32 with
   AVX-512, 16 with AVX2 or SSE). */
#define GROUP 2
/* Pairs per pass through the layers in predict (a multiple of GROUP rows either way). */
#define BLOCK 8
#if defined(__AVX512F__)
#define VW 16
#define VB 8
#elif defined(__AVX2__)
#define VW 8
#define VB 4
#else
#define VW 4
#define VB 4
#endif
typedef float vf __attribute__((vector_size(VW * 4)));
typedef float vfu __attribute__((vector_size(VW * 4), aligned(4)));
typedef int32_t vi __attribute__((vector_size(VW * 4)));

static inline vf load_f32(const float *p) { return *(const vfu *)p; }

/* The later layers' weights are float16 where the CPU converts them in hardware (VW of
   them in one instruction); elsewhere the same float16-rounded values come as float32,
   which gives bit-identical results. */
#if defined(__AVX512F__)
typedef _Float16 wt;
static inline vf load_w(const wt *p) {
    return (vf)_mm512_cvtph_ps(_mm256_loadu_si256((const __m256i *)p));
}
#elif defined(__AVX2__) && defined(__F16C__)
typedef _Float16 wt;
static inline vf load_w(const wt *p) { return (vf)_mm256_cvtph_ps(_mm_loadu_si128((const __m128i *)p)); }
#else
typedef float wt;
#define load_w load_f32
#endif

/* One layer, g = h W + B (then ReLU if relu), for `rows` rows `widest` floats apart, with W
   (in, on) row-major of element type T; nz is scratch of `in` ints. */
#define DEFINE_LAYER(NAME, T, LOAD)                                                                \
    static void NAME(const T *W, const float *B, int32_t in, int32_t on, const float *h,           \
                     float *g, Py_ssize_t widest, Py_ssize_t rows, int relu, int32_t *nz,          \
                     const float *zero) {                                                          \
        for (Py_ssize_t r0 = 0; r0 < rows; r0 += GROUP) {                                          \
            const float *hr[GROUP];                                                                \
            for (int r = 0; r < GROUP; ++r) hr[r] = r0 + r < rows ? h + (r0 + r) * widest : zero;  \
            int32_t nnz = 0;                                                                       \
            for (int32_t i = 0; i < in; ++i) { /* branch-free: which inputs are zero is data */  \
                int any = 0;                                                                       \
                for (int r = 0; r < GROUP; ++r) any |= hr[r][i] != 0.0f;                           \
                nz[nnz] = i;                                                                       \
                nnz += any;                                                                        \
            }                                                                                      \
            int32_t j = 0;                                                                         \
            for (; j + VW * VB <= on; j += VW * VB) {                                              \
                vf acc[GROUP][VB];                                                                 \
                for (int v = 0; v < VB; ++v)                                                       \
                    for (int r = 0; r < GROUP; ++r) acc[r][v] = load_f32(B + j + VW * v);          \
                for (int32_t k = 0; k < nnz; ++k) {                                                \
                    const T *w = W + (size_t)nz[k] * on + j;                                       \
                    vf wv[VB];                                                                     \
                    for (int v = 0; v < VB; ++v) wv[v] = LOAD(w + VW * v);                         \
                    for (int r = 0; r < GROUP; ++r) {                                              \
                        const float a = hr[r][nz[k]];                                              \
                        for (int v = 0; v < VB; ++v) acc[r][v] += a * wv[v];                       \
                    }                                                                              \
                }                                                                                  \
                for (int r = 0; r < GROUP && r0 + r < rows; ++r)                                   \
                    for (int v = 0; v < VB; ++v) {                                                 \
                        vf x = acc[r][v];                                                          \
                        if (relu) x = (vf)((x > (vf){0}) & (vi)x);                                 \
                        *(vfu *)(g + (r0 + r) * widest + j + VW * v) = x;                          \
                    }                                                                              \
            }                                                                                      \
            for (; j + VW <= on; j += VW) { /* the rest, one vector at a time */                 \
                vf acc[GROUP];                                                                     \
                for (int r = 0; r < GROUP; ++r) acc[r] = load_f32(B + j);                          \
                for (int32_t k = 0; k < nnz; ++k) {                                                \
                    const vf wv = LOAD(W + (size_t)nz[k] * on + j);                                \
                    for (int r = 0; r < GROUP; ++r) acc[r] += hr[r][nz[k]] * wv;                   \
                }                                                                                  \
                for (int r = 0; r < GROUP && r0 + r < rows; ++r) {                                 \
                    vf x = acc[r];                                                                 \
                    if (relu) x = (vf)((x > (vf){0}) & (vi)x);                                     \
                    *(vfu *)(g + (r0 + r) * widest + j) = x;                                       \
                }                                                                                  \
            }                                                                                      \
            for (; j < on; ++j)                                                                    \
                for (int r = 0; r < GROUP && r0 + r < rows; ++r) {                                 \
                    float s = B[j];                                                                \
                    for (int32_t k = 0; k < nnz; ++k)                                              \
                        s += hr[r][nz[k]] * (float)W[(size_t)nz[k] * on + j];                      \
                    g[(r0 + r) * widest + j] = relu && !(s > 0.0f) ? 0.0f : s;                     \
                }                                                                                  \
        }                                                                                          \
    }

DEFINE_LAYER(layer_f32, float, load_f32)
DEFINE_LAYER(layer_w, wt, load_w)

/* Run `rows` rows (each `widest` floats apart in h) through the layers: the first with
   float32 weights W1, the others with float16 weights Wh; h and g are scratch of
   rows * widest floats, zero of widest floats, all zero; returns the buffer holding the
   outputs (column 0), or NULL when out of memory. */
static float *run_layers(const int32_t *d, Py_ssize_t layers, Py_ssize_t widest, const float *W1,
                         const wt *Wh, const float *B, float *h, float *g,
                         const float *zero, Py_ssize_t rows) {
    int32_t *nz = malloc((size_t)widest * sizeof(int32_t));
    if (!nz) return NULL;
    for (Py_ssize_t l = 0; l < layers; ++l) {
        const int relu = l + 1 < layers;
        if (l == 0) {
            layer_f32(W1, B, d[0], d[1], h, g, widest, rows, relu, nz, zero);
        } else {
            layer_w(Wh, B, d[l], d[l + 1], h, g, widest, rows, relu, nz, zero);
            Wh += (size_t)d[l] * d[l + 1];
        }
        B += d[l + 1];
        float *t = h; h = g; g = t;
    }
    free(nz);
    return h;
}

/* Check the buffers against the layer sizes; 0 and a ValueError if they do not match. */
static int check_sizes(const int32_t *d, Py_ssize_t layers, const Py_buffer *w1,
                       const Py_buffer *wh, const Py_buffer *b, const char *what,
                       Py_ssize_t *widest, int one_output) {
    Py_ssize_t nh = 0, nb = 0;
    *widest = 0;
    for (Py_ssize_t l = 0; l <= layers && layers >= 1; ++l) if (d[l] > *widest) *widest = d[l];
    for (Py_ssize_t l = 1; l < layers; ++l) nh += (Py_ssize_t)d[l] * d[l + 1];
    for (Py_ssize_t l = 0; l < layers; ++l) nb += d[l + 1];
    if (layers < 1 || d[0] < 1 || (one_output && d[layers] != 1) ||
        w1->len != (Py_ssize_t)d[0] * d[1] * (Py_ssize_t)sizeof(float) ||
        wh->len != nh * (Py_ssize_t)sizeof(wt) || b->len != nb * (Py_ssize_t)sizeof(float)) {
        PyErr_Format(PyExc_ValueError, "%s: buffers do not match the layer sizes", what);
        return 0;
    }
    return 1;
}

/* Scratch for `rows` rows: two activation buffers and a zero row, in one block. */
static float *scratch(Py_ssize_t widest, Py_ssize_t rows) {
    float *buf = calloc((2 * (size_t)(rows ? rows : 1) + 1) * (size_t)widest + 16, sizeof(float));
    if (!buf) PyErr_NoMemory();
    return buf;
}

/* forward(dims int32 (L+1,), first-layer weights float32, other weights float16, biases
           float32, x float32 (n, dims[0]), out float32 (n,)) */
static PyObject *py_forward(PyObject *self, PyObject *args) {
    Py_buffer dims, w1, wh, b, x, out;
    if (!PyArg_ParseTuple(args, "y*y*y*y*y*w*", &dims, &w1, &wh, &b, &x, &out)) return NULL;
    PyObject *result = NULL;
    const int32_t *d = dims.buf;
    Py_ssize_t layers = dims.len / (Py_ssize_t)sizeof(int32_t) - 1, widest;
    if (!check_sizes(d, layers, &w1, &wh, &b, "forward", &widest, 1)) goto done;
    Py_ssize_t rows = x.len / (Py_ssize_t)(sizeof(float) * d[0]);
    if (x.len != rows * d[0] * (Py_ssize_t)sizeof(float) ||
        out.len != rows * (Py_ssize_t)sizeof(float)) {
        PyErr_SetString(PyExc_ValueError, "forward: x and out do not match the layer sizes");
        goto done;
    }
    float *buf = scratch(widest, rows);
    if (!buf) goto done;
    float *o = NULL;
    Py_BEGIN_ALLOW_THREADS
    float *h = buf, *g = buf + (size_t)widest * rows, *zero = g + (size_t)widest * rows;
    for (Py_ssize_t r = 0; r < rows; ++r)
        memcpy(h + r * widest, (const float *)x.buf + r * d[0], (size_t)d[0] * sizeof(float));
    o = run_layers(d, layers, widest, w1.buf, wh.buf, b.buf, h, g, zero, rows);
    if (o)
        for (Py_ssize_t r = 0; r < rows; ++r) ((float *)out.buf)[r] = o[r * widest];
    Py_END_ALLOW_THREADS
    free(buf);
    if (!o) { PyErr_NoMemory(); goto done; }
    result = Py_NewRef(Py_None);
done:
    PyBuffer_Release(&dims); PyBuffer_Release(&w1); PyBuffer_Release(&wh);
    PyBuffer_Release(&b); PyBuffer_Release(&x); PyBuffer_Release(&out);
    return result;
}

/* forward_all(dims, first-layer weights float32, other weights float16, biases float32,
               x float32 (n, dims[0]), out float32 (n, dims[L])): every output of the last
   layer (the embedding network's e and a), row by row. */
static PyObject *py_forward_all(PyObject *self, PyObject *args) {
    Py_buffer dims, w1, wh, b, x, out;
    if (!PyArg_ParseTuple(args, "y*y*y*y*y*w*", &dims, &w1, &wh, &b, &x, &out)) return NULL;
    PyObject *result = NULL;
    const int32_t *d = dims.buf;
    Py_ssize_t layers = dims.len / (Py_ssize_t)sizeof(int32_t) - 1, widest;
    if (!check_sizes(d, layers, &w1, &wh, &b, "forward_all", &widest, 0)) goto done;
    Py_ssize_t rows = x.len / (Py_ssize_t)(sizeof(float) * d[0]), on = d[layers];
    if (x.len != rows * d[0] * (Py_ssize_t)sizeof(float) ||
        out.len != rows * on * (Py_ssize_t)sizeof(float)) {
        PyErr_SetString(PyExc_ValueError, "forward_all: x and out do not match the layer sizes");
        goto done;
    }
    float *buf = scratch(widest, rows);
    if (!buf) goto done;
    float *o = NULL;
    Py_BEGIN_ALLOW_THREADS
    float *h = buf, *g = buf + (size_t)widest * rows, *zero = g + (size_t)widest * rows;
    for (Py_ssize_t r = 0; r < rows; ++r)
        memcpy(h + r * widest, (const float *)x.buf + r * d[0], (size_t)d[0] * sizeof(float));
    o = run_layers(d, layers, widest, w1.buf, wh.buf, b.buf, h, g, zero, rows);
    if (o)
        for (Py_ssize_t r = 0; r < rows; ++r)
            memcpy((float *)out.buf + r * on, o + r * widest, (size_t)on * sizeof(float));
    Py_END_ALLOW_THREADS
    free(buf);
    if (!o) { PyErr_NoMemory(); goto done; }
    result = Py_NewRef(Py_None);
done:
    PyBuffer_Release(&dims); PyBuffer_Release(&w1); PyBuffer_Release(&wh);
    PyBuffer_Release(&b); PyBuffer_Release(&x); PyBuffer_Release(&out);
    return result;
}

/* SV' from the query to `total` cached rows F with per-row terms A. A row is
   [E - o, |E - o|^2, 1] (D + 2 numbers), and with R > 0 quadratic coordinates
   [e - o, |e - o|^2, 1, u - o, |u - o|^2, 1] (D + R + 4: e the first D of E, u the other
   R); F keeps the rows eight to a block, number by number (block b holds rows 8b..8b+7:
   `stride` vectors of eight floats, number j of row 8b + l at F[(b stride + j) 8 + l]),
   so that each number of eight rows is one vector. The result is aq + A_i +
   sqrt(max(|e_i - o|^2 + c2 + (e_i - o) . v, 0)) + max(|u_i - o|^2 + c2u + (u_i - o) . vu,
   0), with v = -2 (e_q - o), c2 = |e_q - o|^2 and vu, c2u the same for u (the last term
   only when R > 0). With AVX2 the rows go eight at a time: each of a dot product's eight
   partial sums is one vector across the eight rows (dots8; no horizontal adds), and the
   square root, the a terms and the conversion to double are done on all eight at once;
   rows past the last whole block (and every row of other builds) go one at a time, their
   dot products in VW lanes (dot_lanes). */
#if defined(__AVX2__) && defined(__FMA__)
/* Lane r: the dot product of v (len floats, a multiple of 8) with row r of the block whose
   first number's vector is at `base` (numbers 8 floats apart): the eight partial sums
   p_l = sum over j = l mod 8 (in order, one fused multiply-add each), then
   ((p0 + p1) + (p2 + p3)) + ((p4 + p5) + (p6 + p7)). */
static inline __m256 dots8(const float *base, Py_ssize_t len, const float *v) {
    __m256 p[8];
    for (int l = 0; l < 8; ++l) {
        __m256 s = _mm256_mul_ps(_mm256_loadu_ps(base + 8 * l), _mm256_broadcast_ss(v + l));
        for (Py_ssize_t j = 8 + l; j < len; j += 8)
            s = _mm256_fmadd_ps(_mm256_loadu_ps(base + 8 * j), _mm256_broadcast_ss(v + j), s);
        p[l] = s;
    }
    const __m256 p01 = _mm256_add_ps(p[0], p[1]), p23 = _mm256_add_ps(p[2], p[3]);
    const __m256 p45 = _mm256_add_ps(p[4], p[5]), p67 = _mm256_add_ps(p[6], p[7]);
    return _mm256_add_ps(_mm256_add_ps(p01, p23), _mm256_add_ps(p45, p67));
}
#endif

/* The dot product of a (n floats) and b, in VW lanes of partial sums (a plain running sum
   would be one dependent add per element). */
static inline float dot_lanes(const float *a, const float *b, Py_ssize_t n) {
    vf acc = {0};
    Py_ssize_t j = 0;
    for (; j + VW <= n; j += VW) acc += load_f32(a + j) * load_f32(b + j);
    float s = 0.0f;
    for (int l = 0; l < VW; ++l) s += acc[l];
    for (; j < n; ++j) s += a[j] * b[j];
    return s;
}

/* The coupling terms of SV' from the query to `total` cached rows, into extra (a multiple
   of eight floats): |(G_q - G_k) dq|^2 + |H_q dp|^2 + |H_k dp|^2 with dq = q_q - q_k and
   dp its coordinates at fi. The rows lie eight to a block, field by field, so each field
   of eight rows is one vector: the states in X (M vectors of floats per block), G and H
   in GH (C x M + Fr x P vectors of weight-type numbers per block: float16 where the CPU
   converts them, as the network's weights). */
typedef float v8 __attribute__((vector_size(32)));
typedef float v8u __attribute__((vector_size(32), aligned(4)));

#if defined(__AVX512F__) || (defined(__AVX2__) && defined(__F16C__))
#define load8_w(p) ((v8)_mm256_cvtph_ps(_mm_loadu_si128((const __m128i *)(p))))
#else
#define load8_w(p) ((v8)(*(const v8u *)(p)))
#endif

static void coupled_pass(const float *X8, const wt *GH8, Py_ssize_t total, Py_ssize_t M,
                         Py_ssize_t C, Py_ssize_t Fr, const int32_t *fi, Py_ssize_t P,
                         const float *q, const float *Gq, const float *Hq, float *extra) {
    const Py_ssize_t wg = C * M + Fr * P, count = (total + 7) / 8;
    v8 dq[M > 0 ? M : 1];
    for (Py_ssize_t b = 0; b < count; ++b) {
        const v8u *X = (const v8u *)(X8 + (size_t)b * M * 8);
        const wt *G = GH8 + (size_t)b * wg * 8, *H = G + C * M * 8;
        for (Py_ssize_t j = 0; j < M; ++j) dq[j] = q[j] - X[j];
        v8 acc = {0};
        Py_ssize_t m = 0;
        for (; m + 4 <= C; m += 4) { /* four rows of G at a time: four chains */
            v8 c0 = {0}, c1 = {0}, c2 = {0}, c3 = {0};
            const float *a0 = Gq + m * M, *a1 = a0 + M, *a2 = a1 + M, *a3 = a2 + M;
            const wt *g0 = G + m * M * 8, *g1 = g0 + M * 8, *g2 = g1 + M * 8, *g3 = g2 + M * 8;
            for (Py_ssize_t j = 0; j < M; ++j) {
                const v8 d = dq[j];
                c0 += (a0[j] - load8_w(g0 + 8 * j)) * d;
                c1 += (a1[j] - load8_w(g1 + 8 * j)) * d;
                c2 += (a2[j] - load8_w(g2 + 8 * j)) * d;
                c3 += (a3[j] - load8_w(g3 + 8 * j)) * d;
            }
            acc += c0 * c0 + c1 * c1 + c2 * c2 + c3 * c3;
        }
        for (; m < C; ++m) {
            v8 c = {0};
            for (Py_ssize_t j = 0; j < M; ++j) c += (Gq[m * M + j] - load8_w(G + (m * M + j) * 8)) * dq[j];
            acc += c * c;
        }
        for (Py_ssize_t f = 0; f < Fr; ++f) {
            v8 fq = {0}, fk = {0};
            for (Py_ssize_t p = 0; p < P; ++p) {
                const v8 d = dq[fi[p]];
                fq += Hq[f * P + p] * d;
                fk += load8_w(H + (f * P + p) * 8) * d;
            }
            acc += fq * fq + fk * fk;
        }
        *(v8u *)(extra + b * 8) = acc;
    }
}

static void query_pass(const float *F, const float *A, Py_ssize_t total, Py_ssize_t D,
                       Py_ssize_t R, const float *v, float c2, const float *vu, float c2u,
                       float aq, const float *extra, double *res, Py_ssize_t *best) {
    const Py_ssize_t stride = R ? D + R + 4 : D + 2;
    Py_ssize_t i = 0;
    /* with best: the index of the least row (the first of equals), tracked per lane */
    float least = INFINITY;
    Py_ssize_t at = -1;
#if defined(__AVX2__) && defined(__FMA__)
    if (D % 8 == 0 && R % 8 == 0) {
        __m256 lmin = _mm256_set1_ps(INFINITY);
        __m256i lidx = _mm256_set1_epi32(-1), cur = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
        const __m256i eight = _mm256_set1_epi32(8);
        const __m256 vc2 = _mm256_set1_ps(c2), vc2u = _mm256_set1_ps(c2u);
        const __m256 zero = _mm256_setzero_ps();
        const __m256d vaq = _mm256_set1_pd((double)aq);
        for (; i + 8 <= total; i += 8) {
            const float *base = F + (size_t)i * stride;
            __m256 d2 = _mm256_add_ps(_mm256_add_ps(_mm256_loadu_ps(base + 8 * D), vc2),
                                      dots8(base, D, v));
            if (extra) d2 = _mm256_add_ps(d2, _mm256_loadu_ps(extra + i));
            d2 = _mm256_sqrt_ps(_mm256_max_ps(d2, zero));
            d2 = _mm256_add_ps(d2, _mm256_loadu_ps(A + i));
            if (R) {
                const float *ub = base + 8 * (D + 2);
                const __m256 u2 = _mm256_add_ps(_mm256_add_ps(_mm256_loadu_ps(ub + 8 * R), vc2u),
                                                dots8(ub, R, vu));
                d2 = _mm256_add_ps(d2, _mm256_max_ps(u2, zero));
            }
            if (!best) { /* with best, no distances are handed back: no stores */
                _mm256_storeu_pd(res + i, _mm256_add_pd(_mm256_cvtps_pd(_mm256_castps256_ps128(d2)), vaq));
                _mm256_storeu_pd(res + i + 4, _mm256_add_pd(_mm256_cvtps_pd(_mm256_extractf128_ps(d2, 1)), vaq));
            } else {
                const __m256 lt = _mm256_cmp_ps(d2, lmin, _CMP_LT_OQ);
                lmin = _mm256_blendv_ps(lmin, d2, lt);
                lidx = _mm256_blendv_epi8(lidx, cur, _mm256_castps_si256(lt));
                cur = _mm256_add_epi32(cur, eight);
            }
        }
        if (best && i) {
            float lv[8];
            int32_t li[8];
            _mm256_storeu_ps(lv, lmin);
            _mm256_storeu_si256((__m256i *)li, lidx);
            for (int l = 0; l < 8; ++l)
                if (li[l] >= 0 && (lv[l] < least || (lv[l] == least && li[l] < at))) {
                    least = lv[l];
                    at = li[l];
                }
        }
    }
#endif
    float row[stride > 0 ? stride : 1];
    for (; i < total; ++i) { /* one row at a time: gathered from its block */
        const float *blk = F + (size_t)(i / 8) * stride * 8 + i % 8;
        for (Py_ssize_t j = 0; j < stride; ++j) row[j] = blk[8 * j];
        const float d2 = row[D] + c2 + dot_lanes(row, v, D) + (extra ? extra[i] : 0.0f);
        float sv = sqrtf(d2 > 0.0f ? d2 : 0.0f) + A[i];
        if (R) {
            const float u2 = row[D + 2 + R] + c2u + dot_lanes(row + D + 2, vu, R);
            sv += u2 > 0.0f ? u2 : 0.0f;
        }
        if (best) {
            if (sv < least) { least = sv; at = i; }
        } else {
            res[i] = (double)sv + (double)aq;
        }
    }
    if (best) *best = at < 0 && total > 0 ? 0 : at;
}

/* a * b + c, fused where the CPU has FMA. The sum of u's squares in a cached row is fused
   (as the pass's dot products are) and e's is not (the compiler computes its squares as
   vectors): spelled out for u, whose loop the compiler may or may not vectorize depending
   on the code around it, so that a cached row keeps the same bits from build to build. */
#if defined(__FMA__)
#define MADD(a, b, c) fmaf((a), (b), (c))
#else
#define MADD(a, b, c) ((a) * (b) + (c))
#endif

/* PackedEmbedding(dims int32 (L+1,), first-layer weights float32, other weights (weight
                   type), biases float32, trig int32 (K,), skip float32 (M, D + R), s,
                   Dm, omega float32 (W, P), inv int32 (P,), w0, C, Fr,
                   frame coordinates int32 (P',), pad)
   An embedding network as embed_query serves it (sv_planning.learn.packing builds it once
   per EmbedModel): the buffers are held for the object's life, and every size and index
   the query reads from them is checked here, once, so that a query checks only its own
   arguments. The layout of the network's outputs: E = [e and waves (Dm), u (R), G (C x M),
   H (Fr x P'), pad zeros] and then a; the first layer's input is [q (M), sin q[trig],
   cos q[trig]]. */
typedef struct {
    PyObject_HEAD
    Py_buffer dims, w1, wh, b, trig, skip, omega, inv, frame;
    int held; /* whether the buffers above are acquired */
    double s;
    Py_ssize_t layers, widest, K, M, Pf, Wc, Dall, D, Dm, R, stride, P, W, w0, C, Fr, pad;
} PackedEmbedding;

static void packed_release(PackedEmbedding *m) {
    if (!m->held) return;
    PyBuffer_Release(&m->dims); PyBuffer_Release(&m->w1); PyBuffer_Release(&m->wh);
    PyBuffer_Release(&m->b); PyBuffer_Release(&m->trig); PyBuffer_Release(&m->skip);
    PyBuffer_Release(&m->omega); PyBuffer_Release(&m->inv); PyBuffer_Release(&m->frame);
    m->held = 0;
}

static void packed_dealloc(PackedEmbedding *m) {
    packed_release(m);
    Py_TYPE(m)->tp_free((PyObject *)m);
}

/* Whether the int32 buffer `v` holds whole int32s, each in 0..M - 1. */
static int indices_ok(const Py_buffer *v, Py_ssize_t M) {
    if (v->len % (Py_ssize_t)sizeof(int32_t)) return 0;
    const int32_t *p = v->buf;
    for (Py_ssize_t i = 0; i < v->len / (Py_ssize_t)sizeof(int32_t); ++i)
        if (p[i] < 0 || p[i] >= M) return 0;
    return 1;
}

static int packed_init(PackedEmbedding *m, PyObject *args, PyObject *kwds) {
    static char *names[] = {"dims", "first", "hidden", "biases", "trig", "skip", "scale",
                            "metric_dim", "omega", "invariant", "wave0", "coupling",
                            "frame", "frame_coordinates", "pad", NULL};
    if (m->held) { /* a query may be reading the buffers with the GIL released */
        PyErr_SetString(PyExc_TypeError, "PackedEmbedding: already built; build another");
        return -1;
    }
    if (!PyArg_ParseTupleAndKeywords(args, kwds, "y*y*y*y*y*y*dny*y*nnny*n", names, &m->dims,
                                     &m->w1, &m->wh, &m->b, &m->trig, &m->skip, &m->s, &m->Dm,
                                     &m->omega, &m->inv, &m->w0, &m->C, &m->Fr, &m->frame,
                                     &m->pad))
        return -1;
    m->held = 1;
    const char *why = NULL;
    const int32_t *d = m->dims.buf;
    const Py_ssize_t i32 = (Py_ssize_t)sizeof(int32_t), f32 = (Py_ssize_t)sizeof(float);
    m->layers = m->dims.len / i32 - 1;
    if (m->dims.len % i32 || m->layers < 1) {
        why = "dims must hold at least two int32 layer sizes";
        goto bad;
    }
    for (Py_ssize_t l = 0; l <= m->layers; ++l)
        if (d[l] < 1) { why = "every layer size must be >= 1"; goto bad; }
    if (!check_sizes(d, m->layers, &m->w1, &m->wh, &m->b, "PackedEmbedding", &m->widest, 0))
        goto fail;
    if (m->trig.len % i32 || m->inv.len % i32 || m->frame.len % i32 || m->omega.len % f32) {
        why = "trig, invariant and frame_coordinates must be int32, omega float32";
        goto bad;
    }
    m->K = m->trig.len / i32;
    m->M = d[0] - 2 * m->K;
    m->Pf = m->frame.len / i32;
    m->P = m->inv.len / i32;
    if (m->M < 1) { why = "the first layer is narrower than its trig inputs"; goto bad; }
    if (!indices_ok(&m->trig, m->M) || !indices_ok(&m->inv, m->M) || !indices_ok(&m->frame, m->M)) {
        why = "trig, invariant and frame_coordinates must be coordinates 0..M - 1";
        goto bad;
    }
    if (m->C < 0 || m->Fr < 0 || m->pad < 0 || (m->Fr > 0) != (m->Pf > 0)) {
        why = "coupling, frame and pad must be >= 0, and frame > 0 exactly with frame coordinates";
        goto bad;
    }
    m->W = m->P ? m->omega.len / (f32 * m->P) : 0;
    m->Wc = m->C * m->M + m->Fr * m->Pf;
    m->Dall = d[m->layers] - 1;
    m->D = m->Dall - m->Wc - m->pad;
    m->R = m->D - m->Dm;
    m->stride = m->R ? m->D + 4 : m->D + 2;
    if (m->omega.len != m->W * m->P * f32 || m->w0 < 0 || m->w0 + 2 * m->W > m->Dm) {
        why = "omega must be (W, P) float32 with waves 2W inside the metric's Dm numbers from wave0";
        goto bad;
    }
    if (m->Dm < 1 || m->R < 0) {
        why = "the last layer does not hold metric_dim >= 1 numbers, G, H, the pad and a";
        goto bad;
    }
    if (m->skip.len != m->M * m->D * f32) { why = "skip must be (M, D + R) float32"; goto bad; }
    return 0;
bad:
    PyErr_Format(PyExc_ValueError, "PackedEmbedding: %s", why);
fail:
    packed_release(m);
    return -1;
}

static PyObject *packed_get(PackedEmbedding *m, void *which) {
    const Py_ssize_t v = (intptr_t)which == 0 ? m->M : (intptr_t)which == 1 ? m->D : m->Wc;
    return PyLong_FromSsize_t(m->held ? v : 0);
}

static PyGetSetDef packed_getset[] = {
    {"dof", (getter)packed_get, NULL, "M, the configurations' length.", (void *)0},
    {"width", (getter)packed_get, NULL, "D + R, the numbers of e, the waves and u.", (void *)1},
    {"coupled_width", (getter)packed_get, NULL, "Numbers of G and H in a served row.", (void *)2},
    {NULL, NULL, NULL, NULL, NULL},
};

static PyTypeObject PackedEmbeddingType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = SV_STR(SV_MODULE) ".PackedEmbedding",
    .tp_doc = "An embedding network packed for embed_query, its sizes checked once.",
    .tp_basicsize = sizeof(PackedEmbedding),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)packed_init,
    .tp_dealloc = (destructor)packed_dealloc,
    .tp_getset = packed_getset,
};

/* embed_query(model (a PackedEmbedding), query float64 (M,), new float64 (n - 1, M),
               F float32 (cap / 8, stride, 8), A float32 (cap,), start, origin float32
               (D + R,), out float64 (start + n - 1,; empty with nearest), nearest, states'
               blocks float32, G and H's blocks (weight type))
   A planner's whole query through the embedding in one call: phi = (E, a) of the n rows
   (the query state, then the nodes added since the last query), those nodes appended to
   the cache at rows start.. (F in query_pass's layout, A: a; origin is set from the first
   of them when start is 0), then SV' from the query to every cached row (query_pass), the
   arithmetic of EmbeddingCache.query. E = head(h)[:D + R] + q skip,
   a = s softplus(head(h)[D + R]); R is the width of E less D. With W waves, E's pairs at
   w0 + 2j, w0 + 2j + 1 are turned by the angle omega_j . q[inv] (EmbedModel's waves).
   With coupling terms (C rows of G, Fr of H), E ends in G (C x M), H (Fr x P') and pad
   zeros (G and H rounded to the weights' type), the
   nodes' fields go to blocks (coupled_pass's layout, eight rows to a block) and their
   terms join the metric's square (coupled_pass).
   Returns None, or with nearest the index of the least SV' in out (the first of equals). */
static PyObject *py_embed_query(PyObject *self, PyObject *args) {
    PackedEmbedding *m;
    Py_buffer query_b, new_b, F_b, A_b, origin_b, out_b, bx_b, bg_b;
    Py_ssize_t start, best = -1;
    int nearest;
    if (!PyArg_ParseTuple(args, "O!y*y*w*w*nw*w*pw*w*", &PackedEmbeddingType, &m, &query_b,
                          &new_b, &F_b, &A_b, &start, &origin_b, &out_b, &nearest, &bx_b, &bg_b))
        return NULL;
    PyObject *result = NULL;
    if (!m->held) {
        PyErr_SetString(PyExc_ValueError, "embed_query: the PackedEmbedding was not built");
        goto done;
    }
    const Py_ssize_t M = m->M, K = m->K, D = m->D, Dm = m->Dm, R = m->R, Wc = m->Wc;
    const Py_ssize_t Dall = m->Dall, stride = m->stride, P = m->P, W = m->W, Pf = m->Pf;
    const Py_ssize_t widest = m->widest, w0 = m->w0, C = m->C, Fr = m->Fr;
    const double s = m->s;
    const Py_ssize_t n = 1 + new_b.len / (Py_ssize_t)(sizeof(double) * M);
    const Py_ssize_t cap = A_b.len / (Py_ssize_t)sizeof(float), total = start + n - 1;
    const Py_ssize_t nblocks = (cap + 7) / 8;
    if (query_b.len != M * (Py_ssize_t)sizeof(double) ||
        new_b.len != (n - 1) * M * (Py_ssize_t)sizeof(double) ||
        A_b.len != cap * (Py_ssize_t)sizeof(float) ||
        F_b.len != nblocks * 8 * stride * (Py_ssize_t)sizeof(float) ||
        origin_b.len != D * (Py_ssize_t)sizeof(float) || start < 0 || total > cap ||
        out_b.len != (nearest ? 0 : total) * (Py_ssize_t)sizeof(double) ||
        bx_b.len != (Wc ? nblocks * 8 * M * (Py_ssize_t)sizeof(float) : 0) ||
        bg_b.len != nblocks * 8 * Wc * (Py_ssize_t)sizeof(wt)) {
        PyErr_SetString(PyExc_ValueError, "embed_query: buffers do not match the model's sizes");
        goto done;
    }
    float *buf = scratch(widest, n);
    if (!buf) goto done;
    /* the coupling terms per cached row, whole blocks of eight */
    float *extra = Wc ? malloc(sizeof(float) * (size_t)(8 * ((total + 7) / 8) + 8)) : NULL;
    if (Wc && !extra) { free(buf); PyErr_NoMemory(); goto done; }
    float *o = NULL;
    Py_BEGIN_ALLOW_THREADS
    const int32_t *d = m->dims.buf;
    const double *qq = query_b.buf, *qn = new_b.buf;
    const int32_t *ti = m->trig.buf;
    const float *S = m->skip.buf, *om = m->omega.buf;
    const int32_t *iv = m->inv.buf, *fi = m->frame.buf;
    float *F = F_b.buf, *A = A_b.buf, *origin = origin_b.buf, *bx = bx_b.buf;
    wt *bg = bg_b.buf;
    double *res = out_b.buf;
    float *h = buf, *g = buf + (size_t)widest * n, *zero = g + (size_t)widest * n;
    for (Py_ssize_t r = 0; r < n; ++r) {
        float *x = h + r * widest;
        const double *q = r ? qn + (r - 1) * M : qq;
        for (Py_ssize_t i = 0; i < M; ++i) x[i] = (float)q[i];
        for (Py_ssize_t t = 0; t < K; ++t) {
            const float v = (float)q[ti[t]];
            x[M + t] = sinf(v);
            x[M + K + t] = cosf(v);
        }
    }
    o = run_layers(d, m->layers, widest, m->w1.buf, m->wh.buf, m->b.buf, h, g, zero, n);
    if (o) {
        float e[Dall > 0 ? Dall : 1], aq = 0.0f;
        for (Py_ssize_t r = 0; r < n; ++r) {
            const float *y = o + r * widest;
            const double *q = r ? qn + (r - 1) * M : qq;
            float full[Dall > 0 ? Dall : 1];
            float *vec = r ? full : e, qf[M];
            for (Py_ssize_t i = 0; i < M; ++i) qf[i] = (float)q[i];
            /* E = head + q skip (the skip reaches e and u only), summed over q in order */
            memcpy(vec, y, (size_t)Dall * sizeof(float));
            for (Py_ssize_t i = 0; i < M; ++i)
                for (Py_ssize_t j = 0; j < D; ++j) vec[j] += qf[i] * S[i * D + j];
            /* G and H in the weights' precision (float16 where the C loop reads it), as
               EmbedModel.phi rounds them */
            for (Py_ssize_t j = D; j < D + Wc; ++j) vec[j] = (float)(wt)vec[j];
            for (Py_ssize_t k = 0; k < W; ++k) { /* the waves */
                float phase = 0.0f;
                for (Py_ssize_t p = 0; p < P; ++p) phase += (float)q[iv[p]] * om[k * P + p];
                const float c = cosf(phase), sn = sinf(phase);
                float *pair = vec + w0 + 2 * k;
                const float x = pair[0], yv = pair[1];
                pair[0] = x * c - yv * sn;
                pair[1] = x * sn + yv * c;
            }
            const double z = (double)y[Dall];
            const float a = (float)(s * (z > 0 ? z + log1p(exp(-z)) : log1p(exp(z))));
            if (r == 0) { aq = a; continue; }
            const Py_ssize_t at = start + r - 1; /* the node's row in the cache */
            if (Wc) { /* the node's state and its G and H into its block */
                float *cx = bx + (size_t)(at / 8) * M * 8 + at % 8;
                wt *cg = bg + (size_t)(at / 8) * Wc * 8 + at % 8;
                for (Py_ssize_t j = 0; j < M; ++j) cx[8 * j] = (float)q[j];
                for (Py_ssize_t j = 0; j < Wc; ++j) cg[8 * j] = (wt)full[D + j];
            }
            if (start == 0 && r == 1) memcpy(origin, full, (size_t)D * sizeof(float));
            /* [e - o, |e - o|^2, 1] and, with R, [u - o, |u - o|^2, 1], into the row's
               place in its block (number j eight floats after number j - 1) */
            float *row = F + (size_t)(at / 8) * stride * 8 + at % 8, n2 = 0.0f, u2 = 0.0f;
            for (Py_ssize_t j = 0; j < Dm; ++j) {
                const float x = full[j] - origin[j];
                row[8 * j] = x;
                n2 += x * x;
            }
            row[8 * Dm] = n2;
            row[8 * (Dm + 1)] = 1.0f;
            if (R) {
                float *ur = row + 8 * (Dm + 2);
                for (Py_ssize_t j = 0; j < R; ++j) {
                    const float x = full[Dm + j] - origin[Dm + j];
                    ur[8 * j] = x;
                    u2 = MADD(x, x, u2);
                }
                ur[8 * R] = u2;
                ur[8 * (R + 1)] = 1.0f;
            }
            A[at] = a;
        }
        float c2 = 0.0f, c2u = 0.0f;
        for (Py_ssize_t j = 0; j < D; ++j) {
            e[j] -= origin[j];
            if (j < Dm) c2 += e[j] * e[j]; else c2u += e[j] * e[j];
            e[j] *= -2.0f;
        }
        if (Wc) { /* the coupling terms of every row */
            float qf[M];
            for (Py_ssize_t j = 0; j < M; ++j) qf[j] = (float)qq[j];
            coupled_pass(bx, bg, total, M, C, Fr, fi, Pf, qf, e + D, e + D + C * M, extra);
        }
        query_pass(F, A, total, Dm, R, e, c2, e + Dm, c2u, aq, extra, res, nearest ? &best : NULL);
    }
    Py_END_ALLOW_THREADS
    free(buf);
    free(extra);
    if (!o) { PyErr_NoMemory(); goto done; }
    result = nearest ? PyLong_FromSsize_t(best) : Py_NewRef(Py_None);
done:
    PyBuffer_Release(&query_b); PyBuffer_Release(&new_b); PyBuffer_Release(&F_b);
    PyBuffer_Release(&A_b); PyBuffer_Release(&origin_b); PyBuffer_Release(&out_b);
    PyBuffer_Release(&bx_b); PyBuffer_Release(&bg_b);
    return result;
}

/* Input row of a pair, in the order NumpyMLP._rows builds it: [x, y] for pair features,
   then |y - x| for the others, then for trig sin and cos of x, y and the midpoint at the
   periodic coordinates, for path sin(u) s and cos(u) s with u = k . (x + y) / 2 and
   s = sinc(k . (y - x) / 2) for each combination k (a row of K). */
enum { PAIR = 0, MIDPOINT = 1, TRIG = 2, PATH = 3 };

static void input_row(float *row, const double *x, const double *y, Py_ssize_t M, int features,
                      const int32_t *periodic, Py_ssize_t P, const double *K, Py_ssize_t nk) {
    for (Py_ssize_t i = 0; i < M; ++i) {
        row[i] = (float)x[i];
        row[M + i] = (float)y[i];
    }
    if (features == PAIR) return;
    for (Py_ssize_t i = 0; i < M; ++i) row[2 * M + i] = (float)fabs(y[i] - x[i]);
    float *e = row + 3 * M;
    if (features == TRIG) {
        for (int which = 0; which < 3; ++which) {
            for (Py_ssize_t t = 0; t < P; ++t) {
                const int32_t i = periodic[t];
                const double q = which == 0 ? x[i] : which == 1 ? y[i] : (x[i] + y[i]) / 2;
                e[2 * which * P + t] = (float)sin(q);
                e[(2 * which + 1) * P + t] = (float)cos(q);
            }
        }
    } else if (features == PATH) {
        for (Py_ssize_t c = 0; c < nk; ++c) {
            double um = 0.0, ud = 0.0;
            for (Py_ssize_t i = 0; i < M; ++i) {
                um += (x[i] + y[i]) / 2 * K[c * M + i];
                ud += (y[i] - x[i]) * K[c * M + i];
            }
            const double half = ud / 2;
            const double damp = half == 0.0 ? 1.0 : sin(half) / half;
            e[c] = (float)(sin(um) * damp);
            e[nk + c] = (float)(cos(um) * damp);
        }
    }
}

/*
 * predict(dims, first-layer weights float32, other weights wt, biases float32,
 *         q1 float64 (n, M), q2 float64 (n, M), features (0 pair, 1 midpoint, 2 trig,
 *         3 path), periodic int32 (P,), combinations float64 (K, M), symmetric, log_target,
 *         mean, std, out float64 (n,))
 * The whole prediction, the features' normalisation being folded into the first layer; a
 * symmetric network also runs the swapped pair and averages; the output is decoded
 * (x std + mean, exp for a log target). The two orders of a pair are neighbours in the
 * batch, so they share a group.
 */
static PyObject *py_predict(PyObject *self, PyObject *args) {
    Py_buffer dims, w1, wh, b, q1, q2, per, comb, out;
    int features, symmetric, log_target;
    double mean, std;
    if (!PyArg_ParseTuple(args, "y*y*y*y*y*y*iy*y*ppddw*", &dims, &w1, &wh, &b, &q1, &q2,
                          &features, &per, &comb, &symmetric, &log_target, &mean, &std, &out))
        return NULL;
    PyObject *result = NULL;
    const int32_t *d = dims.buf;
    Py_ssize_t layers = dims.len / (Py_ssize_t)sizeof(int32_t) - 1, widest;
    if (!check_sizes(d, layers, &w1, &wh, &b, "predict", &widest, 1)) goto done;
    Py_ssize_t n = out.len / (Py_ssize_t)sizeof(double);
    if (n == 0 && q1.len == 0 && q2.len == 0) {
        result = Py_NewRef(Py_None);
        goto done;
    }
    Py_ssize_t M = n ? q1.len / (n * (Py_ssize_t)sizeof(double)) : 0;
    Py_ssize_t P = per.len / (Py_ssize_t)sizeof(int32_t);
    Py_ssize_t nk = M ? comb.len / (M * (Py_ssize_t)sizeof(double)) : 0;
    Py_ssize_t width = features == PAIR ? 2 * M : features == MIDPOINT ? 3 * M
                     : features == TRIG ? 3 * M + 6 * P : 3 * M + 2 * nk;
    int bad = features < PAIR || features > PATH || q1.len != n * M * (Py_ssize_t)sizeof(double)
              || q2.len != q1.len || M < 1 || width != d[0]
              || comb.len != nk * M * (Py_ssize_t)sizeof(double);
    for (Py_ssize_t t = 0; t < P && !bad; ++t)
        bad = ((const int32_t *)per.buf)[t] < 0 || ((const int32_t *)per.buf)[t] >= M;
    if (bad) {
        PyErr_SetString(PyExc_ValueError, "predict: q1, q2, features and out do not match");
        goto done;
    }
    const int orders = symmetric ? 2 : 1;
    /* pairs go through all layers BLOCK at a time, so that a block's activations stay in
       the L1 cache beside the weights they meet (a whole batch's did not, from about 20
       pairs on) */
    const Py_ssize_t block = n < BLOCK ? n : BLOCK, rows = orders * block;
    float *buf = scratch(widest, rows);
    if (!buf) goto done;
    float *o = buf;
    Py_BEGIN_ALLOW_THREADS
    const double *A = q1.buf, *Bq = q2.buf;
    double *res = out.buf;
    float *h = buf, *g = buf + (size_t)widest * rows, *zero = g + (size_t)widest * rows;
    for (Py_ssize_t k0 = 0; k0 < n && o; k0 += block) {
        const Py_ssize_t m = n - k0 < block ? n - k0 : block;
        for (Py_ssize_t k = 0; k < m; ++k)
            for (int order = 0; order < orders; ++order)
                input_row(h + (orders * k + order) * widest,
                          order ? Bq + (k0 + k) * M : A + (k0 + k) * M,
                          order ? A + (k0 + k) * M : Bq + (k0 + k) * M, M, features, per.buf,
                          P, comb.buf, nk);
        o = run_layers(d, layers, widest, w1.buf, wh.buf, b.buf, h, g, zero, orders * m);
        for (Py_ssize_t k = 0; k < m && o; ++k) {
            double raw = symmetric ? 0.5 * ((double)o[2 * k * widest] + (double)o[(2 * k + 1) * widest])
                                   : (double)o[k * widest];
            double yv = raw * std + mean;
            res[k0 + k] = log_target ? exp(yv) : yv;
        }
    }
    Py_END_ALLOW_THREADS
    free(buf);
    if (!o) { PyErr_NoMemory(); goto done; }
    result = Py_NewRef(Py_None);
done:
    PyBuffer_Release(&dims); PyBuffer_Release(&w1); PyBuffer_Release(&wh); PyBuffer_Release(&b);
    PyBuffer_Release(&q1); PyBuffer_Release(&q2); PyBuffer_Release(&per); PyBuffer_Release(&comb);
    PyBuffer_Release(&out);
    return result;
}


static PyMethodDef methods[] = {
    {"cpu_level", py_cpu_level, METH_NOARGS, "The CPU's x86-64 level: 1, 3, 4 (0: not x86-64)."},
    {"forward", py_forward, METH_VARARGS, "ReLU MLP forward pass, row by row."},
    {"forward_all", py_forward_all, METH_VARARGS, "ReLU MLP forward pass, every output."},
    {"embed_query", py_embed_query, METH_VARARGS, "phi of a few states, cached, and one query."},
    {"predict", py_predict, METH_VARARGS, "Features, forward pass and decoding of a few pairs."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, SV_STR(SV_MODULE), "Small-batch MLP forward.", -1, methods};

PyMODINIT_FUNC SV_CAT(PyInit_, SV_MODULE)(void) {
    if (PyType_Ready(&PackedEmbeddingType) < 0) return NULL;
    PyObject *m = PyModule_Create(&module);
    if (m && PyModule_AddObjectRef(m, "PackedEmbedding", (PyObject *)&PackedEmbeddingType) < 0)
        Py_CLEAR(m);
    /* bytes per weight the later layers are passed in: 2 (float16) or 4 (float32) */
    if (m && PyModule_AddIntConstant(m, "weight_bytes", (long)sizeof(wt)) < 0) Py_CLEAR(m);
    return m;
}
