"""The graded notebook: a student's code, in the student's order, with the grader's probes
(run by :mod:`..execute.run`).

:func:`read_submission` turns a submitted file into a notebook or says in a few words why it
cannot be graded. :func:`build` then keeps every code cell the student wrote (answer cells and
cells the student added) and replaces each instructor CHECK cell by the grader's *probe* for
that part: the part's HIDDEN inputs, taken from the instructor's source, followed by code that
prints one line, a per-run random marker and the JSON of the student's values. A check cell is
recognised by its first line, its ``metadata.rotlib``, its cell id or its exact source (any one
is enough: a recognised cell is dropped, so disguising a cell only removes it); a deleted check
is replaced right after the part's answer cell and the student's cells that follow it.

Nothing the submission says about outputs, tags, metadata or kernelspec reaches the graded
notebook: cells are rebuilt from their source alone, with no stored outputs.
"""
import ast
import functools
import json
import sys
import warnings
from dataclasses import dataclass, field

# jsonschema (under nbformat) compiles an IRI grammar when imported, 2 s of CPU here, for a
# string format the notebook schema never uses: leave that optional module out.
sys.modules.setdefault("rfc3987_syntax", None)
import nbformat  # noqa: E402

from ..author.format import announced_role  # noqa: E402
from ..checks.scope import cell_python, rough_python  # noqa: E402

KERNEL_NAME = "rotlib-grader"

TRANSLATION_TIMEOUT = 5.0
"""CPU seconds the translation of one submission's IPython syntax may take."""
MAX_SUBMISSION = 32 << 20
"""Largest submitted file read as a notebook (a notebook of the course is ~100 KB)."""


@dataclass
class Part:
    """What the grader needs of one graded part of an exercise set (from the instructor
    source). `plan` is the part's ``rotlib.course.checks.CheckPlan``."""

    id: str
    points: float
    answer: dict
    check: dict
    hidden: str | None
    plan: object


@dataclass
class Graded:
    """A graded notebook and the map from its code cells back to the submission."""

    notebook: object
    probes: dict = field(default_factory=dict)      # code cell index -> part id
    guards: dict = field(default_factory=dict)      # code cell index -> its probe's index
    origin: dict = field(default_factory=dict)      # code cell index -> submission cell number
    student_cells: list = field(default_factory=list)  # (submission cell number, source)
    notes: dict = field(default_factory=dict)       # part id -> remarks for the feedback
    answers: dict = field(default_factory=dict)     # part id -> code cell index of its answer

    def translate(self, worker, timeout=TRANSLATION_TIMEOUT):
        """Translate the student's cells in `worker` (a child with a CPU-time and memory
        limit, :func:`~.worker.translate_job`); if that fails, each cell is translated
        roughly, line by line (:func:`~..checks.scope.rough_python`)."""
        sources = [source for _, source in self.student_cells]
        python = worker.translate(sources, timeout)
        if python is None:
            python = [rough_python(source) for source in sources]
        self._translated = python

    @functools.cached_property
    def _python_cells(self):
        translated = getattr(self, "_translated", None)
        if translated is None:  # not translated by a worker: here (trusted input only)
            translated = [cell_python(source) for _, source in self.student_cells]
        cells = zip((number for number, _ in self.student_cells), translated)
        return [(number, python) for number, python in cells if python]

    @property
    def translated(self):
        """``{submission cell number: Python}`` of the student's cells that can run (IPython
        syntax translated, the code inside magics appended): what is scanned for forbidden
        functions. A cell that does not compile never runs and is left out."""
        return dict(self._python_cells)

    def cell_of_line(self, line):
        """(submission cell number, line in that cell) of `line` of the cells' Python."""
        for number, python in self._python_cells:
            n = python.count("\n") + 1
            if line <= n:
                return number, line
            line -= n
        return None, line


class Unreadable(Exception):
    """The submission is not a notebook we can grade; the message is the row's status."""


def read_submission(data):
    """Parse the bytes of a submitted file into a version-4 notebook.

    Raises
    ------
    Unreadable
        With a short status: ``file too large``, ``empty file``, ``not JSON``,
        ``not a notebook``, ``invalid notebook``.
    """
    if len(data) > MAX_SUBMISSION:
        raise Unreadable(f"file too large (over {MAX_SUBMISSION >> 20} MB)")
    if not data.strip():
        raise Unreadable("empty file")
    try:
        raw = json.loads(data.decode("utf-8-sig"))
    except (UnicodeDecodeError, ValueError, RecursionError):
        raise Unreadable("not JSON") from None
    if not isinstance(raw, dict) or not isinstance(raw.get("cells", raw.get("worksheets")), list):
        raise Unreadable("not a notebook")
    try:
        with warnings.catch_warnings():  # a 4.5 notebook without cell ids: fixed, not news
            warnings.simplefilter("ignore")
            nb = nbformat.reads(json.dumps(raw), as_version=4)
            nbformat.validate(nb)
    except Exception:  # nbformat raises many kinds on malformed input
        raise Unreadable("invalid notebook") from None
    return nb


def _source(cell):
    src = cell.get("source", "")
    return "".join(src) if isinstance(src, list) else str(src)


def _normal(source):
    """Source compared for identity: without trailing spaces and blank lines."""
    return "\n".join(line.rstrip() for line in source.strip().splitlines())


