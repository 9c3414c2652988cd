"""Which of the student's code a part answers for: the scope of its ``forbid`` list.

A part's forbidden functions cost points only when the code that produces *that part's*
answer uses them; another part's cells are never scanned (a forbidden function costs points
only in the part that forbids it).
The scope is a backward slice over the student's top-level statements, computed from cell
sources alone by :func:`scope`, the one routine both paths call:

- in the grader, on the submission's cells that run before the part's probe (sources from the
  submitted file, never from what the kernel prints: the kernel's output is the student's);
- in the self-check, on the kernel's input history ``In`` up to the CHECK cell being run.

Executed top to bottom, the two lists are the same cells (CHECK cells bind nothing), so both
paths scope, scan and judge the same statements.

The slice starts from the answer's name (``my_matrix_to_zyz``, ``angles_up``) and takes the
statements that bind it and are live where it is used, then, transitively, those of every
global name these statements read. Names read inside a function body or a lambda are resolved
where the answer is used (at the check: globals are looked up at call time), all other names
where the statement runs. A top-level unconditional binding (``x = ...``, ``def x``,
``import x``) hides the earlier ones; bindings inside ``if``/``for``/``try`` blocks, augmented
assignments and in-place changes (``d[k] = ...``, ``d.k = ...``, ``d.append(...)``) add to
them. So a helper function, the global it reads and the import its alias comes from are in
the scope; the cell of another part that calls ``rl.matrix_to_zyz`` is not. A name read but
bound nowhere visible (not a builtin) brings in the statements that can bind names unseen
(``from x import *``, ``exec``, ``%run``, ``globals()[...] = ...``): then the scan flags them.

A static slice cannot see everything a function reaches (``operator.attrgetter(name)(rl)``);
the grader's probe in a kernel without the forbidden functions covers the rest
(``rotlib.course.execute.strip``), and :mod:`.forbid` marks the
constructs that hide what code runs (``exec``, ``run_cell``, ...) as unverifiable.
"""
import ast
import builtins
from dataclasses import dataclass

KNOWN = set(dir(builtins)) | {"In", "Out", "get_ipython", "display", "exit", "quit", "_", "__",
                              "___", "__name__", "__file__", "__builtins__"}
"""Names that need no binding in the cells: builtins and what IPython provides."""

INVISIBLE = {"exec", "eval", "globals", "vars", "locals", "setattr", "__import__",
             "run_cell", "run_line_magic", "run_cell_magic", "push", "ex", "execfile"}
"""Calls that can bind a global without an assignment the scan sees (``%run x.py``,
``globals()[name] = ...``, ``get_ipython().push(...)``)."""


@dataclass(frozen=True)
class Statement:
    """One top-level statement of a cell: ``cell`` is the caller's key for the cell
    (submission cell number, or None), ``node`` its ``ast`` node (line numbers in the cell)."""
    cell: object
    node: ast.stmt


TRANSFORM_LIMIT = 4096
"""Characters of IPython syntax translated by IPython's own transformer where no limit on
time holds (the grader's process): its cost grows with the square of the magic lines, so a
longer cell is translated line by line (:func:`rough_python`), in linear time."""


def cell_python(source, depth=0, bounded=True):
    """A cell's IPython source as Python, followed by the Python inside its magics
    (``%time f(R)``, ``%%capture`` cells); ``""`` if it does not compile (it never runs).
    With `bounded`, a long cell is translated by :func:`rough_python` instead of IPython."""
    try:   # plain Python is its own translation (IPython's syntax is never valid Python)
        python, tree = source, ast.parse(source)
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        if bounded and len(source) > TRANSFORM_LIMIT:
            python = rough_python(source)
            tree = ast.parse(python) if python else None
        else:
            try:
                from IPython.core.inputtransformer2 import TransformerManager
                python = TransformerManager().transform_cell(source)
                tree = ast.parse(python)
            except (ImportError, SyntaxError, ValueError, RecursionError, MemoryError):
                return ""
        if tree is None:
            return ""
    inner = []
    for node in ast.walk(tree):
        if (depth < 3 and isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                and node.func.attr in ("run_line_magic", "run_cell_magic")):
            args = [a.value for a in node.args[1:] if isinstance(a, ast.Constant)]
            inner += [cell_python(str(a), depth + 1, bounded) for a in args]
    return "\n".join([python, *filter(None, inner)])


