/* The compiled loop of rotlib: R = c I + a [k]x + b k k^T, row by row.
 *
 * The same arithmetic, in the same order, as rotlib._rodrigues.rotation_rows_numpy (the
 * tests check that both give identical bits): 21 numpy passes over a chunk become one loop
 * that reads each input once and writes each matrix once, with the GIL released once per
 * call instead of 21 times. Optional: without a C compiler rotlib uses the numpy version.
 *
 *     rotation_rows(x, y, z, a, b, c, out)
 *     axis_angle_rows(x, y, z, t, out)       -> bool
 *
 * Inputs: contiguous float64 buffers of n values; out: a contiguous, writable float64
 * buffer of 9 n values (n row-major 3x3 matrices). axis_angle_rows also computes the
 * coefficients of Rodrigues' formula from t = tan(θ/2) and normalises the axis (a small
 * batch is then one numpy call and one loop instead of a dozen calls); it agrees with the
 * numpy route to rounding (the tests allow 1e-15), not bit for bit.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <float.h>
#include <math.h>

/* one matrix: r = c I + a [k]x + b k k^T, in the order of rotation_rows_numpy */
static inline void
one_rotation(double x, double y, double z, double a, double b, double c, double *r)
{
    double bx = b * x, by = b * y, bz = b * z;
    double xy = bx * y, xz = bx * z, yz = by * z;
    double ax = a * x, ay = a * y, az = a * z;
    r[0] = bx * x + c;  r[1] = xy - az;  r[2] = xz + ay;
    r[3] = xy + az;  r[4] = by * y + c;  r[5] = yz - ax;
    r[6] = xz - ay;  r[7] = yz + ax;  r[8] = bz * z + c;
}

/* n inputs of n doubles and an output of 9 n doubles, or an error set */
static int
get_buffers(PyObject *args, const char *format, int n_in, Py_buffer *in, Py_buffer *out)
{
    int ok;
    if (n_in == 6)
        ok = PyArg_ParseTuple(args, format, &in[0], &in[1], &in[2], &in[3], &in[4], &in[5], out);
    else
        ok = PyArg_ParseTuple(args, format, &in[0], &in[1], &in[2], &in[3], out);
    if (!ok)
        return 0;
    Py_ssize_t n = in[0].len / (Py_ssize_t)sizeof(double);
    ok = out->len == 9 * n * (Py_ssize_t)sizeof(double);
    for (int i = 0; i < n_in; i++)
        ok = ok && in[i].len == n * (Py_ssize_t)sizeof(double);
    if (!ok) {
        for (int i = 0; i < n_in; i++)
            PyBuffer_Release(&in[i]);
        PyBuffer_Release(out);
        PyErr_Format(PyExc_ValueError, "rotlib._kernel: %d buffers of n float64 and one of "
                     "9 n expected", n_in);
    }
    return ok;
}

static void
release(int n_in, Py_buffer *in, Py_buffer *out)
{
    for (int i = 0; i < n_in; i++)
        PyBuffer_Release(&in[i]);
    PyBuffer_Release(out);
}

static PyObject *
rotation_rows(PyObject *self, PyObject *args)
{
    Py_buffer in[6], out;
    if (!get_buffers(args, "y*y*y*y*y*y*w*", 6, in, &out))
        return NULL;
    Py_ssize_t n = in[0].len / (Py_ssize_t)sizeof(double);
    const double *x = in[0].buf, *y = in[1].buf, *z = in[2].buf;
    const double *a = in[3].buf, *b = in[4].buf, *c = in[5].buf;
    double *r = out.buf;
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t i = 0; i < n; i++)
        one_rotation(x[i], y[i], z[i], a[i], b[i], c[i], r + 9 * i);
    Py_END_ALLOW_THREADS
    release(6, in, &out);
    Py_RETURN_NONE;
}

/* R_{k,θ} from the axis k = (x, y, z), any length, and t = tan(θ/2):
 * g = 2 / (1 + t²), s_θ = t g, v_θ = t² g, c_θ = 1 - v_θ, then a = s_θ / |k|, b = v_θ / |k|².
 * False (and out partly written) if some |k|² is zero, subnormal or infinite: the caller
 * rescales those axes first. */
static PyObject *
axis_angle_rows(PyObject *self, PyObject *args)
{
    Py_buffer in[4], out;
    if (!get_buffers(args, "y*y*y*y*w*", 4, in, &out))
        return NULL;
    Py_ssize_t n = in[0].len / (Py_ssize_t)sizeof(double), i;
    const double *x = in[0].buf, *y = in[1].buf, *z = in[2].buf, *t = in[3].buf;
    double *r = out.buf;
    Py_BEGIN_ALLOW_THREADS
    for (i = 0; i < n; i++) {
        double n2 = x[i] * x[i] + y[i] * y[i] + z[i] * z[i];
        if (!(n2 >= DBL_MIN && n2 <= DBL_MAX))
            break;
        double t2 = t[i] * t[i], g = 2.0 / (1.0 + t2), v = t2 * g;
        one_rotation(x[i], y[i], z[i], t[i] * g / sqrt(n2), v / n2, 1.0 - v, r + 9 * i);
    }
    Py_END_ALLOW_THREADS
    release(4, in, &out);
    return PyBool_FromLong(i == n);
}

static PyMethodDef methods[] = {
    {"rotation_rows", rotation_rows, METH_VARARGS,
     "rotation_rows(x, y, z, a, b, c, out): R = c I + a [k]x + b k k^T into out (n, 9)."},
    {"axis_angle_rows", axis_angle_rows, METH_VARARGS,
     "axis_angle_rows(x, y, z, t, out): R_{k,theta} with t = tan(theta/2) into out (n, 9);"
     " False if an axis needs rescaling."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_kernel", NULL, -1, methods};

PyMODINIT_FUNC
PyInit__kernel(void)
{
    return PyModule_Create(&module);
}
