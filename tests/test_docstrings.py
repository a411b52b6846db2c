"""numpydoc on every public function, method and class of geoauv.

Read from the source with ``ast`` (nothing is imported, so optional dependencies do not
matter).  Every public module-level function and class, and every public method of a
public class, has a docstring.  A function or method that takes parameters (besides
``self`` / ``cls``) has a ``Parameters`` section whose names are exactly the
signature's; one that returns a value (a return annotation other than None, or a
``return <value>`` without annotation) has a ``Returns`` (or, a generator, ``Yields``)
section.  Properties need only a docstring.  "Public" is a name without a leading
underscore, in any module (the base modules ``_validate``, ``_jit``, … included).
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "geoauv"


SECTION = re.compile(r"^(Parameters|Returns|Yields|Raises|See Also|Notes|Examples|"
                     r"Attributes|Other Parameters|References|Warnings)\n-{3,}$", re.M)
ENTRY = re.compile(r"^(\*{0,2}[A-Za-z_]\w*(?:\s*,\s*\*{0,2}[A-Za-z_]\w*)*)\s*(?::.*)?$")


def _modules() -> list[tuple[str, Path]]:
    out = []
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out.append((".".join(parts) or "__init__", path))
    return out


def sections(doc: str) -> dict[str, str]:
    """The numpydoc sections of a (cleaned) docstring, name → body."""
    heads = list(SECTION.finditer(doc))
    return {m.group(1): doc[m.end():heads[i + 1].start() if i + 1 < len(heads) else None]
            for i, m in enumerate(heads)}


def documented_names(body: str) -> list[str]:
    """The parameter names of a Parameters section (entries are the unindented lines)."""
    names = []
    for line in body.strip("\n").splitlines():
        if not line.strip() or line[0].isspace():
            continue
        m = ENTRY.match(line.strip())
        if m:
            names += [n.strip().lstrip("*") for n in m.group(1).split(",")]
    return names


def _decorators(node: ast.FunctionDef | ast.AsyncFunctionDef) -> set[str]:
    out = set()
    for d in node.decorator_list:
        d = d.func if isinstance(d, ast.Call) else d
        out.add(d.attr if isinstance(d, ast.Attribute) else getattr(d, "id", ""))
    return out


def _returns(node: ast.FunctionDef | ast.AsyncFunctionDef) -> str | None:
    """"Returns", "Yields" or None (nothing returned)."""
    # the function's own statements, not those of nested functions or classes
    stack, body = list(node.body), []
    while stack:
        n = stack.pop()
        body.append(n)
        if not isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda
                          | ast.ClassDef):
            stack.extend(ast.iter_child_nodes(n))
    if any(isinstance(n, ast.Yield | ast.YieldFrom) for n in body):
        return "Yields"
    ann = node.returns
    if ann is not None:
        text = ast.unparse(ann)
        return None if text in ("None", "NoReturn", "Never") else "Returns"
    has_value = any(isinstance(n, ast.Return) and n.value is not None and not (
        isinstance(n.value, ast.Constant) and n.value.value is None) for n in body)
    return "Returns" if has_value else None


def problems(node: ast.FunctionDef | ast.AsyncFunctionDef, method: bool) -> list[str]:
    """What the docstring of one function or method lacks."""
    doc = ast.get_docstring(node)
    if not doc:
        return ["no docstring"]
    decorators = _decorators(node)
    if decorators & {"property", "cached_property", "setter", "overload"}:
        return []
    args = node.args
    params = [a.arg for a in args.posonlyargs + args.args + args.kwonlyargs]
    if method and "staticmethod" not in decorators and params:
        params = params[1:]
    params += [a.arg for a in (args.vararg, args.kwarg) if a is not None]
    found = sections(doc)
    out = []
    if params:
        if "Parameters" not in found:
            out.append("no Parameters section")
        else:
            names = documented_names(found["Parameters"])
            if sorted(names) != sorted(params):
                out.append(f"Parameters document {names}, the signature has {params}")
    kind = _returns(node)
    if kind is not None and kind not in found:
        out.append(f"no {kind} section")
    return out


def check_module(path: Path) -> list[str]:
    """Every problem of one module, as "name: problem" lines."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    out = []
    for node in tree.body:
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            if not node.name.startswith("_"):
                out += [f"{node.name}: {p}" for p in problems(node, method=False)]
        elif isinstance(node, ast.ClassDef) and not node.name.startswith("_"):
            if not ast.get_docstring(node):
                out.append(f"{node.name}: no docstring")
            for item in node.body:
                if (isinstance(item, ast.FunctionDef | ast.AsyncFunctionDef)
                        and not item.name.startswith("_")):
                    out += [f"{node.name}.{item.name}: {p}"
                            for p in problems(item, method=True)]
    return out


@pytest.mark.parametrize("module, path", [pytest.param(m, p, id=m) for m, p in _modules()])
def test_public_functions_have_numpydoc(module, path):
    assert check_module(path) == []


def test_the_checker_catches_what_it_should(tmp_path):
    src = tmp_path / "m.py"
    src.write_text('''
def good(a, b=1, *, c):
    """Do.

    Parameters
    ----------
    a, b : int
        Two.
    c : str
        Three.

    Returns
    -------
    int
    """
    return a


def wrong_name(a):
    """Do.

    Parameters
    ----------
    x : int
    """


def no_returns() -> int:
    """Do."""
    return 1


def undocumented(): pass


class Thing:
    """A thing."""

    @property
    def size(self) -> int:
        """The size."""
        return 1

    def grow(self, by):
        """Grow."""

    def _private(self, x):
        pass
''')
    assert check_module(src) == [
        "wrong_name: Parameters document ['x'], the signature has ['a']",
        "no_returns: no Returns section",
        "undocumented: no docstring",
        "Thing.grow: no Parameters section",
    ]
