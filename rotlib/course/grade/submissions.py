"""Which submissions a run grades: discovery in the submissions folder, rosters, sharding.

Discovery rules (README, "For teachers: grading a class"):

- ``SUBMISSIONS/<id>.ipynb``, any case of the extension: the file stem is the student id;
- ``SUBMISSIONS/<id>/**/*.ipynb``, one folder per student (GitHub Classroom): the notebook
  named like the set wins when there are several (then one containing the set's name, then
  the largest); the feedback says which one was graded;
- LMS bulk downloads, in a folder or as the ``.zip`` itself: Canvas names a file
  ``<sortable name>[_LATE]_<user id>_<file id>_<original name>`` (the id is the sortable name,
  ``smithjohn``; the user id is kept for ``canvas.csv``, and ``LATE`` counts as late);
  Moodle (``mod/assign``'s "Download all submissions") names a folder or file
  ``<Full Name>_<participant id>_assignsubmission_file_[<original name>]`` (the id is the full
  name in lower case, letters and digits only, ``johnsmith``). Two submissions whose names
  give the same id are refused for that id (its row says so): which one is the roster's
  student is not guessed. ``--id-pattern REGEX`` (a named group
  ``id``, searched in the file or folder name) replaces these rules;
- a symbolic link (to a notebook or a folder) is never followed: its row says
  ``symlink: not graded``; anything else that is not graded is named on the terminal;
- a zip is read member by member, and its entries keep their times (the upload times): a
  member that cannot be extracted (nested too deep, a name that is not valid UTF-8, larger
  than the grader reads) is that student's row with a status, never the run's end.
"""
import contextlib
import hashlib
import io
import os
import re
import shutil
import stat
import tempfile
import zipfile
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path, PurePosixPath

from .. import tables
from .graded import MAX_SUBMISSION
from .options import UsageError

SYMLINK = "symlink: not graded"
NO_SUBMISSION = "no submission"
EMPTY_FOLDER = "no notebook in the folder"
CANVAS = re.compile(r"^(?P<id>[^_]+)(?P<late>_LATE)?_(?P<number>\d+)_\d+_(?P<file>.+)$")
MOODLE = re.compile(r"^(?P<name>.+?)_(?P<number>\d+)_assignsubmission_file_(?P<file>.*)$")
ZIP_MAX_MEMBERS, ZIP_MAX_FILE, ZIP_MAX_TOTAL = 20000, MAX_SUBMISSION, 2 << 30
ZIP_MAX_DEPTH = 32
"""Folders a zip member may be nested in (an LMS download needs three or four)."""
DUPLICATE = "refused: {n} submissions map to this id ({names}); rename them or use --id-pattern"


@dataclass
class Found:
    """What a submissions folder holds: the notebooks to grade and the rows not graded."""
    files: dict = field(default_factory=dict)    # student id -> notebook path
    refused: dict = field(default_factory=dict)  # student id -> status of a row not graded
    notes: dict = field(default_factory=dict)    # student id -> sentences for the feedback
    skipped: list = field(default_factory=list)  # what was left out, for the terminal
    uploads: dict = field(default_factory=dict)  # student id -> {time, origin, late_marker}
    lms_ids: dict = field(default_factory=dict)  # student id -> the LMS's own number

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
    late: bool = False        # the LMS marked it late (Canvas's _LATE)