def _same_id(cell, instructor_cell):
    return bool(cell.get("id")) and cell.get("id") == instructor_cell.get("id")


def _role(cell, parts):
    """("check" | "answer" | None, part id) of a submitted code cell."""
    src = _source(cell)
    match = announced_role(src.splitlines()[0] if src.strip() else "")
    meta = cell.get("metadata", {}).get("rotlib", {})
    meta = meta if isinstance(meta, dict) else {}
    for part in parts:
        if (match == ("CHECK", part.id)
                or (str(meta.get("role")).lower() == "check" and meta.get("part") == part.id)
                or _same_id(cell, part.check)
                or _normal(src) == _normal(_source(part.check))):
            return "check", part.id
    for part in parts:
        if (match == ("ANSWER", part.id)
                or (str(meta.get("role")).lower() == "answer" and meta.get("part") == part.id)
                or _same_id(cell, part.answer)):
            return "answer", part.id
    return None, None


def _probe_positions(roles, parts):
    """Where each part's probe goes: index into `roles` before which it is inserted."""
    positions = {}
    for part in parts:
        checks = [i for i, (kind, p) in enumerate(roles) if kind == "check" and p == part.id]
        answers = [i for i, (kind, p) in enumerate(roles) if kind == "answer" and p == part.id]
        if checks:
            positions[part.id] = checks[-1]
        elif answers:
            later = [i for i in range(answers[-1] + 1, len(roles)) if roles[i][0] is not None]
            positions[part.id] = later[0] if later else len(roles)
        else:
            positions[part.id] = len(roles)
    return positions


PROBE_GUARD = """\
# rotlib: the grader's next cell speaks for itself
def __rotlib_guard():
    import sys, threading
    from ipykernel.kernelapp import IPKernelApp
    shell = IPKernelApp.instance().shell   # the kernel's own, whatever get_ipython now is
    for hooks in shell.events.callbacks.values():
        hooks.clear()
    shell.ast_transformers.clear()
    shell.input_transformers_post.clear()
    manager = shell.input_transformer_manager
    from IPython.core.inputtransformer2 import TransformerManager
    manager.cleanup_transforms[:] = TransformerManager().cleanup_transforms
    manager.line_transforms[:] = TransformerManager().line_transforms
    for trace in (sys.settrace, sys.setprofile, threading.settrace, threading.setprofile):
        trace(None)
    kept = getattr(IPKernelApp, "rotlib_streams", None)
    if kept:
        sys.stdout, sys.stderr, write = kept
        type(sys.stdout).write = write
    sys.displayhook = shell.displayhook
try:
    __rotlib_guard()
except BaseException:
    pass
finally:
    globals().pop("__rotlib_guard", None)
"""
"""A cell of its own right before every probe: it drops the student's IPython event hooks
(``pre_run_cell``, ``post_run_cell``, ...), AST and input transformers (IPython's own put
back) and trace functions, found on the kernel's shell itself (not ``get_ipython``), and gives
back the kernel's own ``sys.stdout`` and ``sys.stderr``. So no hook of the student's sees the
probe's source (its marker, its hidden inputs) or prints after it. The grader takes the *first*
marker line of the probe cell (:func:`rotlib.course.grade.verdict._emitted`), and the marker is
new for every run and appears nowhere the kernel can read before the probe runs (the graded
notebook is outside the kernel's folder). Student code that runs before the probe can still
patch what the probe calls: the probe's values are the student's, judged here."""


def probe_source(part, marker):
    """The probe cell for `part`: code that runs the student's answer (a function on the
    instructor's hidden inputs) and prints `marker` + JSON of the values."""
    return part.plan.emit_code(part.hidden, marker)


def build(submission, parts, marker):
    """The graded notebook for `submission` (a version-4 notebook) and its cell map.

    Parameters
    ----------
    submission : nbformat.NotebookNode
    parts : list of Part
        In the order of the instructor source.
    marker : str
        Per-run random marker the probes print before the student's values.
    """
    code = [(k, c) for k, c in enumerate(submission.cells, start=1) if c.get("cell_type") == "code"]
    roles = [_role(c, parts) for _, c in code]
    positions = _probe_positions(roles, parts)
    graded = Graded(nbformat.v4.new_notebook())
    graded.notebook.metadata = {"kernelspec": {"name": KERNEL_NAME, "display_name": "grader",
                                               "language": "python"}}
    cells = graded.notebook.cells

    def add_probes(index):
        for part in parts:
            if positions[part.id] == index:
                graded.guards[len(cells)] = len(cells) + 1
                cells.append(nbformat.v4.new_code_cell(PROBE_GUARD))
                graded.probes[len(cells)] = part.id
                cells.append(nbformat.v4.new_code_cell(probe_source(part, marker)))

    for index, ((number, cell), (kind, part_id)) in enumerate(zip(code, roles)):
        add_probes(index)
        if kind == "answer":
            graded.answers[part_id] = len(cells)
        if kind != "check":
            graded.origin[len(cells)] = number
            graded.student_cells.append((number, _source(cell)))
            cells.append(nbformat.v4.new_code_cell(_source(cell)))
    add_probes(len(code))
    for part in parts:
        if not any(kind == "check" and p == part.id for kind, p in roles):
            graded.notes.setdefault(part.id, []).append(
                "Its check cell was missing from your notebook; it was graded after your answer.")
    return graded
