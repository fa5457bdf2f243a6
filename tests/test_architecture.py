"""The package's layers: no module imports a layer above its own, and no import cycle.

Read from the source with :mod:`ast`, so function-local imports count as much as the ones
at the top of a file.  The layers, bottom to top, are the order of
:data:`analysis.LAYERS` (the package docstring explains it): a module may import its own
subpackage and any layer below, never one above.
"""

import ast
import tomllib
from pathlib import Path

import pytest

import analysis

SOURCE = Path(analysis.__file__).parent


def module_name(path: Path) -> str:
    parts = list(path.relative_to(SOURCE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def is_module(name: str) -> bool:
    path = SOURCE.parent / name.replace(".", "/")
    return path.with_suffix(".py").is_file() or (path / "__init__.py").is_file()


def imports_of(path: Path) -> set[str]:
    """Every module of the package that ``path`` imports (names resolved to modules)."""
    name = module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.split(".")[0] == "analysis"}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] != "analysis":
                continue
            for alias in node.names:
                candidate = f"{target}.{alias.name}"
                found.add(candidate if is_module(candidate) else target)
    found.discard(name)
    return found


def graph() -> dict[str, set[str]]:
    return {module_name(p): imports_of(p) for p in sorted(SOURCE.rglob("*.py"))}


def layer_of(module: str) -> int | None:
    """Index of ``module``'s layer in :data:`analysis.LAYERS` (None: the package root)."""
    parts = module.split(".")
    if len(parts) == 1:
        return None
    return analysis.LAYERS.index(parts[1])


def upward_imports(edges: dict[str, set[str]]) -> list[str]:
    bad = []
    for module, targets in edges.items():
        own = layer_of(module)
        for target in targets:
            other = layer_of(target)
            if own is not None and other is not None and other > own:
                bad.append(f"{module} imports {target} ({analysis.LAYERS[other]} is above "
                           f"{analysis.LAYERS[own]})")
    return sorted(bad)


def cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on_stack, found = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in edges.get(v, ()):
            if w not in edges:
                continue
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

    for v in edges:
        if v not in index:
            visit(v)
    return found


def test_every_subpackage_has_a_layer():
    subpackages = {p.name for p in SOURCE.iterdir() if (p / "__init__.py").is_file()}
    assert subpackages == set(analysis.LAYERS)
    assert not [p.name for p in SOURCE.glob("*.py") if p.name != "__init__.py"], \
        "modules belong in a stage's subpackage, not at the top of the package"


def test_no_module_imports_a_layer_above_its_own():
    assert upward_imports(graph()) == []


def test_no_import_cycle():
    assert cycles(graph()) == []


@pytest.mark.parametrize("edges, expected", [
    ({"analysis.fields.a": {"analysis.fits.b"}, "analysis.fits.b": set()}, 1),
    ({"analysis.fits.b": {"analysis.fields.a"}, "analysis.fields.a": set()}, 0),
])
def test_the_upward_check_sees_an_upward_import(edges, expected):
    assert len(upward_imports(edges)) == expected


def test_the_cycle_check_sees_a_cycle_hidden_in_a_function():
    edges = {"analysis.dem.a": {"analysis.dem.b"}, "analysis.dem.b": {"analysis.dem.c"},
             "analysis.dem.c": {"analysis.dem.a"}, "analysis.dem.d": {"analysis.dem.a"}}
    assert cycles(edges) == [["analysis.dem.a", "analysis.dem.b", "analysis.dem.c"]]
    source = "def f():\n    from analysis.fields import steady_state\n"
    tree = ast.parse(source)
    assert any(isinstance(n, ast.ImportFrom) for n in ast.walk(tree))  # ast.walk sees inside


def test_the_installed_packages_are_every_subpackage():
    """pyproject.toml lists the packages (the fragments' folder is mapped into the package),
    so a new subpackage left out of it would be missing from a wheel."""


    project = tomllib.loads((SOURCE.parents[1] / "pyproject.toml").read_text())
    listed = set(project["tool"]["setuptools"]["packages"])
    on_disk = {module_name(p.parent / "__init__.py") for p in SOURCE.rglob("__init__.py")}
    assert listed == on_disk | {"analysis.lammps_inputs"}
