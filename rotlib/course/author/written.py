"""Written answers: free text that a person grades, collected by ``grade``.

A WRITTEN part is one cell of the source whose first line is the role line, in a Markdown
cell as an HTML comment (invisible once rendered) or in a code cell as a comment::

    <!-- WRITTEN why_pi 2 -->
    *Your answer (double-click to edit):*

The student writes below that line. A model answer for the teacher (shown by ``mark``, never
released) goes between ``### BEGIN SOLUTION`` and ``### END SOLUTION`` lines in that cell.
``grade`` collects each student's text in the gradebook and ``OUTDIR/written.csv``
(``student, part, answer, points, comment``); the teacher marks them in the browser
(``mark``) or fills in the file, and ``grade ... --manual written.csv`` (or ``merge ...
--manual``) puts those points and comments into the grades, the feedback and the report.
"""
import re
from dataclasses import dataclass

from .format import solution_lines, strip_solution

_WRITTEN = re.compile(r"^\s*(?:<!--\s*)?#?\s*WRITTEN\s+([a-z][a-z0-9_]*)\s+(\d+(?:\.\d+)?)\s*"
                      r"(?:-->)?\s*$")
_LENIENT = re.compile(r"^\s*(?:<!--\s*)?#?\s*WRITTEN\s+([A-Za-z_][A-Za-z0-9_]*)")
MAX_ANSWER = 10_000
"""Characters of a written answer kept (the rest is cut, and the cut is said)."""


@dataclass(frozen=True)
class WrittenPart:
    """A written part of the source: its id, points, and the cell's id in the release."""
    id: str
    points: float
    cell_id: str | None
    prompt: str             # the cell's text below the role line in the source
    model: str = ""         # the instructor's model answer (the cell's solution region)
    question: str = ""      # the Markdown cell before it in the source: the question


def _text(cell):
    src = cell.get("source", "")
    return "".join(src) if isinstance(src, list) else str(src)


def written_role(cell):
    """``(part, points)`` of a source cell that is a WRITTEN part, else ``None``."""
    first = _text(cell).split("\n", 1)[0]
    m = _WRITTEN.match(first)
    return (m.group(1), float(m.group(2))) if m else None


def written_parts(notebook):
    """The WRITTEN parts of a source notebook, in order.

    Raises
    ------
    ValueError
        If a part id appears twice, or a line looks like a WRITTEN role but is malformed.
    """
    parts, seen, previous = [], set(), None
    for cell, previous in zip(notebook.get("cells", []), [None, *notebook.get("cells", [])]):
        first = _text(cell).split("\n", 1)[0]
        role = written_role(cell)
        if role is None:
            if _LENIENT.match(first):
                raise ValueError(f"malformed WRITTEN line {first.strip()!r}: "
                                 "'<!-- WRITTEN part points -->'")
            continue
        if role[0] in seen:
            raise ValueError(f"part {role[0]!r} has two WRITTEN cells")
        seen.add(role[0])
        body = _text(cell).split("\n", 1)[1] if "\n" in _text(cell) else ""
        before = previous if previous is not None and previous.get("cell_type") == "markdown" \
            else None
        parts.append(WrittenPart(role[0], role[1], cell.get("id"), strip_solution(body),
                                 "\n".join(solution_lines(body)).strip(),
                                 _text(before).strip() if before is not None else ""))
    return parts


def collect_answers(notebook, parts):
    """``{part id: text}`` of a student's notebook: the cell with the part's role line (or
    its cell id), without the role line and without the source's own prompt text."""
    by_id = {p.cell_id: p for p in parts if p.cell_id}
    found = {}
    for cell in notebook.get("cells", []):
        lines = _text(cell).split("\n", 1)
        m = _LENIENT.match(lines[0])
        part = next((p for p in parts if m and m.group(1) == p.id), None) or by_id.get(cell.get("id"))
        if part is None or part.id in found:
            continue
        body = lines[1] if m and len(lines) > 1 else ("" if m else _text(cell))
        body = body.replace(part.prompt, "", 1) if part.prompt.strip() else body
        body = body.strip()
        if len(body) > MAX_ANSWER:
            body = body[:MAX_ANSWER] + " [cut after 10,000 characters]"
        found[part.id] = body
    return found
