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

from ..execute import isolation
from ..report.escape import escape
from ..report.feedback import feedback_text
from ..report.classreport import terminal_lines
from .options import GRADER_VERSION
from .copies import with_copy_notes
from .late import submitted_at
from .outputs import finish
from .verdict import grade_file, grader_error, is_grader_error, not_graded


ATTEMPTS = 3
"""How many times a submission is run when the grader or the machine fails (each retry with
a fresh worker): a grader error is never a grade."""


def grade_all(exercise, found, outdir, options, jobs, regrade=(), outputs=None):
    """Grade the :class:`~.submissions.Found` submissions into `outdir`.

    `regrade` names students graded again even if saved (``True``: everyone); `outputs`
    (:class:`~.outputs.OutputOptions`) says what is written beside the table. Returns the
    results ``{student: result}`` as graded, or None if interrupted.
    """
    store = _Store(outdir, exercise, options)
    results = {s: not_graded(exercise, s, status) for s, status in found.refused.items()}
    todo = {}
    for student, path in found.files.items():
        again = regrade is True or student in regrade
        saved = None if again else store.load(student, path)
        if saved is None:
            todo[student] = path
        else:
            results[student] = saved
    progress = _Progress(len(found.files), len(found.files) - len(todo))
    if todo:
        print(f"grade: {isolation.describe()}", file=sys.stderr)
    try:
        jobs_todo = {s: (exercise, s, p) for s, p in todo.items()}
        for student, result, seconds in _run_parallel(jobs_todo, options, jobs):
            result["isolation"] = isolation.mode()
            result["unsandboxed"] = result["isolation"] == "none"
            result["seconds"] = round(seconds, 3)
            if is_grader_error(result):  # not a result: a rerun grades it again
                store.forget(student)
            else:
                result["submitted"] = submitted_at(Path(found.files[student]))
                store.save(student, found.files[student], result)
            results[student] = result
            progress.done(student, result["status"], seconds)
    except KeyboardInterrupt:
        print(f"\ngrade: interrupted; {progress.count} of {len(found.files)} saved in "
              f"{outdir}; rerun the same command to grade the rest", file=sys.stderr)
        return None
    final, summary = finish(outdir, exercise.name, [p.id for p in exercise.parts],
                            with_copy_notes(exercise, results), outputs)
    for student, result in final.items():
        store.feedback_for(student, result, found.notes.get(student, []))
    progress.summary(outdir, results, terminal_lines(summary))
    return results


def _run_parallel(todo, options, jobs):
    """Yield (key, result, seconds) as submissions finish, `jobs` at a time.

    `todo` maps a key to ``(exercise, student, path)``. A failure of the grader or the
    machine (the worker died, the kernel did not start, the grader's own exception) is
    retried with a fresh worker, ``ATTEMPTS`` times in all, then reported as a grader error.
    """
    if not todo:
        return
    workers = queue.Queue()
    pool = [_new_worker() for _ in range(max(1, min(jobs, len(todo))))]
    for w in pool:
        workers.put(w)
    lock, stopping = threading.Lock(), threading.Event()

    def fresh(worker):
        with lock:
            pool.remove(worker)
            worker.close()
            worker = _new_worker()
            pool.append(worker)
        return worker

    def task(key):
        exercise, student, path = todo[key]
        worker = workers.get()
        try:
            for attempt in range(ATTEMPTS):
                if attempt:
                    worker = fresh(worker)
                result, seconds = _attempt(exercise, student, path, options, worker)
                if not is_grader_error(result) or stopping.is_set():
                    break
        finally:
            workers.put(worker)
        return key, result, seconds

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


def _attempt(exercise, student, path, options, worker):
    """One try at grading: (result, seconds); a failure of the grader is a grader error."""
    start = time.monotonic()
    try:
        worker.wait_ready()  # a worker's warm-up is not the student's time
        start = time.monotonic()
        result = grade_file(exercise, student, path, options, worker)
    except RuntimeError as exc:  # the worker failed to start or died
        result = grader_error(exercise, student, str(exc))
    except Exception as exc:  # noqa: BLE001 -- the grader's own bug: not the student's grade
        result = grader_error(exercise, student, f"{type(exc).__name__} in the grader")
    return result, time.monotonic() - start


def _new_worker():
    """A grading worker; one that cannot even be started fails its jobs as grader errors."""
    try:
        return _worker_module().Worker()
    except Exception as exc:  # noqa: BLE001 -- e.g. no process can be started right now
        return _Unstarted(f"grading worker failed to start ({type(exc).__name__})")


class _Unstarted:
    """Stands for a worker that could not be started."""

    def __init__(self, reason):
        self.reason = reason

    def wait_ready(self):
        raise RuntimeError(self.reason)

    def close(self):
        pass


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
        """Save the result (atomically): a rerun on the same file does not grade it again."""
        tmp = self.dir / f"{student}.json.tmp"
        tmp.write_text(json.dumps({"key": self._key(path), "result": result}), encoding="utf-8")
        os.replace(tmp, self.dir / f"{student}.json")

    def forget(self, student):
        """Remove the saved result of `student`, if any."""
        (self.dir / f"{student}.json").unlink(missing_ok=True)

    def feedback_for(self, student, result, notes=()):
        """Write the student's feedback file; `notes` say what of theirs was graded."""
        text = feedback_text({**result, "submission_notes": list(notes)})
        (self.feedback / f"{student}.md").write_text(text, encoding="utf-8")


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
        print(f"[{self.count}/{self.total}] {student} {escape(status, markdown=False)} "
              f"{seconds:.1f}s", file=sys.stderr)

    def summary(self, outdir, results, class_lines=()):
        """The slowest submissions (over twice the median and 2 s), the grader errors, the
        class in a few lines, and where the table and the report are."""
        if self.times:
            median = statistics.median(t for t, _ in self.times.values())
            slow = sorted(((t, s, st) for s, (t, st) in self.times.items()
                           if t > max(2 * median, 2.0)), reverse=True)[:10]
            if slow:
                print("grade: slowest: " + ", ".join(f"{s} {t:.1f}s ({escape(st, False)})"
                                                     for t, s, st in slow), file=sys.stderr)
        errors = sorted(s for s, r in results.items() if is_grader_error(r))
        if errors:
            print(f"grade: {len(errors)} grader error(s), not saved (a failure of the grader "
                  f"or the machine, not a grade): {', '.join(errors)}; rerun the same command "
                  "to grade them again", file=sys.stderr)
        for line in class_lines:
            print(f"grade: {line}", file=sys.stderr)
        print(f"grade: wrote {outdir / 'grades.csv'} and {outdir / 'report.html'}",
              file=sys.stderr)
