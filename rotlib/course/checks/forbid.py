"""Which forbidden functions a piece of student code uses: a pure, AST-based scan.

``forbid`` names functions or whole modules, e.g. ``["rotlib.matrix_to_zyz", "scipy"]``. A use
is an import of them (``import scipy.spatial``, ``from rotlib import matrix_to_zyz as f``), an
attribute path that resolves to them through the usual aliases (``rl.matrix_to_zyz``,
``rotlib.euler.matrix_to_zyz``: same module root and same function name), ``getattr(x,
"matrix_to_zyz")``, or a dynamic import or evaluation (``__import__``, ``importlib``, ``eval``,
``exec``, ``sys.modules``) that could hide one. Text in comments and strings is not a use.
"""
import ast
import textwrap

DEFAULT_ALIASES = {"rl": "rotlib", "np": "numpy", "sp": "sympy"}
"""The names the course's notebooks import (``import rotlib as rl``), assumed known."""

DYNAMIC = {"__import__", "importlib", "eval", "exec", "compile", "sys.modules",
           "builtins.__import__"}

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
    if not isinstance(node, ast.Name):
        return None
    root = aliases.get(node.id, node.id)
    return ".".join([root] + parts[::-1])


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
    forbid = list(forbid or ())
    tree = _parse(source) if forbid else None
    if tree is None:
        return []
    found = {}
    for line, path in sorted(_uses(tree, _aliases(tree))):
        hit = next((f for f in forbid if _matches(path, f)), None)
        if hit is None and any(_matches(path, d) for d in DYNAMIC):
            hit = f"{path} (a dynamic import or evaluation)"
        if hit is None and path.endswith(LOOKUPS):
            module = path.rsplit(".", 1)[0]
            if any(f == module or f.startswith(module + ".") for f in forbid):
                hit = f"{module} (a lookup by computed name)"
        if hit is not None:
            found.setdefault(hit, line)
    return [f"{name} (line {line})" for name, line in found.items()]
