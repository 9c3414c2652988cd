"""The class report: ``OUTDIR/report.md`` and ``OUTDIR/report.html``, and the terminal summary.

The HTML is one self-contained file: inline CSS and inline SVG plots, no script, no external
resource, so it opens from disk, from an e-mail or an LMS the same way. Every piece of text
that came from a submission (student ids, statuses, notes) is escaped before it is written.
"""
import html
import os

from .escape import escape
from .summary import histogram, summarize

NAMES_SHOWN = 12
"""Students named per mistake before "and N more"."""


def write_report(outdir, set_name, part_ids, results, gradebook=()):
    """Write ``report.md`` and ``report.html`` in `outdir`; return the summary. `gradebook`
    is the table across the class's sets (:func:`.gradebook_view.gradebook_table`), if any."""
    summary = summarize(set_name, part_ids, results)
    summary.gradebook = gradebook
    for name, text in (("report.md", markdown(summary)), ("report.html", page(summary))):
        tmp = outdir / f".{name}.tmp"
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, outdir / name)
    return summary


def terminal_lines(summary):
    """A few lines for the end of ``grade``: the mean, and each part's commonest mistake."""
    absent = summary.students - summary.submitted
    lines = [f"class: {len(summary.totals)} graded, mean {summary.mean_total:.1f} / "
             f"{summary.max:g}" + (f" ({summary.students} on the roster, "
                                   f"{summary.submitted} submitted)" if absent else "")]
    for p in summary.parts:
        top = p.mistakes[0] if p.mistakes else None
        common = f"; most common mistake: {top[1]} ({len(top[2])})" if top else ""
        lines.append(f"  {p.id}: mean {p.mean:.2f} / {p.max:g}, full points {p.full} of "
                     f"{p.graded}{common}")
    if summary.integrity:
        lines.append(f"  {len(summary.integrity)} integrity note(s) (code that hides what it "
                     "calls, answers fitting another student's numbers): see the report")
    if summary.late:
        lines.append(f"  {len(summary.late)} late submission(s)")
    pending = sum(w.pending for w in summary.written)
    if pending:
        lines.append(f"  {pending} written answer(s) waiting for your marks: "
                     "`python -m rotlib.course mark` or written.csv")
    if summary.grader_errors:
        lines.append(f"  {len(summary.grader_errors)} grader error(s): rerun to grade them")
    return lines


# ---------------------------------------------------------------------------------------
# Markdown


def _md(text):
    """`text` as inert Markdown on one line: no markup, no line break of its own."""
    return escape(text)


def _names(students):
    shown = ", ".join(_md(s) for s in students[:NAMES_SHOWN])
    more = len(students) - NAMES_SHOWN
    return shown + (f" and {more} more" if more > 0 else "")


