"""The package's shape: no import cycle, no private name used across a module line.

Read from the source with ``ast`` (every import statement, function-level and
``TYPE_CHECKING`` ones included), so a cycle that only a rarely taken branch would run
is found as well.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "sv_planning"


def _modules(root: Path) -> dict[str, Path]:
    out = {}
    for path in root.rglob("*.py"):
        parts = path.with_suffix("").relative_to(root.parent).parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _ancestors(name: str) -> list[str]:
    parts = name.split(".")
    return [".".join(parts[:i]) for i in range(1, len(parts))]


def _imports(modules: dict[str, Path]):
    """``(importer, imported module, imported name or None)`` for every import."""
    for name, path in modules.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                for alias in node.names:
                    yield name, alias.name, None
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")[: len(package.split(".")) - node.level + 1]
                    source = ".".join(base + ([node.module] if node.module else []))
                else:
                    source = node.module or ""
                for alias in node.names:
                    sub = f"{source}.{alias.name}"
                    if sub in modules:
                        yield name, sub, None
                    else:
                        yield name, source, alias.name


def _graph(modules: dict[str, Path]) -> dict[str, set[str]]:
    """Who imports whom, with the packages Python runs on the way to a submodule."""
    edges: dict[str, set[str]] = {m: set() for m in modules}
    for importer, source, _ in _imports(modules):
        if source not in modules:
            continue
        own = set(_ancestors(importer))
        for target in [*_ancestors(source), source]:
            if target in modules and target != importer and target not in own:
                edges[importer].add(target)
    return edges


def _cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan's algorithm)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(edges[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return found


def _private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def _private_imports(modules: dict[str, Path]) -> list[str]:
    """Private names taken from another module, and private modules taken from outside
    the package that holds them (``sv_planning._warn`` serves the whole package,
    ``sv_planning.learn._mlp`` only ``sv_planning.learn``)."""
    bad = []
    for importer, source, name in _imports(modules):
        if not source.startswith("sv_planning"):
            continue
        if name is not None and _private(name):
            bad.append(f"{importer} imports {name} from {source}")
        parts = source.split(".")
        for i, part in enumerate(parts):
            owner = ".".join(parts[:i])
            if _private(part) and not (importer == owner or importer.startswith(owner + ".")):
                bad.append(f"{importer} imports the private module {source}")
                break
    return bad


def test_the_checks_find_what_they_look_for(tmp_path):
    """A planted cycle (through a function-level import) and a planted private import."""
    pkg = tmp_path / "sv_planning"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sub" / "__init__.py").write_text("from .a import f\n")
    (pkg / "sub" / "a.py").write_text("def f():\n    from .b import _g\n    return _g()\n")
    (pkg / "sub" / "b.py").write_text("from .a import f\n\ndef _g():\n    return f\n")
    (pkg / "sub" / "_k.py").write_text("")
    (pkg / "other.py").write_text("from .sub import _k\n")
    modules = _modules(pkg)
    assert _cycles(_graph(modules)) == [["sv_planning.sub.a", "sv_planning.sub.b"]]
    assert sorted(_private_imports(modules)) == [
        "sv_planning.other imports the private module sv_planning.sub._k",
        "sv_planning.sub.a imports _g from sv_planning.sub.b",
    ]


def test_the_checks_see_a_package_run_on_the_way_to_its_submodule(tmp_path):
    """Importing ``x.y.m`` runs ``x/y/__init__``: a cycle through it is a cycle."""
    pkg = tmp_path / "sv_planning"
    (pkg / "x").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "x" / "__init__.py").write_text("from .m import f\nfrom ..z import g\n")
    (pkg / "x" / "m.py").write_text("def f():\n    pass\n")
    (pkg / "z.py").write_text("from .x.m import f\n\ndef g():\n    return f\n")
    assert _cycles(_graph(_modules(pkg))) == [["sv_planning.x", "sv_planning.z"]]


@pytest.fixture(scope="module")
def modules():
    return _modules(PACKAGE)


def test_no_import_cycle(modules):
    assert _cycles(_graph(modules)) == []


def test_no_private_name_crosses_a_module_line(modules):
    assert _private_imports(modules) == []
