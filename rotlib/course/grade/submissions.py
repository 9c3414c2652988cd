"""Which submissions a run grades: discovery in the submissions folder, rosters, sharding.

Discovery rules (README, "For teachers: grading a class"):

- ``SUBMISSIONS/<id>.ipynb``, any case of the extension: the file stem is the student id;
- ``SUBMISSIONS/<id>/**/*.ipynb``, one folder per student (GitHub Classroom): the notebook
  named like the set wins when there are several (then one containing the set's name, then
  the largest); the feedback says which one was graded;
- LMS bulk downloads, in a folder or as the ``.zip`` itself: Canvas names a file
  ``<sortable name>[_LATE]_<user id>_<file id>_<original name>`` (the id is the sortable name,
  ``smithjohn``); Moodle (``mod/assign``'s "Download all submissions") names a folder or file
  ``<Full Name>_<participant id>_assignsubmission_file_[<original name>]`` (the id is the full
  name in lower case, letters and digits only, ``johnsmith``). Two students whose names give
  the same id get ``_<LMS number>`` appended to it. ``--id-pattern REGEX`` (a named group
  ``id``, searched in the file or folder name) replaces these rules;
- a symbolic link (to a notebook or a folder) is never followed: its row says
  ``symlink: not graded``; anything else that is not graded is named on the terminal.
"""
import contextlib
import hashlib
import os
import re
import shutil
import stat
import tempfile
import zipfile
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath

from .. import tables
from .options import UsageError

SYMLINK = "symlink: not graded"
NO_SUBMISSION = "no submission"
EMPTY_FOLDER = "no notebook in the folder"
CANVAS = re.compile(r"^(?P<id>[^_]+)(?:_LATE)?_(?P<number>\d+)_\d+_(?P<file>.+)$")
MOODLE = re.compile(r"^(?P<name>.+?)_(?P<number>\d+)_assignsubmission_file_(?P<file>.*)$")
ZIP_MAX_MEMBERS, ZIP_MAX_FILE, ZIP_MAX_TOTAL = 20000, 64 << 20, 2 << 30


@dataclass
class Found:
    """What a submissions folder holds: the notebooks to grade and the rows not graded."""
    files: dict = field(default_factory=dict)    # student id -> notebook path
    refused: dict = field(default_factory=dict)  # student id -> status of a row not graded
    notes: dict = field(default_factory=dict)    # student id -> sentences for the feedback
    skipped: list = field(default_factory=list)  # what was left out, for the terminal

    @property
    def students(self):
        return set(self.files) | set(self.refused)


@dataclass
class _Candidate:
    """One file or folder of the submissions folder, as a student's submission."""
    id: str
    number: str | None        # the LMS's own number of the student, if any
    name: str                 # the original file name, for the "named like the set" rule
    path: Path
    status: str | None = None  # a row that is not graded (symlink, empty folder)
    note: str | None = None


def submissions_in(folder, set_name="", id_pattern=None):
    """The :class:`Found` submissions of `folder` for set `set_name`."""
    folder = Path(folder)
    if not folder.is_dir():
        raise UsageError(f"no such folder: {folder}")
    pattern = _compile(id_pattern)
    found, candidates = Found(), []
    for entry in sorted(folder.iterdir()):
        candidate = _candidate(entry, set_name, pattern, found.skipped)
        if candidate:
            candidates.append(candidate)
    for group in _by_id(candidates).values():
        best = min(group, key=lambda c: _rank(c, set_name))
        found.skipped += [f"{c.path.name} (another submission of {best.id} is graded: "
                          f"{best.path.name})" for c in group if c is not best]
        if best.status:
            found.refused[best.id] = best.status
        else:
            found.files[best.id] = best.path
        if best.note:
            found.notes[best.id] = [best.note]
    return found


def _compile(id_pattern):
    if id_pattern is None:
        return None
    try:
        pattern = re.compile(id_pattern)
    except re.error as exc:
        raise UsageError(f"--id-pattern {id_pattern!r} is not a regular expression: {exc}")
    if "id" not in pattern.groupindex:
        raise UsageError(f"--id-pattern {id_pattern!r} needs a named group (?P<id>...)")
    return pattern


