"""One formula per map: a single call gives the bits of its row in a batch, and the compiled
loops (rotlib/_kernel.c) give the bits of the numpy evaluation (ROTLIB_NO_C=1).

The inputs mix random samples, near-singular ones (gimbal lock, θ near 0 and π, the 1e-15
threshold from both sides) and extremes (vectors up to 1e300 and down to subnormal, angles of
many turns). Before, the axis-angle batch used tan(θ/2) after a Cody-Waite reduction while the
single call used sin and cos of θ/2 (rows differed in 1,982 of 2,000 samples), the batch
rotation vector squared θ and lost the w w^T term beyond 1e154, and the compiled axis-angle
loop differed from numpy in the last bit.
"""
import math
import os
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import rotlib as rl
from rotlib import _compiled

pytestmark = pytest.mark.filterwarnings("error::RuntimeWarning")

N = 400


def _angles(rng):
    near = [0.0, 1e-300, 5e-324, 1e-16, 9e-16, 1e-15, 1.1e-15, 1e-12, math.pi / 2,
            math.pi / 2 - 9e-16, math.pi / 2 + 9e-16, math.pi, math.pi - 9e-16,
            math.nextafter(math.pi, 0), 1e6, -3e7, 1e300, -1e300, 2.0 ** 40 + 0.5]
    a = rng.uniform(-4, 4, N)
    a[:len(near)] = near
    a[len(near):2 * len(near)] = -np.array(near)
    return a


def _vectors(rng, m):
    v = rng.normal(size=(N, m))
    v[0:20] *= 10.0 ** rng.integers(-300, 300, size=(20, 1))
    v[20:40, 1:] *= 1e-170                               # one large and two tiny components
    v[40] = [1e155, 0, 0, 0][:m]
    v[41] = [1e300, 1e300, -1e300, 1e300][:m]
    v[42] = [5e-324, 0, 0, 0][:m]
    v[43] = [0.6, 0.0, 0.8, 0.0][:m]
    v[44:60] /= np.linalg.norm(v[44:60], axis=1, keepdims=True)   # unit to rounding
    v[60, 0] = 1e-160
    v[60, 1:] = 0.0
    return v


def _matrices(rng):
    R = rl.rotvec_to_matrix(rng.normal(size=(N, 3)))
    theta = np.array([0.0, 1e-16, 9e-16, 1e-15, 1.1e-15, 1e-12, math.pi - 9e-16, math.pi,
                      math.pi - 1e-12])
    k = len(theta)
    R[:k] = rl.zyz_to_matrix(0.7, theta, 0.3)
    R[k:2 * k] = rl.rpy_to_matrix(0.7, math.pi / 2 - theta, 0.3)
    R[2 * k:3 * k] = rl.rpy_to_matrix(0.7, theta - math.pi / 2, 0.3)
    R[3 * k:4 * k] = rl.axis_angle_to_matrix([0.48, -0.6, 0.64], theta)
    R[4 * k] = np.eye(3)
    R[4 * k + 1] = np.diag([1.0, -1.0, -1.0])
    return R


def inputs(seed=20):
    rng = np.random.default_rng(seed)
    return {"angles": [_angles(rng) for _ in range(3)], "v3": _vectors(rng, 3),
            "v4": _vectors(rng, 4), "v4b": _vectors(rng, 4)[::-1].copy(), "R": _matrices(rng),
            "R1": _matrices(rng)[::-1].copy(), "t": rng.uniform(0, 1, N)}


def maps(x):
    """name -> (function, batch arguments, keyword arguments): every public map."""
    a, b, c = x["angles"]
    deg = {"degrees": True}
    out = {name: (getattr(rl, name), (a,), {}) for name in ("rotx", "roty", "rotz")}
    out["rotz (degrees)"] = (rl.rotz, (a,), deg)
    for name in ("zyz_to_matrix", "rpy_to_matrix"):
        out[name] = (getattr(rl, name), (a, b, c), {})
        out[name + " (degrees)"] = (getattr(rl, name), (a, b, c), deg)
    axes = x["v3"].copy()
    axes[~axes.any(axis=1)] = 1.0
    out["axis_angle_to_matrix"] = (rl.axis_angle_to_matrix, (axes, a), {})
    out["axis_angle_to_matrix (degrees)"] = (rl.axis_angle_to_matrix, (axes, a), deg)
    out["rotvec_to_matrix"] = (rl.rotvec_to_matrix, (x["v3"],), {})
    out["quaternion_to_matrix"] = (rl.quaternion_to_matrix, (x["v4"],), {})
    out["quaternion_multiply"] = (rl.quaternion_multiply,
                                  (x["v4"] / np.abs(x["v4"]).max(axis=1, keepdims=True),
                                   x["v4b"] / np.abs(x["v4b"]).max(axis=1, keepdims=True)), {})
    out["skew"] = (rl.skew, (x["v3"],), {})
    for name in ("matrix_to_zyz", "matrix_to_rpy"):
        for branch in (1, -1):
            out[f"{name} (branch {branch})"] = (getattr(rl, name), (x["R"],), {"branch": branch})
        out[name + " (degrees)"] = (getattr(rl, name), (x["R"],), deg)
    for name in ("matrix_to_quaternion", "matrix_to_rotvec", "is_rotation",
                 "zyz_singular_margin", "rpy_singular_margin"):
        out[name] = (getattr(rl, name), (x["R"],), {})
    out["matrix_to_axis_angle"] = (rl.matrix_to_axis_angle, (x["R"],), {})
    out["matrix_to_axis_angle (degrees)"] = (rl.matrix_to_axis_angle, (x["R"],), deg)
    out["near_gimbal_lock"] = (rl.near_gimbal_lock, (x["R"], "zyz"), {})
    out["slerp"] = (lambda R0, R1, t: rl.slerp(R0, R1, float(t)) if np.ndim(R0) == 2
                    else np.stack([rl.slerp(R0, R1, tt)[i] for i, tt in enumerate(t)]),
                    (x["R"], x["R1"], x["t"]), {})
    return out


