/*
 * Forward pass of a small ReLU MLP for a few rows at a time.
 *
 * numpy spends about a microsecond per operation whatever the size, so a handful of rows
 * through a few layers costs tens of microseconds in overhead alone; this loop does the
 * same arithmetic (float32, the layers' weights stored (in, out) row-major) in one call.
 * Large batches still go through numpy's BLAS, which is faster per row.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stdint.h>
#include <stdlib.h>
#include <math.h>
#include <string.h>

/* Run `rows` rows (each `widest` floats apart in h) through the layers; h and g are
   scratch of rows * widest floats; returns the buffer holding the outputs (column 0). */
static float *run_layers(const int32_t *d, Py_ssize_t layers, Py_ssize_t widest, const float *W,
                         const float *B, float *h, float *g, Py_ssize_t rows) {
    for (Py_ssize_t l = 0; l < layers; ++l) {
        const int32_t in = d[l], on = d[l + 1];
        for (Py_ssize_t r = 0; r < rows; ++r) memcpy(g + r * widest, B, (size_t)on * sizeof(float));
        for (int32_t i = 0; i < in; ++i) {
            const float *row = W + (size_t)i * on;
            for (Py_ssize_t r = 0; r < rows; ++r) {
                const float hi = h[r * widest + i];
                float *gr = g + r * widest;
                for (int32_t j = 0; j < on; ++j) gr[j] += hi * row[j];
            }
        }
        if (l + 1 < layers)
            for (Py_ssize_t r = 0; r < rows; ++r)
                for (int32_t j = 0; j < on; ++j)
                    g[r * widest + j] = g[r * widest + j] > 0.0f ? g[r * widest + j] : 0.0f;
        W += (size_t)in * on;
        B += on;
        float *t = h; h = g; g = t;
    }
    return h;
}

/* forward(dims int32 (L+1,), weights float32, biases float32, x float32 (n, dims[0]), out float32 (n,)) */
static PyObject *py_forward(PyObject *self, PyObject *args) {
    Py_buffer dims, w, b, x, out;
    if (!PyArg_ParseTuple(args, "y*y*y*y*w*", &dims, &w, &b, &x, &out)) return NULL;
    PyObject *result = NULL;
    const int32_t *d = dims.buf;
    Py_ssize_t layers = dims.len / (Py_ssize_t)sizeof(int32_t) - 1;
    Py_ssize_t nw = 0, nb = 0, widest = 0;
    for (Py_ssize_t l = 0; l <= layers; ++l) if (d[l] > widest) widest = d[l];
    for (Py_ssize_t l = 0; l < layers; ++l) { nw += (Py_ssize_t)d[l] * d[l + 1]; nb += d[l + 1]; }
    Py_ssize_t rows = layers >= 1 && d[0] > 0 ? x.len / (Py_ssize_t)(sizeof(float) * d[0]) : -1;
    if (layers < 1 || d[layers] != 1 || w.len != nw * (Py_ssize_t)sizeof(float) ||
        b.len != nb * (Py_ssize_t)sizeof(float) || rows < 0 ||
        x.len != rows * d[0] * (Py_ssize_t)sizeof(float) || out.len != rows * (Py_ssize_t)sizeof(float)) {
        PyErr_SetString(PyExc_ValueError, "forward: buffers do not match the layer sizes");
        goto done;
    }
    /* all rows advance layer by layer, so each weight is read once per call, not per row */
    float *buf = malloc(2 * (size_t)widest * (size_t)(rows ? rows : 1) * sizeof(float));
    if (!buf) { PyErr_NoMemory(); goto done; }
    Py_BEGIN_ALLOW_THREADS
    float *h = buf, *g = buf + (size_t)widest * rows;
    for (Py_ssize_t r = 0; r < rows; ++r)
        memcpy(h + r * widest, (const float *)x.buf + r * d[0], (size_t)d[0] * sizeof(float));
    h = run_layers(d, layers, widest, w.buf, b.buf, h, g, rows);
    for (Py_ssize_t r = 0; r < rows; ++r) ((float *)out.buf)[r] = h[r * widest];
    Py_END_ALLOW_THREADS
    free(buf);
    result = Py_NewRef(Py_None);
done:
    PyBuffer_Release(&dims); PyBuffer_Release(&w); PyBuffer_Release(&b);
    PyBuffer_Release(&x); PyBuffer_Release(&out);
    return result;
}

