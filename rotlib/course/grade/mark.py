"""``python -m rotlib.course mark --class CLASSDIR SET``: mark written answers in the browser.

A page served on this machine only (``127.0.0.1``, a random port, a token in the address)
shows each WRITTEN part's answers one after another, with the question, the instructor's
model answer and the points; identical answers (as a spreadsheet would show them) are one
card, marked at once. Points and a comment are saved into the gradebook as soon as they are
entered, and the set's ``grades.csv``, report and feedback are written again from it.

Keys: a digit (or ``.``) types the points, ``Enter`` saves and goes to the next answer,
``n`` / ``p`` (or the arrow keys) go to the next / previous answer, ``c`` goes to the
comment (``Ctrl+Enter`` there saves and goes on, ``Escape`` leaves it), ``u`` jumps to the
next answer not marked yet.

Why the standard library's HTTP server and not a Jupyter server extension: marking needs
three requests (the page, the answers, a save), and a handler of ``http.server`` serves them
with nothing to install or enable, from the same process that holds the gradebook; an
extension would need a running Jupyter server configured for it and its own authentication
plumbing, for a page that is not a notebook.
"""
import html
import json
import secrets
import sys
import threading
import webbrowser
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from urllib.parse import parse_qs, urlparse

from . import classdir
from .gradebook import Gradebook
from .manual import current_marks, parse_points, same_answer
from .options import UsageError
from .outputs import OutputOptions, finish

MAX_BODY = 1 << 20


def add_arguments(parser):
    """The ``mark`` subcommand's arguments."""
    parser.add_argument("set", help="the exercise set whose written answers to mark")
    parser.add_argument("--out", help="without --class: a grade output folder")
    parser.add_argument("--port", type=int, default=0, help="the port (default: a free one)")
    parser.add_argument("--no-browser", action="store_true",
                        help="print the address instead of opening a browser")
    classdir.add_class_argument(parser)
    parser.set_defaults(func=run)


class Marking:
    """The answers of one set to mark, and the saving of marks into the gradebook."""

    def __init__(self, book, set_name, out, outputs, source=None):
        self.book, self.set, self.out, self.outputs = book, set_name, Path(out), outputs
        self.lock = threading.Lock()
        self.parts = _written_parts(set_name, source)

    def cards(self):
        """One card per written part and distinct answer: ``{part, max, question, model,
        answer, students, points, comment}`` (the points and comment if all agree)."""
        results = self.book.results(self.set)
        marks = current_marks(self.book, self.set, results)
        cards = []
        maxima = {pid: w["max"] for r in results.values() for pid, w in
                  (r.get("written") or {}).items()}
        for pid, maximum in maxima.items():
            groups = []
            for student in sorted(results):
                w = (results[student].get("written") or {}).get(pid)
                if w is None or not w["text"].strip():
                    continue
                group = next((g for g in groups if same_answer(g["answer"], w["text"])), None)
                if group is None:
                    groups.append(group := {"answer": w["text"], "students": []})
                group["students"].append(student)
            info = self.parts.get(pid, {})
            for g in groups:
                got = {marks.get((s, pid), (None, None, ""))[1:] for s in g["students"]}
                points, comment = got.pop() if len(got) == 1 else (None, "")
                cards.append({"part": pid, "max": maximum, "question": info.get("question", ""),
                              "model": info.get("model", ""), "answer": g["answer"],
                              "students": g["students"], "points": points,
                              "comment": comment or ""})
        return cards

    def save(self, part, students, points, comment):
        """Store the mark of `students`' current answers to `part`; write the files again."""
        results = self.book.results(self.set)
        maximum = None
        with self.lock:
            for student in students:
                w = ((results.get(student) or {}).get("written") or {}).get(part)
                if w is None:
                    raise UsageError(f"no written answer of {student!r} to {part!r}")
                maximum = w["max"]
                if points is not None and not 0 <= points <= maximum:
                    raise UsageError(f"{points:g} points is outside 0 to {maximum:g}")
                self.book.mark(self.set, student, part, w["text"], points, comment)
            recorded = self.book.settings(self.set) or {}
            finish(self.out, self.set, self.book, self.outputs.with_recorded(recorded))
        return maximum


def _written_parts(set_name, source=None):
    """``{part: {"question", "model"}}`` from the set's source (empty if it cannot be read)."""
    import nbformat
    from ..author.format import source_path
    from ..author.written import written_parts
    try:
        nb = nbformat.read(source_path(set_name, source), as_version=4)
        return {p.id: {"question": p.question, "model": p.model} for p in written_parts(nb)}
    except (OSError, ValueError):
        return {}


