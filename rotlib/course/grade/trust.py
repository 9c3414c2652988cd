"""Can a set be graded? Its authoring checks, its release, and its own source's grade.

The instructor source, graded by the grader itself as if a student had handed in the
solutions, must earn every part's full points: a broken check would otherwise zero the class
silently. It is graded on the numbers its own VARIANT cell draws (the public ones), the
numbers its solutions compute from. That grading costs a kernel run per set, so its outcome
is cached in the system's temporary folder, keyed by everything it depends on: the source's
bytes, the class secret's digest (it draws the hidden inputs), the grader's own code and the
options. The cache is a folder of the grading user's own (mode 0700; another owner's or a
group-writable one is not used), and each entry carries a MAC under a key kept in it: a
planted or edited entry is ignored and the source graded again.
"""
import hmac
import hashlib
import json
import os
import stat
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
    from ..author.variants import GENERIC
    keys = {}
    for exercise, path in items:
        keys[exercise.name] = _cache_key(exercise, path, options)
        cached = _load(keys[exercise.name])
        if cached is not None:
            out[exercise.name] = cached
        else:   # on the source's own (public) numbers, whatever the secret
            todo[exercise.name] = (exercise.numbered_for(GENERIC), "source", Path(path))
    for name, result, _ in _run_parallel(todo, options, jobs):
        if is_grader_error(result):
            out[name] = result["status"]
            continue
        out[name] = {pid: (p["points"], p["max"], "" if p["points"] >= p["max"] else
                           p["message"]) for pid, p in result["parts"].items()}
        _save(keys[name], out[name])
    return out


def _cache_key(exercise, source, options):
    """The key of a source's marks: its bytes, the secret's digest (in the set's digest),
    the grader's code and the options."""
    return hashlib.sha256(f"{GRADER_VERSION};{grader_digest()};{options.key()};"
                          f"{exercise.digest};".encode() + Path(source).read_bytes()).hexdigest()


def cache_folder():
    """The cache folder, made the grading user's own with mode 0700; None if the one there
    is not (another user's, or others may write in it): then nothing is cached."""
    folder = Path(tempfile.gettempdir()) / f"{CACHE}-{os.getuid()}"
    try:
        folder.mkdir(mode=0o700, exist_ok=True)
        info = os.lstat(folder)
    except OSError:
        return None
    if not stat.S_ISDIR(info.st_mode) or info.st_uid != os.getuid() or info.st_mode & 0o077:
        print(f"grade: warning: {folder} is not a private folder of this user: the source's "
              "marks are not cached", file=sys.stderr)
        return None
    return folder


def _mac_key(folder):
    """The key the cache's entries are signed with (created once, readable by its owner)."""
    path = folder / ".key"
    try:
        return path.read_bytes()
    except FileNotFoundError:
        pass
    key = os.urandom(32)
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except FileExistsError:
        return path.read_bytes()
    with os.fdopen(fd, "wb") as f:
        f.write(key)
    return key


def _mac(folder, key, body):
    return hmac.new(_mac_key(folder), key.encode() + b"\0" + body.encode(),
                    hashlib.sha256).hexdigest()


def _load(key):
    """The cached marks under `key`, if the entry is there and its MAC holds; else None."""
    folder = cache_folder()
    if folder is None:
        return None
    try:
        entry = json.loads((folder / f"{key}.json").read_text(encoding="utf-8"))
        body, mac = entry["marks"], entry["mac"]
        if not hmac.compare_digest(mac, _mac(folder, key, body)):
            return None
        return {p: tuple(m) for p, m in json.loads(body).items()}
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return None


def _save(key, marks):
    folder = cache_folder()
    if folder is None:
        return
    body = json.dumps(marks, sort_keys=True)
    tmp = folder / f".{key}.{os.getpid()}.tmp"
    tmp.write_text(json.dumps({"marks": body, "mac": _mac(folder, key, body)}),
                   encoding="utf-8")
    os.replace(tmp, folder / f"{key}.json")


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

