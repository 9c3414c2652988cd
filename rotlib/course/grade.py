"""Grade a folder of submitted notebooks: grades.csv and one feedback file per student.

``python -m rotlib.course grade NAME SUBMISSIONS --out OUTDIR`` grades every
``SUBMISSIONS/<student>.ipynb`` against the instructor's source of set NAME. Each submission
runs under nbval in its own scratch folder (see :mod:`rotlib.course.graded` for what runs and
:mod:`rotlib.course.sandbox` for the containment); the kernel only prints the student's
values, and every point is decided here, in the grader's process, by the part's checker.

Results are saved in ``OUTDIR/.grades/`` as each student finishes, keyed by the submission's
content, the set's source and the options: an interrupted run, rerun, grades only what is
missing. ``--gradescope`` grades one submission the way Gradescope's ``run_autograder`` does
and writes its ``results.json``.
"""
import csv
import hashlib
import json
import os
import queue
import re
import secrets
import statistics
import sys
import tempfile
import threading
import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from pathlib import Path

from . import graded as graded_nb
from . import sandbox

GRADER_VERSION = "1"
CELL_TIMEOUT = 10.0
NOTEBOOK_TIMEOUT = 60.0


def add_arguments(parser):
    """The ``grade`` subcommand's arguments."""
    parser.add_argument("name", help="exercise set (exercises/source/NAME.ipynb)")
    parser.add_argument("submissions", nargs="?", help="folder of <student>.ipynb files")
    parser.add_argument("--out", help="output folder (created): grades.csv, feedback/")
    parser.add_argument("--jobs", type=int, default=2 * (os.cpu_count() or 1),
                        help="submissions graded in parallel (default: twice the number of "
                             "cores: a submission spends most of its time waiting)")
    parser.add_argument("--cell-timeout", type=float, default=CELL_TIMEOUT,
                        help=f"seconds a cell may run (default {CELL_TIMEOUT:g})")
    parser.add_argument("--timeout", type=float, default=NOTEBOOK_TIMEOUT,
                        help=f"seconds a whole notebook may run (default {NOTEBOOK_TIMEOUT:g})")
    parser.add_argument("--source", help="instructor notebook to use instead of the set's")
    parser.add_argument("--gradescope", action="store_true",
                        help="grade the one notebook in --submission-dir, write --results")
    parser.add_argument("--shard", metavar="K/N",
                        help="grade only the K-th of N shares of the class (split by a hash "
                             "of the student id), e.g. on machine 2 of 4: --shard 2/4")
    parser.add_argument("--submission-dir", default="/autograder/submission",
                        help="with --gradescope: where the submission is")
    parser.add_argument("--results", default="/autograder/results/results.json",
                        help="with --gradescope: the results.json to write")
    parser.set_defaults(func=run)


def run(args):
    """Entry point of ``grade``: exit status 0 when the run completed."""
    from . import gradescope
    try:
        exercise = load_set(args.name, args.source)
        if args.gradescope:
            return gradescope.run(args, exercise)
        if not args.submissions or not args.out:
            raise UsageError("give SUBMISSIONS and --out (or --gradescope)")
        files = shard(submissions_in(args.submissions), args.shard)
    except UsageError as exc:
        print(f"grade: {exc}", file=sys.stderr)
        return 2
    options = Options(args.cell_timeout, args.timeout)
    return 0 if grade_all(exercise, files, Path(args.out), options, args.jobs) else 130


class UsageError(Exception):
    """The command cannot run (unknown set, missing folder...)."""


class Options:
    """Timeouts of a run (part of every result's key: changing them regrades)."""

    def __init__(self, cell_timeout=CELL_TIMEOUT, timeout=NOTEBOOK_TIMEOUT, fork_kernel=True):
        self.cell_timeout, self.timeout = float(cell_timeout), float(timeout)
        self.fork_kernel = fork_kernel

    def key(self):
        """The options as a string, for the results' key."""
        return f"cell={self.cell_timeout:g};nb={self.timeout:g}"


class ExerciseSet:
    """The instructor's side of a set, as the grader needs it."""

    def __init__(self, name, parts, source_bytes):
        self.name, self.parts = name, parts
        self.digest = hashlib.sha256(source_bytes).hexdigest()

    @property
    def max_points(self):
        """The points of all parts."""
        return sum(p.points for p in self.parts)


