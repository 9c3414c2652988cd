"""Which forbidden functions a piece of student code uses: a pure, AST-based scan.

``forbid`` names functions or whole modules, e.g. ``["rotlib.matrix_to_zyz", "scipy"]``. A use
is an import of them (``import scipy.spatial``, ``from rotlib import matrix_to_zyz as f``), an
attribute path that resolves to them through the usual aliases (``rl.matrix_to_zyz``,
``rotlib.euler.matrix_to_zyz``: same module root and same function name), ``getattr(x,
"matrix_to_zyz")``, or a lookup by computed name in a module that holds one. Text in comments
and strings is not a use.

:func:`scan` looks at the statements of a part's scope (:mod:`.scope`) and also reports the
constructs that hide what code runs, which no scan can see through: running
text as code (``exec``, ``eval``, ``compile``, ``__import__``, ``importlib``, ``runpy``,
``get_ipython().run_cell``, IPython event hooks, a magic other than the harmless ones),
importing a module the notebook wrote (one that is not installed), and reaching into code or
frames (``__code__``, ``sys._getframe``, ``gc``, ``ctypes``, ``sys.setprofile``...). Those make the part *unverifiable*: not a guess either way.
"""
import ast
import importlib.machinery
import os
import sys
import textwrap

DEFAULT_ALIASES = {"rl": "rotlib", "np": "numpy", "sp": "sympy"}
"""The names the course's notebooks import (``import rotlib as rl``), assumed known."""

DYNAMIC = {"__import__", "importlib", "eval", "exec", "compile", "sys.modules",
           "builtins.__import__", "builtins.exec", "builtins.eval", "builtins.compile",
           "runpy", "marshal", "types.CodeType", "types.FunctionType", "gc", "ctypes",
           "sys._getframe", "sys.setprofile", "sys.settrace", "sys.monitoring",
           "threading.setprofile", "threading.settrace", "inspect.currentframe",
           "inspect.stack", "inspect.trace"}
"""Paths that run text as code or reach into code objects and frames."""

HIDING_ATTRIBUTES = {"__code__", "__closure__", "cell_contents", "co_consts", "f_back",
                     "f_globals", "f_locals", "f_builtins", "tb_frame", "gi_frame",
                     "cr_frame", "__kwdefaults__", "__defaults__", "meta_path", "run_cell",
                     "run_code", "run_source", "runcode", "safe_execfile", "safe_run_module",
                     "events", "ex", "ev", "user_ns", "push"}
"""Attribute names (on anything) that hide what runs: code and frames, IPython's runners."""

HARMLESS_MAGICS = {"time", "timeit", "capture", "precision", "matplotlib", "config",
                   "load_ext", "who", "whos", "pprint", "xmode", "history"}
"""IPython magics whose code is scanned like any other (``%time f(R)``)."""

LOOKUPS = (".__dict__", ".__getattr__")
"""Path suffixes of a lookup by computed name (``vars(rl)[...]``, ``rl.__dict__[...]``,
``getattr(rl, "matrix_to_" + "zyz")``): forbidden when the module holds a forbidden name."""


def _matches(path, forbidden):
    """Does the dotted ``path`` name (or live inside) the forbidden ``forbidden``?"""
    if path == forbidden or path.startswith(forbidden + "."):
        return True
    if path.endswith(".*"):  # from rotlib import *
        return forbidden.startswith(path[:-1])
    p, f = path.split("."), forbidden.split(".")
    return len(f) > 1 and len(p) > 1 and p[0] == f[0] and p[-1] == f[-1]


def _dotted(node, aliases):
    """The dotted path of a Name/Attribute chain with its root alias resolved, or None."""
    parts = []
    while isinstance(node, ast.Attribute):
        parts.append(node.attr)
        node = node.value
    imported = _imported_by_call(node, aliases)
    if imported:   # __import__("rotlib").is_rotation: the module it names
        return ".".join([imported] + parts[::-1])
    if not isinstance(node, ast.Name):
        return None
    root = aliases.get(node.id, node.id)
    return ".".join([root] + parts[::-1])


