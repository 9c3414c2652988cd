"""A copy of rotlib without a part's forbidden functions, and third-party modules hidden.

For a part with ``forbid=``, the grader probes the student's answer in a kernel where the
forbidden functions do not exist (:func:`overlays`): rotlib is a copy made at grade time in
which each forbidden function's body (every function of a forbidden module, all of rotlib
for ``"rotlib"``; never the course's own checkers) is replaced by ``raise
ForbiddenFunctionError``, bound read-only over the real package in the sandbox's mount
namespace; a forbidden third-party package (``scipy``, ``transforms3d``) is a folder whose
import raises there. The copy has no compiled extension (rotlib's optional C loops: the
Python ones run instead) and no bytecode but its own, compiled from the stripped sources
when it is made; the real folder is hidden
whole, so no alias, frame walk, code copy or library-internal route reaches the real code.
"""
import ast
import atexit
import compileall
import importlib.util
import json
import os
import shutil
import tempfile

from . import isolation, sandbox

ERROR = "ForbiddenFunctionError"
"""The name of the exception a stripped function raises (the judge looks for it)."""
TOUCHED = "@@rotlib-removed-function-called@@"
"""What a stripped function prints before it raises, so that the grader knows a removed
function was reached even where the student's code caught the error: on ``sys.stderr`` (the
cell's output, which says which cell) and on the kernel's own stderr, a copy of file
descriptor 2 made before ipykernel starts (:data:`TOUCH_FD`), which no ``%%capture``,
``redirect_stderr`` or output cap of the cell reaches."""
TOUCH_FD = "ROTLIB_TOUCH_FD"
"""The environment variable that holds that descriptor's number in the kernel."""


def raise_source(name, base="RuntimeError"):
    """Python that tells the grader `name` was reached, then raises :data:`ERROR` (a subclass
    of `base`): the body of a stripped function, or a hidden package's ``__init__``."""
    line = f"{TOUCHED} {name}\n"
    return (f"import os as _o, sys as _s; _s.stderr.write({line!r}); "
            f"_o.write(int(_o.environ.get({TOUCH_FD!r}, '2')), {line.encode()!r}); "
            f"raise type({ERROR!r}, ({base},), {{}})({name + ' may not be used in this part'!r})")
NEEDED = ("numpy",)
"""Packages the kernel cannot run without: a forbidden function of theirs (``numpy.linalg.inv``)
is not hidden with its package but replaced in the kernel before any student code runs
(:data:`ABSENT`, read by :func:`.kernel.remove_absent`)."""
ABSENT = "absent.json"
"""The list of those functions, written into the copy's ``rotlib/course/execute/``."""

_made = {}


def overlays(forbid):
    """``[(host path, path inside the sandbox)]`` that remove `forbid` from the kernel's
    view (made once per grading process and forbid list)."""
    key = tuple(sorted(forbid))
    if key not in _made:
        _made[key] = _build(key)
    return _made[key]


def _build(forbid):
    base = tempfile.mkdtemp(prefix="rotlib-stripped-")
    atexit.register(sandbox.remove_tree, base)
    real = isolation.rotlib_dir()
    copy = os.path.join(base, "rotlib")
    shutil.copytree(real, copy, ignore=shutil.ignore_patterns("__pycache__", "*.so", "*.pyc",
                                                              "*.pyd"))
    ours = [f for f in forbid if f == "rotlib" or f.startswith("rotlib.")]
    modules = list(_modules(copy))
    trees = {module: ast.parse(open(path, encoding="utf-8").read()) for path, module in modules}
    chosen = {module: _targets(module, ours, trees[module]) for module in trees}
    chosen = _with_private_helpers(trees, chosen)
    for path, module in modules:
        if chosen[module]:
            _strip_file(path, module, chosen[module])
    result = [(copy, real)]
    needed = [n for n in forbid if n.split(".")[0] in NEEDED]
    with open(os.path.join(copy, "course", "execute", ABSENT), "w", encoding="utf-8") as f:
        json.dump(needed, f)
    for name in forbid:
        if not (name == "rotlib" or name.startswith("rotlib.") or name in needed):
            folder = _package_folder(name)
            if folder:
                result.append((_unimportable(base, name), folder))
    # the copy's own bytecode (of the stripped sources), so that each kernel does not compile
    # rotlib again: its imports cost about half a CPU second more without it
    compileall.compile_dir(copy, quiet=1, workers=1)
    for root, dirs, files in os.walk(base):  # readable by the kernel's own uid
        os.chmod(root, 0o755)
        for f in files:
            os.chmod(os.path.join(root, f), 0o644)
    return result


def _unimportable(base, name):
    """A package folder for `name` whose import fails: ``BASE/name`` (also first on the
    kernel's path where no mount namespace hides the real one)."""
    top = name.split(".")[0]
    folder = os.path.join(base, top)
    os.makedirs(folder, exist_ok=True)
    with open(os.path.join(folder, "__init__.py"), "w", encoding="utf-8") as f:
        f.write(raise_source(name, "ImportError") + "\n")
    return folder


