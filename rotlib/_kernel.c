/* The compiled loops of rotlib: the batch form of the formulas of rotlib._rodrigues.
 *
 * Each loop evaluates, sample by sample, exactly the arithmetic of the Python function named
 * beside it, in the same order (and built with -ffp-contract=off, so no fused multiply-add):
 * the single call (Python floats), the numpy batch and this loop give the same bits (the
 * tests check it). Optional: without a C compiler rotlib uses the numpy evaluation.
 *
 *     axis_angle_rows(k, theta, out)  -> -1, or the index of the first zero axis
 *     rotvec_rows(w, out)             -> -1, or the index of the first non-finite vector
 *     quaternion_rows(q, out)         -> -1, or the index of the first zero or non-finite
 *                                        quaternion
 *     orthonormality(r, err, det)     (the check of every function taking a matrix)
 *     shepperd_rows(kind, r, tol, out) -> -1, or the index of the first matrix that fails the
 *                                        check (kind 0: matrix_to_quaternion, out n 4-vectors;
 *                                        1: matrix_to_rotvec, out n 3-vectors; r: n row-major
 *                                        3x3 matrices)
 *     nearest_rows(m, chunk, out, hard) nearest_rotation's quaternion method (rotlib/so3.py,
 *                                        _nearest_by_quaternion) on n row-major 3x3 matrices
 *                                        m, chunk by chunk (its Newton loop stops when the
 *                                        whole chunk has converged, as numpy's does); hard
 *                                        (n bytes): 1 where the SVD is to answer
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

/* rotvec_entries; 0 for a non-finite vector */
static inline int
rotvec_one(const double *w, double *r)
{
    if (!(isfinite(w[0]) && isfinite(w[1]) && isfinite(w[2])))
        return 0;
    double scale = max_abs(w, 3);
    if (!(scale > 0.0))
        scale = 1.0;
    double x = w[0] / scale, y = w[1] / scale, z = w[2] / scale;
    double n = sqrt(x * x + y * y + z * z), n1 = 1.0 / (n > 0.0 ? n : 1.0), a, b, c;
    half_angle_coefficients(n * (0.5 * scale), &a, &b, &c);
    rotation_entries(x * n1, y * n1, z * n1, a, b, c, r);
    return 1;
}

