"""The gradebook: every result of a class in one SQLite file, the one store of grading.

``grades.csv``, the LMS files, the report and the feedback are written from it; a rerun, a
shard, a merge or a ``--regrade`` updates it and loses nothing it holds. What it holds:

- ``students``: the roster (its CSV row as JSON);
- ``sets``: per set, the settings its results were graded with (timeouts, the source's and
  the secret's digests, deadline, late policy), so ``merge`` can compare shards;
- ``submissions``: per set and student, the graded result (the JSON dict
  :func:`~.verdict.grade_file` returns, kept whole), its key (file, set and options), the
  file's digest, its upload time and where that time came from, and the queried columns
  (total, max, status);
- ``written``: the teacher's points and comment per written answer, with the answer they
  were given for (a new answer is pending again);
- ``adjustments``: the teacher's overrides; ``integrity``: notes for the teacher;
- ``grades``: the points that count (written marks, late work and overrides applied), as
  the last run wrote them to ``grades.csv``: the gradebook view across sets reads them.

The schema's version is SQLite's ``user_version``; an older file is migrated when opened.

Examples
--------
>>> import tempfile, pathlib
>>> with tempfile.TemporaryDirectory() as tmp:
...     book = Gradebook(pathlib.Path(tmp) / "gradebook.sqlite")
...     book.save("s", "alice", "k", {"student": "alice", "total": 1, "max": 2,
...               "status": "ok"}, digest="d")
...     book.results("s")["alice"]["total"], book.version()
(1, 2)
"""
import json
import sqlite3
from pathlib import Path

VERSION = 2

SCHEMA_V1 = """
CREATE TABLE results (set_name TEXT, student TEXT, key TEXT, result TEXT,
                      PRIMARY KEY (set_name, student));
"""
"""The first version: the results only (kept to test the migration)."""

SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT);
CREATE TABLE IF NOT EXISTS students (id TEXT PRIMARY KEY, row TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS sets (name TEXT PRIMARY KEY, settings TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS submissions (
    set_name TEXT NOT NULL, student TEXT NOT NULL, key TEXT, digest TEXT,
    submitted TEXT, origin TEXT, total REAL, max REAL, status TEXT, result TEXT NOT NULL,
    graded_at TEXT DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
    PRIMARY KEY (set_name, student));
CREATE TABLE IF NOT EXISTS written (
    set_name TEXT NOT NULL, student TEXT NOT NULL, part TEXT NOT NULL, answer TEXT,
    points REAL, comment TEXT NOT NULL DEFAULT '',
    PRIMARY KEY (set_name, student, part));
CREATE TABLE IF NOT EXISTS adjustments (
    set_name TEXT NOT NULL, student TEXT NOT NULL, part TEXT NOT NULL, points REAL NOT NULL,
    reason TEXT NOT NULL DEFAULT '', PRIMARY KEY (set_name, student, part));
CREATE TABLE IF NOT EXISTS grades (
    set_name TEXT NOT NULL, student TEXT NOT NULL, total REAL, max REAL, status TEXT,
    late_hours REAL, penalty REAL, PRIMARY KEY (set_name, student));
CREATE TABLE IF NOT EXISTS integrity (
    set_name TEXT NOT NULL, student TEXT NOT NULL, note TEXT NOT NULL,
    PRIMARY KEY (set_name, student, note));
"""


class Gradebook:
    """One class's gradebook file (created, or migrated to :data:`VERSION`, when opened)."""

    def __init__(self, path):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        # autocommit: every save is on disk at once (an interrupted run keeps what it graded)
        self.db = sqlite3.connect(self.path, isolation_level=None, check_same_thread=False)
        self.db.execute("PRAGMA busy_timeout = 30000")
        self._migrate()

    def version(self):
        return self.db.execute("PRAGMA user_version").fetchone()[0]

    def _migrate(self):
        version = self.version()
        if version > VERSION:
            raise ValueError(f"{self.path} is a gradebook of a newer rotlib (schema "
                             f"{version}; this one reads up to {VERSION})")
        with self.db:
            self.db.executescript(SCHEMA)
            if version == 1 or _has_table(self.db, "results"):
                for set_name, student, key, text in self.db.execute(
                        "SELECT set_name, student, key, result FROM results").fetchall():
                    self._put(set_name, student, key, json.loads(text))
                self.db.execute("DROP TABLE results")
            self.db.execute(f"PRAGMA user_version = {VERSION}")

    def close(self):
        self.db.close()

    # -- results ------------------------------------------------------------------------
    def save(self, set_name, student, key, result, digest=None, origin=None):
        """Store `result` (replacing the student's previous one in this set)."""
        self._put(set_name, student, key, result, digest, origin)

    def _put(self, set_name, student, key, result, digest=None, origin=None, graded_at=None):
        self.db.execute(
            "INSERT OR REPLACE INTO submissions (set_name, student, key, digest, submitted, "
            "origin, total, max, status, result, graded_at) VALUES (?,?,?,?,?,?,?,?,?,?,"
            "coalesce(?, strftime('%Y-%m-%dT%H:%M:%fZ', 'now')))",
            (set_name, student, key, digest, result.get("submitted"),
             origin or result.get("submitted_from"), result.get("total"), result.get("max"),
             result.get("status"), json.dumps(result, sort_keys=True), graded_at))

    def load(self, set_name, student, key):
        """The stored result of `student` if it was graded under `key`, else None."""
        row = self.db.execute("SELECT key, result FROM submissions WHERE set_name=? AND "
                              "student=?", (set_name, student)).fetchone()
        return json.loads(row[1]) if row and key is not None and row[0] == key else None

    def forget(self, set_name, student):
        self.db.execute("DELETE FROM submissions WHERE set_name=? AND student=?",
                        (set_name, student))

    def results(self, set_name):
        """``{student: result}`` of every stored row of the set."""
        return {s: json.loads(r) for s, r in self.db.execute(
            "SELECT student, result FROM submissions WHERE set_name=? ORDER BY student",
            (set_name,))}

    def rows(self, set_name):
        """``{student: (key, digest, graded_at)}`` of the set (what merge compares)."""
        return {s: (k, d, g) for s, k, d, g in self.db.execute(
            "SELECT student, key, digest, graded_at FROM submissions WHERE set_name=?",
            (set_name,))}

    def set_names(self):
        names = {n for (n,) in self.db.execute("SELECT DISTINCT set_name FROM submissions")}
        return sorted(names | {n for (n,) in self.db.execute("SELECT name FROM sets")})

    def get_meta(self, key):
        row = self.db.execute("SELECT value FROM meta WHERE key=?", (key,)).fetchone()
        return row[0] if row else None

    def set_meta(self, key, value):
        self.db.execute("INSERT OR REPLACE INTO meta VALUES (?, ?)", (key, value))

    # -- settings, roster -----------------------------------------------------------------
    def record_settings(self, set_name, settings):
        self.db.execute("INSERT OR REPLACE INTO sets (name, settings) VALUES (?, ?)",
                        (set_name, json.dumps(settings, sort_keys=True)))

    def settings(self, set_name):
        row = self.db.execute("SELECT settings FROM sets WHERE name=?", (set_name,)).fetchone()
        return json.loads(row[0]) if row else None

    def set_roster(self, roster):
        """Store the roster (``{student: row}``) in file order, replacing the previous one."""
        with self.db:
            self.db.execute("DELETE FROM students")
            self.db.executemany("INSERT INTO students (id, row) VALUES (?, ?)",
                                [(s, json.dumps(row)) for s, row in roster.items()])

    def roster(self):
        return {s: json.loads(r) for s, r in
                self.db.execute("SELECT id, row FROM students ORDER BY rowid")}

    # -- the teacher's marks -----------------------------------------------------------------
    def written(self, set_name):
        """``{(student, part): (answer, points or None, comment)}`` of the set."""
        return {(s, p): (a, pts, c) for s, p, a, pts, c in self.db.execute(
            "SELECT student, part, answer, points, comment FROM written WHERE set_name=?",
            (set_name,))}

    def mark(self, set_name, student, part, answer, points, comment=""):
        """Store the teacher's points (None: not marked) and comment for one answer."""
        self.db.execute("INSERT OR REPLACE INTO written (set_name, student, part, answer, "
                        "points, comment) VALUES (?,?,?,?,?,?)",
                        (set_name, student, part, answer, points, comment or ""))

    def set_adjustments(self, set_name, rows):
        """Replace the set's overrides by `rows` ``[(student, part, points, reason)]``."""
        with self.db:
            self.db.execute("DELETE FROM adjustments WHERE set_name=?", (set_name,))
            self.add_adjustments(set_name, rows)

    def add_adjustments(self, set_name, rows):
        self.db.executemany("INSERT OR REPLACE INTO adjustments VALUES (?,?,?,?,?)",
                            [(set_name, s, p, pts, r) for s, p, pts, r in rows])

    def adjustments(self, set_name):
        return [tuple(r) for r in self.db.execute(
            "SELECT student, part, points, reason FROM adjustments WHERE set_name=? "
            "ORDER BY student, part", (set_name,))]

    def set_integrity(self, set_name, notes):
        """Replace the set's integrity notes by `notes` ``{student: [note, ...]}``."""
        with self.db:
            self.db.execute("DELETE FROM integrity WHERE set_name=?", (set_name,))
            self.db.executemany("INSERT OR IGNORE INTO integrity VALUES (?,?,?)",
                                [(set_name, s, n) for s, ns in notes.items() for n in ns])

    def integrity(self, set_name):
        out = {}
        for s, n in self.db.execute("SELECT student, note FROM integrity WHERE set_name=? "
                                    "ORDER BY student, rowid", (set_name,)):
            out.setdefault(s, []).append(n)
        return out

    def set_grades(self, set_name, final):
        """Replace the set's final grades by those of `final` ``{student: result}``."""
        with self.db:
            self.db.execute("DELETE FROM grades WHERE set_name=?", (set_name,))
            self.db.executemany("INSERT INTO grades VALUES (?,?,?,?,?,?,?)", [
                (set_name, s, r["total"], r["max"], r["status"], r.get("late_hours"),
                 r.get("penalty")) for s, r in final.items()])

    def grades(self):
        """``{set: {student: (total, max, status)}}`` of every set."""
        out = {}
        for set_name, s, total, maximum, status in self.db.execute(
                "SELECT set_name, student, total, max, status FROM grades ORDER BY set_name"):
            out.setdefault(set_name, {})[s] = (total, maximum, status)
        return out

    def import_legacy(self, folder, set_name=None):
        """Results saved by an older rotlib, one JSON file each in `folder` (``OUTDIR/.grades``),
        into the gradebook, where it holds none of that student (of `set_name` only, if given)."""
        folder = Path(folder)
        if not folder.is_dir():
            return
        for path in sorted(folder.glob("*.json")):
            try:
                saved = json.loads(path.read_text(encoding="utf-8"))
                result = saved["result"]
                student, name = result["student"], result["set"]
            except (OSError, ValueError, KeyError, TypeError):
                continue
            if (set_name is None or name == set_name) and student not in self.rows(name):
                self.save(name, student, saved.get("key"), result)

    def absorb(self, other, set_name):
        """Copy `other`'s rows of `set_name` in (a shard's gradebook into the merged one);
        a student in both keeps the row graded last."""
        mine = self.rows(set_name)
        theirs = other.rows(set_name)
        results = other.results(set_name)
        for student, (key, digest, graded_at) in theirs.items():
            if student in mine and (mine[student][2] or "") > (graded_at or ""):
                continue
            self._put(set_name, student, key, results[student], digest, graded_at=graded_at)
        for (student, part), (answer, points, comment) in other.written(set_name).items():
            if points is not None or comment:
                self.mark(set_name, student, part, answer, points, comment)
        self.add_adjustments(set_name, other.adjustments(set_name))
        roster = self.roster()
        extra = {s: r for s, r in other.roster().items() if s not in roster}
        if extra:
            self.set_roster({**roster, **extra})


def _has_table(db, name):
    return db.execute("SELECT 1 FROM sqlite_master WHERE type='table' AND name=?",
                      (name,)).fetchone() is not None
