"""The package's layers only point down.

Every module of ``src/geoauv`` is parsed with :mod:`ast`; every import in it (at module
level, inside functions, under ``TYPE_CHECKING``, and ``importlib.import_module`` of a
constant name) must name a module of its own layer or of a layer below.  No module but
the CLI imports :mod:`geoauv.cli`, and none imports the ``geoauv`` top level (the facade
``geoauv/__init__.py``, which re-exports the public names, is the one exception).

:data:`LAYERS` is the order, written once: README's Layout section and
docs/conventions.md print it as :func:`order_text` does, and a test checks they do.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "geoauv"

#: bottom → top; each entry: the layer's name and the top-level modules/packages in it
LAYERS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("base", ("errors", "_validate", "_display", "_jit", "_compile_cost", "_optional",
              "_version", "_console", "_files", "_work", "io")),
    ("geometry", ("geometry",)),
    ("vehicle", ("vehicle",)),
    ("dynamics", ("dynamics",)),
    ("analysis", ("analysis",)),
    ("actuation", ("actuation",)),
    ("planning", ("planning",)),
    ("simulation", ("simulation",)),
    ("mission", ("mission",)),
    ("study", ("study",)),
    ("validation", ("validation",)),
    ("report", ("report",)),
    ("cli", ("cli", "__main__", "_prebuild")),
)

FACADE = "geoauv"
_RANK = {name: k for k, (layer, names) in enumerate(LAYERS) for name in (layer, *names)}
_LAYER_OF = {name: layer for layer, names in LAYERS for name in names}


def order_text() -> str:
    """The layer order as README and docs/conventions.md print it."""
    return " → ".join(f"`{layer}`" for layer, _ in LAYERS)


def layer_of(module: str) -> str | None:
    """The layer of a dotted module name of the package (None: the facade; KeyError:
    a top-level module no layer lists)."""
    parts = module.split(".")
    if parts[0] != "geoauv":
        raise ValueError(module)
    if len(parts) == 1:
        return None
    return _LAYER_OF[parts[1]]


def _module_name(path: Path) -> tuple[str, str]:
    """(dotted module name, the package relative imports start from)."""
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
        return ".".join(parts), ".".join(parts)
    return ".".join(parts), ".".join(parts[:-1])


def _is_submodule(dotted: str) -> bool:
    rel = Path(*dotted.split(".")[1:])
    return (PACKAGE / rel).with_suffix(".py").is_file() or (PACKAGE / rel / "__init__.py").is_file()


def imports(path: Path) -> list[tuple[int, str, bool]]:
    """(line, imported module, at function level) for every import in the file that
    names a module of the package."""
    return imports_in(path.read_text(encoding="utf-8"), _module_name(path)[1], str(path))


def imports_in(source: str, package: str, filename: str = "<source>"
               ) -> list[tuple[int, str, bool]]:
    """:func:`imports` of the text of a module whose relative imports start from
    ``package``."""
    tree = ast.parse(source, filename=filename)
    nested: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda):
            nested.update(id(n) for n in ast.walk(node) if n is not node)
    found: list[tuple[int, str, bool]] = []

    def add(node: ast.AST, target: str) -> None:
        if target == "geoauv" or target.startswith("geoauv."):
            found.append((node.lineno, target, id(node) in nested))  # type: ignore[attr-defined]

    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                add(node, alias.name)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                if node.level > 1:
                    base = base[: len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target == "geoauv":
                # `from geoauv import simulation` imports the submodule; any other name
                # is the facade's
                for alias in node.names:
                    sub = f"geoauv.{alias.name}"
                    add(node, sub if _is_submodule(sub) else "geoauv")
            else:
                add(node, target)
        elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
              and node.func.attr == "import_module" and node.args
              and isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str)):
            add(node, node.args[0].value)
    return found


def _modules() -> list[Path]:
    return sorted(PACKAGE.rglob("*.py"))


def test_every_module_has_a_layer():
    unknown = []
    for path in _modules():
        module, _ = _module_name(path)
        try:
            layer_of(module)
        except KeyError:
            unknown.append(module)
    assert not unknown, f"modules in no layer (add them to LAYERS): {unknown}"


def test_imports_only_point_down():
    upward = []
    for path in _modules():
        module, _ = _module_name(path)
        own = layer_of(module)
        if own is None:                     # the facade re-exports every layer
            continue
        for line, target, in_function in imports(path):
            theirs = layer_of(target)
            if theirs is None:
                continue
            if _RANK[theirs] > _RANK[own]:
                where = " (inside a function)" if in_function else ""
                upward.append(f"{module}:{line} ({own}) imports {target} ({theirs}){where}")
    assert not upward, "imports pointing up the layers:\n" + "\n".join(upward)


def test_nothing_but_the_facade_imports_the_top_level():
    found = [f"{_module_name(path)[0]}:{line}" for path in _modules()
             if _module_name(path)[0] != FACADE
             for line, target, _ in imports(path) if target == FACADE]
    assert not found, f"import the submodule, not the geoauv top level: {found}"


def test_only_the_cli_imports_the_cli():
    found = [f"{module}:{line} imports {target}"
             for path in _modules()
             for module in [_module_name(path)[0]]
             if module != FACADE and layer_of(module) != "cli"
             for line, target, _ in imports(path)
             if target == "geoauv.cli" or target.startswith("geoauv.cli.")]
    assert not found, found


@pytest.mark.parametrize("doc", ["README.md", "docs/conventions.md"])
def test_docs_print_the_layer_order(doc):
    assert order_text() in (ROOT / doc).read_text(encoding="utf-8"), (
        f"{doc} should print the layer order as: {order_text()}")


def test_the_checker_sees_every_kind_of_import():
    """Module-level, function-level, relative, ``from geoauv import`` and
    ``importlib.import_module`` imports are all found."""
    text = ("from ..simulation import simulate\n"
            "def f():\n    from geoauv.report import html\n    import geoauv.cli.app\n"
            "from .. import errors\n"
            "from geoauv import plan\n"
            "import importlib\n"
            "g = lambda: importlib.import_module('geoauv.mission')\n")
    found = {(target, fn) for _, target, fn in imports_in(text, "geoauv.geometry")}
    assert found == {("geoauv", False), ("geoauv.mission", True),
                     ("geoauv.simulation", False), ("geoauv.report", True),
                     ("geoauv.cli.app", True), ("geoauv.errors", False)}
