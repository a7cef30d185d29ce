"""Layering: the physics imports without Gymnasium; importing the package still registers the ids."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

PHYSICS = ["clearance_env.rigid", "clearance_env.flexible", "clearance_env.design", "clearance_env.haines"]


def _run(code: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)


def test_physics_does_not_import_gymnasium_and_the_ids_register_in_either_order() -> None:
    code = (
        "import sys\n"
        + "".join(f"import {m}\n" for m in PHYSICS)
        + "assert 'gymnasium' not in sys.modules, 'physics imported gymnasium'\n"
        "assert 'stable_baselines3' not in sys.modules and 'torch' not in sys.modules\n"
        "import gymnasium\n"
        "assert 'SliderCrankClearance-v1' in gymnasium.registry, 'not registered after a later gymnasium import'\n"
    )
    proc = _run(code)
    assert proc.returncode == 0, proc.stderr
    proc = _run("import gymnasium, clearance_env\nassert 'SliderCrankClearance-v1' in gymnasium.registry\n")
    assert proc.returncode == 0, proc.stderr


@pytest.mark.parametrize("module", PHYSICS)
def test_physics_modules_do_not_name_gymnasium_or_sb3(module: str) -> None:
    import importlib
    import inspect
    import pkgutil

    mod = importlib.import_module(module)
    mods = [mod]
    if hasattr(mod, "__path__"):
        mods += [importlib.import_module(f"{module}.{m.name}") for m in pkgutil.iter_modules(mod.__path__)]
    for m in mods:
        src = inspect.getsource(m)
        assert "import gymnasium" not in src and "stable_baselines3" not in src, m.__name__


def test_importing_the_environments_first_registers_them() -> None:
    """``import clearance_env.envs.conditions`` before gymnasium: the hook must not re-enter the half-imported envs."""
    proc = _run(
        "import clearance_env.envs.conditions, gymnasium\nassert 'SliderCrankClearance-v1' in gymnasium.registry\n"
    )
    assert proc.returncode == 0, proc.stderr


def test_installed_version_is_the_package_version() -> None:
    """One version: the distribution's metadata (what reports print) reads clearance_env.__version__."""
    from importlib import metadata

    import clearance_env

    assert metadata.version("clearance-env") == clearance_env.__version__


# --- no import circles among the package's modules ------------------------------------------------------------


def _module_names(root: Path, package: str) -> dict[str, Path]:
    out = {}
    for path in sorted((root / package).rglob("*.py")):
        parts = path.relative_to(root).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = path
    return out


def import_graph(root: Path, package: str) -> dict[str, set[str]]:
    """Every import between ``package``'s modules: module-level, inside functions and under TYPE_CHECKING.

    An edge ``a -> b`` for each ``import``/``from ... import`` in ``a`` that names module ``b`` (or a name defined
    in ``b``). Deferred and type-checking imports count: a circle through them is still a circle of the design,
    and one moved to module level fails at import time. The implicit import of a parent package is not an edge.
    """
    modules = _module_names(root, package)
    graph: dict[str, set[str]] = {m: set() for m in modules}
    for name, path in modules.items():
        here = name if path.name == "__init__.py" else name.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = here.split(".")[: len(here.split(".")) - (node.level - 1)]
                    mod = ".".join(base + ([node.module] if node.module else []))
                else:
                    mod = node.module or ""
                targets = [f"{mod}.{a.name}" if f"{mod}.{a.name}" in modules else mod for a in node.names]
            graph[name] |= {t for t in targets if t in modules and t != name}
    return graph


def import_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    cycles: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                cycles.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return cycles


def test_the_package_has_no_import_circles() -> None:
    root = Path(__file__).resolve().parents[1]
    graph = import_graph(root, "clearance_env")
    assert len(graph) > 50 and "clearance_env.contact_laws" in graph["clearance_env.params"]
    cycles = import_cycles(graph)
    assert not cycles, "import circles (break them with a leaf module or a Protocol): " + "; ".join(
        " <-> ".join(c) for c in cycles
    )


def test_the_circle_check_finds_deferred_and_type_checking_circles(tmp_path: Path) -> None:
    """The detector itself: a circle closed only inside a function or under TYPE_CHECKING is found."""
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from .sub.b import f\n")
    (pkg / "sub" / "b.py").write_text("def f():\n    from .. import a\n")
    (pkg / "c.py").write_text(
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from pkg.d import D\n"
    )
    (pkg / "d.py").write_text("import pkg.c\nD = 1\n")
    (pkg / "e.py").write_text("from . import a\n")
    assert import_cycles(import_graph(tmp_path, "pkg")) == [["pkg.a", "pkg.sub.b"], ["pkg.c", "pkg.d"]]


def test_the_contact_law_table_is_a_leaf_module() -> None:
    """The table params validates against imports nothing of the package (a fresh interpreter sees no circle)."""
    proc = _run(
        "import sys\nimport clearance_env.contact_laws as t, clearance_env.contact as c, clearance_env.params as p\n"
        "assert c.CONTACT_LAWS is t.CONTACT_LAWS and p.CONTACT_LAWS == tuple(t.CONTACT_LAWS)\n"
    )
    assert proc.returncode == 0, proc.stderr
    root = Path(__file__).resolve().parents[1]
    assert import_graph(root, "clearance_env")["clearance_env.contact_laws"] == set()


def test_nothing_outside_the_tests_imports_the_tests() -> None:
    """The package, the studies, benchmarks, baselines and validation scripts share code through the package."""
    root = Path(__file__).resolve().parents[1]
    offenders = []
    for folder in ("clearance_env", "studies", "benchmarks", "baselines", "validation"):
        for path in sorted((root / folder).rglob("*.py")):
            for node in ast.walk(ast.parse(path.read_text(), str(path))):
                names = []
                if isinstance(node, ast.Import):
                    names = [a.name for a in node.names]
                elif isinstance(node, ast.ImportFrom) and not node.level:
                    names = [node.module or ""]
                if any(n == "tests" or n.startswith("tests.") for n in names):
                    offenders.append(f"{path.relative_to(root)}:{node.lineno}")
    assert not offenders, f"modules importing from tests/: {offenders}"