def _imported_by_call(node, aliases):
    """``"rotlib"`` for ``__import__("rotlib")`` or ``importlib.import_module("rotlib")``
    (a constant name), else None."""
    if not (isinstance(node, ast.Call) and node.args and isinstance(node.args[0], ast.Constant)
            and isinstance(node.args[0].value, str)):
        return None
    func = node.func
    name = func.id if isinstance(func, ast.Name) else (
        f"{aliases.get(func.value.id, func.value.id)}.{func.attr}"
        if isinstance(func, ast.Attribute) and isinstance(func.value, ast.Name) else None)
    return node.args[0].value if name in ("__import__", "importlib.import_module") else None


def _parse(source):
    """Parse cell or function text, dropping IPython magics and shell lines."""
    lines = [ln for ln in textwrap.dedent(source).splitlines()
             if not ln.lstrip().startswith(("%", "!"))]
    try:
        return ast.parse("\n".join(lines))
    except SyntaxError:
        return None


def _aliases(tree):
    """Names bound by the imports of ``tree``, on top of ``DEFAULT_ALIASES``."""
    aliases = dict(DEFAULT_ALIASES)
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                aliases[a.asname or a.name.split(".")[0]] = a.name if a.asname else a.name.split(".")[0]
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            for a in node.names:
                aliases[a.asname or a.name] = f"{node.module}.{a.name}"
    return aliases