def _modules(copy):
    """``(file, dotted module name)`` of every Python file of the copy, but the course's."""
    for root, dirs, files in os.walk(copy):
        rel = os.path.relpath(root, copy)
        if rel == "course" or rel.startswith("course" + os.sep):
            dirs[:] = []
            continue
        for f in files:
            if f.endswith(".py"):
                parts = ["rotlib"] + ([] if rel == "." else rel.split(os.sep))
                if f != "__init__.py":
                    parts.append(f[:-3])
                yield os.path.join(root, f), ".".join(parts)


def _targets(module, forbid, tree):
    """The qualified names of the functions of `module` that `forbid` names: all of them
    for ``"rotlib"``, the public ones (and their own helpers, :func:`_with_private_helpers`)
    for a forbidden module."""
    names = set()
    for f in forbid:
        if f == "rotlib":
            return set(_functions(tree))
        if f == module or module.startswith(f + "."):
            return {q for q in _functions(tree) if not q.startswith("_")}
        names |= _defined_as(f, module)
    return names


def _functions(tree):
    """``{qualified name: names it reads}`` of the functions and methods of a module."""
    found = {}

    def visit(node, scope):
        for sub in ast.iter_child_nodes(node):
            if isinstance(sub, (ast.FunctionDef, ast.AsyncFunctionDef)):
                found[".".join(scope + [sub.name])] = {
                    n.id if isinstance(n, ast.Name) else n.attr for n in ast.walk(sub)
                    if isinstance(n, (ast.Name, ast.Attribute))}
            elif isinstance(sub, ast.ClassDef):
                visit(sub, scope + [sub.name])
    visit(tree, [])
    return found


def _with_private_helpers(trees, chosen):
    """`chosen` plus the private functions (``_name``) that only stripped functions reach:
    a forbidden function's own helpers (``rotlib.euler._zyz``) go with it, while a helper
    that an allowed function also calls (``_check_branch``) stays."""
    reads = {(m, q): names for m, tree in trees.items() for q, names in _functions(tree).items()}
    private = {k for k in reads if k[1].split(".")[-1].startswith("_")}
    stripped = {(m, q) for m, names in chosen.items() for q in names}

    def reached(starts):
        seen, todo = set(), list(starts)
        while todo:
            key = todo.pop()
            for other in private - seen:
                if other[1].split(".")[-1] in reads[key]:
                    seen.add(other)
                    todo.append(other)
        return seen

    kept = reached(k for k in reads if k not in stripped and k not in private)
    for m, q in reached(stripped) - kept - stripped:
        chosen[m] = set(chosen[m]) | {q}
    return chosen


def _defined_as(name, module):
    """The qualified names in `module` under which the object ``name`` is defined (an alias
    such as ``rotlib.matrix_to_zyz`` is found where it is defined: ``rotlib.euler``)."""
    import importlib
    parts = name.split(".")
    for k in range(len(parts) - 1, 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:k]))
        except ImportError:
            continue
        for attr in parts[k:]:
            obj = getattr(obj, attr, None)
        if obj is None:
            return set()
        obj = getattr(obj, "__func__", obj)
        if getattr(obj, "__module__", None) == module and hasattr(obj, "__qualname__"):
            return {obj.__qualname__}
        return set()
    return set()


class _Stripper(ast.NodeTransformer):
    """Replace the bodies of the chosen functions by ``raise ForbiddenFunctionError``."""

    def __init__(self, module, targets):
        self.module, self.targets, self.scope = module, targets, []

    def _function(self, node):
        qualname = ".".join(self.scope + [node.name])
        if qualname in self.targets:
            label = f"{self.module}.{qualname}"
            doc = node.body[:1] if ast.get_docstring(node) is not None else []
            raise_stmt = ast.parse(raise_source(label)).body
            node.body = doc + raise_stmt
            return node
        self.scope.append(node.name)
        self.generic_visit(node)
        self.scope.pop()
        return node

    visit_FunctionDef = visit_AsyncFunctionDef = _function

    def visit_ClassDef(self, node):
        self.scope.append(node.name)
        self.generic_visit(node)
        self.scope.pop()
        return node


def _strip_file(path, module, targets):
    with open(path, encoding="utf-8") as f:
        tree = ast.parse(f.read())
    tree = ast.fix_missing_locations(_Stripper(module, targets).visit(tree))
    with open(path, "w", encoding="utf-8") as f:
        f.write(ast.unparse(tree) + "\n")


def _package_folder(name):
    """The folder (or file) of the deepest importable module in the dotted `name`."""
    parts = name.split(".")
    for k in range(len(parts), 0, -1):
        try:
            spec = importlib.util.find_spec(".".join(parts[:k]))
        except (ImportError, ValueError):
            spec = None
        if spec is not None:
            if spec.submodule_search_locations:
                return os.path.realpath(list(spec.submodule_search_locations)[0])
            return None  # a single-file module: bwrap binds folders over folders only
    return None
