"""Benchmark: rotlib against scipy.spatial.transform.Rotation and transforms3d, in one run.

For each operation (matrix -> ZYZ, matrix -> RPY, matrix -> axis-angle, the three forward
maps, and nearest_rotation against scipy's orthonormalising ``from_matrix``) it measures,
side by side:

- throughput on N = 1,000,000 rotations (best of three; transforms3d has no batch API, so its
  per-rotation Python loop is timed on a subset and reported as a rate), and the ratio to
  scipy at N = 1e3, 1e4, 1e5, 1e6;
- single-call latency (median over timeit repeats), and is_rotation on one matrix;
- peak memory of one batch call (tracemalloc, which sees numpy's allocations), and what it
  allocates beyond its output;
- round-trip accuracy, max Frobenius |forward(inverse(R)) - R|, on random and near-singular
  sets (the seeded sets of tests/strategies.py), and nearest_rotation against the SVD;
- matrix -> ZYZ on 2,000,000 matrices alone and beside a busy Python thread
  (``while True: pass``), rotlib and scipy;

and prints the ratios rotlib / scipy next to the targets below (bench/README.md). Run it as

    python3 bench/bench_rotations.py            # N = 1,000,000, about a minute or two
    python3 bench/bench_rotations.py --n 100000 # quicker

Not a test: nothing here fails; the "target" column says met or MISSED.
"""

import argparse
import os
import platform
import statistics
import subprocess
import sys
import time
import timeit
import tracemalloc
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Optional

import numpy as np

import rotlib as rl

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
from strategies import (frobenius, ref_quaternion, sample_sets, svd_nearest,  # noqa: E402
                        well_conditioned)

try:
    from scipy.spatial.transform import Rotation
except ImportError:                                   # a bench-only dependency
    Rotation = None
try:
    import transforms3d
    from transforms3d import axangles as t3d_axangles
    from transforms3d import euler as t3d_euler
except ImportError:
    transforms3d = None


# ---------------------------------------------------------------------------------------------
# The operations: one callable per library, on that library's natural input format
# ---------------------------------------------------------------------------------------------

@dataclass
class Op:
    """One operation, its targets and its implementations."""

    name: str
    speed_target: float                       # rotlib throughput / scipy throughput, at least
    kind: str                                 # "inverse" (matrices in) or "forward"
    rotlib: Callable
    scipy: Optional[Callable]
    t3d: Optional[Callable]                   # one rotation per call: it has no batch API
    rotlib_one: Callable                      # single-call forms
    scipy_one: Optional[Callable]


def _scipy_euler(seq):
    return lambda R: Rotation.from_matrix(R).as_euler(seq)


def _scipy_from_euler(seq):
    return lambda A: Rotation.from_euler(seq, A).as_matrix()


def _t3d_loop(fn):
    """Apply a per-rotation transforms3d function to every item of a batch input."""
    return lambda *batch: [fn(*item) for item in zip(*batch)]


def _scipy_nearest(M):
    return Rotation.from_matrix(M).as_matrix()        # orthonormalises a non-rotation


