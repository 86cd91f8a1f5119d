"""The package's import graph: layers import only the layers before them, and nothing cycles.

Every ``import`` statement is parsed (module level and inside functions; only the blocks under
``if TYPE_CHECKING:`` are left out, they never run), so a lazy import cannot hide an upward
dependency or a cycle.
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "planner"
#: Layer order of docs/how-it-works.md ("Layers"); a module imports its own layer and those before.
LAYERS = ("errors", "core", "robot", "sets", "planning", "app")
#: Order of the sub-packages inside a layer package (same rule: a sub-package imports only itself
#: and those before it): the planning layer reads as the job, paths -> maps -> ... -> task.
SUBLAYERS: dict[str, tuple[str, ...]] = {
    "planner.planning": (
        "paths",
        "maps",
        "search",
        "objectives",
        "timing",
        "motion",
        "strategies",
        "task",
    ),
    "planner.planning.strategies": (
        "problem",
        "result",
        "corridor",
        "mapped",
        "length",
        "margin",
        "feasible",
        "follow",
    ),
}
HEAVY = ("ompl", "coal", "matplotlib", "pinocchio", "toppra", "scipy", "trimesh", "yaml")
HEAVY += ("meshcat", "numba", "rosbags", "IPython", "PIL")


def _module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _imports(path: Path) -> set[str]:
    """Absolute names of the planner modules a file imports (relative imports resolved)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    me = _module_name(path)
    package = me if path.name == "__init__.py" else me.rpartition(".")[0]
    found: set[str] = set()

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                mod = ".".join([*base, node.module] if node.module else base)
            else:
                mod = node.module or ""
            found.add(mod)
            found.update(f"{mod}.{a.name}" for a in node.names)  # `from pkg import module`
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(tree)
    return found


def _graph() -> dict[str, set[str]]:
    files = {_module_name(p): p for p in PACKAGE.rglob("*.py")}
    graph: dict[str, set[str]] = {}
    for name, path in files.items():
        deps = set()
        for imp in _imports(path):
            if imp in files and imp != name:
                deps.add(imp)
        graph[name] = deps
    return graph


def _layer(module: str) -> int | None:
    parts = module.split(".")
    if len(parts) < 2:
        return None  # planner/__init__ and __main__ sit above every layer
    return LAYERS.index(parts[1]) if parts[1] in LAYERS else None


def test_every_module_is_in_a_layer() -> None:
    stray = [m for m in _graph() if m.count(".") >= 1 and _layer(m) is None]
    stray = [m for m in stray if m not in ("planner.__main__", "planner._entry")]  # entry points
    assert not stray, f"modules outside the layers of docs/how-it-works.md: {stray}"


def test_no_upward_imports() -> None:
    bad = []
    for mod, deps in _graph().items():
        lm = _layer(mod)
        if lm is None:
            continue
        for dep in deps:
            ld = _layer(dep)
            if ld is not None and ld > lm:
                bad.append(f"{mod} imports {dep} ({LAYERS[lm]} -> {LAYERS[ld]})")
    assert not bad, "upward imports:\n" + "\n".join(sorted(bad))


def _sublayer(module: str, package: str) -> int | None:
    """Index of the sub-package (or module) of ``package`` that holds ``module``, if any."""
    if not module.startswith(package + "."):
        return None
    child = module[len(package) + 1 :].split(".")[0]
    order = SUBLAYERS[package]
    return order.index(child) if child in order else None


def test_every_planning_module_is_in_a_sublayer() -> None:
    stray = [
        m
        for m in _graph()
        for pkg in SUBLAYERS
        if m.startswith(pkg + ".") and _sublayer(m, pkg) is None
    ]
    assert not stray, f"modules outside the sub-packages of SUBLAYERS: {stray}"


def test_no_upward_imports_between_sublayers() -> None:
    bad = []
    for mod, deps in _graph().items():
        for pkg, order in SUBLAYERS.items():
            lm = _sublayer(mod, pkg)
            if lm is None:
                continue
            for dep in deps:
                ld = _sublayer(dep, pkg)
                if ld is not None and ld > lm:
                    bad.append(f"{mod} imports {dep} ({order[lm]} -> {order[ld]})")
    assert not bad, "upward imports between sub-packages:\n" + "\n".join(sorted(bad))


def test_no_import_cycles() -> None:
    graph = _graph()
    # a package's __init__ is entered before its modules: "pkg.mod imports pkg" is not a cycle
    # worth reporting unless __init__ itself imports pkg.mod back, which the edge covers.
    state: dict[str, int] = {}
    stack: list[str] = []
    cycles: list[list[str]] = []

    def dfs(node: str) -> None:
        state[node] = 1
        stack.append(node)
        for dep in sorted(graph[node]):
            if state.get(dep) == 1:
                cycles.append([*stack[stack.index(dep) :], dep])
            elif dep not in state:
                dfs(dep)
        stack.pop()
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            dfs(node)
    assert not cycles, "import cycles:\n" + "\n".join(" -> ".join(c) for c in cycles)


def test_the_test_sees_lazy_imports(tmp_path: Path) -> None:
    """The parser finds imports inside functions and skips TYPE_CHECKING blocks."""
    f = tmp_path / "planner" / "core" / "x.py"
    f.parent.mkdir(parents=True)
    f.write_text(
        "from typing import TYPE_CHECKING\n"
        "if TYPE_CHECKING:\n    from planner.app import cli\n"
        "def f():\n    from planner.planning import search\n    from . import y\n"
    )
    global PACKAGE
    old, PACKAGE = PACKAGE, tmp_path / "planner"
    try:
        found = _imports(f)
    finally:
        PACKAGE = old
    assert "planner.planning.search" in found and "planner.core.y" in found
    assert "planner.app.cli" not in found


@pytest.mark.parametrize(
    "statement",
    [
        "import planner",
        "import planner.core.intervals",
        "import planner.app.scene",
        "import planner._entry",
        "import planner.app.cli",
    ],
)
def test_light_imports(statement: str) -> None:
    """`import planner` and the scene parser load none of the heavy libraries."""
    code = f"{statement}; import sys; print([m for m in {HEAVY!r} if m in sys.modules])"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    loaded = ast.literal_eval(out.stdout.strip())  # a list literal printed by the child
    allowed = {"import planner.app.scene": {"yaml"}}.get(statement, set())
    assert set(loaded) <= allowed, f"{statement} loads {loaded}"


#: What a `planner plan --no-view` that writes nothing needs none of: plots, the 3-D view, the
#: bag, meshes, the notebook display (and OMPL on a scene the grid programme settles).
NOT_FOR_A_PLAN = ("matplotlib", "PIL", "meshcat", "trimesh", "IPython", "rosbags", "ompl")


def test_plan_without_outputs_imports_no_output_library() -> None:
    """`planner plan --no-view` on the default scene (a fresh process, the command's own
    `main`) plans without importing matplotlib, meshcat, trimesh, rosbags or OMPL."""
    code = (
        "import json, sys\n"
        "from planner.app.cli import main\n"
        "code = main(['plan', '--no-view', '--json'])\n"
        f"print(json.dumps([code, [m for m in {NOT_FOR_A_PLAN!r} if m in sys.modules]]))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    code, loaded = json.loads(out.stdout.strip().splitlines()[-1])
    assert code == 0 and json.loads(out.stdout.strip().splitlines()[0])["success"]
    assert loaded == [], f"planner plan --no-view loads {loaded}"
