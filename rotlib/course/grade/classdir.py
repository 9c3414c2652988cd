"""A class is one folder: ``class.toml`` (what every run is told) and ``gradebook.sqlite``.

``python -m rotlib.course init CLASSDIR`` writes a commented ``CLASSDIR/class.toml``; then
``grade``, ``merge``, ``report``, ``export`` and ``mark`` take ``--class CLASSDIR`` and read
the roster, the secret, the set's deadline and the late policy from it. An option given on
the command line overrides the file for that run, and the settings a result was graded with
are recorded with it in the gradebook (:mod:`.gradebook`), so ``merge`` needs none of them
again. Each set's files (``grades.csv``, the report, feedback, LMS files) are written to
``CLASSDIR/<set>/`` unless ``--out`` says otherwise.
"""
import sys
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from .late import parse_deadline
from .options import UsageError

CLASS_FILE = "class.toml"
GRADEBOOK = "gradebook.sqlite"
LMS_KINDS = ("none", "canvas", "moodle")

TEMPLATE = '''\
# The class: read by `python -m rotlib.course grade|merge|report|export|mark --class {folder}`.
# Options given on the command line override this file for one run; the settings each result
# was graded with are recorded in gradebook.sqlite beside this file.

[class]
# CSV with a `student` column (optional: name, email, deadline, canvas_id, sis_login_id,
# section); each student on it without a submission gets a row `no submission`.
roster = "roster.csv"
# The class secret that per-student numbers are drawn with: a file OUTSIDE the repository
# (students may see the repository). Leave empty for a class without per-student numbers.
secret = ""
# Which learning-management system the gradebook files are written for: none, canvas, moodle.
lms = "none"

[late]
# The fraction of the points lost per started day late (0: late work is flagged only).
penalty_per_day = 0.0
# Hours after the deadline that still count as on time.
grace_hours = 0.0
# At most this fraction of the points is lost, however late (1: all of them).
cap = 1.0

[late.extensions]
# A later deadline for some students (ISO 8601), e.g.:
# alice = "2027-03-08T23:59"

# One table per exercise set: its deadline (ISO 8601, local time unless an offset is given)
# and where its submissions are (a folder or an LMS bulk-download .zip, relative to here).
[sets.composition]
deadline = "2027-03-01T23:59"
submissions = "submissions/composition.zip"
'''


@dataclass
class LatePolicy:
    """How late work loses points: per started day, after a grace period, up to a cap."""
    penalty_per_day: float = 0.0
    grace_hours: float = 0.0
    cap: float = 1.0
    extensions: dict = field(default_factory=dict)   # student -> ISO deadline

    def settings(self):
        """The policy as plain values, recorded with the results."""
        return {"late_penalty": self.penalty_per_day, "grace_hours": self.grace_hours,
                "late_cap": self.cap, "extensions": dict(sorted(self.extensions.items()))}


@dataclass
class ClassFolder:
    """The parsed ``class.toml`` of a class folder."""
    folder: Path
    roster: Path | None = None
    secret: Path | None = None
    lms: str = "none"
    late: LatePolicy = field(default_factory=LatePolicy)
    sets: dict = field(default_factory=dict)   # set name -> {"deadline", "submissions"}

    @property
    def gradebook(self):
        return self.folder / GRADEBOOK

    def out(self, set_name):
        """The folder a set's files are written to."""
        return self.folder / set_name

    def deadline(self, set_name):
        text = self.sets.get(set_name, {}).get("deadline")
        return parse_deadline(text, f"{CLASS_FILE}: sets.{set_name}.deadline") if text else None

    def submissions(self, set_name):
        where = self.sets.get(set_name, {}).get("submissions")
        return self._path(where) if where else None

    def _path(self, text):
        path = Path(text).expanduser()
        return path if path.is_absolute() else self.folder / path


def init(folder, set_name="composition"):
    """Write a commented ``class.toml`` in `folder` (created); refuse to overwrite one."""
    folder = Path(folder)
    path = folder / CLASS_FILE
    if path.exists():
        raise UsageError(f"{path} exists already: edit it")
    folder.mkdir(parents=True, exist_ok=True)
    path.write_text(TEMPLATE.format(folder=folder).replace("composition", set_name),
                    encoding="utf-8")
    return path


def load(folder):
    """The :class:`ClassFolder` of `folder` (UsageError naming the file and the fix)."""
    folder = Path(folder)
    path = folder / CLASS_FILE
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError:
        raise UsageError(f"no {path}: create it with `python -m rotlib.course init "
                         f"{folder}`") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise UsageError(f"{path}: not valid TOML ({exc})") from None
    klass, late = data.get("class", {}), data.get("late", {})
    cf = ClassFolder(folder)
    if klass.get("roster"):
        cf.roster = cf._path(klass["roster"])
        if not cf.roster.is_file():
            raise UsageError(f"{path}: class.roster {klass['roster']!r}: no such file")
    if klass.get("secret"):
        cf.secret = cf._path(klass["secret"])
    cf.lms = str(klass.get("lms", "none")).lower()
    if cf.lms not in LMS_KINDS:
        raise UsageError(f"{path}: class.lms is one of {', '.join(LMS_KINDS)}, not {cf.lms!r}")
    try:
        cf.late = LatePolicy(float(late.get("penalty_per_day", 0.0)),
                             float(late.get("grace_hours", 0.0)), float(late.get("cap", 1.0)),
                             {str(k): str(v) for k, v in late.get("extensions", {}).items()})
    except (TypeError, ValueError) as exc:
        raise UsageError(f"{path}: [late]: {exc}") from None
    check_policy(cf.late, str(path))
    for student, text in cf.late.extensions.items():
        parse_deadline(text, f"{path}: late.extensions.{student}")
    cf.sets = {str(k): dict(v) for k, v in data.get("sets", {}).items() if isinstance(v, dict)}
    for name in cf.sets:
        cf.deadline(name)   # a malformed deadline is refused before anything is graded
    return cf


def check_policy(policy, where):
    """Refuse a late policy whose numbers make no sense (UsageError naming `where`)."""
    if not 0 <= policy.penalty_per_day <= 1:
        raise UsageError(f"{where}: the late penalty is a fraction per day, 0 to 1, not "
                         f"{policy.penalty_per_day:g}")
    if not 0 <= policy.cap <= 1:
        raise UsageError(f"{where}: the late cap is a fraction, 0 to 1, not {policy.cap:g}")
    if policy.grace_hours < 0:
        raise UsageError(f"{where}: the grace period is hours >= 0, not {policy.grace_hours:g}")


def add_class_argument(parser):
    """``--class CLASSDIR``, shared by every command that reads a class folder."""
    parser.add_argument("--class", dest="classdir", metavar="CLASSDIR",
                        help="the class folder (its class.toml and gradebook.sqlite); "
                             "options given here override the file")


def run_init(args):
    """Entry point of ``init``."""
    try:
        path = init(args.folder, args.set)
    except UsageError as exc:
        print(f"init: {exc}", file=sys.stderr)
        return 2
    print(f"init: wrote {path}: fill in the roster, the secret and the sets",
          file=sys.stderr)
    return 0


def add_init_arguments(parser):
    """The ``init`` subcommand's arguments."""
    parser.add_argument("folder", help="the class folder (created)")
    parser.add_argument("--set", default="composition",
                        help="the exercise set of the example [sets.NAME] table")
    parser.set_defaults(func=run_init)