def load_set(name, source=None):
    """The parts of set `name` (from `source`, or ``exercises/source/NAME.ipynb``)."""
    from . import format as fmt
    from .checks import plan_check
    from .release import ROOT, release_cell_id
    path = Path(source) if source else ROOT / "source" / f"{name}.ipynb"
    if not path.is_file():
        raise UsageError(f"unknown exercise set {name!r} (no {path})")
    try:
        exercise = fmt.load_source(path)
        plans = [plan_check(p.check_source) for p in exercise.parts]
    except ValueError as exc:
        raise UsageError(f"exercise set {name!r} is malformed: {exc}") from None
    cells = exercise.notebook.cells

    def as_released(cell):  # the id and source this cell has in the student's notebook
        index = next(i for i, c in enumerate(cells) if c is cell)
        return {"id": release_cell_id(exercise.name, index, cell), "source": cell.source}

    parts = [graded_nb.Part(p.id, p.points, as_released(p.answer_cell), as_released(p.check_cell),
                            p.hidden_source, plan) for p, plan in zip(exercise.parts, plans)]
    return ExerciseSet(name, parts, path.read_bytes())


def submissions_in(folder):
    """``{student: path}`` of the notebooks in `folder` (the file stem is the student id)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise UsageError(f"no such folder: {folder}")
    return {p.stem: p for p in sorted(folder.glob("*.ipynb")) if not p.name.startswith(".")}


def shard(files, spec):
    """The students of share K of N (``spec = "K/N"``; None: everyone)."""
    if not spec:
        return files
    try:
        k, n = (int(x) for x in spec.split("/"))
        assert 1 <= k <= n
    except (ValueError, AssertionError):
        raise UsageError(f"--shard takes K/N with 1 <= K <= N, not {spec!r}") from None
    def share(student):
        return int(hashlib.sha256(student.encode()).hexdigest(), 16) % n + 1
    return {s: p for s, p in files.items() if share(s) == k}


# ---------------------------------------------------------------------------------------
# One submission


def grade_file(exercise, student, path, options, worker):
    """Grade one submitted file; return its result (a JSON-able dict)."""
    data = Path(path).read_bytes()
    try:
        nb = graded_nb.read_submission(data)
    except graded_nb.Unreadable as exc:
        return _result(exercise, student, {}, str(exc), [], {})
    marker = "@@rotlib-" + secrets.token_hex(16) + "@@"
    graded = graded_nb.build(nb, exercise.parts, marker)
    with tempfile.TemporaryDirectory(prefix="rotlib-grade-", ignore_cleanup_errors=True) as root:
        records, reply = _execute(graded, Path(root), options, worker)
    return _judge(exercise, student, graded, marker, records, reply, options)


def _execute(graded, root, options, worker):
    """Run the graded notebook under nbval in `root`; the capture plugin's records."""
    kernel_dir = root / "kernel"
    for sub in ("home", "tmp", "runtime", "ipython", "mpl"):
        (kernel_dir / sub).mkdir(parents=True)
    notebook = kernel_dir / "graded.ipynb"
    notebook.write_text(json.dumps(graded.notebook), encoding="utf-8")
    spec_dir = root / "share" / "jupyter" / "kernels" / graded_nb.KERNEL_NAME
    spec_dir.mkdir(parents=True)
    argv = [sys.executable, "-m", "rotlib.course.sandbox", str(kernel_dir), "-f",
            "{connection_file}"]
    (spec_dir / "kernel.json").write_text(json.dumps(
        {"argv": argv, "display_name": "rotlib grader", "language": "python"}))
    results = root / "results.jsonl"
    (root / "plan.json").write_text(json.dumps(
        {"results": str(results), "cell_timeout": options.cell_timeout,
         "probes": sorted(graded.probes), "fork_kernel": options.fork_kernel}))
    (root / "pytest.ini").write_text("[pytest]\n")
    args = [str(notebook), "-c", str(root / "pytest.ini"), "--rootdir", str(root), "-q",
            "-p", "nbval.plugin", "-p", "rotlib.course._nbval_capture", "--nbval-lax",
            "--noconftest", "-p", "no:cacheprovider", "-p", "no:stepwise",
            "--nbval-kernel-name", graded_nb.KERNEL_NAME,
            "--nbval-cell-timeout", f"{options.cell_timeout:g}",
            "--nbval-kernel-startup-timeout", "20",
            "--rotlib-plan", str(root / "plan.json")]
    job = {"cwd": str(root), "log": str(root / "pytest.log"), "args": args,
           "env": _environment(root, kernel_dir), "timeout": options.timeout}
    reply = worker.run(job)
    error = kernel_dir / "kernel-error.txt"  # written by a kernel that failed to start
    if error.is_file():
        reply["kernel_error"] = error.read_text(errors="replace").strip()[-300:]
    return _read_records(results), reply