def submissions_in(folder, set_name="", id_pattern=None, failed=None, times=None):
    """The :class:`Found` submissions of `folder` for set `set_name`.

    `failed` maps an entry name of the folder (a zip member that could not be extracted) to
    its status, `times` an extracted path (relative to `folder`) to its zip entry's time.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise UsageError(f"no such folder: {folder}")
    pattern = _compile(id_pattern)
    found, candidates = Found(), []
    for entry in sorted(folder.iterdir()):
        candidate = _candidate(entry, set_name, pattern, found.skipped)
        if candidate:
            candidates.append(candidate)
    for name, status in sorted((failed or {}).items()):
        ident = _identify(name[:-6] if name.lower().endswith(".ipynb") else name, pattern)
        if ident:
            candidates.append(_Candidate(*ident[:3], folder / name, status, late=ident[3]))
    for student, group in _by_id(candidates).items():
        if len({c.number for c in group}) > 1:    # two people, one id: not guessed
            names = ", ".join(c.path.name for c in group)
            found.refused[student] = DUPLICATE.format(n=len(group), names=names)
            continue
        best = min(group, key=lambda c: _rank(c, set_name))
        found.skipped += [f"{c.path.name} (another submission of {best.id} is graded: "
                          f"{best.path.name})" for c in group if c is not best]
        if best.status:
            found.refused[best.id] = best.status
        else:
            found.files[best.id] = best.path
            rel = best.path.relative_to(folder).as_posix()
            if times and rel in times:
                found.uploads[best.id] = {"time": times[rel], "origin": "zip entry"}
        if best.late:
            found.uploads.setdefault(best.id, {"origin": "LMS name"})["late_marker"] = True
        if best.number and _is_canvas(best.path.stem):   # Canvas's user id, for canvas.csv
            found.lms_ids[best.id] = best.number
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
    student, number, name, late = ident
    if entry.is_symlink():
        if not (is_notebook or entry.is_dir()):
            skipped.append(f"{entry.name} (a symbolic link, not a notebook)")
            return None
        return _Candidate(student, number, name, entry, SYMLINK, late=late)
    if is_notebook:
        return _Candidate(student, number, name, entry, late=late)
    path, note, status = pick_in_folder(entry, set_name, skipped)
    return _Candidate(student, number, path.stem if path else name, path or entry, status, note,
                      late)


def _is_canvas(stem):
    return bool(CANVAS.match(stem)) and not MOODLE.match(stem)


def _identify(stem, pattern):
    """(student id, LMS number or None, original name, marked late) from a file stem or
    folder name."""
    if pattern is not None:
        m = pattern.search(stem)
        return (m.group("id"), None, stem, False) if m and m.group("id") else None
    m = MOODLE.match(stem)
    if m:
        name = "".join(ch for ch in m.group("name").lower() if ch.isalnum())
        return name or "participant", m.group("number"), m.group("file"), False
    m = CANVAS.match(stem)
    if m:
        return m.group("id"), m.group("number"), m.group("file"), bool(m.group("late"))
    return stem, None, stem, False


def _by_id(candidates):
    """Candidates grouped by student id (namesakes with different LMS numbers stay in one
    group: :func:`submissions_in` refuses the id rather than guess who is who)."""
    groups = {}
    for c in candidates:
        groups.setdefault(c.id, []).append(c)
    return groups


def _rank(candidate, set_name):
    """Sort key: what to grade when a student has several submissions (smallest wins)."""
    name = candidate.name.lower()
    named = 0 if name == set_name.lower() else 1 if set_name and set_name.lower() in name else 2
    size = candidate.path.lstat().st_size if candidate.status is None else -1
    empty = candidate.status == EMPTY_FOLDER   # a member that failed says more
    return candidate.status is not None, empty, named, -size, str(candidate.path)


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


@dataclass
class Extracted:
    """What a zip gave: the members left out (for the terminal), the members that are a
    student's row (``{top-level name: status}``) and the entries' times (``{path: ISO}``)."""
    skipped: list = field(default_factory=list)
    failed: dict = field(default_factory=dict)
    times: dict = field(default_factory=dict)


@contextlib.contextmanager
def submissions_folder(path):
    """``(folder, extracted)``: `path` itself, or a zip (an LMS bulk download) extracted into
    the system's temporary folder for the time of the run (:class:`Extracted`)."""
    path = Path(path)
    if not (path.is_file() and path.suffix.lower() == ".zip"):
        yield path, Extracted()
        return
    with tempfile.TemporaryDirectory(prefix="rotlib-zip-") as tmp:
        yield Path(tmp), read_zip(path, Path(tmp))


def extract_zip(archive, target):
    """Extract the notebooks of `archive` into `target`; return what was left out."""
    return read_zip(archive, target).skipped


def read_zip(archive, target):
    """Extract the notebooks of `archive` into `target`, safely, member by member.

    No member may leave `target` (absolute paths, ``..``), symbolic links are recreated as
    dangling links (so that their rows say ``symlink: not graded``) and never followed, sizes
    are capped (``ZIP_MAX_FILE`` per notebook, the size the grader reads; ``ZIP_MAX_TOTAL``
    in all), and a notebook keeps its entry's time. A member that cannot be extracted is its
    student's row (:attr:`Extracted.failed`); only a file that is no zip at all stops the run.
    """
    out, total = Extracted(), 0
    try:
        with _open_zip(archive) as (zf, bad_names):
            members = zf.infolist()
            if len(members) > ZIP_MAX_MEMBERS:
                raise UsageError(f"{archive}: more than {ZIP_MAX_MEMBERS} files")
            for info in members:
                try:
                    if info.filename in bad_names:
                        raise _MemberError("its name is not valid UTF-8")
                    total += _extract_member(zf, info, target, total, out)
                except _MemberError as exc:
                    _fail(out, info.filename, str(exc))
                except (OSError, ValueError, RecursionError, zipfile.BadZipFile) as exc:
                    _fail(out, info.filename, f"could not be extracted ({type(exc).__name__})")
    except (zipfile.BadZipFile, OSError, ValueError) as exc:
        raise UsageError(f"{archive}: not a readable zip file ({exc})") from None
    return out


class _MemberError(Exception):
    """A zip member that is its student's row rather than a notebook to grade."""