def _batch(f, args, kw):
    out = f(*args, **kw)
    return np.concatenate([np.asarray(o).reshape(N, -1) for o in out], axis=1) \
        if type(out) is tuple else np.asarray(out).reshape(N, -1)


def batches(seed=20):
    """name -> the batch result (N, k) of every map, as bytes-comparable arrays."""
    return {name: _batch(*spec) for name, spec in maps(inputs(seed)).items()}


@pytest.mark.parametrize("name", list(maps(inputs())))
def test_a_single_call_gives_the_bits_of_its_row_in_a_batch(name):
    f, args, kw = maps(inputs())[name]
    got = _batch(f, args, kw)
    rows = [args[0]] if name != "near_gimbal_lock" else [args[0]]
    for i in range(N):
        one = f(*(a[i] if isinstance(a, np.ndarray) else a for a in args), **kw)
        one = np.concatenate([np.ravel(o) for o in one]) if type(one) is tuple else np.ravel(one)
        if not np.array_equal(one.view(np.uint8) if one.dtype != bool else one,
                              got[i].view(np.uint8) if got.dtype != bool else got[i]):
            pytest.fail(f"{name}: sample {i} ({[np.asarray(a[i]).tolist() for a in rows]}): "
                        f"single {one.tolist()} != batch row {got[i].tolist()}")


def test_slerp_of_a_batch_of_pairs_gives_the_rows_of_single_calls():
    x = inputs()
    R0, R1, t = x["R"][:20], x["R1"][:20], np.array([0.0, 0.3, 1.0])
    got = rl.slerp(R0, R1, t)
    assert got.shape == (3, 20, 3, 3)
    for j, tt in enumerate(t):
        for i in range(20):
            np.testing.assert_array_equal(got[j, i], rl.slerp(R0[i], R1[i], float(tt)))


@pytest.mark.skipif(not _compiled.COMPILED, reason="rotlib/_kernel.c was not built here")
def test_without_the_compiled_loops_every_map_gives_the_same_bits():
    """ROTLIB_NO_C=1 (a machine without a C compiler) gives the same bits for every map."""
    here = Path(__file__).resolve().parent
    code = ("import pickle, sys; sys.path.insert(0, sys.argv[1]); import test_one_formula as t;"
            "from rotlib import _compiled; assert not _compiled.COMPILED;"
            "sys.stdout.buffer.write(pickle.dumps(t.batches()))")
    run = subprocess.run([sys.executable, "-c", code, str(here)], capture_output=True,
                         env={**os.environ, "ROTLIB_NO_C": "1"})
    assert run.returncode == 0, run.stderr.decode()
    without = pickle.loads(run.stdout)
    for name, got in batches().items():
        assert got.tobytes() == without[name].tobytes(), name


def test_the_rotation_vector_batch_is_right_for_any_finite_vector():
    """The batch squared θ = |w|: beyond 1e154 the w w^T term vanished (R[0, 0] = -0.9994)."""
    w = np.array([[1e155, 0, 0], [0, 0.1, 0]])
    got = rl.rotvec_to_matrix(w)
    assert rl.is_rotation(got).all()
    np.testing.assert_array_equal(got[0], rl.rotvec_to_matrix([1e155, 0, 0]))
    np.testing.assert_allclose(got[0], rl.rotx(1e155), rtol=0, atol=1e-15)
    for scale in (1e154, 1e200, 1e300, 1.7e308):
        w = np.array([[scale, 0, 0], [0, -scale, 0], [0, 0, 0.5], [scale, scale, 0]])
        got = rl.rotvec_to_matrix(w)
        assert rl.is_rotation(got, tol=1e-14).all(), scale
        np.testing.assert_allclose(got[0], rl.rotx(scale), rtol=0, atol=1e-15)
        np.testing.assert_allclose(got[1], rl.roty(-scale), rtol=0, atol=1e-15)
