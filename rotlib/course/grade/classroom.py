"""A class graded: saved results, parallel workers, progress on the terminal."""
import hashlib
import json
import os
import queue
import statistics
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from pathlib import Path

from ..execute import isolation, sandbox
from ..report.feedback import feedback_text
from ..report.table import write_csv
from .options import GRADER_VERSION
from .verdict import grade_file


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
    if todo:
        _say_isolation()
    try:
        for student, result, seconds in _run_parallel(exercise, todo, options, jobs):
            result["unsandboxed"] = not sandbox.landlock_abi()
            result["isolation"] = isolation.mode()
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


def _say_isolation():
    """One line on the terminal: which protections the kernels have here, what is weaker."""
    if not sandbox.landlock_abi():
        print("grade: Landlock is not available: kernels run unconfined", file=sys.stderr)
    weaker = isolation.weaker()
    if weaker:
        print(f"grade: WARNING: weaker isolation: {weaker}", file=sys.stderr)
    else:
        print(f"grade: isolation: {isolation.mode()} (each kernel in its own namespaces, "
              f"as its own unprivileged user, with hard limits; {isolation.cgroup_note()})",
              file=sys.stderr)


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
    from ..execute import worker  # imported only when there is something to grade
    return worker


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
