"""Grading speed: 100 generated submissions of one set, mixed correct and wrong, two hanging.

    python bench/bench_grading.py [--set zyz_euler] [--n 100] [--jobs N] [--hangs 2]

Prints the wall time of the whole run, the grading time of a normal submission (median and
90th percentile; each runs on one core), the throughput in seconds per submission per core
(wall time x cores / submissions, warm-up included), the CPU time a normal submission
costs (the per-core figure on an idle machine), and what a hanging submission cost next
to the cell timeout. The target: <= 1.5 s per normal submission per core.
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
    parser.add_argument("--jobs", type=int, default=2 * os.cpu_count())
    parser.add_argument("--cell-timeout", type=float, default=10)
    args = parser.parse_args()
    rng = random.Random(1)
    pool = variants(args.set)
    with tempfile.TemporaryDirectory() as tmp:
        subs, out = Path(tmp) / "subs", Path(tmp) / "out"
        subs.mkdir()
        hangs = {f"s{i:03d}" for i in rng.sample(range(args.n), args.hangs)}
        for i in range(args.n):
            sid = f"s{i:03d}"
            nb = hanging(args.set) if sid in hangs else rng.choice(pool)
            nb.cells.append(nbformat.v4.new_markdown_cell(f"student {sid}"))  # all distinct
            nbformat.write(nb, subs / f"{sid}.ipynb")
        start = time.monotonic()
        subprocess.run([sys.executable, "-m", "rotlib.course", "grade", args.set, str(subs),
                        "--out", str(out), "--jobs", str(args.jobs),
                        "--cell-timeout", str(args.cell_timeout)],
                       check=True, stderr=subprocess.DEVNULL)
        wall = time.monotonic() - start
        results = {p.stem: json.loads(p.read_text())["result"]
                   for p in (out / ".grades").glob("*.json")}
        shutil.copyfile(out / "grades.csv", Path(tmp) / "grades.csv")
    normal = sorted(r["seconds"] for s, r in results.items() if s not in hangs)
    cpu = sorted(r["cpu"] for s, r in results.items() if s not in hangs and r.get("cpu"))
    hung = [results[s]["seconds"] for s in sorted(hangs)]
    print(f"set {args.set}: {args.n} submissions ({args.hangs} hanging), {args.jobs} jobs, "
          f"{os.cpu_count()} cores")
    print(f"wall time {wall:.1f} s, throughput {wall * os.cpu_count() / args.n:.2f} s per "
          "submission per core (wall time x cores / submissions, warm-up and hangs included)")
    print(f"normal submission: median {statistics.median(normal):.2f} s, 90th percentile "
          f"{normal[int(0.9 * len(normal))]:.2f} s")
    print(f"CPU per normal submission (pytest + nbval + kernel): median "
          f"{statistics.median(cpu):.2f} s, 90th percentile {cpu[int(0.9 * len(cpu))]:.2f} s")
    print(f"hanging submission: {', '.join(f'{t:.1f}' for t in hung)} s "
          f"(cell timeout {args.cell_timeout:g} s)")


if __name__ == "__main__":
    main()
