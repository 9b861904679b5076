/*
 * What the compiled kernels share: their module name, and the CPU check of the loader.
 *
 * Each kernel is built once per CPU level (setup.py): _NAME for any CPU of its architecture,
 * and on x86-64 also _NAME_x86_64_v3 (AVX2, FMA, F16C) and _NAME_x86_64_v4 (AVX-512), each
 * with -DSV_MODULE=<its name>. sv_planning/_native.py asks the baseline build which level
 * the CPU runs and imports the best build there is.
 */
#ifndef SV_PLANNING_NATIVE_H
#define SV_PLANNING_NATIVE_H
#define SV_CAT_(a, b) a##b
#define SV_CAT(a, b) SV_CAT_(a, b)
#define SV_STR_(x) #x
#define SV_STR(x) SV_STR_(x)

/* The highest x86-64 micro-architecture level this CPU (and its OS) runs: 1, 3 or 4; 0 on
   other architectures. The baseline build answers it for the loader. */
static PyObject *py_cpu_level(PyObject *self, PyObject *args) {
    (void)self; (void)args;
    long level = 0;
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
    __builtin_cpu_init();
    level = 1;
    if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")
        && __builtin_cpu_supports("bmi") && __builtin_cpu_supports("bmi2")
        && __builtin_cpu_supports("f16c")) {
        level = 3;
        if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw")
            && __builtin_cpu_supports("avx512cd") && __builtin_cpu_supports("avx512dq")
            && __builtin_cpu_supports("avx512vl"))
            level = 4;
    }
#endif
    return PyLong_FromLong(level);
}

#endif