def markdown(summary):
    """The report as Markdown."""
    s = summary
    out = [f"# Class report: {_md(s.set_name)}", "", _counts(s) + f"; mean total "
           f"{s.mean_total:.2f} of {s.max:g}.", "", "## Parts", "",
           "| part | max | mean | full points |", "|---|---|---|---|"]
    out += [f"| {_md(p.id)} | {p.max:g} | {p.mean:.2f} | {p.full} of {p.graded} "
            f"({_share(p.full, p.graded)}) |" for p in s.parts]
    out += ["", "## Mistakes, per part", ""]
    for p in s.parts:
        out.append(f"**{_md(p.id)}**" + ("" if p.mistakes else ": no named mistake"))
        out += [f"- {_md(label)}: {len(who)} of {p.graded}: {_names(who)}"
                for _, label, who in p.mistakes]
        out.append("")
    if s.written:
        out += ["## Written parts", "", "| part | max | answered | marked | mean of the marked "
                "| pending |", "|---|---|---|---|---|---|"]
        out += [f"| {_md(w.id)} | {w.max:g} | {w.answered} | {w.marked} | {w.mean:.2f} | "
                f"{w.pending} |" for w in s.written]
        out.append("")
    counts, edges = histogram(s.totals.values(), s.max)
    out += ["## Totals", "", "| total | students |", "|---|---|"]
    out += [f"| {edges[i]:g}–{edges[i + 1]:g} | {'█' * c} {c} |" for i, c in enumerate(counts)]
    out += ["", "## Statuses", ""]
    out += [f"- {_md(status)}: {len(who)} ({_names(who)})" for status, who in s.statuses]
    if s.grader_errors:
        out += ["", "## Grader errors (not grades: rerun the same command)", ""]
        out += [f"- {_md(student)}: {_md(status)}" for student, status in s.grader_errors]
    if s.integrity:
        out += ["", "## Integrity notes (for the teacher only)", ""]
        out += [f"- {_md(student)}: {_md(note)}" for student, note in s.integrity]
    if s.adjustments:
        out += ["", f"## Adjustments ({len(s.adjustments)})", ""]
        out += [f"- {_md(st)}, {_md(part)}: {a:g} → {b:g} points" + (f": {_md(why)}" if why
                                                                     else "")
                for st, part, a, b, why in s.adjustments]
    if s.late:
        out += ["", f"## Late submissions ({len(s.late)})", ""]
        out += [f"- {_md(st)}: {h:.1f} h after the deadline" for st, h in s.late]
    if s.gradebook:
        sets, rows = s.gradebook
        out += ["", "## Gradebook (every set)", "",
                "| student | " + " | ".join(_md(n) for n in sets) + " | all sets |",
                "|" + "---|" * (len(sets) + 2)]
        out += ["| " + " | ".join(_md(c) for c in row) + " |" for row in rows]
    if s.slowest:
        out += ["", "## Slowest submissions", ""]
        out += [f"- {_md(st)}: {t:.1f} s ({_md(status)})" for st, t, status in s.slowest]
    return "\n".join(out) + "\n"


def _counts(s):
    """"30 on the roster, 9 submitted, 9 graded" (without absentees: "9 submissions, ...")."""
    if s.students != s.submitted:
        return f"{s.students} on the roster, {s.submitted} submitted, {len(s.totals)} graded"
    return f"{s.students} submissions, {len(s.totals)} graded"


def _share(k, n):
    return f"{100 * k / n:.0f} %" if n else "–"


# ---------------------------------------------------------------------------------------
# HTML

_CSS = """
body{font:15px/1.45 system-ui,-apple-system,"Segoe UI",sans-serif;margin:2em auto;max-width:62em;
color:#1d232b;padding:0 1em}
h1{font-size:1.6em;margin-bottom:.2em}h2{font-size:1.2em;margin-top:1.8em;border-bottom:1px solid
#d7dde4}table{border-collapse:collapse;margin:.5em 0}td,th{padding:.25em .7em;text-align:left;
border-bottom:1px solid #e6eaef}th{background:#f3f5f8}td.n{text-align:right;white-space:nowrap;
font-variant-numeric:tabular-nums}.part table,table.wide{width:100%}.part td:first-child{width:20em}.who{color:#56606b;font-size:.92em}.lede{color:#56606b}.part{margin:.8em 0 1.2em}
.bar{display:inline-block;height:.8em;background:#3c7dd9;vertical-align:middle}
.warn{background:#fff6e0;border-left:4px solid #e0a100;padding:.5em 1em}
"""


def _h(text):
    return html.escape(escape(text, markdown=False))


