"""Mutation testing of a notebook's assertions: can each ``assert`` fail when its claim is false?

A lesson proves its claims with ``assert`` statements, and nbval fails the lesson when one of
them fails. An assertion that cannot fail (``G == G.T`` for a ``G`` symmetric by construction,
a frame count the same code just set) proves nothing. This module runs a notebook's code cells
in order in one namespace, in this process (a kernel per mutation would take minutes), and for
every ``assert`` it meets it tries small changes of the asserted claim, one at a time:

* a sign swapped (``a - b`` to ``a + b``, ``-x`` to ``x``, ``f(x)`` to ``f(-x)``);
* a number perturbed (``0.7`` to ``0.7 * 1.01 + 0.01``, ``3`` to ``4``), except tolerances
  (``atol=``, ``rtol=``, ``tol=``, and the bound of ``... < 1e-15``); an expected string changed;
  a flag flipped (``naive=False`` to ``naive=True``);
* two compared things made equal: ``a - b`` to ``a - a``, and for a claim that two things
  differ (``not np.allclose(a, b)``, ``a != b``) the second replaced by the first.

A change may be made in the asserted expression or in a statement of the same cell before it
(the computation the claim is about). The assertion passes the test when at least one change
makes it false (an error of another kind, such as a shape mismatch, does not count). Works for
any notebook: cells tagged ``your-turn`` run as stored, IPython magics are no-ops, matplotlib
draws off screen, and cells that only draw (``nbval-ignore-output``, no assert) are skipped.
"""
from __future__ import annotations

import ast
import contextlib
import copy
import dataclasses
import io
import json
import os
import pathlib
import signal
from collections.abc import Iterator
from typing import Any

TOLERANCE_KEYWORDS = {"atol", "rtol", "tol", "abs_tol", "rel_tol", "margin", "decimal"}
MAX_MUTANTS = 60  # changes tried per assertion before it is reported
MUTANT_SECONDS = 3  # a change that makes SymPy (or a loop) run longer counts as not failing


@dataclasses.dataclass
class Assertion:
    """One ``assert`` of a notebook and the outcome of its mutants."""

    cell: str          # the cell's id (or its index)
    line: int          # line in the cell
    source: str        # the assert statement
    killed_by: str = ""  # the first change that made it fail, "" when none did
    tried: int = 0

    @property
    def label(self) -> str:
        return f"cell {self.cell}, line {self.line}: {self.source.splitlines()[0][:90]}"


class _FakeIPython:
    """Enough of ``get_ipython()`` for ``%matplotlib inline`` and ``%config``: ignore them."""

    def run_line_magic(self, *args: Any, **kwargs: Any) -> None:
        return None

    def run_cell_magic(self, *args: Any, **kwargs: Any) -> None:
        return None

    def system(self, *args: Any, **kwargs: Any) -> None:
        return None


def code_cells(path: pathlib.Path) -> list[tuple[str, str, list[str]]]:
    """(id, Python source, tags) of every code cell, magics turned into ``get_ipython()`` calls."""
    from IPython.core.inputtransformer2 import TransformerManager

    transform = TransformerManager().transform_cell
    cells = json.loads(path.read_text())["cells"]
    return [(cell.get("id", str(n)), transform("".join(cell["source"])),
             cell.get("metadata", {}).get("tags", []))
            for n, cell in enumerate(cells) if cell["cell_type"] == "code"]


def is_picture(source: str, tags: list[str]) -> bool:
    """A cell that only draws: its output is not compared (``nbval-ignore-output``) and it
    asserts nothing. Skipped (drawing is most of a lesson's run time) until a later statement
    needs one of its names (a NameError), then run."""
    return "nbval-ignore-output" in tags and not _asserts(ast.parse(source))


def _is_tolerance(node: ast.AST, parents: dict[ast.AST, ast.AST]) -> bool:
    """Whether the constant ``node`` is a tolerance: a tol keyword, or the bound of a ``<``."""
    child, parent = node, parents.get(node)
    while isinstance(parent, (ast.UnaryOp, ast.BinOp)):   # -1e-9, 3 * eps, ...
        child, parent = parent, parents.get(parent)
    if isinstance(parent, ast.keyword):
        return parent.arg in TOLERANCE_KEYWORDS
    if isinstance(parent, ast.Compare):
        ops = parent.ops
        # ``x < tol``, ``tol > x``, ``x <= tol``: the literal side of an inequality
        return any(isinstance(op, (ast.Lt, ast.LtE, ast.Gt, ast.GtE)) for op in ops) and (
            child is not parent.left or isinstance(ops[0], (ast.Gt, ast.GtE)))
    return False