def _candidate(entry, set_name, pattern, skipped):
    """The submission `entry` (a file or folder) stands for, or None (named in `skipped`)."""
    is_notebook = entry.suffix.lower() == ".ipynb"
    if entry.name.startswith((".", "__MACOSX")):
        skipped.append(f"{entry.name} (hidden)")
        return None
    if not (is_notebook or entry.is_dir() or entry.is_symlink()):
        skipped.append(f"{entry.name} (not a notebook)")
        return None
    ident = _identify(entry.stem if is_notebook else entry.name, pattern)
    if ident is None:
        skipped.append(f"{entry.name} (its name does not match --id-pattern)")
        return None
    student, number, name = ident
    if entry.is_symlink():
        if not (is_notebook or entry.is_dir()):
            skipped.append(f"{entry.name} (a symbolic link, not a notebook)")
            return None
        return _Candidate(student, number, name, entry, SYMLINK)
    if is_notebook:
        return _Candidate(student, number, name, entry)
    path, note, status = pick_in_folder(entry, set_name, skipped)
    return _Candidate(student, number, path.stem if path else name, path or entry, status, note)


def _identify(stem, pattern):
    """(student id, LMS number or None, original name) from a file stem or folder name."""
    if pattern is not None:
        m = pattern.search(stem)
        return (m.group("id"), None, stem) if m and m.group("id") else None
    m = MOODLE.match(stem)
    if m:
        name = "".join(ch for ch in m.group("name").lower() if ch.isalnum())
        return name or "participant", m.group("number"), m.group("file")
    m = CANVAS.match(stem)
    if m:
        return m.group("id"), m.group("number"), m.group("file")
    return stem, None, stem


def _by_id(candidates):
    """Candidates grouped by student id; namesakes (different LMS numbers) told apart."""
    groups = {}
    for c in candidates:
        groups.setdefault(c.id, []).append(c)
    out = {}
    for student, group in groups.items():
        numbers = {c.number for c in group}
        for c in group:
            if len(numbers) > 1:
                c.id = f"{student}_{c.number}" if c.number else student
            out.setdefault(c.id, []).append(c)
    return out


def _rank(candidate, set_name):
    """Sort key: what to grade when a student has several submissions (smallest wins)."""
    name = candidate.name.lower()
    named = 0 if name == set_name.lower() else 1 if set_name and set_name.lower() in name else 2
    size = candidate.path.lstat().st_size if candidate.status is None else -1
    return candidate.status is not None, named, -size, str(candidate.path)


def pick_in_folder(folder, set_name, skipped):
    """``(notebook, feedback note, status)`` of one student's folder (``folder/**/*.ipynb``).

    Symbolic links are neither followed nor graded; hidden folders (``.git``,
    ``.ipynb_checkpoints``) are ignored. Without a notebook, `notebook` is None and `status`
    says why.
    """
    folder = Path(folder)
    notebooks, links = [], []
    for root, dirs, files in os.walk(folder):     # os.walk does not follow symlinked folders
        dirs[:] = sorted(d for d in dirs if not d.startswith("."))
        links += [Path(root, d) for d in dirs if Path(root, d).is_symlink()]
        for name in sorted(files):
            path = Path(root, name)
            if path.suffix.lower() == ".ipynb" and not name.startswith("."):
                (links if path.is_symlink() else notebooks).append(path)
    skipped += [f"{_rel(p, folder.parent)} (a symbolic link)" for p in links]
    if not notebooks:
        return None, None, SYMLINK if links else EMPTY_FOLDER
    cands = [_Candidate("", None, p.stem, p) for p in notebooks]
    best = min(cands, key=lambda c: _rank(c, set_name)).path
    others = [_rel(p, folder) for p in notebooks if p != best]
    skipped += [f"{_rel(p, folder.parent)} (not graded: {_rel(best, folder.parent)} is)"
                for p in notebooks
                if p != best]
    note = None
    if others:
        note = (f"Graded: {_rel(best, folder.parent)}, the notebook named like the set or the "
                f"largest; also in your folder, not graded: {', '.join(others)}.")
    return best, note, None


def _rel(path, folder):
    return str(Path(path).relative_to(folder))


@contextlib.contextmanager
def submissions_folder(path):
    """The folder to discover in: `path` itself, or a zip (an LMS bulk download) extracted
    into the system's temporary folder for the time of the run."""
    path = Path(path)
    if not (path.is_file() and path.suffix.lower() == ".zip"):
        yield path, []
        return
    with tempfile.TemporaryDirectory(prefix="rotlib-zip-") as tmp:
        yield Path(tmp), extract_zip(path, Path(tmp))