/*
 * predict(dims, weights, biases, q1 float64 (n, M), q2 float64 (n, M), with_abs, symmetric,
 *         log_target, mean, std, out float64 (n,))
 * The whole prediction for pair or midpoint features, whose normalisation is folded into the
 * first layer: each row is [q1, q2] or [q1, q2, |q2 - q1|]; a symmetric network also runs
 * [q2, q1, ...] and averages; the output is decoded (x std + mean, exp for a log target).
 */
static PyObject *py_predict(PyObject *self, PyObject *args) {
    Py_buffer dims, w, b, q1, q2, out;
    int with_abs, symmetric, log_target;
    double mean, std;
    if (!PyArg_ParseTuple(args, "y*y*y*y*y*pppddw*", &dims, &w, &b, &q1, &q2, &with_abs,
                          &symmetric, &log_target, &mean, &std, &out))
        return NULL;
    PyObject *result = NULL;
    const int32_t *d = dims.buf;
    Py_ssize_t layers = dims.len / (Py_ssize_t)sizeof(int32_t) - 1;
    Py_ssize_t n = out.len / (Py_ssize_t)sizeof(double);
    Py_ssize_t M = d[0] / (with_abs ? 3 : 2);
    Py_ssize_t nw = 0, nb = 0, widest = 0;
    for (Py_ssize_t l = 0; l <= layers; ++l) if (d[l] > widest) widest = d[l];
    for (Py_ssize_t l = 0; l < layers; ++l) { nw += (Py_ssize_t)d[l] * d[l + 1]; nb += d[l + 1]; }
    if (layers < 1 || d[layers] != 1 || M * (with_abs ? 3 : 2) != d[0] ||
        w.len != nw * (Py_ssize_t)sizeof(float) || b.len != nb * (Py_ssize_t)sizeof(float) ||
        q1.len != n * M * (Py_ssize_t)sizeof(double) || q2.len != q1.len) {
        PyErr_SetString(PyExc_ValueError, "predict: buffers do not match the layer sizes");
        goto done;
    }
    Py_ssize_t rows = symmetric ? 2 * n : n;
    float *buf = malloc(2 * (size_t)widest * (size_t)(rows ? rows : 1) * sizeof(float));
    if (!buf) { PyErr_NoMemory(); goto done; }
    Py_BEGIN_ALLOW_THREADS
    const double *A = q1.buf, *Bq = q2.buf;
    float *h = buf, *g = buf + (size_t)widest * rows;
    for (Py_ssize_t k = 0; k < n; ++k) {
        for (int order = 0; order < (symmetric ? 2 : 1); ++order) {
            const double *x = order ? Bq + k * M : A + k * M, *y = order ? A + k * M : Bq + k * M;
            float *row = h + (order ? n + k : k) * widest;
            for (Py_ssize_t i = 0; i < M; ++i) {
                row[i] = (float)x[i];
                row[M + i] = (float)y[i];
                if (with_abs) row[2 * M + i] = (float)fabs(y[i] - x[i]);
            }
        }
    }
    h = run_layers(d, layers, widest, w.buf, b.buf, h, g, rows);
    double *o = out.buf;
    for (Py_ssize_t k = 0; k < n; ++k) {
        double raw = symmetric ? 0.5 * ((double)h[k * widest] + (double)h[(n + k) * widest])
                               : (double)h[k * widest];
        double yv = raw * std + mean;
        o[k] = log_target ? exp(yv) : yv;
    }
    Py_END_ALLOW_THREADS
    free(buf);
    result = Py_NewRef(Py_None);
done:
    PyBuffer_Release(&dims); PyBuffer_Release(&w); PyBuffer_Release(&b);
    PyBuffer_Release(&q1); PyBuffer_Release(&q2); PyBuffer_Release(&out);
    return result;
}

static PyMethodDef methods[] = {
    {"forward", py_forward, METH_VARARGS, "ReLU MLP forward pass, row by row."},
    {"predict", py_predict, METH_VARARGS, "Features, forward pass and decoding of a few pairs."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_mlp", "Small-batch MLP forward.", -1, methods};

PyMODINIT_FUNC PyInit__mlp(void) { return PyModule_Create(&module); }
