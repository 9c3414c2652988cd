"""Quaternions, rotation vectors and slerp: rotlib against scipy, side by side in one run.

    python bench/bench_quaternions.py [--n 1000000]

Prints, per operation, the batch throughput ratio (scipy's time / rotlib's at N rotations;
above 1: rotlib faster) and the single-call latency ratio (rotlib's time / scipy's; below 1:
rotlib faster). scipy puts the scalar last: its quaternions are reordered outside the timing.
"""
import argparse
import timeit

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

import rotlib as rl


def best(f, number=1, repeat=5):
    """The best time of one call of f, in seconds."""
    return min(timeit.repeat(f, number=number, repeat=repeat)) / number


def cases(n):
    R = Rotation.random(n, random_state=1).as_matrix()
    q = rl.matrix_to_quaternion(R)
    xyzw = np.ascontiguousarray(q[:, [1, 2, 3, 0]])
    w = rl.matrix_to_rotvec(R)
    t = np.linspace(0, 1, n)
    key = Slerp([0, 1], Rotation.from_matrix(R[:2]))
    batch = {
        "matrix -> quaternion": (lambda: rl.matrix_to_quaternion(R),
                                 lambda: Rotation.from_matrix(R).as_quat()),
        "quaternion -> matrix": (lambda: rl.quaternion_to_matrix(q),
                                 lambda: Rotation.from_quat(xyzw).as_matrix()),
        "quaternion product": (lambda: rl.quaternion_multiply(q, q[::-1]),
                               lambda: (Rotation.from_quat(xyzw)
                                        * Rotation.from_quat(xyzw[::-1])).as_quat()),
        "matrix -> rotvec": (lambda: rl.matrix_to_rotvec(R),
                             lambda: Rotation.from_matrix(R).as_rotvec()),
        "rotvec -> matrix": (lambda: rl.rotvec_to_matrix(w),
                             lambda: Rotation.from_rotvec(w).as_matrix()),
        "slerp (N times)": (lambda: rl.slerp(R[0], R[1], t), lambda: key(t).as_matrix()),
    }
    R1, q1, x1, w1 = R[0], q[0], xyzw[0], w[0]
    single = {
        "matrix -> quaternion": (lambda: rl.matrix_to_quaternion(R1),
                                 lambda: Rotation.from_matrix(R1).as_quat()),
        "quaternion -> matrix": (lambda: rl.quaternion_to_matrix(q1),
                                 lambda: Rotation.from_quat(x1).as_matrix()),
        "quaternion product": (lambda: rl.quaternion_multiply(q1, q1),
                               lambda: (Rotation.from_quat(x1) * Rotation.from_quat(x1)).as_quat()),
        "matrix -> rotvec": (lambda: rl.matrix_to_rotvec(R1),
                             lambda: Rotation.from_matrix(R1).as_rotvec()),
        "rotvec -> matrix": (lambda: rl.rotvec_to_matrix(w1),
                             lambda: Rotation.from_rotvec(w1).as_matrix()),
        "slerp (N times)": (lambda: rl.slerp(R[0], R[1], 0.3), lambda: key(0.3).as_matrix()),
    }
    return batch, single


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--n", type=int, default=10**6)
    args = parser.parse_args()
    batch, single = cases(args.n)
    print(f"| operation | batch N={args.n:.0e}: scipy / rotlib | single call: rotlib / scipy |")
    print("|---|---|---|")
    for name in batch:
        (ra, sa), (rs, ss) = batch[name], single[name]
        through = best(sa) / best(ra)
        latency = best(rs, 2000) / best(ss, 2000)
        print(f"| {name} | {through:.2f}x | {latency:.2f} |", flush=True)


if __name__ == "__main__":
    main()