def make_handler(marking, token):
    """The request handler of the marking page (every request needs the token)."""

    class Handler(BaseHTTPRequestHandler):
        def log_message(self, *args):   # quiet: the terminal shows what is saved
            pass

        def _allowed(self):
            query = parse_qs(urlparse(self.path).query)
            given = query.get("token", [""])[0] or self.headers.get("X-Token", "")
            if not secrets.compare_digest(given, token):
                self._send(403, "text/plain", b"wrong or missing token")
                return False
            return True

        def _send(self, code, kind, body):
            self.send_response(code)
            self.send_header("Content-Type", kind + "; charset=utf-8")
            self.send_header("Content-Length", str(len(body)))
            self.send_header("Cache-Control", "no-store")
            self.end_headers()
            self.wfile.write(body)

        def do_GET(self):
            if not self._allowed():
                return
            route = urlparse(self.path).path
            if route == "/":
                self._send(200, "text/html", page(marking.set, token).encode())
            elif route == "/api/cards":
                self._send(200, "application/json", json.dumps(marking.cards()).encode())
            else:
                self._send(404, "text/plain", b"not found")

        def do_POST(self):
            if not self._allowed():
                return
            if urlparse(self.path).path != "/api/mark":
                return self._send(404, "text/plain", b"not found")
            try:
                size = int(self.headers.get("Content-Length", "0"))
                if size > MAX_BODY:
                    raise ValueError("too large")
                data = json.loads(self.rfile.read(size))
                points = parse_points(data.get("points") or "")
                marking.save(str(data["part"]), [str(s) for s in data["students"]], points,
                             str(data.get("comment") or ""))
            except (ValueError, KeyError, TypeError, UsageError) as exc:
                return self._send(400, "application/json", json.dumps(
                    {"error": str(exc)}).encode())
            print(f"mark: {data['part']}: {', '.join(map(str, data['students']))}: "
                  f"{'no points' if points is None else f'{points:g} points'}",
                  file=sys.stderr)
            self._send(200, "application/json", b'{"saved": true}')

    return Handler


def serve(marking, port=0):
    """``(server, address)``: the marking page served on 127.0.0.1 (call
    ``server.serve_forever()``; ``server.shutdown()`` stops it)."""
    token = secrets.token_urlsafe(16)
    server = ThreadingHTTPServer(("127.0.0.1", port), make_handler(marking, token))
    return server, f"http://127.0.0.1:{server.server_address[1]}/?token={token}"


def run(args):
    """Entry point of ``mark``: serves until interrupted (Ctrl+C); 2 if it cannot run."""
    try:
        marking = open_marking(args)
    except UsageError as exc:
        print(f"mark: {exc}", file=sys.stderr)
        return 2
    server, address = serve(marking, args.port)
    print(f"mark: {len(marking.cards())} answer(s) of {args.set} to look at: {address}\n"
          "mark: saved into the gradebook as you go; Ctrl+C to stop", file=sys.stderr)
    if not args.no_browser:
        webbrowser.open(address)
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        pass
    finally:
        server.server_close()
    return 0


def open_marking(args):
    """The :class:`Marking` of ``--class`` (or ``--out``) and the set."""
    if args.classdir:
        klass = classdir.load(args.classdir)
        book_path, out = klass.gradebook, Path(args.out) if args.out else klass.out(args.set)
    elif args.out:
        klass, out = None, Path(args.out)
        book_path = out / classdir.GRADEBOOK
    else:
        raise UsageError("give --class CLASSDIR (or --out OUTDIR)")
    if not Path(book_path).is_file():
        raise UsageError(f"no {book_path}: grade the set first")
    book = Gradebook(book_path)
    if not book.results(args.set):
        raise UsageError(f"the gradebook holds no results of {args.set}")
    recorded = book.settings(args.set) or {}
    outputs = OutputOptions.from_args(_NoOptions(), klass, args.set)
    return Marking(book, args.set, out, outputs, recorded.get("source_path"))


class _NoOptions:
    """No command-line output options: the class file's and the recorded ones count."""