/* quaternion_entries; 0 for a zero or non-finite quaternion */
static inline int
quaternion_one(const double *q, double *r)
{
    double scale = max_abs(q, 4);
    if (scale == 0.0 || !(isfinite(q[0]) && isfinite(q[1]) && isfinite(q[2]) && isfinite(q[3])))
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
    Py_ssize_t n, i, bad = -1;
    if (!PyArg_ParseTuple(args, "y*w*", &in[0], &out))
        return NULL;
    if (!sizes_ok(in, m, 1, &out, &n)) {
        release(1, in, &out);
        return NULL;
    }
    const double *w = in[0].buf;
    double *r = out.buf;
    Py_BEGIN_ALLOW_THREADS
    for (i = 0; i < n; i++)
        if (!rotvec_one(w + 3 * i, r + 9 * i)) {
            bad = i;
            break;
        }
    Py_END_ALLOW_THREADS
    release(1, in, &out);
    return PyLong_FromSsize_t(bad);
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
/* _orthonormality (rotlib/so3.py) of one matrix whose row-major entries are e[0], e[stride],
 * ..., e[8 * stride]: max |R^T R - I| (NaN propagated) and det R. */
static inline void
orthonormality_one(const double *e, Py_ssize_t stride, double *err, double *det)
{
    double r11 = e[0], r12 = e[stride], r13 = e[2 * stride];
    double r21 = e[3 * stride], r22 = e[4 * stride], r23 = e[5 * stride];
    double r31 = e[6 * stride], r32 = e[7 * stride], r33 = e[8 * stride];
    double m = fabs(r11 * r11 + r21 * r21 + r31 * r31 - 1.0);
    m = max_nan(m, fabs(r12 * r12 + r22 * r22 + r32 * r32 - 1.0));
    m = max_nan(m, fabs(r13 * r13 + r23 * r23 + r33 * r33 - 1.0));
    m = max_nan(m, fabs(r11 * r12 + r21 * r22 + r31 * r32));
    m = max_nan(m, fabs(r11 * r13 + r21 * r23 + r31 * r33));
    m = max_nan(m, fabs(r12 * r13 + r22 * r23 + r32 * r33));
    *err = m;
    *det = (r11 * (r22 * r33 - r23 * r32) - r12 * (r21 * r33 - r23 * r31)
            + r13 * (r21 * r32 - r22 * r31));
}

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
    for (Py_ssize_t i = 0; i < n; i++)
        orthonormality_one(e + i, n, out_err + i, out_det + i);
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
    double err, det;
    orthonormality_one(e, 1, &err, &det);
    return err <= tol && det > 0;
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


/* _minors (rotlib/so3.py) of the 4x4 matrix a */
static inline void
minors4(const double a[4][4], double *top, double *bottom)
{
    static const int pairs[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
    for (int k = 0; k < 6; k++) {
        int i = pairs[k][0], j = pairs[k][1];
        top[k] = a[0][i] * a[1][j] - a[1][i] * a[0][j];
        bottom[k] = a[2][i] * a[3][j] - a[3][i] * a[2][j];
    }
}

/* The scaled entries of sample i and K (rotlib/so3.py, _nearest_by_quaternion) */
static inline void
nearest_k(const double *e, double m[9], double k[4][4])
{
    double scale = fabs(e[0]);
    for (int j = 1; j < 9; j++)
        if (fabs(e[j]) > scale)
            scale = fabs(e[j]);
    if (scale == 0)
        scale = 1.0;
    for (int j = 0; j < 9; j++)
        m[j] = e[j] / scale;
    double m11 = m[0], m12 = m[1], m13 = m[2], m21 = m[3], m22 = m[4], m23 = m[5];
    double m31 = m[6], m32 = m[7], m33 = m[8];
    k[0][0] = m11 + m22 + m33;  k[0][1] = m32 - m23;  k[0][2] = m13 - m31;  k[0][3] = m21 - m12;
    k[1][1] = m11 - m22 - m33;  k[1][2] = m12 + m21;  k[1][3] = m13 + m31;
    k[2][2] = m22 - m11 - m33;  k[2][3] = m23 + m32;
    k[3][3] = m33 - m11 - m22;
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < i; j++)
            k[i][j] = k[j][i];
}

/* One chunk of n samples; tmp holds 5 n doubles */
static void
nearest_chunk(const double *e, Py_ssize_t n, double *out, unsigned char *hard, double *tmp)
{
    double *lam = tmp, *c0 = tmp + n, *c1 = tmp + 2 * n, *c2 = tmp + 3 * n, *dp = tmp + 4 * n;
    double m[9], k[4][4], s[6], c[6], step_tol = 1e-15 * 3.0;
    Py_ssize_t i;
    for (i = 0; i < n; i++) {
        nearest_k(e + 9 * i, m, k);
        double m11 = m[0], m12 = m[1], m13 = m[2], m21 = m[3], m22 = m[4], m23 = m[5];
        double m31 = m[6], m32 = m[7], m33 = m[8];
        double frob2 = m11 * m11 + m12 * m12 + m13 * m13 + m21 * m21 + m22 * m22 + m23 * m23
            + m31 * m31 + m32 * m32 + m33 * m33;
        c2[i] = -2.0 * frob2;
        c1[i] = -8.0 * (m11 * (m22 * m33 - m23 * m32) - m12 * (m21 * m33 - m23 * m31)
                        + m13 * (m21 * m32 - m22 * m31));
        minors4((const double (*)[4])k, s, c);
        c0[i] = s[0] * c[5] - s[1] * c[4] + s[2] * c[3] + s[3] * c[2] - s[4] * c[1] + s[5] * c[0];
        lam[i] = sqrt(3.0 * frob2);
    }
    /* the step of each sample's last iteration is kept in hard's place, as a double, below */
    double *step = out;   /* out (9 n) is scratch until the last pass: n doubles of it */
    for (int it = 0; it < 60; it++) {
        double biggest = 0.0;
        for (i = 0; i < n; i++) {
            double l = lam[i], l2 = l * l;
            double d = (4.0 * l2 + 2.0 * c2[i]) * l + c1[i];
            double st = ((l2 + c2[i]) * l2 + c1[i] * l + c0[i]) / d;
            lam[i] = l - st;
            dp[i] = d;
            step[i] = st;
            biggest = max_nan(biggest, fabs(st));
        }
        if (!(biggest > step_tol))
            break;
    }
    for (i = 0; i < n; i++)   /* hard, before out's first n doubles are overwritten */
        hard[i] = !(fabs(dp[i]) > 0.1 * pow(lam[i], 3.0) && fabs(step[i]) <= step_tol);
    for (i = 0; i < n; i++) {
        double a[4][4], b[4][4];
        nearest_k(e + 9 * i, m, k);
        for (int p = 0; p < 4; p++)
            for (int q = 0; q < 4; q++)
                a[p][q] = p == q ? k[p][q] - lam[i] : k[p][q];
        minors4((const double (*)[4])a, s, c);
        double a00 = a[0][0], a01 = a[0][1], a02 = a[0][2], a03 = a[0][3];
        double a11 = a[1][1], a12 = a[1][2], a13 = a[1][3], a22 = a[2][2], a23 = a[2][3];
        double a33 = a[3][3];
        b[0][0] = a11 * c[5] - a12 * c[4] + a13 * c[3];
        b[0][1] = -a01 * c[5] + a02 * c[4] - a03 * c[3];
        b[0][2] = a13 * s[5] - a23 * s[4] + a33 * s[3];
        b[0][3] = -a12 * s[5] + a22 * s[4] - a23 * s[3];
        b[1][1] = a00 * c[5] - a02 * c[2] + a03 * c[1];
        b[1][2] = -a03 * s[5] + a23 * s[2] - a33 * s[1];
        b[1][3] = a02 * s[5] - a22 * s[2] + a23 * s[1];
        b[2][2] = a03 * s[4] - a13 * s[2] + a33 * s[0];
        b[2][3] = -a02 * s[4] + a12 * s[2] - a23 * s[0];
        b[3][3] = a02 * s[3] - a12 * s[1] + a22 * s[0];
        b[1][0] = b[0][1];  b[2][0] = b[0][2];  b[3][0] = b[0][3];
        b[2][1] = b[1][2];  b[3][1] = b[1][3];  b[3][2] = b[2][3];
        double d0 = fabs(b[0][0]), d1 = fabs(b[1][1]), d2 = fabs(b[2][2]), d3 = fabs(b[3][3]);
        int row = d0 >= max_nan(max_nan(d1, d2), d3) ? 0 : d1 >= max_nan(d2, d3) ? 1
            : d2 >= d3 ? 2 : 3;
        double w = b[row][0], x = b[row][1], y = b[row][2], z = b[row][3];
        double inv = 1.0 / sqrt(w * w + x * x + y * y + z * z);
        w = w * inv;  x = x * inv;  y = y * inv;  z = z * inv;
        double xx = x * x, yy = y * y, zz = z * z;
        double xy = x * y, xz = x * z, yz = y * z, wx = w * x, wy = w * y, wz = w * z;
        double *r = out + 9 * i;
        r[0] = 1.0 - 2.0 * (yy + zz);  r[1] = 2.0 * (xy - wz);  r[2] = 2.0 * (xz + wy);
        r[3] = 2.0 * (xy + wz);  r[4] = 1.0 - 2.0 * (xx + zz);  r[5] = 2.0 * (yz - wx);
        r[6] = 2.0 * (xz - wy);  r[7] = 2.0 * (yz + wx);  r[8] = 1.0 - 2.0 * (xx + yy);
    }
}

static PyObject *
nearest_rows(PyObject *self, PyObject *args)
{
    Py_buffer e, out, hard;
    Py_ssize_t chunk, n;
    if (!PyArg_ParseTuple(args, "y*nw*w*", &e, &chunk, &out, &hard))
        return NULL;
    n = e.len / (Py_ssize_t)(9 * sizeof(double));
    if (chunk < 1 || e.len != n * 9 * (Py_ssize_t)sizeof(double) || out.len != e.len
            || hard.len != n) {
        PyBuffer_Release(&e);
        PyBuffer_Release(&out);
        PyBuffer_Release(&hard);
        PyErr_SetString(PyExc_ValueError, "rotlib._kernel.nearest_rows: 9 n float64 in and "
                        "out, n bytes of hard and a positive chunk expected");
        return NULL;
    }
    double *tmp = PyMem_RawMalloc(5 * (size_t)(chunk < n ? chunk : (n > 0 ? n : 1))
                                  * sizeof(double));
    if (tmp == NULL) {
        PyBuffer_Release(&e);
        PyBuffer_Release(&out);
        PyBuffer_Release(&hard);
        return PyErr_NoMemory();
    }
    const double *m = e.buf;
    double *o = out.buf;
    unsigned char *h = hard.buf;
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t start = 0; start < n; start += chunk) {
        Py_ssize_t len = n - start < chunk ? n - start : chunk;
        nearest_chunk(m + 9 * start, len, o + 9 * start, h + start, tmp);
    }
    Py_END_ALLOW_THREADS
    PyMem_RawFree(tmp);
    PyBuffer_Release(&e);
    PyBuffer_Release(&out);
    PyBuffer_Release(&hard);
    Py_RETURN_NONE;
}