def _compiles(source):
    """`source` if it is Python as it is, else "" (a cell the translation could not do)."""
    try:
        ast.parse(source)
        return source
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        return ""


def rough_python(source):
    """`source` made Python line by line, in linear time: a magic or shell line becomes its
    argument where that is Python (``%time f(R)`` -> ``f(R)``), else ``pass``; "" if the
    result still does not compile."""
    lines = []
    for line in source.splitlines():
        body = line.lstrip()
        if body.startswith(("%", "!")):
            args = body.lstrip("%!").partition(" ")[2].strip()
            body = args if args and _compiles(args) else "pass"
        lines.append(line[:len(line) - len(line.lstrip())] + body)
    return _compiles("\n".join(lines))


def statements(cells):
    """The top-level statements of ``cells`` (``(key, source)`` pairs, in execution order)."""
    out = []
    for key, source in cells:
        python = cell_python(source)
        if python:
            out += [Statement(key, node) for node in ast.parse(python).body]
    return out


def _targets(node):
    """Names bound by an assignment target (``a``, ``a, b``, ``*a``)."""
    if isinstance(node, ast.Name):
        return {node.id}
    if isinstance(node, (ast.Tuple, ast.List)):
        return set().union(*(_targets(e) for e in node.elts)) if node.elts else set()
    if isinstance(node, ast.Starred):
        return _targets(node.value)
    return set()


def _changed(node):
    """Root names changed in place by a target (``d[k] = ...``, ``d.k = ...``)."""
    while isinstance(node, (ast.Subscript, ast.Attribute)):
        node = node.value
        if isinstance(node, ast.Name):
            return {node.id}
    return set()


MUTATORS = {"append", "extend", "insert", "update", "setdefault", "add", "__setitem__",
            "__setattr__"}


def _mutator(func):
    """Is ``func`` a method that changes its object in place (``d.update``)?"""
    return isinstance(func, ast.Attribute) and func.attr in MUTATORS


def _bound_here(node):
    """Names an unconditional top-level statement binds outright (hiding earlier bindings)."""
    if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
        return {node.name}
    if isinstance(node, ast.Assign):
        return set().union(*(_targets(t) for t in node.targets))
    if isinstance(node, ast.AnnAssign) and node.value is not None:
        return _targets(node.target)
    if isinstance(node, (ast.Import, ast.ImportFrom)):
        return {a.asname or a.name.split(".")[0] for a in node.names}
    return set()


