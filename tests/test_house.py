"""House rules that a change can break without any other test noticing.

* No bare tolerance literal in code: a float below 1e-2 written inside a function (its body or
  its signature's defaults) must be a named constant of a ``tolerances`` module or a named
  module constant (``NAME = ...`` with its reason in a ``#:`` comment). Dataclass field
  defaults are data (material constants, option defaults documented in the class) and are
  allowed.
* No function over 80 lines (``def`` line to its last line, docstring included): one function
  per check or per stage.
* No module over 600 lines.

Each failure lists the places, so the message says what to fix.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1] / "lmi_codesign"
MAX_FUNCTION_LINES = 80
MAX_MODULE_LINES = 600
#: Below this, a float literal in code is taken to be a tolerance (or a step, or a floor).
TOLERANCE_CEILING = 1e-2


def _modules():
    for p in sorted(ROOT.rglob("*.py")):
        yield p, ast.parse(p.read_text(encoding="utf-8"))


def _small_floats(node: ast.AST):
    for m in ast.walk(node):
        if (isinstance(m, ast.Constant) and isinstance(m.value, float)
                and 0 < abs(m.value) < TOLERANCE_CEILING):
            yield m


def _bare_tolerances(path: Path, tree: ast.Module) -> list[str]:
    if path.name == "tolerances.py":
        return []
    out = []
    for fn in ast.walk(tree):
        if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
            for m in _small_floats(fn):
                out.append(f"{path.relative_to(ROOT.parent)}:{m.lineno}: {m.value!r}")
    return sorted(set(out))


def test_no_bare_tolerance_literal_in_functions():
    found = [hit for p, t in _modules() for hit in _bare_tolerances(p, t)]
    assert not found, ("tolerance literals in code; name them in a tolerances module:\n"
                       + "\n".join(found))


def test_the_literal_finder_finds_literals():
    tree = ast.parse("X = 1e-9\ndef f(a=1e-6):\n    return a * 1e-12 + 0.5\n")
    hits = _bare_tolerances(Path(ROOT / "example.py"), tree)
    assert [h.rsplit(" ", 1)[1] for h in hits] == ["1e-06", "1e-12"]


def test_no_long_function():
    long = [f"{p.relative_to(ROOT.parent)}:{n.lineno}: {n.name} ({n.end_lineno - n.lineno + 1})"
            for p, t in _modules() for n in ast.walk(t)
            if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))
            and n.end_lineno - n.lineno + 1 > MAX_FUNCTION_LINES]
    assert not long, f"functions over {MAX_FUNCTION_LINES} lines:\n" + "\n".join(long)


def test_no_long_module():
    long = [f"{p.relative_to(ROOT.parent)} ({n})" for p, _ in _modules()
            if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_MODULE_LINES]
    assert not long, f"modules over {MAX_MODULE_LINES} lines: {long}"