static PyMethodDef methods[] = {
    {"axis_angle_rows", axis_angle_rows, METH_VARARGS,
     "axis_angle_rows(k, theta, out): R_{k,theta} into out (n, 9); -1, or the index of the"
     " first zero axis."},
    {"rotvec_rows", rotvec_rows, METH_VARARGS,
     "rotvec_rows(w, out): exp([w]x) into out (n, 9); -1, or the index of the first"
     " non-finite vector."},
    {"quaternion_rows", quaternion_rows, METH_VARARGS,
     "quaternion_rows(q, out): R(q) into out (n, 9); -1, or the index of the first zero"
     " or non-finite quaternion."},
    {"orthonormality", orthonormality, METH_VARARGS,
     "orthonormality(r, err, det): max |R^T R - I| and det R of the matrices whose entries"
     " are the rows of r (9, n)."},
    {"shepperd_rows", shepperd_rows, METH_VARARGS,
     "shepperd_rows(kind, r, tol, out): the unit quaternions (kind 0) or rotation vectors"
     " (kind 1) of the matrices r (n, 9) into out; -1, or the index of the first matrix that"
     " is not a rotation within tol (out is then partly written)."},
    {"nearest_rows", nearest_rows, METH_VARARGS,
     "nearest_rows(m, chunk, out, hard): nearest_rotation's quaternion answer for the"
     " matrices m (n, 9) into out (n, 9), chunk by chunk; hard (n bytes) marks those left to"
     " the SVD."},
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
