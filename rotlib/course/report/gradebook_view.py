"""The gradebook across sets: one row per student, one column per set (``CLASSDIR/
gradebook.html`` and ``gradebook.md``), from the points that count of each set."""
import html
import os

from .escape import escape
from .feedback import num


def gradebook_table(grades, roster=()):
    """``(sets, rows)``: the set names, and per student ``[student, cell per set, total]``
    where a cell is ``"points / max"`` or ``"-"`` (no row in that set)."""
    sets = sorted(grades)
    students = list(dict.fromkeys([*roster, *sorted({s for g in grades.values() for s in g})]))
    rows = []
    for student in students:
        cells, total, maximum = [], 0.0, 0.0
        for name in sets:
            row = grades[name].get(student)
            set_max = next(iter(grades[name].values()))[1] if grades[name] else 0.0
            maximum += set_max or 0.0
            if row is None:
                cells.append("-")
                continue
            total += row[0] or 0.0
            cells.append(f"{num(row[0])} / {num(row[1])}")
        rows.append([student, *cells, f"{num(total)} / {num(maximum)}"])
    return sets, rows


def write_gradebook_view(folder, book):
    """Write ``gradebook.html`` and ``gradebook.md`` in `folder`; return the HTML's path."""
    sets, rows = gradebook_table(book.grades(), book.roster())
    head = ["student", *sets, "all sets"]
    md = ["# Gradebook", "", "| " + " | ".join(escape(h) for h in head) + " |",
          "|" + "---|" * len(head)]
    md += ["| " + " | ".join([escape(r[0]), *r[1:]]) + " |" for r in rows]   # numbers as they are
    cells = "".join(f"<th>{html.escape(h)}</th>" for h in head)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>"
                   for r in rows)
    page = ("<!DOCTYPE html><html><head><meta charset='utf-8'><title>Gradebook</title>"
            "<style>body{font-family:sans-serif}td,th{padding:2px 8px;border-bottom:1px solid "
            "#ddd;text-align:right}td:first-child,th:first-child{text-align:left}</style>"
            f"</head><body><h1>Gradebook</h1><table><tr>{cells}</tr>{body}</table>"
            "</body></html>\n")
    for name, text in (("gradebook.md", "\n".join(md) + "\n"), ("gradebook.html", page)):
        tmp = folder / f".{name}.tmp"
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, folder / name)
    return folder / "gradebook.html"