def operations():
    """The inverse and forward maps, and nearest_rotation."""
    sp = Rotation is not None
    t3 = transforms3d is not None
    return [
        Op("matrix -> ZYZ", 5, "inverse", rl.matrix_to_zyz,
           _scipy_euler("ZYZ") if sp else None,
           (lambda R: t3d_euler.mat2euler(R, "rzyz")) if t3 else None,
           rl.matrix_to_zyz, _scipy_euler("ZYZ") if sp else None),
        Op("matrix -> RPY", 5, "inverse", rl.matrix_to_rpy,
           _scipy_euler("ZYX") if sp else None,
           (lambda R: t3d_euler.mat2euler(R, "rzyx")) if t3 else None,
           rl.matrix_to_rpy, _scipy_euler("ZYX") if sp else None),
        Op("matrix -> axis-angle", 3, "inverse", rl.matrix_to_axis_angle,
           (lambda R: Rotation.from_matrix(R).as_rotvec()) if sp else None,
           t3d_axangles.mat2axangle if t3 else None,
           rl.matrix_to_axis_angle,
           (lambda R: Rotation.from_matrix(R).as_rotvec()) if sp else None),
        Op("ZYZ -> matrix", 3, "zyz", rl.zyz_to_matrix,
           _scipy_from_euler("ZYZ") if sp else None,
           (lambda a, b, c: t3d_euler.euler2mat(a, b, c, "rzyz")) if t3 else None,
           rl.zyz_to_matrix, _scipy_from_euler("ZYZ") if sp else None),
        Op("RPY -> matrix", 3, "rpy", rl.rpy_to_matrix,
           _scipy_from_euler("ZYX") if sp else None,
           (lambda a, b, c: t3d_euler.euler2mat(a, b, c, "rzyx")) if t3 else None,
           rl.rpy_to_matrix, _scipy_from_euler("ZYX") if sp else None),
        Op("axis-angle -> matrix", 1.5, "axis-angle", rl.axis_angle_to_matrix,
           (lambda k, t: Rotation.from_rotvec(k * t[:, None]).as_matrix()) if sp else None,
           t3d_axangles.axangle2mat if t3 else None,
           rl.axis_angle_to_matrix,
           (lambda k, t: Rotation.from_rotvec(k * t).as_matrix()) if sp else None),
        Op("nearest_rotation", 1, "noisy", rl.nearest_rotation,
           _scipy_nearest if sp else None, None, rl.nearest_rotation,
           _scipy_nearest if sp else None),
        # the quaternion and rotation-vector maps (scipy's quaternions in rotlib's order)
        Op("matrix -> quaternion", 3, "inverse", rl.matrix_to_quaternion,
           (lambda R: Rotation.from_matrix(R).as_quat(scalar_first=True)) if sp else None,
           None, rl.matrix_to_quaternion,
           (lambda R: Rotation.from_matrix(R).as_quat(scalar_first=True)) if sp else None),
        Op("matrix -> rotvec", 3, "inverse", rl.matrix_to_rotvec,
           (lambda R: Rotation.from_matrix(R).as_rotvec()) if sp else None, None,
           rl.matrix_to_rotvec, (lambda R: Rotation.from_matrix(R).as_rotvec()) if sp else None),
        Op("quaternion -> matrix", 1, "quaternion", rl.quaternion_to_matrix,
           (lambda q: Rotation.from_quat(q, scalar_first=True).as_matrix()) if sp else None,
           None, rl.quaternion_to_matrix,
           (lambda q: Rotation.from_quat(q, scalar_first=True).as_matrix()) if sp else None),
        Op("rotvec -> matrix", 1, "rotvec", rl.rotvec_to_matrix,
           (lambda w: Rotation.from_rotvec(w).as_matrix()) if sp else None, None,
           rl.rotvec_to_matrix, (lambda w: Rotation.from_rotvec(w).as_matrix()) if sp else None),
    ]


# ---------------------------------------------------------------------------------------------
# Inputs, batch and single, in each library's format
# ---------------------------------------------------------------------------------------------

def batch_inputs(n, seed=1):
    """Random rotations as matrices, ZYZ/RPY angles and (axis, angle), all seeded."""
    rng = np.random.default_rng(seed)
    R = ref_quaternion(rng.normal(size=(n, 4)))
    angles = rng.uniform(-np.pi, np.pi, (3, n))           # three contiguous arrays
    k = rng.normal(size=(n, 3))
    k /= np.linalg.norm(k, axis=1, keepdims=True)
    theta = rng.uniform(0, np.pi, n)
    noisy = R + rng.normal(scale=1e-3, size=R.shape)      # e.g. a rotation integrated over time
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    w = k * theta[:, None]
    return {
        "inverse": {"rotlib": (R,), "scipy": (R,)},
        "noisy": {"rotlib": (noisy,), "scipy": (noisy,)},
        "zyz": {"rotlib": tuple(angles), "scipy": (angles.T.copy(),)},
        "rpy": {"rotlib": tuple(angles), "scipy": (angles.T.copy(),)},
        "axis-angle": {"rotlib": (k, theta), "scipy": (k, theta)},
        "quaternion": {"rotlib": (q,), "scipy": (q,)},
        "rotvec": {"rotlib": (w,), "scipy": (w,)},
    }


