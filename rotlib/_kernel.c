/* The compiled loops of rotlib: the batch form of the formulas of rotlib._rodrigues.
 *
 * Each loop evaluates, sample by sample, exactly the arithmetic of the Python function named
 * beside it, in the same order (and built with -ffp-contract=off, so no fused multiply-add):
 * the single call (Python floats), the numpy batch and this loop give the same bits (the
 * tests check it). Optional: without a C compiler rotlib uses the numpy evaluation.
 *
 *     axis_angle_rows(k, theta, out)  -> -1, or the index of the first zero axis
 *     rotvec_rows(w, out)
 *     quaternion_rows(q, out)         -> -1, or the index of the first zero quaternion
 *     orthonormality(r, err, det)     (the check of every function taking a matrix)
 *     shepperd_rows(kind, r, tol, out) -> -1, or the index of the first matrix that fails the
 *                                        check (kind 0: matrix_to_quaternion, out n 4-vectors;
 *                                        1: matrix_to_rotvec, out n 3-vectors; r: n row-major
 *                                        3x3 matrices)
 *     euler_rows(kind, f, t, p, out)  -> -1, or the index of the first non-finite angle
 *                                        (kind 0: ZYZ, rotlib.euler; 1: RPY, rotlib.rpy)
 *
 * Buffers are contiguous float64: k and w hold n 3-vectors, q n 4-vectors, theta n angles,
 * out n row-major 3x3 matrices. The GIL is released once per call.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <float.h>

/* rotation_entries: r = c I + a [k]x + b k k^T */
static inline void
rotation_entries(double x, double y, double z, double a, double b, double c, double *r)
{
    double bx = b * x, by = b * y, bz = b * z;
    double xy = bx * y, xz = bx * z, yz = by * z;
    double ax = a * x, ay = a * y, az = a * z;
    r[0] = bx * x + c;  r[1] = xy - az;  r[2] = xz + ay;
    r[3] = xy + az;  r[4] = by * y + c;  r[5] = yz - ax;
    r[6] = xz - ay;  r[7] = yz + ax;  r[8] = bz * z + c;
}

/* largest |v_i| (max_abs) */
static inline double
max_abs(const double *v, int m)
{
    double s = fabs(v[0]);
    for (int i = 1; i < m; i++)
        if (fabs(v[i]) > s)
            s = fabs(v[i]);
    return s;
}

/* half_angle_coefficients: (s_θ, v_θ, c_θ) from the half angle */
static inline void
half_angle_coefficients(double half, double *a, double *b, double *c)
{
    double sh = sin(half), ch = cos(half), s2 = 2.0 * sh;
    *a = s2 * ch;
    *b = s2 * sh;
    *c = (ch - sh) * (ch + sh);
}

/* axis_angle_entries */
static inline int
axis_angle_one(const double *k, double theta, double *r)
{
    double scale = max_abs(k, 3);
    if (scale == 0.0)
        return 0;
    double x = k[0] / scale, y = k[1] / scale, z = k[2] / scale;
    double n = 1.0 / sqrt(x * x + y * y + z * z), a, b, c;
    half_angle_coefficients(0.5 * theta, &a, &b, &c);
    rotation_entries(x * n, y * n, z * n, a, b, c, r);
    return 1;
}

/* rotvec_entries */
static inline void
rotvec_one(const double *w, double *r)
{
    double scale = max_abs(w, 3);
    if (!(scale > 0.0))
        scale = 1.0;
    double x = w[0] / scale, y = w[1] / scale, z = w[2] / scale;
    double n = sqrt(x * x + y * y + z * z), n1 = 1.0 / (n > 0.0 ? n : 1.0), a, b, c;
    half_angle_coefficients(n * (0.5 * scale), &a, &b, &c);
    rotation_entries(x * n1, y * n1, z * n1, a, b, c, r);
}

/* quaternion_entries */
static inline int
quaternion_one(const double *q, double *r)
{
    double scale = max_abs(q, 4);
    if (scale == 0.0)
        return 0;
    double w = q[0] / scale, x = q[1] / scale, y = q[2] / scale, z = q[3] / scale;
    double n2 = w * w + x * x + y * y + z * z;
    double b = 2.0 / n2, a = w * b, c = a * w - 1.0;
    rotation_entries(x, y, z, a, b, c, r);
    return 1;
}