def page(summary):
    """The report as one self-contained HTML page (inline CSS and SVG, no script)."""
    s = summary
    body = [f"<h1>Class report: {_h(s.set_name)}</h1>",
            f"<p class='lede'>{_h(_counts(s))}; mean total "
            f"<b>{s.mean_total:.2f}</b> of {s.max:g}.</p>"]
    if s.grader_errors:
        body.append(f"<p class='warn'>{len(s.grader_errors)} submission(s) hit a grader "
                    "error and are not graded yet: rerun the same command.</p>")
    body += ["<h2>Totals</h2>", _histogram_svg(s), "<h2>Parts</h2>", _parts_table(s),
             _parts_svg(s), "<h2>Mistakes, per part</h2>"]
    for p in s.parts:
        body.append(f"<div class='part'><b>{_h(p.id)}</b> "
                    f"<span class='who'>({p.full} of {p.graded} with full points)</span>")
        if not p.mistakes:
            body.append("<div class='who'>no named mistake</div>")
        else:
            rows = "".join(
                f"<tr><td>{_h(label)}</td><td class='n'>{len(who)} of {p.graded}</td>"
                f"<td class='who'>{_h(_plain_names(who))}</td></tr>"
                for _, label, who in p.mistakes)
            body.append(f"<table>{rows}</table>")
        body.append("</div>")
    body.append("<h2>Statuses</h2><table class='wide'><tr><th>status</th><th>students</th><th></th></tr>"
                + "".join(f"<tr><td>{_h(st)}</td><td class='n'>{len(who)}</td>"
                          f"<td class='who'>{_h(_plain_names(who))}</td></tr>"
                          for st, who in s.statuses) + "</table>")
    if s.grader_errors:
        body.append("<h2>Grader errors</h2><table>" + "".join(
            f"<tr><td>{_h(a)}</td><td>{_h(b)}</td></tr>" for a, b in s.grader_errors)
            + "</table>")
    if s.integrity:
        body.append("<h2>Integrity notes <span class='who'>(for the teacher only)</span></h2>"
                    "<table>" + "".join(f"<tr><td>{_h(a)}</td><td>{_h(b)}</td></tr>"
                                        for a, b in s.integrity) + "</table>")
    if s.written:
        body.append("<h2>Written parts</h2><table><tr><th>part</th><th>max</th><th>answered"
                    "</th><th>marked</th><th>mean of the marked</th><th>pending</th></tr>"
                    + "".join(f"<tr><td>{_h(w.id)}</td><td class='n'>{w.max:g}</td><td "
                              f"class='n'>{w.answered}</td><td class='n'>{w.marked}</td><td "
                              f"class='n'>{w.mean:.2f}</td><td class='n'>{w.pending}</td></tr>"
                              for w in s.written) + "</table>")
    if s.adjustments:
        body.append(f"<h2>Adjustments ({len(s.adjustments)})</h2><table>" + "".join(
            f"<tr><td>{_h(st)}</td><td>{_h(part)}</td><td class='n'>{a:g} → {b:g}</td>"
            f"<td class='who'>{_h(why)}</td></tr>" for st, part, a, b, why in s.adjustments)
            + "</table>")
    if s.late:
        body.append(f"<h2>Late submissions ({len(s.late)})</h2><table>" + "".join(
            f"<tr><td>{_h(st)}</td><td class='n'>{h:.1f} h late</td></tr>" for st, h in s.late)
            + "</table>")
    if s.slowest:
        body.append("<h2>Slowest submissions</h2><table>" + "".join(
            f"<tr><td>{_h(st)}</td><td class='n'>{t:.1f} s</td><td class='who'>{_h(status)}"
            "</td></tr>" for st, t, status in s.slowest) + "</table>")
    if s.gradebook:
        sets, rows = s.gradebook
        head = "".join(f"<th>{_h(h)}</th>" for h in ["student", *sets, "all sets"])
        body.append("<h2>Gradebook <span class='who'>(every set)</span></h2><table "
                    f"class='wide'><tr>{head}</tr>" + "".join(
                        "<tr>" + "".join(f"<td>{_h(c)}</td>" for c in row) + "</tr>"
                        for row in rows) + "</table>")
    return ("<!DOCTYPE html>\n<html lang='en'><head><meta charset='utf-8'>"
            f"<title>Class report: {_h(s.set_name)}</title><style>{_CSS}</style></head>"
            "<body>\n" + "\n".join(body) + "\n</body></html>\n")