def single_inputs(batch):
    """The first rotation of each batch input: Python floats for angles, as a user has them."""
    R, (a, b, c), (k, t) = (batch["inverse"]["rotlib"][0][0], batch["zyz"]["rotlib"],
                            batch["axis-angle"]["rotlib"])
    M = batch["noisy"]["rotlib"][0][0]
    angles = (float(a[0]), float(b[0]), float(c[0]))
    return {
        "inverse": {"rotlib": (R,), "scipy": (R,)},
        "noisy": {"rotlib": (M,), "scipy": (M,)},
        "zyz": {"rotlib": angles, "scipy": (np.array(angles),)},
        "rpy": {"rotlib": angles, "scipy": (np.array(angles),)},
        "axis-angle": {"rotlib": (k[0], float(t[0])), "scipy": (k[0], float(t[0]))},
        "quaternion": {"rotlib": (batch["quaternion"]["rotlib"][0][0],),
                       "scipy": (batch["quaternion"]["rotlib"][0][0],)},
        "rotvec": {"rotlib": (batch["rotvec"]["rotlib"][0][0],),
                   "scipy": (batch["rotvec"]["rotlib"][0][0],)},
    }


def subset(args, m):
    return tuple(a[:m] for a in args)


# ---------------------------------------------------------------------------------------------
# Measurements
# ---------------------------------------------------------------------------------------------