def _kinds(node: ast.AST, parents: dict[ast.AST, ast.AST]) -> list[str]:
    """The changes that can be made at ``node``."""
    kinds = []
    if isinstance(node, ast.BinOp) and isinstance(node.op, (ast.Add, ast.Sub)):
        kinds.append("sign")
    if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Sub):
        kinds.append("equalize")                       # a - b  ->  a - a
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
        kinds.append("unminus")
    if isinstance(node, ast.Constant) and type(node.value) in (int, float) and \
            not _is_tolerance(node, parents):
        kinds.append("number")
    if isinstance(node, ast.Constant) and isinstance(node.value, bool) and \
            isinstance(parents.get(node), ast.keyword):
        kinds.append("flag")                           # naive=False  ->  naive=True
    if isinstance(node, ast.Constant) and isinstance(node.value, str) and \
            isinstance(parents.get(node), ast.Compare):
        kinds.append("text")                           # an expected string
    if isinstance(node, ast.Call) and node.args and isinstance(node.args[0], (ast.Name, ast.Starred)):
        kinds.append("minus-arg")
    if isinstance(node, ast.Call) and len(node.args) >= 2 and \
            isinstance(parents.get(node), ast.UnaryOp) and isinstance(parents[node].op, ast.Not):
        kinds.append("equalize")                       # not f(a, b)  ->  not f(a, a)
    if isinstance(node, ast.Compare) and len(node.ops) == 1 and isinstance(node.ops[0], ast.NotEq):
        kinds.append("equalize")                       # a != b  ->  a != a
    return kinds


def _changed(node: ast.AST, kind: str) -> ast.AST:
    """The node that replaces ``node`` for the change ``kind``."""
    if kind == "sign":
        node.op = ast.Sub() if isinstance(node.op, ast.Add) else ast.Add()
    elif kind == "equalize" and isinstance(node, ast.BinOp):
        node.right = copy.deepcopy(node.left)
    elif kind == "unminus":
        return node.operand
    elif kind == "number":
        value = node.value
        node.value = value + 1 if isinstance(value, int) else value * 1.01 + 0.01
    elif kind == "flag":
        node.value = not node.value
    elif kind == "text":
        node.value = node.value + " (changed)"
    elif kind == "minus-arg":
        first = node.args[0]
        if isinstance(first, ast.Starred):
            first.value = ast.ListComp(
                elt=ast.UnaryOp(op=ast.USub(), operand=ast.Name(id="_m", ctx=ast.Load())),
                generators=[ast.comprehension(target=ast.Name(id="_m", ctx=ast.Store()),
                                              iter=first.value, ifs=[], is_async=0)])
        else:
            node.args[0] = ast.UnaryOp(op=ast.USub(), operand=first)
    elif kind == "equalize" and isinstance(node, ast.Call):
        node.args[1] = copy.deepcopy(node.args[0])
    elif kind == "equalize":
        node.comparators[0] = copy.deepcopy(node.left)
    return node


class _Mutate(ast.NodeTransformer):
    """Counts the change sites of a tree and, if ``target`` is one of them, makes that change."""

    def __init__(self, parents: dict[ast.AST, ast.AST], target: int = -1):
        self.parents, self.target, self.count, self.change = parents, target, 0, ""
        self.nodes: list[ast.AST] = []   # the node of each site, in order

    def generic_visit(self, node: ast.AST) -> ast.AST:
        kinds = _kinds(node, self.parents)
        self.nodes.extend([node] * len(kinds))
        if self.target - self.count in range(len(kinds)):
            before = ast.unparse(node)
            node = _changed(node, kinds[self.target - self.count])
            self.change = f"{before}  ->  {ast.unparse(node)}"
        self.count += len(kinds)
        return super().generic_visit(node)


def _parents(tree: ast.AST) -> dict[ast.AST, ast.AST]:
    return {child: parent for parent in ast.walk(tree) for child in ast.iter_child_nodes(parent)}


def _mutants(statements: list[ast.stmt], target: int,
             which: int) -> Iterator[tuple[int, list[ast.stmt], str]]:
    """(start, mutant, change): ``statements[start:target + 1]`` with one change in its first.

    The changes inside the assert itself come first (they are the cheapest to run: the claim
    alone), then the rest of its statement, then the statements before it, nearest first.
    """
    for where in range(target, -1, -1):
        probe = copy.deepcopy(statements[where])
        counter = _Mutate(_parents(probe))
        counter.visit(probe)
        order = list(range(counter.count))
        if where == target:
            inside = set(ast.walk(_asserts(probe)[which]))
            order.sort(key=lambda k: counter.nodes[k] not in inside)
        for k in order:
            mutated = copy.deepcopy(statements[where:target + 1])
            change = _Mutate(_parents(mutated[0]), k)
            mutated[0] = change.visit(mutated[0])
            yield where, mutated, change.change


class _Killed(Exception):
    """Raised by the mutated assert in place of AssertionError, to tell it from the others."""


class _Isolate(ast.NodeTransformer):
    """The target assert raises _Killed when false; every other assert is removed."""

    def __init__(self, target: ast.Assert):
        self.target = target

    def visit_Assert(self, node: ast.Assert) -> ast.AST:
        if node is self.target:
            test = ast.UnaryOp(op=ast.Not(), operand=node.test)
            raise_ = ast.Raise(exc=ast.Name(id="_MutationKilled", ctx=ast.Load()), cause=None)
            return ast.If(test=test, body=[raise_], orelse=[])
        return ast.Expr(value=ast.Constant(value=None))