def _plain_names(students):
    more = len(students) - NAMES_SHOWN
    return ", ".join(students[:NAMES_SHOWN]) + (f" and {more} more" if more > 0 else "")


def _parts_table(s):
    rows = "".join(
        f"<tr><td>{_h(p.id)}</td><td class='n'>{p.max:g}</td><td class='n'>{p.mean:.2f}</td>"
        f"<td class='n'>{p.full} of {p.graded}</td><td class='n'>{_share(p.full, p.graded)}</td>"
        "</tr>" for p in s.parts)
    return ("<table><tr><th>part</th><th>max</th><th>mean</th><th>full points</th><th>share"
            f"</th></tr>{rows}</table>")


def _histogram_svg(s, width=560, height=220):
    """Students per band of totals, as an inline SVG bar chart."""
    counts, edges = histogram(s.totals.values(), s.max)
    left, bottom, top = 40, 36, 12
    plot_w, plot_h = width - left - 10, height - bottom - top
    peak = max(counts) or 1
    bw = plot_w / len(counts)
    bars, labels = [], []
    for i, c in enumerate(counts):
        h = plot_h * c / peak
        x = left + i * bw
        bars.append(f"<rect x='{x + 2:.1f}' y='{top + plot_h - h:.1f}' width='{bw - 4:.1f}' "
                    f"height='{h:.1f}' fill='#3c7dd9'><title>{edges[i]:g}–{edges[i + 1]:g}: "
                    f"{c}</title></rect>")
        if c:
            bars.append(f"<text x='{x + bw / 2:.1f}' y='{top + plot_h - h - 3:.1f}' "
                        f"text-anchor='middle' font-size='11'>{c}</text>")
        labels.append(f"<text x='{x:.1f}' y='{top + plot_h + 14}' text-anchor='middle' "
                      f"font-size='11'>{edges[i]:g}</text>")
    labels.append(f"<text x='{left + plot_w:.1f}' y='{top + plot_h + 14}' "
                  f"text-anchor='middle' font-size='11'>{edges[-1]:g}</text>")
    axis = (f"<line x1='{left}' y1='{top + plot_h}' x2='{left + plot_w}' y2='{top + plot_h}' "
            "stroke='#56606b'/>"
            f"<text x='{left + plot_w / 2:.1f}' y='{height - 4}' text-anchor='middle' "
            f"font-size='12'>total points (of {s.max:g})</text>"
            f"<text x='12' y='{top + plot_h / 2:.1f}' font-size='12' text-anchor='middle' "
            f"transform='rotate(-90 12 {top + plot_h / 2:.1f})'>students</text>")
    return (f"<svg xmlns='http://www.w3.org/2000/svg' width='{width}' height='{height}' "
            f"role='img' aria-label='histogram of totals'>{''.join(bars)}{''.join(labels)}"
            f"{axis}</svg>")


def _parts_svg(s, width=560, row=22):
    """Share of the class with full points, one horizontal bar per part."""
    left, plot_w = 150, width - 150 - 60
    rows = []
    for i, p in enumerate(s.parts):
        share = p.full / p.graded if p.graded else 0.0
        y = 6 + i * row
        rows.append(f"<text x='{left - 8}' y='{y + 13}' text-anchor='end' font-size='12'>"
                    f"{_h(p.id)}</text><rect x='{left}' y='{y}' width='{plot_w}' height='16' "
                    f"fill='#e6eaef'/><rect x='{left}' y='{y}' width='{plot_w * share:.1f}' "
                    f"height='16' fill='#2e9e5b'/><text x='{left + plot_w + 6}' y='{y + 13}' "
                    f"font-size='12'>{100 * share:.0f} %</text>")
    height = 12 + row * len(s.parts)
    return (f"<svg xmlns='http://www.w3.org/2000/svg' width='{width}' height='{height}' "
            f"role='img' aria-label='share with full points per part'>{''.join(rows)}</svg>")