def throughput(fn, args, repeat=3):
    """Rotations per second of fn(*args): best of `repeat` runs (of several calls each for
    small batches, so that a run takes at least ~0.02 s)."""
    n = len(args[0])
    number = max(1, 20_000 // n)
    best = min(timeit.repeat(lambda: fn(*args), number=number, repeat=repeat)) / number
    return n / best


def ratios_by_size(op, ins, sizes):
    """rotlib throughput / scipy throughput at each batch size (the first rows of `ins`)."""
    return [throughput(op.rotlib, subset(ins["rotlib"], m), 5)
            / throughput(op.scipy, subset(ins["scipy"], m), 5) for m in sizes]


def busy_thread_case(n=2_000_000):
    """Seconds of matrix -> ZYZ on n matrices, alone and beside a busy Python thread.

    A widget callback, a progress thread or a grader's watchdog can be that thread: every
    GIL hand-over then waits for the busy thread's switch interval (5 ms).
    """
    import threading
    R = ref_quaternion(np.random.default_rng(3).normal(size=(n, 4)))
    fns = {"rotlib": lambda: rl.matrix_to_zyz(R)}
    if Rotation is not None:
        fns["scipy"] = lambda: Rotation.from_matrix(R).as_euler("ZYZ")
    alone = {lib: min(timeit.repeat(f, number=1, repeat=3)) for lib, f in fns.items()}
    stop = threading.Event()

    def spin():                                        # pure Python: it holds the GIL
        while not stop.is_set():
            pass

    spinner = threading.Thread(target=spin, daemon=True)
    spinner.start()
    try:
        busy = {lib: min(timeit.repeat(f, number=1, repeat=2)) for lib, f in fns.items()}
    finally:
        stop.set()
        spinner.join()
    return alone, busy


def latency(fn, args, repeat=7):
    """Median seconds per call of fn(*args), each repeat about 0.1 s of calls."""
    timer = timeit.Timer(lambda: fn(*args))
    number, _ = timer.autorange()
    number = max(1, number // 2)
    return statistics.median(t / number for t in timer.repeat(repeat=repeat, number=number))


def peak_memory(fn, args):
    """Peak bytes allocated during one fn(*args) call (tracemalloc; numpy reports to it),
    and the bytes of its result."""
    tracemalloc.start()
    tracemalloc.reset_peak()
    base = tracemalloc.get_traced_memory()[0]
    out = fn(*args)
    peak = tracemalloc.get_traced_memory()[1] - base
    tracemalloc.stop()
    size = sum(np.asarray(o).nbytes for o in (out if isinstance(out, tuple) else (out,)))
    del out
    return peak, size


def nearest_accuracy(n):
    """Max Frobenius |nearest_rotation(M) - SVD answer| on noisy rotations and on
    well-conditioned matrices with det < 0."""
    rng = np.random.default_rng(4)
    R = ref_quaternion(rng.normal(size=(n, 4)))
    noisy = R + rng.normal(scale=1e-3, size=R.shape)
    flipped = well_conditioned(rng, n, (1.0, 1.0, -1.0))
    return {name: frobenius(rl.nearest_rotation(M), svd_nearest(M)).max()
            for name, M in (("noisy rotations", noisy), ("det < 0", flipped))}


def round_trip_errors(R, n_t3d):
    """Max Frobenius round-trip error per library for ZYZ, RPY and axis-angle on R."""
    errs = {}
    errs["matrix -> ZYZ"] = {
        "rotlib": frobenius(rl.zyz_to_matrix(*rl.matrix_to_zyz(R).T), R).max()}
    errs["matrix -> RPY"] = {
        "rotlib": frobenius(rl.rpy_to_matrix(*rl.matrix_to_rpy(R).T), R).max()}
    errs["matrix -> axis-angle"] = {
        "rotlib": frobenius(rl.axis_angle_to_matrix(*rl.matrix_to_axis_angle(R)), R).max()}
    if Rotation is not None:
        with warnings.catch_warnings():                      # "Gimbal lock detected"
            warnings.simplefilter("ignore")
            for name, seq in (("matrix -> ZYZ", "ZYZ"), ("matrix -> RPY", "ZYX")):
                back = Rotation.from_euler(seq, Rotation.from_matrix(R).as_euler(seq))
                errs[name]["scipy"] = frobenius(back.as_matrix(), R).max()
            back = Rotation.from_rotvec(Rotation.from_matrix(R).as_rotvec())
            errs["matrix -> axis-angle"]["scipy"] = frobenius(back.as_matrix(), R).max()
    if transforms3d is not None:
        S = R[:n_t3d]
        for name, axes in (("matrix -> ZYZ", "rzyz"), ("matrix -> RPY", "rzyx")):
            back = [t3d_euler.euler2mat(*t3d_euler.mat2euler(M, axes), axes) for M in S]
            errs[name]["t3d"] = frobenius(np.array(back), S).max()
        back = [t3d_axangles.axangle2mat(*t3d_axangles.mat2axangle(M)) for M in S]
        errs["matrix -> axis-angle"]["t3d"] = frobenius(np.array(back), S).max()
    return errs


def accuracy(n, n_t3d):
    """{op: {lib: (max error on 'uniform', max error near-singular, worst set)}}."""
    per_set = {name: round_trip_errors(R, n_t3d) for name, R in sample_sets(n).items()}
    result = {}
    for op in per_set["uniform"]:
        result[op] = {}
        for lib in per_set["uniform"][op]:
            near = {s: e[op][lib] for s, e in per_set.items() if s != "uniform"}
            worst = max(near, key=near.get)
            result[op][lib] = (per_set["uniform"][op][lib], near[worst], worst)
    return result


# ---------------------------------------------------------------------------------------------
# Report
# ---------------------------------------------------------------------------------------------

def verdict(ok):
    return "met" if ok else "MISSED"


def fmt_rate(x):
    return "-" if x is None else f"{x / 1e6:.2f}"


def fmt_us(x):
    return "-" if x is None else f"{x * 1e6:.1f}"


def fmt_err(e):
    return "-" if e is None else f"{e[0]:.1e} / {e[1]:.1e}"


def table(header, rows):
    """A Markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def environment():
    cpu = next((line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo")
                if line.startswith("model name")), platform.processor()) \
        if os.path.exists("/proc/cpuinfo") else platform.processor()
    libs = [f"numpy {np.__version__}"]
    if Rotation is not None:
        import scipy
        libs.append(f"scipy {scipy.__version__}")
    if transforms3d is not None:
        libs.append(f"transforms3d {transforms3d.__version__}")
    blas = {v: os.environ.get(v, "unset") for v in ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE")}
    return (f"Python {platform.python_version()}, {', '.join(libs)}; CPU {cpu}, "
            f"{os.cpu_count()} cores. OPENBLAS_CORETYPE={blas['OPENBLAS_CORETYPE']}, "
            f"OPENBLAS_L2_SIZE={blas['OPENBLAS_L2_SIZE']} (irrelevant here: these are "
            "elementwise kernels, no BLAS call on the timed paths).")


SIZES = (1_000, 10_000, 100_000, 1_000_000)
#: the batch sizes of the summary table (N = 1 is a batch of one: shape (1, 3, 3) ...)
SUMMARY_SIZES = (1, 10, 100, 10_000, 1_000_000)
MEMORY_N = 10_000_000


def memcpy_bandwidth(nbytes=256 * 2 ** 20, repeat=5):
    """Bytes per second moved by a large copy (each byte read once and written once): the
    rate a one-pass map cannot beat."""
    src = np.ones(nbytes // 8)
    dst = np.empty_like(src)
    best = min(timeit.repeat(lambda: np.copyto(dst, src), number=1, repeat=repeat))
    return 2 * nbytes / best


def nbytes(values):
    return sum(np.asarray(v).nbytes for v in (values if isinstance(values, tuple) else (values,)))


def floor_fraction(op, args, rate, bandwidth):
    """The memory-bound floor (read the input, write the output at `bandwidth`) over
    rotlib's time for the batch `args`: 1.0 would be a map as fast as a copy."""
    n = len(args[0])
    moved = nbytes(args) + nbytes(op.rotlib(*args))
    return (moved / bandwidth) / (n / rate)


def timed_rate(fn, args, repeat=5, run_seconds=0.05):
    """Rotations per second of fn(*args), best of `repeat` runs of about `run_seconds` each
    (one call sets the number of calls per run: tiny batches get thousands)."""
    n = len(args[0])
    start = time.perf_counter()
    fn(*args)
    number = max(1, int(run_seconds / max(time.perf_counter() - start, 1e-7)))
    best = min(timeit.repeat(lambda: fn(*args), number=number, repeat=repeat)) / number
    return n / best


def peak_memory_ratio(op, n=MEMORY_N):
    """Peak resident set above the start over the output's size, at N = n: one process per
    map, by bench/bench_memory.py."""
    script = Path(__file__).resolve().parent / "bench_memory.py"
    run = subprocess.run([sys.executable, str(script), "--n", str(n), "--one",
                          op.rotlib.__name__], capture_output=True, text=True, check=True)
    size, peak, _ = map(int, run.stdout.split())
    return peak / size


def summary(ops, batch, single, n, bandwidth, memory=True):
    """The one table: ratio to scipy at every summary size, single call, floor fraction at
    N = n, peak memory at N = MEMORY_N, against the goals."""
    rows = []
    for op in ops:
        if op.scipy is None:
            continue
        ins, one = batch[op.kind], single[op.kind]
        by_size = [timed_rate(op.rotlib, subset(ins["rotlib"], m))
                   / timed_rate(op.scipy, subset(ins["scipy"], m)) for m in SUMMARY_SIZES]
        one_ratio = latency(op.rotlib_one, one["rotlib"]) / latency(op.scipy_one, one["scipy"])
        args = subset(ins["rotlib"], n)
        floor = floor_fraction(op, args, throughput(op.rotlib, args), bandwidth)
        mem = peak_memory_ratio(op) if memory else None
        goal = 3.0 if op.kind in ("inverse", "noisy") and op.name != "nearest_rotation" else 1.0
        misses = [f"N={m:.0e}" for m, x in zip(SUMMARY_SIZES, by_size)
                  if m >= 10 and x < 1.0 or m >= 10_000 and x < goal]
        if one_ratio > 0.25:
            misses.append("single")
        if mem is not None and mem > 1.3:
            misses.append("memory")
        rows.append([op.name] + [f"{x:.2f}x" for x in by_size]
                    + [f"{one_ratio:.2f}", f"{100 * floor:.0f} %",
                       "-" if mem is None else f"{mem:.2f}x",
                       f">= 1x; >= {goal:g}x at N >= 1e4", ", ".join(misses) or "met"])
        print(f"  summarised {op.name}", file=sys.stderr, flush=True)
    header = (["operation"] + [f"N = {m:.0e}" if m >= 10_000 else f"N = {m}"
                               for m in SUMMARY_SIZES]
              + ["single call, time / scipy's", f"floor fraction (N = {n:.0e})",
                 f"peak memory / output (N = {MEMORY_N:.0e})", "speed goal", "misses"])
    return table(header, rows)


def load_line(before, after, bandwidth):
    return (f"Load average (1, 5, 15 min) at the start {before[0]:.2f}, {before[1]:.2f}, "
            f"{before[2]:.2f}; at the end {after[0]:.2f}, {after[1]:.2f}, {after[2]:.2f}. "
            f"memcpy bandwidth {bandwidth / 1e9:.1f} GB/s (read + write).")


SUMMARY_TEXT = (
    "Summary: throughput ratio rotlib/scipy by batch size (best of 5 each); single call, "
    "rotlib's time over scipy's (median; goal <= 0.25); the memory-bound floor (input read "
    "and output written at the memcpy bandwidth) over rotlib's time; peak resident memory "
    "over the output's size (bench_memory.py, one process per map; goal <= 1.3x):")


def run(n, n_t3d, n_acc, n_busy, memory=True, summary_only=False):
    load_before = os.getloadavg()
    ops = operations()
    batch = batch_inputs(max(n, max(SIZES)))
    single = single_inputs(batch)
    bandwidth = memcpy_bandwidth()
    summary_table = summary(ops, batch, single, n, bandwidth, memory)
    if summary_only:
        return "\n".join([f"N = {n:,} rotations. {environment()}",
                          load_line(load_before, os.getloadavg(), bandwidth), "",
                          SUMMARY_TEXT, summary_table])
    speed_rows, size_rows, latency_rows, memory_rows = [], [], [], []
    for op in ops:
        ins, one = batch[op.kind], single[op.kind]
        ins_n = {lib: subset(args, n) for lib, args in ins.items()}
        rl_rate = throughput(op.rotlib, ins_n["rotlib"])
        sp_rate = throughput(op.scipy, ins_n["scipy"]) if op.scipy else None
        t3_rate = (throughput(_t3d_loop(op.t3d), subset(ins["rotlib"], n_t3d), 1)
                   if op.t3d else None)
        ratio = rl_rate / sp_rate if sp_rate else None
        speed_rows.append([op.name, fmt_rate(rl_rate), fmt_rate(sp_rate), fmt_rate(t3_rate),
                           f"{ratio:.2f}x" if ratio else "-", f">= {op.speed_target}x",
                           verdict(ratio >= op.speed_target) if ratio else "-"])
        if op.scipy:
            by_size = ratios_by_size(op, ins, SIZES)
            size_rows.append([op.name] + [f"{r:.2f}x" for r in by_size]
                             + [f">= {op.speed_target}x",
                                verdict(min(by_size) >= op.speed_target)])
        rl_lat = latency(op.rotlib_one, one["rotlib"])
        sp_lat = latency(op.scipy_one, one["scipy"]) if op.scipy_one else None
        t3_lat = latency(op.t3d, one["rotlib"]) if op.t3d else None
        lat_ratio = rl_lat / sp_lat if sp_lat else None
        latency_rows.append([op.name, fmt_us(rl_lat), fmt_us(sp_lat), fmt_us(t3_lat),
                             f"{lat_ratio:.3f}" if lat_ratio else "-", "<= 0.25",
                             verdict(lat_ratio <= 0.25) if lat_ratio else "-"])
        (rl_mem, rl_out), (sp_mem, _) = (peak_memory(op.rotlib, ins_n["rotlib"]),
                                         peak_memory(op.scipy, ins_n["scipy"]) if op.scipy
                                         else (None, None))
        memory_rows.append([op.name, f"{rl_mem / 1e6:.0f}",
                            f"{sp_mem / 1e6:.0f}" if sp_mem is not None else "-",
                            f"{rl_mem / n:.0f}", f"{max(rl_mem - rl_out, 0) / n:.0f}",
                            f"{sp_mem / n:.0f}" if sp_mem is not None else "-"])
        print(f"  measured {op.name}", file=sys.stderr, flush=True)
    R1 = batch["inverse"]["rotlib"][0][0]
    is_rot_lat = latency(rl.is_rotation, (R1,))
    latency_rows.append(["is_rotation (one matrix)", fmt_us(is_rot_lat), "-", "-", "-",
                         "<= 5 us", verdict(is_rot_lat <= 5e-6)])

    acc = accuracy(n_acc, n_t3d // 10)
    acc_rows = []
    for op, libs in acc.items():
        worst = max(libs["rotlib"][:2])
        acc_rows.append([op, fmt_err(libs.get("rotlib")), libs["rotlib"][2],
                         fmt_err(libs.get("scipy")), fmt_err(libs.get("t3d")),
                         "<= 1e-14", verdict(worst <= 1e-14)])
    near = nearest_accuracy(n_acc)
    print("  measured accuracy", file=sys.stderr, flush=True)
    alone, busy = busy_thread_case(n_busy)
    busy_rows = [[lib, f"{alone[lib]:.3f}", f"{busy[lib]:.3f}",
                  f"{busy[lib] / alone[lib]:.1f}x"] + (["<= 2x", verdict(busy[lib] <= 2 * alone[lib])]
                                                      if lib == "rotlib" else ["", ""])
                 for lib in alone]

    load_after = os.getloadavg()
    out = [
        f"N = {n:,} rotations (transforms3d: a Python loop over {n_t3d:,}). {environment()}",
        load_line(load_before, load_after, bandwidth),
        "",
        SUMMARY_TEXT,
        summary_table,
        "",
        "Throughput, million rotations per second (best of 3):",
        table(["operation", "rotlib", "scipy", "transforms3d", "rotlib/scipy", "target",
               ""], speed_rows),
        "",
        "Throughput ratio rotlib/scipy by batch size (best of 5 each):",
        table(["operation"] + [f"N = {m:.0e}" for m in SIZES] + ["target", ""], size_rows),
        "",
        "Single-call latency, microseconds (median):",
        table(["operation", "rotlib", "scipy", "transforms3d", "rotlib/scipy", "target",
               ""], latency_rows),
        "",
        f"Round-trip accuracy, max Frobenius |forward(inverse(R)) - R|, random / worst "
        f"near-singular set ({n_acc:,} per set; transforms3d {n_t3d // 10:,}):",
        table(["operation", "rotlib", "rotlib's worst set", "scipy", "transforms3d", "target",
               ""], acc_rows),
        "",
        f"nearest_rotation against numpy's SVD answer, max Frobenius difference ({n_acc:,} "
        "each; numpy's SVD is itself off by up to ~5e-14 on the det < 0 set, see "
        "tests/test_so3.py):",
        table(["input", "max |rotlib - SVD|"], [[k, f"{v:.1e}"] for k, v in near.items()]),
        "",
        f"matrix -> ZYZ on {n_busy:,} matrices, alone and beside one busy Python thread "
        "(`while True: pass`), seconds (best of 3 / of 2):",
        table(["library", "alone", "busy thread", "slowdown", "target", ""], busy_rows),
        "",
        "Peak memory of one batch call of N (tracemalloc; it sees what numpy and Python "
        "allocate, not buffers that scipy's compiled kernels allocate themselves, so scipy's "
        "figures are lower bounds):",
        table(["operation", "rotlib MB", "scipy MB (at least)", "rotlib B/rotation",
               "rotlib B/rotation beyond its output", "scipy B/rotation (at least)"],
              memory_rows),
    ]
    return "\n".join(out)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--n", type=int, default=1_000_000, help="batch size")
    parser.add_argument("--n-t3d", type=int, default=20_000,
                        help="rotations for transforms3d's per-rotation loop")
    parser.add_argument("--n-accuracy", type=int, default=20_000,
                        help="rotations per accuracy set")
    parser.add_argument("--n-busy", type=int, default=2_000_000,
                        help="matrices of the busy-thread case")
    parser.add_argument("--summary-only", action="store_true",
                        help="only the summary table (ratios by N, single call, floor, memory)")
    parser.add_argument("--no-memory", action="store_true",
                        help="skip the peak-memory column (N = 1e7: ~3 GB per map)")
    args = parser.parse_args(argv)
    if Rotation is None:
        print("scipy is not installed: only rotlib's columns are filled", file=sys.stderr)
    start = time.perf_counter()
    print(run(args.n, args.n_t3d, args.n_accuracy, args.n_busy, not args.no_memory,
              args.summary_only))
    print(f"\n(benchmark took {time.perf_counter() - start:.0f} s)")


if __name__ == "__main__":
    main()