def _uses(tree, aliases):
    """Every (line, dotted path) that the code imports, calls or reads."""
    for node in ast.walk(tree):
        line = getattr(node, "lineno", 0)
        if isinstance(node, ast.Import):
            yield from ((line, a.name) for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            yield from ((line, f"{node.module}.{a.name}") for a in node.names)
        elif isinstance(node, ast.Attribute) or (isinstance(node, ast.Name)
                                                 and isinstance(node.ctx, ast.Load)):
            path = _dotted(node, aliases)
            if path:
                yield line, path
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.args:
            base = _dotted(node.args[0], aliases) or "?"
            if node.func.id == "getattr" and len(node.args) > 1:
                name = node.args[1]
                constant = isinstance(name, ast.Constant) and isinstance(name.value, str)
                yield line, f"{base}.{name.value}" if constant else f"{base}.__getattr__"
            elif node.func.id == "vars":
                yield line, f"{base}.__dict__"


def _trusted_roots():
    """Folders of installed code: the standard library, site-packages, rotlib's checkout."""
    import sysconfig
    roots = {sysconfig.get_paths()[k] for k in ("stdlib", "platstdlib", "purelib", "platlib")}
    roots.add(os.path.abspath(__file__).rsplit(os.sep + "course" + os.sep, 1)[0])  # rotlib/
    return tuple(os.path.abspath(r) + os.sep for r in roots)


def _installed(module):
    """Is ``module`` part of the standard library or an installed package (not a file that
    the notebook may have written into its folder)?"""
    top = module.split(".")[0]
    if top in sys.builtin_module_names:
        return True
    origin = getattr(sys.modules.get(top), "__file__", None)
    if origin is None:
        try:
            spec = importlib.machinery.PathFinder.find_spec(top, [p for p in sys.path if p])
        except (ImportError, ValueError):
            spec = None
        origin = spec.origin if spec is not None else None
    return bool(origin) and os.path.abspath(origin).startswith(_trusted_roots())


def _hiding(node, aliases):
    """``(line, what)`` of each construct in ``node`` that hides what code runs."""
    for sub in ast.walk(node):
        line = getattr(sub, "lineno", 0)
        if isinstance(sub, ast.Attribute) and sub.attr in HIDING_ATTRIBUTES:
            yield line, sub.attr
        if isinstance(sub, (ast.Import, ast.ImportFrom)) and not getattr(sub, "level", 0):
            names = [a.name for a in sub.names] if isinstance(sub, ast.Import) else [sub.module]
            yield from ((line, f"import {n} (not an installed module)") for n in names
                        if n and not _installed(n))
        if (isinstance(sub, ast.Call) and isinstance(sub.func, ast.Attribute)
                and sub.func.attr in ("run_line_magic", "run_cell_magic")):
            magic = sub.args[0] if sub.args else None
            if not (isinstance(magic, ast.Constant) and magic.value in HARMLESS_MAGICS
                    and all(isinstance(a, ast.Constant) for a in sub.args[1:])):
                yield line, "an IPython magic"
        if isinstance(sub, (ast.Name, ast.Attribute)):
            path = _dotted(sub, aliases)
            hit = path and next((d for d in DYNAMIC if _matches(path, d)), None)
            if hit:
                yield line, hit


def _label(path, hit):
    """How a use is named: the forbidden entry, or for a name inside a forbidden module the
    function's full name where it is defined (``rotlib.so3.is_rotation``)."""
    if not path.startswith(hit + "."):
        return hit
    import importlib
    parts = path.split(".")
    try:
        obj = importlib.import_module(parts[0])
        for attr in parts[1:]:
            obj = getattr(obj, attr)
    except (ImportError, AttributeError, ValueError):
        return hit
    module, name = getattr(obj, "__module__", None), getattr(obj, "__qualname__", None)
    return f"{module}.{name}" if isinstance(module, str) and isinstance(name, str) else hit


def scan(stmts, forbid):
    """Forbidden uses and hiding constructs in the statements of a part's scope.

    Parameters
    ----------
    stmts : list of scope.Statement
        The scope (:func:`.scope.scope`), each statement with its cell's key.
    forbid : iterable of str

    Returns
    -------
    (forbidden, hidden) : two lists of ``(what, cell key, line)``
        One entry per distinct forbidden name or hiding construct, first use first.
    """
    forbid = list(forbid or ())
    if not forbid or not stmts:
        return [], []
    aliases = _aliases(ast.Module(body=[s.node for s in stmts], type_ignores=[]))
    found, hidden = {}, {}
    for s in stmts:
        tree = ast.Module(body=[s.node], type_ignores=[])
        for line, path in sorted(_uses(tree, aliases)):
            hit = next((f for f in forbid if _matches(path, f)), None)
            if hit is None and path.endswith(LOOKUPS):
                module = path.rsplit(".", 1)[0]
                if any(f == module or f.startswith(module + ".") for f in forbid):
                    hit = f"{module} (a lookup by computed name)"
            if hit is not None:
                found.setdefault(_label(path, hit), (s.cell, line))
        for line, what in sorted(_hiding(tree, aliases)):
            hidden.setdefault(what, (s.cell, line))
    return ([(w, c, n) for w, (c, n) in found.items()],
            [(w, c, n) for w, (c, n) in hidden.items()])


def where(cell, line):
    """`` (cell K, line M)`` or `` (line M)`` for a use."""
    return f" (cell {cell}, line {line})" if cell is not None else f" (line {line})"


def forbidden_uses(source, forbid):
    """The forbidden names that ``source`` uses, as ``"rotlib.matrix_to_zyz (line 3)"``.

    Parameters
    ----------
    source : str
        Python source: a function (``inspect.getsource``) or notebook cells.
    forbid : iterable of str
        Dotted names of forbidden functions or modules.

    Returns
    -------
    list of str
        One entry per distinct forbidden name (first line where it is used), in order of
        appearance; dynamic imports/evaluation are reported as such. Empty when clean, when
        ``forbid`` is empty, or when the source does not parse.
    """
    from .scope import Statement
    tree = _parse(source) if forbid else None
    if tree is None:
        return []
    found, hidden = scan([Statement(None, node) for node in tree.body], forbid)
    hidden = [(f"{w} (a dynamic import or evaluation)", c, n) for w, c, n in hidden]
    return [f"{w}{where(c, n)}" for w, c, n in sorted(found + hidden, key=lambda u: u[2])]
