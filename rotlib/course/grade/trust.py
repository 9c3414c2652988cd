"""Can a set be graded? Its authoring checks, its release, and its own source's grade.

The instructor source, graded by the grader itself as if a student had handed in the
solutions, must earn every part's full points: a broken check would otherwise zero the class
silently. That grading costs a kernel run per set, so its outcome is cached in the system's
temporary folder, keyed by the source's bytes, the grader's own code and the options: a
result is a function of those alone.
"""
import hashlib
import json
import os
import sys
import tempfile
from pathlib import Path

from .options import GRADER_VERSION, Options

CACHE = "rotlib-source-marks"


def set_problems(exercise, name, source=None, options=None):
    """Why set `name` must not be graded (one line each; [] if it may): authoring errors, an
    out-of-date release, parts its own source does not earn in full."""
    from ..author.validate import source_errors, static_errors
    from ..author.format import source_path
    path = source_path(name, source)
    problems = static_errors(path) + release_problems(path)
    if problems:
        return problems
    marks = source_marks([(exercise, path)], options or Options())[exercise.name]
    if isinstance(marks, str):  # the machine failed, not the set: say so, do not refuse
        print(f"grade: warning: the set's own source could not be graded ({marks}); it is "
              "checked again on the next run", file=sys.stderr)
        return []
    return source_errors(name, path, marks)


def release_problems(path):
    """[] if the release of the source at `path` is up to date (or it has no release folder:
    a source outside ``exercises/source/``), else one line saying so."""
    from ..author.student_copy import release_notebook
    path = Path(path)
    release = path.parent.parent / "release" / path.name
    if path.parent.name != "source" or not release.parent.is_dir():
        return []
    if release.is_file() and release.read_text(encoding="utf-8") == release_notebook(path):
        return []
    return [f"{path.stem}: {release} is out of date: run `python -m rotlib.course release` "
            "and hand out the new file"]


def source_marks(items, options, jobs=2):
    """``{set name: {part: (points, max, message)}}`` of each ``(exercise, source path)`` in
    `items`, the source graded as a submission; a status string instead if that grading
    failed (a grader error, not cached)."""
    from .classroom import _run_parallel
    from .verdict import is_grader_error
    out, todo = {}, {}
    for exercise, path in items:
        cached = _cache_file(path, options)
        try:
            out[exercise.name] = {p: tuple(m) for p, m in json.loads(cached.read_text()).items()}
        except (OSError, ValueError):
            todo[exercise.name] = (exercise, "source", Path(path))
    for name, result, _ in _run_parallel(todo, options, jobs):
        if is_grader_error(result):
            out[name] = result["status"]
            continue
        out[name] = {pid: (p["points"], p["max"], "" if p["points"] >= p["max"] else
                           p["message"]) for pid, p in result["parts"].items()}
        _save(_cache_file(todo[name][2], options), out[name])
    return out


def _save(path, marks):
    path.parent.mkdir(exist_ok=True)
    tmp = path.with_suffix(f".{os.getpid()}.tmp")
    tmp.write_text(json.dumps(marks), encoding="utf-8")
    os.replace(tmp, path)


def _cache_file(source, options):
    key = hashlib.sha256(f"{GRADER_VERSION};{grader_digest()};{options.key()};".encode()
                         + Path(source).read_bytes()).hexdigest()
    return Path(tempfile.gettempdir()) / CACHE / f"{key}.json"


_digest = {}


def grader_digest():
    """A digest of rotlib's own code (the grader and the checkers): a changed grader
    regrades the sources."""
    if "rotlib" not in _digest:
        import rotlib
        root = Path(rotlib.__file__).parent
        h = hashlib.sha256()
        for path in sorted(root.rglob("*.py")):
            h.update(str(path.relative_to(root)).encode() + b"\0" + path.read_bytes())
        _digest["rotlib"] = h.hexdigest()
    return _digest["rotlib"]