def _asserts(tree: ast.AST) -> list[ast.Assert]:
    return [node for node in ast.walk(tree) if isinstance(node, ast.Assert)]


def _namespace_copy(namespace: dict[str, Any]) -> dict[str, Any]:
    """A copy a mutant may change: dict shallow, numpy arrays copied (in-place ops on them)."""
    import numpy as np

    return {name: value.copy() if isinstance(value, np.ndarray) else value
            for name, value in namespace.items()}


def _kills(statements: list[ast.stmt], which: int, namespace: dict[str, Any]) -> bool:
    """Whether running ``statements`` (a mutant) makes its last statement's assert ``which`` fail."""
    module = ast.Module(body=statements, type_ignores=[])
    target = _asserts(statements[-1])[which]
    module = ast.fix_missing_locations(_Isolate(target).visit(module))
    scope = _namespace_copy(namespace)
    scope["_MutationKilled"] = _Killed
    try:
        with contextlib.redirect_stdout(io.StringIO()), _time_limit(MUTANT_SECONDS):
            exec(compile(module, "<mutant>", "exec"), scope)
    except _Killed:
        return True
    except Exception:
        return False
    return False


class _TooSlow(Exception):
    """A mutant ran past its time limit."""


@contextlib.contextmanager
def _time_limit(seconds: float) -> Iterator[None]:
    """Raise _TooSlow in the block after ``seconds`` (SIGALRM: main thread, POSIX)."""
    def expire(signum: int, frame: Any) -> None:
        raise _TooSlow()

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def _assigned(source: str) -> set[str]:
    """The names a cell defines (assignments, functions, classes, imports)."""
    names = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
            names.add(node.id)
        elif isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            names.update((alias.asname or alias.name).split(".")[0] for alias in node.names)
    return names


def _run_needing(code: Any, namespace: dict[str, Any], skipped: list[tuple[str, str]],
                 snapshots: list[dict[str, Any]]) -> None:
    """Run ``code``; on a NameError for a name that a skipped picture cell defines, run that
    cell (into ``namespace`` and, for the mutants, into ``snapshots``) and try again."""
    while True:
        try:
            with contextlib.redirect_stdout(io.StringIO()):
                exec(code, namespace)
            return
        except NameError as err:
            cell = next((c for c in reversed(skipped) if err.name in _assigned(c[1])), None)
            if cell is None:
                raise
            skipped.remove(cell)
            known = set(namespace)
            with contextlib.redirect_stdout(io.StringIO()):
                exec(compile(cell[1], f"<cell {cell[0]}>", "exec"), namespace)
            for snapshot in snapshots:
                snapshot.update({name: namespace[name] for name in set(namespace) - known})


def mutation_report(path: pathlib.Path, max_mutants: int = MAX_MUTANTS) -> list[Assertion]:
    """Run ``path``'s code cells in order and try to break each of its assertions.

    Parameters
    ----------
    path : pathlib.Path
        A notebook (``.ipynb``), run from its own folder (relative paths work as in Jupyter).
    max_mutants : int
        Changes tried per assertion before it counts as one that cannot fail.

    Returns
    -------
    list of Assertion
        Every top-level or nested ``assert`` of every code cell, with the change that made it
        fail (``killed_by``) or ``""``.
    """
    os.environ.setdefault("MPLBACKEND", "Agg")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    namespace: dict[str, Any] = {"__name__": "__main__", "get_ipython": _FakeIPython}
    results: list[Assertion] = []
    here = pathlib.Path.cwd()
    os.chdir(path.parent)
    show = plt.show
    plt.show = lambda *args, **kwargs: None
    try:
        skipped: list[tuple[str, str]] = []     # pictures not drawn (yet): (id, source)
        for cell_id, source, tags in code_cells(path):
            if is_picture(source, tags):
                skipped.append((cell_id, source))
                continue
            statements = ast.parse(source).body
            before: list[dict[str, Any]] = []   # the namespace before each statement
            for index, statement in enumerate(statements):
                before.append(_namespace_copy(namespace))
                module = ast.Module(body=[statement], type_ignores=[])
                _run_needing(compile(module, f"<cell {cell_id}>", "exec"), namespace, skipped, before)
                for which, node in enumerate(_asserts(statement)):
                    found = Assertion(cell_id, node.lineno, ast.unparse(node))
                    for start, mutated, change in _mutants(statements, index, which):
                        if found.tried >= max_mutants:
                            break
                        found.tried += 1
                        if _kills(mutated, which, before[start]):
                            found.killed_by = change
                            break
                    results.append(found)
            plt.close("all")   # a cell's figures, after the cell (a statement may draw on them)
    finally:
        plt.show = show
        os.chdir(here)
    return results