def _environment(root, kernel_dir):
    """The environment of pytest and the kernel: everything points into the scratch folder."""
    env = {k: os.environ[k] for k in ("PATH", "LANG", "LC_ALL", "PYTHONPATH", "SYSTEMROOT",
                                             "ROTLIB_NO_LANDLOCK")
           if k in os.environ}
    env.update(HOME=str(kernel_dir / "home"), TMPDIR=str(kernel_dir / "tmp"),
               IPYTHONDIR=str(kernel_dir / "ipython"), MPLCONFIGDIR=str(kernel_dir / "mpl"),
               JUPYTER_RUNTIME_DIR=str(kernel_dir / "runtime"),
               JUPYTER_PATH=str(root / "share" / "jupyter"),
               JUPYTER_CONFIG_DIR=str(root / "config"), JUPYTER_DATA_DIR=str(root / "data"),
               JUPYTER_PLATFORM_DIRS="1", PYTEST_DISABLE_PLUGIN_AUTOLOAD="1",
               PYTHONDONTWRITEBYTECODE="1", MPLBACKEND="agg", PYDEVD_DISABLE_FILE_VALIDATION="1",
               OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    return env


def _read_records(path):
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except OSError:
        return []
    records = []
    for line in lines:
        try:
            records.append(json.loads(line))
        except ValueError:  # a line cut by a kill
            pass
    return records


def _emitted(stdout, marker):
    """The JSON the probe printed after `marker` (its last such line), or None."""
    lines = [ln for ln in (stdout or "").splitlines() if ln.startswith(marker)]
    return lines[-1][len(marker):] if lines else None


def _judge(exercise, student, graded, marker, records, reply, options):
    """Points, status and feedback notes from the capture plugin's records."""
    cells = {r["cell"]: r for r in records if "cell" in r and r.get("cell") is not None}
    final = next((r for r in records if r.get("final")), None)
    started = any(r.get("event") == "kernel started" for r in records)
    problems = _problems(graded, records, cells, final, started, reply, options)
    verdicts, notes = {}, {p: list(v) for p, v in graded.notes.items()}
    for index, part_id in graded.probes.items():
        part = next(p for p in exercise.parts if p.id == part_id)
        record = cells.get(index)
        if record is None or record["outcome"] in ("timeout", "kernel died"):
            stops = [p for p in problems if p.startswith(("timed out", "kernel"))]
            reason = (stops or problems or ["it did not run"])[0]
            verdicts[part_id] = (0.0, f"Not graded: your notebook stopped before this part "
                                      f"could be checked ({reason}).", None)
        else:
            verdicts[part_id] = _verdict(part, _emitted(record.get("stdout"), marker), graded)
    result = _result(exercise, student, verdicts, "; ".join(problems[:2]) or "ok",
                     problems, notes)
    result["cpu"] = reply.get("cpu")  # seconds of CPU: pytest, nbval and the kernel
    if not started and reply.get("kernel_error"):  # for the teacher: no student code ran
        print(f"grade: {student}: the kernel did not start:\n{reply['kernel_error']}",
              file=sys.stderr)
    return result


def _verdict(part, emitted, graded):
    """(score in points, message, mistake) from the part's checker, run here; the checker
    also scans the student's cells for the part's forbidden functions."""
    try:
        v = part.plan.judge(emitted, part.hidden, graded.python_source)
        score = min(max(float(v.score), 0.0), 1.0)
        return round(score * part.points, 4), _cell_lines(str(v.message), graded), v.mistake
    except Exception as exc:  # a checker bug must not cost the other parts
        return 0.0, f"Your answer could not be checked ({type(exc).__name__}).", None


def _cell_lines(message, graded):
    """`message` with "(line N)" of the joined source told as "(cell K, line M)"."""
    def where(match):
        cell, line = graded.cell_of_line(int(match.group(1)))
        return f"(cell {cell}, line {line})" if cell else match.group(0)
    return re.sub(r"\(line (\d+)\)", where, message)


def _problems(graded, records, cells, final, started, reply, options):
    """What went wrong, in a few words each, in the order it happened."""
    if not started:
        return ["kernel did not start"]
    problems = []
    for index in sorted(cells):
        r = cells[index]
        where = _where(graded, index)
        if r["outcome"] == "error":
            what = "syntax error" if r.get("ename") in ("SyntaxError", "IndentationError",
                                                        "TabError") else f"{r['ename']}"
            problems.append(f"{what} in {where}")
        elif r["outcome"] in ("timeout", "kernel died"):
            problems.append(("timed out" if r["outcome"] == "timeout" else "kernel died")
                            + f" in {where}")
    if final is not None and final.get("cell") is None:
        problems.append("kernel died")
    if reply.get("timed_out"):
        problems.append(f"timed out (notebook over {options.timeout:g} s)")
    elif final is None and not any(r.get("event") == "finished" for r in records):
        begun = [r["begin"] for r in records if "begin" in r and r["begin"] not in cells]
        where = _where(graded, begun[0]) if begun else "the notebook"
        problems.append(f"grading stopped in {where}")  # e.g. pytest out of memory
    return problems


def _where(graded, index):
    if index in graded.probes:
        return f"the check of part {graded.probes[index]}"
    return f"cell {graded.origin.get(index, '?')}"


def _result(exercise, student, verdicts, status, problems, notes):
    parts = {}
    for part in exercise.parts:
        points, message, mistake = verdicts.get(part.id, (0.0, "Not graded: " + status, None))
        parts[part.id] = {"points": points, "max": part.points, "message": message,
                          "mistake": mistake, "notes": notes.get(part.id, [])}
    total = round(sum(p["points"] for p in parts.values()), 4)
    return {"student": student, "set": exercise.name, "parts": parts, "total": total,
            "max": exercise.max_points, "status": status, "problems": problems}


# ---------------------------------------------------------------------------------------
# Feedback and the grade table


def feedback_text(result):
    """The student's feedback (Markdown): points and the checker's sentence per part."""
    lines = [f"# {result['set']}: feedback for {result['student']}", "",
             f"**Total: {_num(result['total'])} / {_num(result['max'])} points**", ""]
    if result["status"] != "ok":
        lines += [f"Status: {result['status']}.", ""]
    for pid, p in result["parts"].items():
        lines += [f"## {pid}: {_num(p['points'])} / {_num(p['max'])}", "", p["message"]]
        lines += [""] + [f"- {n}" for n in p["notes"]] if p["notes"] else []
        lines.append("")
    if result["problems"]:
        lines += ["## What did not run", ""] + [f"- {_sentence(x)}" for x in result["problems"]]
        lines.append("")
    if result.get("unsandboxed"):
        lines += ["_(Graded without the Landlock sandbox: it is not available here.)_", ""]
    return "\n".join(lines)


def _sentence(problem):
    return problem[0].upper() + problem[1:] + "."


def _num(x):
    return f"{x:g}"


def write_csv(path, exercise, results):
    """``grades.csv``: student, one column per part, total, max, status."""
    ids = [p.id for p in exercise.parts]
    tmp = path.with_suffix(".csv.tmp")
    with open(tmp, "w", newline="", encoding="utf-8") as f:
        out = csv.writer(f)
        out.writerow(["student", *ids, "total", "max", "status"])
        for r in sorted(results, key=lambda r: r["student"]):
            out.writerow([r["student"], *(_num(r["parts"][i]["points"]) for i in ids),
                          _num(r["total"]), _num(r["max"]), r["status"]])
    os.replace(tmp, path)


# ---------------------------------------------------------------------------------------
# A class


def grade_all(exercise, files, outdir, options, jobs):
    """Grade `files` ({student: path}) into `outdir`; False if interrupted."""
    store = _Store(outdir, exercise, options)
    results, todo = {}, {}
    for student, path in files.items():
        saved = store.load(student, path)
        if saved is None:
            todo[student] = path
        else:
            results[student] = saved
    progress = _Progress(len(files), len(results))
    if not sandbox.landlock_abi():
        print("grade: Landlock is not available: kernels run unconfined", file=sys.stderr)
    try:
        for student, result, seconds in _run_parallel(exercise, todo, options, jobs):
            result["unsandboxed"] = not sandbox.landlock_abi()
            result["seconds"] = round(seconds, 3)
            store.save(student, files[student], result)
            results[student] = result
            progress.done(student, result["status"], seconds)
    except KeyboardInterrupt:
        print(f"\ngrade: interrupted; {len(results)} of {len(files)} saved in {outdir}; "
              "rerun the same command to grade the rest", file=sys.stderr)
        return False
    write_csv(outdir / "grades.csv", exercise, results.values())
    progress.summary(outdir)
    return True


def _run_parallel(exercise, todo, options, jobs):
    """Yield (student, result, seconds) as submissions finish, `jobs` at a time."""
    if not todo:
        return
    workers = queue.Queue()
    pool = [_worker_module().Worker() for _ in range(max(1, min(jobs, len(todo))))]
    for w in pool:
        workers.put(w)
    lock, stopping = threading.Lock(), threading.Event()

    def task(student):
        worker = workers.get()
        worker.wait_ready()  # a worker's warm-up is not the student's time
        start = time.monotonic()
        try:
            result = grade_file(exercise, student, todo[student], options, worker)
        except RuntimeError:  # the worker itself died: replace it, grade once more
            if stopping.is_set():
                raise
            with lock:
                pool.remove(worker)
                worker = _worker_module().Worker()
                pool.append(worker)
            result = grade_file(exercise, student, todo[student], options, worker)
        finally:
            workers.put(worker)
        return student, result, time.monotonic() - start

    executor = ThreadPoolExecutor(max_workers=len(pool))
    try:
        futures = [executor.submit(task, s) for s in todo]
        for future in as_completed(futures):
            yield future.result()
    finally:
        stopping.set()
        for f in futures:
            f.cancel()
        for w in list(pool):
            w.close()
        executor.shutdown(wait=False, cancel_futures=True)


def _worker_module():
    from . import _worker
    return _worker


class _Store:
    """Per-student results in ``OUTDIR/.grades``, and feedback in ``OUTDIR/feedback``."""

    def __init__(self, outdir, exercise, options):
        self.dir = outdir / ".grades"
        self.feedback = outdir / "feedback"
        self.dir.mkdir(parents=True, exist_ok=True)
        self.feedback.mkdir(exist_ok=True)
        self.salt = f"{GRADER_VERSION};{exercise.name};{exercise.digest};{options.key()}"

    def _key(self, path):
        return hashlib.sha256(self.salt.encode() + Path(path).read_bytes()).hexdigest()

    def load(self, student, path):
        """The saved result of `student` if it was graded from this very file, else None."""
        try:
            saved = json.loads((self.dir / f"{student}.json").read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return None
        if saved.get("key") != self._key(path):
            return None
        return saved["result"]

    def save(self, student, path, result):
        """Write the student's feedback, then the result (atomically, last)."""
        (self.feedback / f"{student}.md").write_text(feedback_text(result), encoding="utf-8")
        tmp = self.dir / f"{student}.json.tmp"
        tmp.write_text(json.dumps({"key": self._key(path), "result": result}), encoding="utf-8")
        os.replace(tmp, self.dir / f"{student}.json")


class _Progress:
    """``[37/300] alice ok 1.2s`` on stderr, the slowest named at the end."""

    def __init__(self, total, already):
        self.total, self.count, self.times = total, already, {}
        if already:
            print(f"grade: {already} of {total} already graded (saved)", file=sys.stderr)

    def done(self, student, status, seconds):
        """One line per graded submission."""
        self.count += 1
        self.times[student] = (seconds, status)
        print(f"[{self.count}/{self.total}] {student} {status} {seconds:.1f}s", file=sys.stderr)

    def summary(self, outdir):
        """The slowest submissions (over twice the median and 2 s), and where the table is."""
        if self.times:
            median = statistics.median(t for t, _ in self.times.values())
            slow = sorted(((t, s, st) for s, (t, st) in self.times.items()
                           if t > max(2 * median, 2.0)), reverse=True)[:10]
            if slow:
                print("grade: slowest: " + ", ".join(f"{s} {t:.1f}s ({st})"
                                                     for t, s, st in slow), file=sys.stderr)
        print(f"grade: wrote {outdir / 'grades.csv'}", file=sys.stderr)