def extract_zip(archive, target):
    """Extract the notebooks of `archive` into `target`, safely; return what was left out.

    No member may leave `target` (absolute paths, ``..``), symbolic links are recreated as
    dangling links (so that their rows say ``symlink: not graded``) and never followed, and
    sizes are capped: ``ZIP_MAX_FILE`` per notebook, ``ZIP_MAX_TOTAL`` in all.
    """
    skipped, total = [], 0
    try:
        with zipfile.ZipFile(archive) as zf:
            members = zf.infolist()
            if len(members) > ZIP_MAX_MEMBERS:
                raise UsageError(f"{archive}: more than {ZIP_MAX_MEMBERS} files")
            for info in members:
                try:
                    total += _extract_member(zf, info, target, total, skipped)
                except (OSError, ValueError, zipfile.BadZipFile) as exc:  # this member only
                    skipped.append(f"{info.filename} (not extracted: {exc})")
    except (zipfile.BadZipFile, OSError, ValueError) as exc:
        raise UsageError(f"{archive}: not a readable zip file ({exc})") from None
    return skipped


def _extract_member(zf, info, target, total, skipped):
    """Extract one member of the zip `zf` into `target` if it may be; its size in bytes."""
    parts = _safe_parts(info.filename)
    if info.is_dir():
        return 0
    if parts is None:
        skipped.append(f"{info.filename} (a path outside the zip's folder)")
        return 0
    dest = target.joinpath(*parts)
    if any(target.joinpath(*parts[:i]).is_symlink() for i in range(1, len(parts))):
        skipped.append(f"{info.filename} (inside a symbolic link)")
        return 0
    dest.parent.mkdir(parents=True, exist_ok=True)
    if stat.S_ISLNK(info.external_attr >> 16):
        os.symlink(os.devnull, dest)
        return 0
    if not parts[-1].lower().endswith(".ipynb"):
        skipped.append(f"{info.filename} (not a notebook)")
        return 0
    if info.file_size > ZIP_MAX_FILE or total + info.file_size > ZIP_MAX_TOTAL:
        skipped.append(f"{info.filename} (too large: {info.file_size} bytes)")
        return 0
    try:
        with zf.open(info) as src, open(dest, "xb") as out:
            shutil.copyfileobj(_capped(src, ZIP_MAX_FILE), out)
    except (ValueError, zipfile.BadZipFile):
        dest.unlink()       # no half-written notebook is graded
        raise
    return info.file_size


def _safe_parts(name):
    """The path components of a zip member name, or None if it would leave the folder."""
    name = name.replace("\\", "/")
    path = PurePosixPath(name)
    parts = [p for p in path.parts if p not in ("", ".")]
    if path.is_absolute() or not parts or ".." in parts or ":" in parts[0]:
        return None
    return parts


class _capped:
    """A reader that refuses to give more than `limit` bytes (a lying zip header)."""

    def __init__(self, f, limit):
        self.f, self.left = f, limit

    def read(self, n=-1):
        data = self.f.read(self.left + 1 if n < 0 else min(n, self.left + 1))
        self.left -= len(data)
        if self.left < 0:
            raise ValueError("a member is larger than its header says")
        return data


def read_roster(path):
    """``{student: row}`` of a roster CSV, in file order: a ``student`` column, and optional
    ones (``name``, ``email``, ``deadline``, LMS ids) for the LMS files and late work."""
    try:
        return tables.read_roster(path)
    except ValueError as exc:
        raise UsageError(f"roster {exc}") from None


def apply_roster(found, roster):
    """Rows ``no submission`` for roster students without one; the ids not on the roster."""
    for student in roster:
        if student not in found.students:
            found.refused[student] = NO_SUBMISSION
    return sorted(found.students - set(roster))


def shard(found, spec):
    """The students of share K of N (``spec = "K/N"``; None: everyone), in place."""
    if not spec:
        return found
    try:
        k, n = (int(x) for x in spec.split("/"))
        assert 1 <= k <= n
    except (ValueError, AssertionError):
        raise UsageError(f"--shard takes K/N with 1 <= K <= N, not {spec!r}") from None

    def share(student):
        return int(hashlib.sha256(student.encode()).hexdigest(), 16) % n + 1
    found.files = {s: p for s, p in found.files.items() if share(s) == k}
    found.refused = {s: r for s, r in found.refused.items() if share(s) == k}
    return found
