"""Peak memory of one batch call per map, at N = 10^7 (not a test).

Each map runs in its own process: the peak resident set (VmHWM, reset just before the call)
above the resident set before it, divided by the size of the output; and what stays resident
after the output is freed. Goal: at most 1.3x the output for every map.

    python3 bench/bench_memory.py            # N = 1e7: ~3 GB of memory, a minute or two
    python3 bench/bench_memory.py --n 1e6
"""
import argparse
import gc
import subprocess
import sys

import numpy as np

OPS = ["nearest_rotation", "matrix_to_zyz", "matrix_to_rpy", "matrix_to_axis_angle",
       "matrix_to_quaternion", "matrix_to_rotvec", "quaternion_to_matrix", "rotvec_to_matrix",
       "axis_angle_to_matrix", "zyz_to_matrix"]


def _status(key):
    for line in open("/proc/self/status"):
        if line.startswith(key):
            return int(line.split()[1]) * 1024
    return 0


def measure(op, n):
    """(output bytes, peak above start, resident after freeing the output) of one call."""
    import rotlib as rl
    rng = np.random.default_rng(1)
    q = rng.normal(size=(n, 4))
    if op == "quaternion_to_matrix":
        args = (q,)
    elif op == "rotvec_to_matrix":
        args = (q[:, :3].copy(),)
    elif op == "axis_angle_to_matrix":
        args = (q[:, :3].copy(), q[:, 3].copy())
    elif op in ("zyz_to_matrix", "rpy_to_matrix"):
        args = tuple(rng.uniform(-3, 3, (3, n)))
    else:
        R = rl.quaternion_to_matrix(q)
        if op == "nearest_rotation":
            R += rng.normal(scale=1e-3, size=R.shape)
        args = (R,)
    del q
    gc.collect()
    base = _status("VmRSS")
    with open("/proc/self/clear_refs", "w") as f:      # resets VmHWM to the current RSS
        f.write("5")
    out = getattr(rl, op)(*args)
    peak = _status("VmHWM")
    size = sum(np.asarray(o).nbytes for o in (out if isinstance(out, tuple) else (out,)))
    del out
    gc.collect()
    return size, peak - base, _status("VmRSS") - base


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--n", type=float, default=1e7)
    parser.add_argument("--one", help=argparse.SUPPRESS)
    args = parser.parse_args()
    n = int(args.n)
    if args.one:
        print(*measure(args.one, n))
        return
    print(f"| map (N = {n:.0e}) | output | peak above start | ratio | resident after |")
    print("|---|---|---|---|---|")
    for op in OPS:
        run = subprocess.run([sys.executable, __file__, "--n", str(n), "--one", op],
                             capture_output=True, text=True, check=True)
        size, peak, after = map(int, run.stdout.split())
        print(f"| {op} | {size / 1e6:.0f} MB | {peak / 1e6:.0f} MB | {peak / size:.2f}x "
              f"| {after / 1e6:.0f} MB |", flush=True)


if __name__ == "__main__":
    main()