/* _zyz_entries (rotlib/euler.py) */
static inline void
zyz_one(double f, double t, double p, double *r)
{
    double cf = cos(f), sf = sin(f), ct = cos(t), st = sin(t), cp = cos(p), sp = sin(p);
    r[0] = cf * ct * cp - sf * sp;  r[1] = -cf * ct * sp - sf * cp;  r[2] = cf * st;
    r[3] = sf * ct * cp + cf * sp;  r[4] = -sf * ct * sp + cf * cp;  r[5] = sf * st;
    r[6] = -st * cp;  r[7] = st * sp;  r[8] = ct;
}

/* _rpy_entries (rotlib/rpy.py) */
static inline void
rpy_one(double f, double t, double p, double *r)
{
    double cf = cos(f), sf = sin(f), ct = cos(t), st = sin(t), cp = cos(p), sp = sin(p);
    r[0] = cf * ct;  r[1] = -sf * cp + cf * st * sp;  r[2] = sf * sp + cf * st * cp;
    r[3] = sf * ct;  r[4] = cf * cp + sf * st * sp;  r[5] = -cf * sp + sf * st * cp;
    r[6] = -st;  r[7] = ct * sp;  r[8] = ct * cp;
}

/* Buffers of m n doubles (n from the output's 9 n), or an error set. */
static int
sizes_ok(Py_buffer *in, const int *m, int n_in, Py_buffer *out, Py_ssize_t *n)
{
    *n = out->len / (Py_ssize_t)(9 * sizeof(double));
    int ok = out->len == *n * 9 * (Py_ssize_t)sizeof(double);
    for (int i = 0; i < n_in; i++)
        ok = ok && in[i].len == *n * m[i] * (Py_ssize_t)sizeof(double);
    if (!ok)
        PyErr_SetString(PyExc_ValueError, "rotlib._kernel: buffer sizes do not match "
                        "(contiguous float64 inputs and an output of 9 n expected)");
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
axis_angle_rows(PyObject *self, PyObject *args)
{
    Py_buffer in[2], out;
    static const int m[2] = {3, 1};
    Py_ssize_t n, i, bad = -1;
    if (!PyArg_ParseTuple(args, "y*y*w*", &in[0], &in[1], &out))
        return NULL;
    if (!sizes_ok(in, m, 2, &out, &n)) {
        release(2, in, &out);
        return NULL;
    }
    const double *k = in[0].buf, *theta = in[1].buf;
    double *r = out.buf;
    Py_BEGIN_ALLOW_THREADS
    for (i = 0; i < n; i++)
        if (!axis_angle_one(k + 3 * i, theta[i], r + 9 * i)) {
            bad = i;
            break;
        }
    Py_END_ALLOW_THREADS
    release(2, in, &out);
    return PyLong_FromSsize_t(bad);
}

static PyObject *
rotvec_rows(PyObject *self, PyObject *args)
{
    Py_buffer in[1], out;
    static const int m[1] = {3};
    Py_ssize_t n;
    if (!PyArg_ParseTuple(args, "y*w*", &in[0], &out))
        return NULL;
    if (!sizes_ok(in, m, 1, &out, &n)) {
        release(1, in, &out);
        return NULL;
    }
    const double *w = in[0].buf;
    double *r = out.buf;
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t i = 0; i < n; i++)
        rotvec_one(w + 3 * i, r + 9 * i);
    Py_END_ALLOW_THREADS
    release(1, in, &out);
    Py_RETURN_NONE;
}

static PyObject *
quaternion_rows(PyObject *self, PyObject *args)
{
    Py_buffer in[1], out;
    static const int m[1] = {4};
    Py_ssize_t n, i, bad = -1;
    if (!PyArg_ParseTuple(args, "y*w*", &in[0], &out))
        return NULL;
    if (!sizes_ok(in, m, 1, &out, &n)) {
        release(1, in, &out);
        return NULL;
    }
    const double *q = in[0].buf;
    double *r = out.buf;
    Py_BEGIN_ALLOW_THREADS
    for (i = 0; i < n; i++)
        if (!quaternion_one(q + 4 * i, r + 9 * i)) {
            bad = i;
            break;
        }
    Py_END_ALLOW_THREADS
    release(1, in, &out);
    return PyLong_FromSsize_t(bad);
}