def _touched(node):
    """Every name a statement binds or changes anywhere outside function bodies."""
    names = set(_bound_here(node))
    for sub in _outside_functions(node):
        if isinstance(sub, ast.Name) and isinstance(sub.ctx, (ast.Store, ast.Del)):
            names.add(sub.id)
        elif isinstance(sub, (ast.Subscript, ast.Attribute)) and isinstance(sub.ctx, ast.Store):
            names |= _changed(sub)
        elif isinstance(sub, ast.Call) and _mutator(sub.func):
            names |= _changed(sub.func)       # lst.append(f), d.update(...)
        elif (isinstance(sub, ast.Call) and isinstance(sub.func, ast.Name)
              and sub.func.id in ("setattr", "delattr") and sub.args):
            names |= _changed(ast.Attribute(sub.args[0], "x", ast.Store()))
        elif isinstance(sub, (ast.Import, ast.ImportFrom)):
            names |= {a.asname or a.name.split(".")[0] for a in sub.names}
        elif isinstance(sub, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            names.add(sub.name)
    return names


def _outside_functions(node):
    """The nodes of ``node`` outside function bodies and lambdas (run when it runs)."""
    stack = [node]
    while stack:
        sub = stack.pop()
        yield sub
        if isinstance(sub, (ast.FunctionDef, ast.AsyncFunctionDef)):
            stack += sub.decorator_list + _defaults(sub.args)
            stack += [a.annotation for a in _all_args(sub.args) if a.annotation]
        elif isinstance(sub, ast.Lambda):
            stack += _defaults(sub.args)
        else:
            stack += list(ast.iter_child_nodes(sub))


def _defaults(args):
    return [d for d in args.defaults + args.kw_defaults if d is not None]


def _all_args(args):
    return args.posonlyargs + args.args + args.kwonlyargs + [a for a in (args.vararg,
                                                                           args.kwarg) if a]


def _bodies(node):
    """The function bodies and lambdas of ``node`` (run later, when called)."""
    for sub in ast.walk(node):
        if isinstance(sub, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
            yield sub


def _free_names(fn):
    """Global names a function or lambda reads: loaded names that are neither parameters
    nor assigned in it (an over-approximation of Python's scoping, on the safe side)."""
    local = {a.arg for sub in ast.walk(fn) if isinstance(sub, (ast.FunctionDef,
             ast.AsyncFunctionDef, ast.Lambda)) for a in _all_args(sub.args)}
    declared = {n for sub in ast.walk(fn) if isinstance(sub, ast.Global) for n in sub.names}
    for sub in ast.walk(fn):
        if isinstance(sub, ast.Name) and isinstance(sub.ctx, (ast.Store, ast.Del)):
            local.add(sub.id)
        elif sub is not fn and isinstance(sub, (ast.FunctionDef, ast.AsyncFunctionDef,
                                                ast.ClassDef)):
            local.add(sub.name)
        elif isinstance(sub, (ast.Import, ast.ImportFrom)):
            local |= {a.asname or a.name.split(".")[0] for a in sub.names}
    local -= declared
    body = fn.body if isinstance(fn.body, list) else [fn.body]
    return {sub.id for stmt in body for sub in ast.walk(stmt)
            if isinstance(sub, ast.Name) and isinstance(sub.ctx, ast.Load)} - local


def _reads(node):
    """``(eager, deferred)``: global names the statement reads when it runs, and those its
    function bodies and lambdas read when called."""
    eager = {sub.id for sub in _outside_functions(node)
             if isinstance(sub, ast.Name) and isinstance(sub.ctx, ast.Load)}
    eager |= _touched(node) - _bound_here(node)   # x += 1, d[k] = v read x, d
    deferred = set().union(*(_free_names(fn) for fn in _bodies(node)))
    return eager, deferred


def _live(touched, bound, name, end):
    """Indices of the statements before ``end`` whose binding of ``name`` is live there
    (``touched``/``bound``: :func:`_touched`/:func:`_bound_here` of each statement)."""
    found = []
    for i in range(end - 1, -1, -1):
        if name in touched[i]:
            found.append(i)
            if name in bound[i]:
                break
    return found


def _binds_invisibly(node):
    """Can the statement bind globals that no assignment shows (``from x import *``,
    ``exec``, ``%run``, ``globals()[...] = ...``)?"""
    for sub in _outside_functions(node):
        if isinstance(sub, ast.ImportFrom) and any(a.name == "*" for a in sub.names):
            return True
        if isinstance(sub, ast.Call):
            f = sub.func
            name = f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else ""
            if name in INVISIBLE:
                return True
    return False


def answer_root(answer_expr):
    """The global name an answer expression starts from (``ns.f`` -> ``ns``)."""
    return answer_expr.split(".", 1)[0].strip()


def scope(stmts, answer_expr):
    """The statements of ``stmts`` (from :func:`statements`) that produce the answer.

    Parameters
    ----------
    stmts : list of Statement
        The student's top-level statements that ran before the check, in order.
    answer_expr : str
        The check's answer (a name, or a dotted name whose root is a global).

    Returns
    -------
    list of Statement
        In execution order; empty if nothing binds the answer.
    """
    chosen, todo, end = set(), [(answer_root(answer_expr), len(stmts))], len(stmts)
    touched = [_touched(s.node) for s in stmts]
    bound = [_bound_here(s.node) for s in stmts]
    while todo:
        name, before = todo.pop()
        live = _live(touched, bound, name, before)
        if not live and name not in KNOWN:   # bound where the scan cannot see: take those
            live = [i for i in range(before) if _binds_invisibly(stmts[i].node)]
        for i in live:
            if i not in chosen:
                chosen.add(i)
                eager, deferred = _reads(stmts[i].node)
                todo += [(n, i) for n in eager] + [(n, end) for n in deferred]
    return [stmts[i] for i in sorted(chosen)]