def _fail(out, name, reason):
    """Record a member that could not be extracted: named, and a row for its student when
    it is a notebook (or inside a student's folder)."""
    out.skipped.append(f"{name} (not extracted: {reason})")
    parts = [p for p in name.replace("\\", "/").split("/") if p not in ("", ".")]
    if parts and parts[0] != ".." and (len(parts) > 1 or parts[0].lower().endswith(".ipynb")):
        out.failed.setdefault(parts[0], f"zip member not extracted: {reason}")


@contextlib.contextmanager
def _open_zip(archive):
    """``(ZipFile, names that are not valid UTF-8)``. A member name with the UTF-8 flag but
    other bytes makes :mod:`zipfile` refuse the whole archive; such names are read as
    cp437 instead (their flag cleared in a copy in memory) and refused one by one."""
    bad = set()
    try:
        zf = zipfile.ZipFile(archive)
    except UnicodeDecodeError:
        data, bad = _clear_bad_utf8_flags(Path(archive).read_bytes())
        zf = zipfile.ZipFile(io.BytesIO(data))
    with zf:
        yield zf, bad


def _clear_bad_utf8_flags(data):
    """`data` (a zip) with the UTF-8 flag cleared on entries whose names are not UTF-8, in
    the central directory and the local headers; and those names, as zipfile now reads them."""
    data = bytearray(data)
    end = data.rfind(b"PK\x05\x06")
    if end < 0:
        raise zipfile.BadZipFile("no end of central directory")
    count = int.from_bytes(data[end + 10:end + 12], "little")
    pos = int.from_bytes(data[end + 16:end + 20], "little")
    bad = set()
    for _ in range(count):
        if data[pos:pos + 4] != b"PK\x01\x02":
            raise zipfile.BadZipFile("a damaged central directory")
        flags = int.from_bytes(data[pos + 8:pos + 10], "little")
        n, m, k = (int.from_bytes(data[pos + o:pos + o + 2], "little") for o in (28, 30, 32))
        name = bytes(data[pos + 46:pos + 46 + n])
        local = int.from_bytes(data[pos + 42:pos + 46], "little")
        if flags & 0x800:
            try:
                name.decode("utf-8")
            except UnicodeDecodeError:
                for at in (pos + 8, local + 6):   # the flags of both headers
                    data[at:at + 2] = (flags & ~0x800).to_bytes(2, "little")
                bad.add(name.decode("cp437"))
        pos += 46 + n + m + k
    return bytes(data), bad


def _extract_member(zf, info, target, total, out):
    """Extract one member of the zip `zf` into `target` if it may be; its size in bytes."""
    skipped = out.skipped
    parts = _safe_parts(info.filename)
    if info.is_dir():
        return 0
    if parts is None:
        skipped.append(f"{info.filename} (a path outside the zip's folder)")
        return 0
    if len(parts) > ZIP_MAX_DEPTH:
        raise _MemberError(f"nested {len(parts) - 1} folders deep (at most {ZIP_MAX_DEPTH})")
    dest = target.joinpath(*parts)
    if any(target.joinpath(*parts[:i]).is_symlink() for i in range(1, len(parts))):
        skipped.append(f"{info.filename} (inside a symbolic link)")
        return 0
    link = stat.S_ISLNK(info.external_attr >> 16)
    if not link and not parts[-1].lower().endswith(".ipynb"):
        skipped.append(f"{info.filename} (not a notebook)")
        return 0
    if not link and info.file_size > ZIP_MAX_FILE:
        skipped.append(f"{info.filename} (too large: {info.file_size} bytes)")
        raise _MemberError(f"too large ({info.file_size} bytes; the grader reads at most "
                           f"{ZIP_MAX_FILE >> 20} MB)")
    if total + info.file_size > ZIP_MAX_TOTAL:
        raise _MemberError(f"the zip is over {ZIP_MAX_TOTAL >> 20} MB in all")
    dest.parent.mkdir(parents=True, exist_ok=True)
    if link:
        os.symlink(os.devnull, dest)
        return 0
    try:
        with zf.open(info) as src, open(dest, "xb") as f:
            shutil.copyfileobj(_capped(src, ZIP_MAX_FILE), f)
    except (ValueError, zipfile.BadZipFile):
        dest.unlink()       # no half-written notebook is graded
        raise
    moment = entry_time(info)
    os.utime(dest, (moment.timestamp(), moment.timestamp()))
    out.times["/".join(parts)] = moment.astimezone(timezone.utc).isoformat()
    return info.file_size


def entry_time(info):
    """The time of a zip entry, as an aware datetime: the extended-timestamp field's (UTC)
    if the zip has one, else the DOS date and time, read in the grading machine's zone."""
    extra = info.extra
    while len(extra) >= 4:
        tag, size = int.from_bytes(extra[:2], "little"), int.from_bytes(extra[2:4], "little")
        body = extra[4:4 + size]
        if tag == 0x5455 and size >= 5 and body[0] & 1:
            return datetime.fromtimestamp(int.from_bytes(body[1:5], "little"), timezone.utc)
        extra = extra[4 + size:]
    return datetime(*info.date_time).astimezone()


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