_PAGE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>Mark: {title}</title>
<style>
body{{font:15px/1.5 system-ui,sans-serif;max-width:54em;margin:1.5em auto;padding:0 1em;
color:#1d232b}}
.box{{border:1px solid #d7dde4;border-radius:6px;padding:.6em 1em;margin:.6em 0;
white-space:pre-wrap}}
.model{{background:#f1f7ee}} .answer{{background:#f6f8fb;font-size:1.05em}}
.who,.keys{{color:#56606b;font-size:.92em}} #status{{color:#2d7a2d;min-height:1.5em}}
input#points{{width:5em;font-size:1.2em}} textarea{{width:100%;height:4em;font:inherit}}
.marked{{color:#2d7a2d}} .error{{color:#b00020}}
</style></head><body>
<h1>Written answers: {title}</h1>
<p class="keys">Keys: digits type the points, Enter saves and goes on, n / p (or the arrows)
next / previous, c the comment (Ctrl+Enter saves, Escape leaves it), u the next unmarked.</p>
<div id="where"></div>
<div><b id="part"></b> <span class="who" id="max"></span></div>
<div class="box" id="question"></div>
<div class="box model" id="model"></div>
<div class="who" id="students"></div>
<div class="box answer" id="answer"></div>
<p>Points: <input id="points" inputmode="decimal" autocomplete="off"> <span id="outof"></span>
</p>
<p>Comment (shown in the feedback):<br><textarea id="comment"></textarea></p>
<div id="status"></div>
<script>
const TOKEN = {token};
let cards = [], at = 0;
const $ = (id) => document.getElementById(id);
async function load() {{
  const r = await fetch("/api/cards?token=" + encodeURIComponent(TOKEN));
  cards = await r.json(); show();
}}
function show() {{
  if (!cards.length) {{ $("where").textContent = "No written answers to mark."; return; }}
  const c = cards[at];
  const done = cards.filter(k => k.points !== null).length;
  $("where").textContent = `Answer ${{at + 1}} of ${{cards.length}} (${{done}} marked)`;
  $("part").textContent = c.part; $("max").textContent = `(at most ${{c.max}} points)`;
  $("question").textContent = c.question || "(no question text in the source)";
  $("model").textContent = c.model ? "Model answer: " + c.model : "(no model answer)";
  $("students").textContent = (c.students.length > 1 ? `${{c.students.length}} identical `
    + "answers: " : "") + c.students.join(", ");
  $("answer").textContent = c.answer;
  $("points").value = c.points === null ? "" : c.points;
  $("outof").textContent = "/ " + c.max;
  $("comment").value = c.comment;
  $("status").textContent = c.points === null ? "" : "marked";
  $("status").className = c.points === null ? "" : "marked";
}}
async function save() {{
  const c = cards[at], text = $("points").value.trim();
  const body = {{part: c.part, students: c.students, points: text === "" ? null : text,
                comment: $("comment").value}};
  const r = await fetch("/api/mark?token=" + encodeURIComponent(TOKEN),
    {{method: "POST", headers: {{"Content-Type": "application/json"}},
     body: JSON.stringify(body)}});
  const reply = await r.json();
  if (!r.ok) {{ $("status").textContent = reply.error; $("status").className = "error";
               return false; }}
  c.points = text === "" ? null : Number(text); c.comment = body.comment;
  $("status").textContent = "saved"; $("status").className = "marked";
  return true;
}}
function go(step) {{
  at = Math.min(Math.max(at + step, 0), cards.length - 1);
  if (document.activeElement) document.activeElement.blur();   // keys navigate again
  show();
}}
document.addEventListener("keydown", async (e) => {{
  const inComment = document.activeElement === $("comment");
  if (inComment) {{
    if (e.key === "Escape") {{ $("comment").blur(); e.preventDefault(); }}
    else if (e.key === "Enter" && e.ctrlKey) {{
      e.preventDefault(); $("comment").blur(); if (await save()) go(1); }}
    return;
  }}
  if (e.key === "Enter") {{ e.preventDefault(); if (await save()) go(1); }}
  else if (document.activeElement === $("points")) {{
    if (e.key === "Escape") $("points").blur();
    else if (e.key === "c") {{ e.preventDefault(); $("comment").focus(); }}
    return;
  }}
  else if (/^[0-9.]$/.test(e.key)) {{
    e.preventDefault(); $("points").value = e.key; $("points").focus(); }}
  else if (e.key === "n" || e.key === "ArrowRight" || e.key === "ArrowDown") go(1);
  else if (e.key === "p" || e.key === "ArrowLeft" || e.key === "ArrowUp") go(-1);
  else if (e.key === "c") {{ e.preventDefault(); $("comment").focus(); }}
  else if (e.key === "u") {{
    const next = cards.findIndex((k, i) => i > at && k.points === null);
    if (next >= 0) {{ at = next; show(); }}
  }}
}});
load();
</script></body></html>
"""


def page(set_name, token):
    """The marking page (self-contained: inline style and script)."""
    return _PAGE.format(title=html.escape(set_name), token=json.dumps(token))