static PyObject *
euler_rows(PyObject *self, PyObject *args)
{
    Py_buffer in[3], out;
    static const int m[3] = {1, 1, 1};
    Py_ssize_t n, i, bad = -1;
    int kind;
    if (!PyArg_ParseTuple(args, "iy*y*y*w*", &kind, &in[0], &in[1], &in[2], &out))
        return NULL;
    if (!sizes_ok(in, m, 3, &out, &n)) {
        release(3, in, &out);
        return NULL;
    }
    if (kind != 0 && kind != 1) {
        release(3, in, &out);
        PyErr_SetString(PyExc_ValueError, "rotlib._kernel.euler_rows: kind 0 (ZYZ) or 1 (RPY)");
        return NULL;
    }
    const double *f = in[0].buf, *t = in[1].buf, *p = in[2].buf;
    double *r = out.buf;
    Py_BEGIN_ALLOW_THREADS
    for (i = 0; i < n; i++) {
        if (!(isfinite(f[i]) && isfinite(t[i]) && isfinite(p[i]))) {
            bad = i;
            break;
        }
        if (kind == 0)
            zyz_one(f[i], t[i], p[i], r + 9 * i);
        else
            rpy_one(f[i], t[i], p[i], r + 9 * i);
    }
    Py_END_ALLOW_THREADS
    release(3, in, &out);
    return PyLong_FromSsize_t(bad);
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

/* _orthonormality (rotlib/so3.py) of one row-major matrix: whether err <= tol and det > 0 */
static inline int
is_rotation_one(const double *e, double tol)
{
    double r11 = e[0], r12 = e[1], r13 = e[2];
    double r21 = e[3], r22 = e[4], r23 = e[5];
    double r31 = e[6], r32 = e[7], r33 = e[8];
    double m = fabs(r11 * r11 + r21 * r21 + r31 * r31 - 1.0);
    m = max_nan(m, fabs(r12 * r12 + r22 * r22 + r32 * r32 - 1.0));
    m = max_nan(m, fabs(r13 * r13 + r23 * r23 + r33 * r33 - 1.0));
    m = max_nan(m, fabs(r11 * r12 + r21 * r22 + r31 * r32));
    m = max_nan(m, fabs(r11 * r13 + r21 * r23 + r31 * r33));
    m = max_nan(m, fabs(r12 * r13 + r22 * r23 + r32 * r33));
    double det = (r11 * (r22 * r33 - r23 * r32) - r12 * (r21 * r33 - r23 * r31)
                  + r13 * (r21 * r32 - r22 * r31));
    return m <= tol && det > 0;
}

static inline double
max3(double a, double b, double c)  /* numpy.maximum.reduce of finite values */
{
    double m = a > b ? a : b;
    return m > c ? m : c;
}

/* _shepperd (rotlib/quaternion.py): unit q = (w, x, y, z), w >= 0 */
static inline void
shepperd_one(const double *e, double *q)
{
    double r11 = e[0], r12 = e[1], r13 = e[2];
    double r21 = e[3], r22 = e[4], r23 = e[5];
    double r31 = e[6], r32 = e[7], r33 = e[8];
    double a = r32 - r23, b = r13 - r31, c = r21 - r12;
    double d = r12 + r21, f = r13 + r31, g = r23 + r32;
    double dw = 1.0 + r11 + r22 + r33, dx = 1.0 + r11 - r22 - r33;
    double dy = 1.0 - r11 + r22 - r33, dz = 1.0 - r11 - r22 + r33;
    double w, x, y, z;
    if (dw >= max3(dx, dy, dz)) {
        w = dw;  x = a;  y = b;  z = c;
    } else if (dx >= (dy > dz ? dy : dz)) {
        w = a;  x = dx;  y = d;  z = f;
    } else if (dy >= dz) {
        w = b;  x = d;  y = dy;  z = g;
    } else {
        w = c;  x = f;  y = g;  z = dz;
    }
    double lead = w != 0 ? w : (x != 0 ? x : (y != 0 ? y : z));
    double inv = (lead < 0 ? -1.0 : 1.0) / sqrt(w * w + x * x + y * y + z * z);
    q[0] = w * inv;  q[1] = x * inv;  q[2] = y * inv;  q[3] = z * inv;
}

/* _rotvec (rotlib/quaternion.py): θ k from the unit quaternion, w >= 0 */
static inline void
rotvec_of(const double *q, double *v)
{
    double w = q[0], x = q[1], y = q[2], z = q[3];
    double n2 = x * x + y * y + z * z, f = 1.0;
    if (n2 < DBL_MIN) {                 /* θ < ~1e-150: rescaled exactly, by 2^600 */
        f = 0x1p600;
        n2 = (x * f) * (x * f) + (y * f) * (y * f) + (z * f) * (z * f);
    }
    double n = sqrt(n2) / f;
    double factor = n > 0 ? 2.0 * atan2(n, w) / n : 2.0;
    v[0] = factor * x;  v[1] = factor * y;  v[2] = factor * z;
}

static PyObject *
shepperd_rows(PyObject *self, PyObject *args)
{
    Py_buffer r, out;
    Py_ssize_t n, i, bad = -1;
    int kind;
    double tol;
    if (!PyArg_ParseTuple(args, "iy*dw*", &kind, &r, &tol, &out))
        return NULL;
    int width = kind == 0 ? 4 : 3;
    n = r.len / (Py_ssize_t)(9 * sizeof(double));
    if ((kind != 0 && kind != 1) || r.len != n * 9 * (Py_ssize_t)sizeof(double)
            || out.len != n * width * (Py_ssize_t)sizeof(double)) {
        PyBuffer_Release(&r);
        PyBuffer_Release(&out);
        PyErr_SetString(PyExc_ValueError, "rotlib._kernel.shepperd_rows: kind 0 or 1, 9 n "
                        "float64 in and 4 n (kind 0) or 3 n (kind 1) out expected");
        return NULL;
    }
    const double *e = r.buf;
    double *o = out.buf, q[4];
    Py_BEGIN_ALLOW_THREADS
    for (i = 0; i < n; i++) {
        if (!is_rotation_one(e + 9 * i, tol)) {
            bad = i;
            break;
        }
        if (kind == 0) {
            shepperd_one(e + 9 * i, o + 4 * i);
        } else {
            shepperd_one(e + 9 * i, q);
            rotvec_of(q, o + 3 * i);
        }
    }
    Py_END_ALLOW_THREADS
    PyBuffer_Release(&r);
    PyBuffer_Release(&out);
    return PyLong_FromSsize_t(bad);
}

static PyMethodDef methods[] = {
    {"axis_angle_rows", axis_angle_rows, METH_VARARGS,
     "axis_angle_rows(k, theta, out): R_{k,theta} into out (n, 9); -1, or the index of the"
     " first zero axis."},
    {"rotvec_rows", rotvec_rows, METH_VARARGS,
     "rotvec_rows(w, out): exp([w]x) into out (n, 9)."},
    {"quaternion_rows", quaternion_rows, METH_VARARGS,
     "quaternion_rows(q, out): R(q) into out (n, 9); -1, or the index of the first zero"
     " quaternion."},
    {"orthonormality", orthonormality, METH_VARARGS,
     "orthonormality(r, err, det): max |R^T R - I| and det R of the matrices whose entries"
     " are the rows of r (9, n)."},
    {"shepperd_rows", shepperd_rows, METH_VARARGS,
     "shepperd_rows(kind, r, tol, out): the unit quaternions (kind 0) or rotation vectors"
     " (kind 1) of the matrices r (n, 9) into out; -1, or the index of the first matrix that"
     " is not a rotation within tol (out is then partly written)."},
    {"euler_rows", euler_rows, METH_VARARGS,
     "euler_rows(kind, phi, theta, psi, out): R_ZYZ (kind 0) or R_RPY (kind 1) into out"
     " (n, 9); -1, or the index of the first sample with a non-finite angle (out is then"
     " partly written)."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_kernel", NULL, -1, methods};

PyMODINIT_FUNC
PyInit__kernel(void)
{
    return PyModule_Create(&module);
}
