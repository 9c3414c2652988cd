"""Grading speed: 100 generated submissions of one set, mixed correct and wrong, two hanging.

    python bench/bench_grading.py [--set zyz_euler] [--n 100] [--jobs N] [--hangs 2]
                                  [--before COMMIT]

With ``--before COMMIT`` the same submissions are also graded by the grader of that commit
(its files from ``git archive``, put first on the path), right before, on the same machine.

Prints the wall time of the whole run, the grading time of a normal submission (median and
90th percentile; each runs on one core), the throughput in seconds per submission per core
(wall time x cores / submissions, warm-up included), the CPU time a normal submission
costs (the per-core figure on an idle machine), and what a hanging submission cost next
to the cell timeout. The target: <= 1.0 s per submission per core with bubblewrap.
"""
import argparse
import json
import os
import random
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import nbformat

from rotlib.course.grade.gradebook import Gradebook

ROOT = Path(__file__).resolve().parents[1] / "exercises"


def variants(name):
    """Correct, blank and wrong notebooks of set `name` (wrong: one answer cell broken)."""
    source = nbformat.read(ROOT / "source" / f"{name}.ipynb", as_version=4)
    release = nbformat.read(ROOT / "release" / f"{name}.ipynb", as_version=4)
    answers = [i for i, c in enumerate(release.cells) if c.source.startswith("# ANSWER")]
    solved = nbformat.from_dict(json.loads(json.dumps(release)))
    by_id = {c.get("id"): c for c in source.cells}
    for i in answers:
        solved.cells[i].source = by_id[solved.cells[i]["id"]].source
    def broken(i):
        nb = nbformat.from_dict(json.loads(json.dumps(solved)))
        nb.cells[i].source += "\nraise ValueError('student bug')" if i % 2 else ""
        nb.cells[i].source = nb.cells[i].source.replace("np.arctan2(", "np.arctan2(0 * ", 1)
        return nb
    return [solved, release] + [broken(i) for i in answers]


def hanging(name):
    nb = variants(name)[0]
    first = next(c for c in nb.cells if c.source.startswith("# ANSWER"))
    first.source += "\nwhile True:\n    pass"
    return nb


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--set", default="zyz_euler")
    parser.add_argument("--n", type=int, default=100)
    parser.add_argument("--hangs", type=int, default=2)
    parser.add_argument("--jobs", type=int, default=os.cpu_count())
    parser.add_argument("--before", metavar="COMMIT", help="also grade with this commit")
    parser.add_argument("--cell-timeout", type=float, default=10)
    args = parser.parse_args()
    rng = random.Random(1)
    pool = variants(args.set)
    with tempfile.TemporaryDirectory() as tmp:
        subs = Path(tmp) / "subs"
        subs.mkdir()
        hangs = {f"s{i:03d}" for i in rng.sample(range(args.n), args.hangs)}
        for i in range(args.n):
            sid = f"s{i:03d}"
            nb = hanging(args.set) if sid in hangs else rng.choice(pool)
            nb.cells.append(nbformat.v4.new_markdown_cell(f"student {sid}"))  # all distinct
            nbformat.write(nb, subs / f"{sid}.ipynb")
        if args.before:
            old = Path(tmp) / "before"
            old.mkdir()
            archive = subprocess.run(["git", "archive", args.before, "rotlib", "exercises"],
                                     check=True, capture_output=True, cwd=ROOT.parent).stdout
            subprocess.run(["tar", "-x", "-C", str(old)], input=archive, check=True)
            for so in (ROOT.parent / "rotlib").glob("_kernel*.so"):  # the same C loops
                shutil.copy(so, old / "rotlib")
            report(f"before ({args.before})", grade(args, subs, Path(tmp) / "out0", old),
                   args, hangs)
        report("after" if args.before else "this checkout",
               grade(args, subs, Path(tmp) / "out1"), args, hangs)


def grade(args, subs, out, checkout=None):
    """Grade `subs` into `out` (with the grader of `checkout` if given): (wall, results)."""
    env = dict(os.environ)
    if checkout is not None:
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(checkout),
                                                          env.get("PYTHONPATH")]))
    start = time.monotonic()
    subprocess.run([sys.executable, "-m", "rotlib.course", "grade", args.set, str(subs),
                    "--out", str(out), "--jobs", str(args.jobs),
                    "--cell-timeout", str(args.cell_timeout)],
                   check=True, stderr=subprocess.DEVNULL, env=env, cwd=out.parent)
    wall = time.monotonic() - start
    book = out / "gradebook.sqlite"
    if book.is_file():   # the gradebook holds every result; an older grader's .grades/ files
        return wall, Gradebook(book).results(args.set)
    results = {p.stem: json.loads(p.read_text())["result"]
               for p in (out / ".grades").glob("*.json")}
    return wall, results


def report(title, graded, args, hangs):
    """Print the figures of one grading run."""
    wall, results = graded
    normal = sorted(r["seconds"] for s, r in results.items() if s not in hangs)
    cpu = sorted(r["cpu"] + (r.get("kernel_cpu") or 0) for s, r in results.items()
                 if s not in hangs and r.get("cpu"))
    hung = [results[s]["seconds"] for s in sorted(hangs)]
    print(f"{title}: set {args.set}: {args.n} submissions ({args.hangs} hanging), {args.jobs} jobs, "
          f"{os.cpu_count()} cores")
    print(f"wall time {wall:.1f} s, throughput {wall * os.cpu_count() / args.n:.2f} s per "
          "submission per core (wall time x cores / submissions, warm-up and hangs included)")
    print(f"normal submission: median {statistics.median(normal):.2f} s, 90th percentile "
          f"{normal[int(0.9 * len(normal))]:.2f} s")
    print(f"CPU per normal submission (grading child, and the kernel where recorded): median "
          f"{statistics.median(cpu):.2f} s, 90th percentile {cpu[int(0.9 * len(cpu))]:.2f} s")
    print(f"hanging submission: {', '.join(f'{t:.1f}' for t in hung)} s "
          f"(cell timeout {args.cell_timeout:g} s)")


if __name__ == "__main__":
    main()
