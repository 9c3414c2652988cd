/* The compiled loop of rotlib: R = c I + a [k]x + b k k^T, row by row.
 *
 * The same arithmetic, in the same order, as rotlib._rodrigues.rotation_rows_numpy (the
 * tests check that both give identical bits): 21 numpy passes over a chunk become one loop
 * that reads each input once and writes each matrix once, with the GIL released once per
 * call instead of 21 times. Optional: without a C compiler rotlib uses the numpy version.
 *
 *     rotation_rows(x, y, z, a, b, c, out)
 *     axis_angle_rows(x, y, z, t, out)       -> bool
 *     orthonormality(r, err, det)            (the check of every function taking a matrix)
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

static inline double
max_nan(double a, double b)  /* numpy.maximum: NaN wins */
{
    return (a > b || a != a) ? a : b;
}

/* err = max |R^T R - I| and det R of n matrices given as the rows r (9 n: r11 of every
 * matrix, then r12, ...), in the order of rotlib.so3._orthonormality. */
static PyObject *
orthonormality(PyObject *self, PyObject *args)
{
    Py_buffer r, err, det;
    if (!PyArg_ParseTuple(args, "y*w*w*", &r, &err, &det))
        return NULL;
    Py_ssize_t n = err.len / (Py_ssize_t)sizeof(double);
    if (det.len != err.len || r.len != 9 * err.len) {
        PyBuffer_Release(&r);
        PyBuffer_Release(&err);
        PyBuffer_Release(&det);
        PyErr_SetString(PyExc_ValueError, "rotlib._kernel.orthonormality: a buffer of 9 n "
                        "float64 and two of n expected");
        return NULL;
    }
    const double *e = r.buf;
    double *out_err = err.buf, *out_det = det.buf;
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t i = 0; i < n; i++) {
        double r11 = e[i], r12 = e[n + i], r13 = e[2 * n + i];
        double r21 = e[3 * n + i], r22 = e[4 * n + i], r23 = e[5 * n + i];
        double r31 = e[6 * n + i], r32 = e[7 * n + i], r33 = e[8 * n + i];
        double m = fabs(r11 * r11 + r21 * r21 + r31 * r31 - 1.0);
        m = max_nan(m, fabs(r12 * r12 + r22 * r22 + r32 * r32 - 1.0));
        m = max_nan(m, fabs(r13 * r13 + r23 * r23 + r33 * r33 - 1.0));
        m = max_nan(m, fabs(r11 * r12 + r21 * r22 + r31 * r32));
        m = max_nan(m, fabs(r11 * r13 + r21 * r23 + r31 * r33));
        m = max_nan(m, fabs(r12 * r13 + r22 * r23 + r32 * r33));
        out_err[i] = m;
        out_det[i] = (r11 * (r22 * r33 - r23 * r32) - r12 * (r21 * r33 - r23 * r31)
                      + r13 * (r21 * r32 - r22 * r31));
    }
    Py_END_ALLOW_THREADS
    PyBuffer_Release(&r);
    PyBuffer_Release(&err);
    PyBuffer_Release(&det);
    Py_RETURN_NONE;
}

static PyMethodDef methods[] = {
    {"rotation_rows", rotation_rows, METH_VARARGS,
     "rotation_rows(x, y, z, a, b, c, out): R = c I + a [k]x + b k k^T into out (n, 9)."},
    {"axis_angle_rows", axis_angle_rows, METH_VARARGS,
     "axis_angle_rows(x, y, z, t, out): R_{k,theta} with t = tan(theta/2) into out (n, 9);"
     " False if an axis needs rescaling."},
    {"orthonormality", orthonormality, METH_VARARGS,
     "orthonormality(r, err, det): max |R^T R - I| and det R of the matrices whose entries"
     " are the rows of r (9, n)."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_kernel", NULL, -1, methods};

PyMODINIT_FUNC
PyInit__kernel(void)
{
    return PyModule_Create(&module);
}
