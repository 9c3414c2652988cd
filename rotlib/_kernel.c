/* The one compiled loop of rotlib: R = c I + a [k]x + b k k^T, row by row.
 *
 * The same arithmetic, in the same order, as rotlib._rodrigues.rotation_rows_numpy (the
 * tests check that both give identical bits): 21 numpy passes over a chunk become one loop
 * that reads each input once and writes each matrix once, with the GIL released once per
 * call instead of 21 times. Optional: without a C compiler rotlib uses the numpy version.
 *
 *     rotation_rows(x, y, z, a, b, c, out)
 *
 * x, y, z, a, b, c: contiguous float64 buffers of n values; out: a contiguous, writable
 * float64 buffer of 9 n values (n row-major 3x3 matrices).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

static PyObject *
rotation_rows(PyObject *self, PyObject *args)
{
    Py_buffer in[6], out;
    if (!PyArg_ParseTuple(args, "y*y*y*y*y*y*w*", &in[0], &in[1], &in[2], &in[3], &in[4],
                          &in[5], &out))
        return NULL;
    Py_ssize_t n = in[0].len / (Py_ssize_t)sizeof(double);
    int ok = out.len == 9 * n * (Py_ssize_t)sizeof(double);
    for (int i = 0; i < 6; i++)
        ok = ok && in[i].len == n * (Py_ssize_t)sizeof(double);
    if (ok) {
        const double *x = in[0].buf, *y = in[1].buf, *z = in[2].buf;
        const double *a = in[3].buf, *b = in[4].buf, *c = in[5].buf;
        double *r = out.buf;
        Py_BEGIN_ALLOW_THREADS
        for (Py_ssize_t i = 0; i < n; i++, r += 9) {
            double bx = b[i] * x[i], by = b[i] * y[i], bz = b[i] * z[i];
            double xy = bx * y[i], xz = bx * z[i], yz = by * z[i];
            double ax = a[i] * x[i], ay = a[i] * y[i], az = a[i] * z[i];
            r[0] = bx * x[i] + c[i];  r[1] = xy - az;  r[2] = xz + ay;
            r[3] = xy + az;  r[4] = by * y[i] + c[i];  r[5] = yz - ax;
            r[6] = xz - ay;  r[7] = yz + ax;  r[8] = bz * z[i] + c[i];
        }
        Py_END_ALLOW_THREADS
    }
    for (int i = 0; i < 6; i++)
        PyBuffer_Release(&in[i]);
    PyBuffer_Release(&out);
    if (!ok) {
        PyErr_SetString(PyExc_ValueError,
                        "rotation_rows: six buffers of n float64 and one of 9 n expected");
        return NULL;
    }
    Py_RETURN_NONE;
}

static PyMethodDef methods[] = {
    {"rotation_rows", rotation_rows, METH_VARARGS,
     "rotation_rows(x, y, z, a, b, c, out): R = c I + a [k]x + b k k^T into out (n, 9)."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_kernel", NULL, -1, methods};

PyMODINIT_FUNC
PyInit__kernel(void)
{
    return PyModule_Create(&module);
}
