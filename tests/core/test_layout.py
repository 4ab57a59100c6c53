"""The house rules of DESIGN.md's Layers section, checked on the installed package."""

from __future__ import annotations

import pkgutil
import subprocess
import sys
from pathlib import Path

import grimp

import robotol.core

ROOT = Path(__file__).resolve().parents[2]
#: DESIGN.md: "no module much over ~800 lines".
MAX_MODULE_LINES = 800


def _strongly_connected(graph: grimp.ImportGraph) -> list[set[str]]:
    """Tarjan's components of more than one module (an import cycle each), iteratively."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    cycles: list[set[str]] = []
    for root in sorted(graph.modules):
        if root in index:
            continue
        work = [(root, iter(sorted(graph.find_modules_directly_imported_by(root))))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = len(index)
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph.find_modules_directly_imported_by(child)))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = set()
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.add(member)
                    if member == node:
                        break
                if len(component) > 1:
                    cycles.append(component)
    return cycles


def test_no_import_cycles():
    graph = grimp.build_graph("robotol.core", "robotol.app", exclude_type_checking_imports=True)
    # A package's __init__ importing its own submodules is not a cycle of design.
    for module in sorted(graph.modules):
        for child in graph.find_children(module):
            if graph.direct_import_exists(importer=child, imported=module):
                graph.remove_import(importer=child, imported=module)
    assert _strongly_connected(graph) == []


def test_modules_stay_readable():
    long = {}
    for folder in ("core", "app"):
        for path in (ROOT / folder).rglob("*.py"):
            lines = len(path.read_text(encoding="utf-8").splitlines())
            if lines > MAX_MODULE_LINES:
                long[str(path.relative_to(ROOT))] = lines
    assert long == {}


def _modules_loaded_by(module: str) -> set[str]:
    out = subprocess.run([sys.executable, "-c", f"import sys, {module}; print(*sys.modules)"],
                         capture_output=True, text=True, timeout=120, check=True)
    return set(out.stdout.split())


def _modules_loaded_after_each(modules: list[str]) -> list[set[str]]:
    """The modules loaded after importing each of ``modules`` in turn, in one fresh interpreter."""
    script = "import importlib, sys\n" + "".join(
        f"importlib.import_module({m!r}); print(*sys.modules)\n" for m in modules)
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120,
                         check=True)
    loaded = [set(line.split()) for line in out.stdout.splitlines()]
    assert len(loaded) == len(modules)
    return loaded


def test_cli_report_and_plot_builders_never_import_qt():
    # One interpreter imports them in turn: a module that loads Qt is the first after which Qt
    # shows (none loaded alone can, if Qt is absent even after all three).
    modules = ["robotol.app.cli", "robotol.app.report", "robotol.app.figures.draw"]
    for module, loaded in zip(modules, _modules_loaded_after_each(modules), strict=True):
        assert module in loaded
        assert not {m for m in loaded if m.split(".")[0] in ("PySide6", "shiboken6", "superqt")}, module


def test_core_never_imports_a_qt_matplotlib_backend():
    modules = [m.name for m in pkgutil.walk_packages(robotol.core.__path__, "robotol.core.")]
    loaded = _modules_loaded_by(", ".join(modules))
    assert not {m for m in loaded if m.startswith("matplotlib.backends.backend_qt")}
    assert not {m for m in loaded if m.startswith("robotol.app")}


def test_every_package_folder_is_installed():
    """pyproject.toml lists the packages (package-dir maps core/ and app/ under robotol)."""
    import tomllib

    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    folders = {"robotol." + ".".join(init.parent.relative_to(ROOT).parts)
               for folder in ("core", "app") for init in (ROOT / folder).rglob("__init__.py")}
    assert folders <= listed
