"""A class graded: saved results, parallel workers, progress on the terminal."""
import hashlib
import json
import queue
import statistics
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from pathlib import Path

from ..execute import isolation
from ..report.escape import escape
from ..report.classreport import terminal_lines
from .options import GRADER_VERSION
from .copies import copy_notes
from .gradebook import Gradebook
from .late import submitted_at
from .submissions import NO_SUBMISSION
from .outputs import finish
from .verdict import grade_file, grader_error, is_grader_error, not_graded


ATTEMPTS = 3
"""How many times a submission is run when the grader or the machine fails (each retry with
a fresh worker): a grader error is never a grade."""


def grade_all(exercise, found, outdir, options, jobs, regrade=(), outputs=None, book=None,
              settings=None):
    """Grade the :class:`~.submissions.Found` submissions into `outdir`.

    `regrade` names students graded again even if saved (``True``: everyone); `outputs`
    (:class:`~.outputs.OutputOptions`) says what is written beside the table; `book` is the
    :class:`~.gradebook.Gradebook` results are stored in (default ``OUTDIR/gradebook.sqlite``)
    and `settings` what is recorded with them. Returns the results ``{student: result}`` as
    graded, or None if interrupted.
    """
    store = _Store(outdir, exercise, options, book)
    if settings is not None:
        store.book.record_settings(exercise.name, settings)
    results = {s: not_graded(exercise, s, status) for s, status in found.refused.items()}
    for student, result in results.items():
        store.save_row(student, result, found)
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
        copies = {s: _released_for(exercise, p) for s, p in todo.items()}
        jobs_todo = {s: (exercise.numbered_for(copies[s]) if copies[s] else exercise, s, p)
                     for s, p in todo.items()}
        for student, result, seconds in _run_parallel(jobs_todo, options, jobs):
            _say_whose_numbers(student, copies[student], result)
            result["isolation"] = isolation.mode()
            result["unsandboxed"] = result["isolation"] == "none"
            result["seconds"] = round(seconds, 3)
            if is_grader_error(result):  # not a result: a rerun grades it again
                store.forget(student)
            else:
                store.save(student, found.files[student], result, found)
            results[student] = result
            progress.done(student, result["status"], seconds)
    except KeyboardInterrupt:
        print(f"\ngrade: interrupted; {progress.count} of {len(found.files)} saved in "
              f"{outdir}; rerun the same command to grade the rest", file=sys.stderr)
        return None
    store.book.set_integrity(exercise.name, copy_notes(exercise, store.book.results(
        exercise.name)))
    final, summary = finish(outdir, exercise.name, store.book, outputs,
                            {s: r for s, r in results.items() if is_grader_error(r)})
    progress.summary(outdir, results, terminal_lines(summary))
    return results


def _released_for(exercise, path):
    """The id whose numbers the copy at `path` holds (its metadata), or None: a set without
    per-student numbers, no secret, the generic copy, or a file that does not read."""
    if not (exercise.has_variants and exercise.secret is not None):
        return None
    from ..author.variants import released_for
    from .graded import MAX_SUBMISSION
    try:
        if Path(path).stat().st_size > MAX_SUBMISSION:
            return None
        return released_for(json.loads(Path(path).read_bytes()))
    except (OSError, ValueError, AttributeError, TypeError):
        return None


def _say_whose_numbers(student, copy_id, result):
    """A copy released for another id than the submission's: graded on the copy's numbers
    (the ones the student saw), and named for the teacher, never guessed."""
    if not copy_id:
        return
    result["numbers_of"] = copy_id
    if copy_id == student:
        return
    note = (f"the copy was released for {copy_id!r}, not {student!r}: graded on "
            f"{copy_id}'s numbers; check which student this is")
    result.setdefault("integrity", []).append(note)
    print(f"grade: {student}: {note}", file=sys.stderr)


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
    """The results of one set in the gradebook (default ``OUTDIR/gradebook.sqlite``), each
    keyed by the file's content, the set's source and the options."""

    def __init__(self, outdir, exercise, options, book=None):
        outdir.mkdir(parents=True, exist_ok=True)
        self.book = book if book is not None else Gradebook(outdir / GRADEBOOK_FILE)
        self.set = exercise.name
        self.salt = f"{GRADER_VERSION};{exercise.name};{exercise.digest};{options.key()}"
        self.book.import_legacy(outdir / ".grades", self.set)

    def _key(self, path):
        return hashlib.sha256(self.salt.encode() + Path(path).read_bytes()).hexdigest()

    def load(self, student, path):
        """The saved result of `student` if it was graded from this very file, else None."""
        return self.book.load(self.set, student, self._key(path))

    def save(self, student, path, result, found=None):
        """Store the graded result: a rerun on the same file does not grade it again."""
        data = Path(path).read_bytes()
        self._with_origin(student, path, result, found)
        self.book.save(self.set, student, self._key(path), result,
                       digest=hashlib.sha256(data).hexdigest())

    def save_row(self, student, result, found):
        """Store a row that was not graded (symlink, duplicate id, unreadable member...);
        ``no submission`` never replaces a graded result."""
        if result["status"] == NO_SUBMISSION and self.book.rows(self.set).get(student):
            return
        self._with_origin(student, None, result, found)
        self.book.save(self.set, student, None, result)

    @staticmethod
    def _with_origin(student, path, result, found):
        """The upload time (and where it comes from) and the submission's notes."""
        upload = (found.uploads.get(student) if found is not None else None) or {}
        result["submitted"] = upload.get("time") or (submitted_at(Path(path)) if path
                                                     else None)
        result["submitted_from"] = upload.get("origin") or ("file time" if path else None)
        if upload.get("late_marker"):
            result["late_marker"] = True
        if found is not None and found.lms_ids.get(student):
            result["lms_id"] = found.lms_ids[student]   # Canvas's user id, for canvas.csv
        if found is not None and found.notes.get(student):
            result["submission_notes"] = list(found.notes[student])

    def forget(self, student):
        """Remove the saved result of `student`, if any."""
        self.book.forget(self.set, student)


GRADEBOOK_FILE = "gradebook.sqlite"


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
