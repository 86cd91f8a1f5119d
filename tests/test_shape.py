"""The package's shape (issue 25): short functions with few parameters, small folders and
modules, no module reading another's private names.

Every function and method under ``planner/`` is parsed with `ast`. Compiled kernels are exempt:
functions decorated with numba's ``njit`` / ``jit`` and every function of a kernels module
(``kernels*.py``, ``*_kernels.py``). The exceptions below are few, each with its reason.
"""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "planner"
MAX_PARAMS = 8  # not counting self / cls
MAX_BODY_LINES = 100  # from the first statement after the docstring to the end
MAX_MODULES_PER_FOLDER = 15
MAX_MODULE_LINES = 400

#: Public entry points whose options are keyword-only, each documented, with defaults.
KEYWORD_OPTIONS = "public API: keyword-only options with defaults, each in the docstring"
#: "module:function" -> why it may have more parameters or lines.
FUNCTION_EXCEPTIONS = {
    "planner.app.batch:run_batch": KEYWORD_OPTIONS,
    "planner.app.pipeline:plan_scene": KEYWORD_OPTIONS,
    "planner.app.placement:place_base": KEYWORD_OPTIONS,
    "planner.planning.timing.parameterize:time_parameterize": (
        "public timing API: toppra's inputs (limits, position bounds, grid, jerk), "
        "called so by scripts/bench"
    ),
}
#: "module:name" of a private name read from another module -> why.
PRIVATE_EXCEPTIONS = {
    "planner.planning.timing.time_law:_us": "toppra's parametrizer keeps sdd only as _us",
    "planner.planning.timing.time_law:_ts": "toppra's parametrizer keeps t only as _ts",
}
#: module -> why it may be longer than MAX_MODULE_LINES.
MODULE_EXCEPTIONS: dict[str, str] = {}


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _modules() -> list[tuple[str, Path, ast.Module]]:
    return [
        (_module_name(p), p, ast.parse(p.read_text(), filename=str(p)))
        for p in sorted(PACKAGE.rglob("*.py"))
    ]


def _is_kernel_module(path: Path) -> bool:
    return path.stem.startswith("kernels") or path.stem.endswith("_kernels")


def _is_compiled(fn: ast.FunctionDef | ast.AsyncFunctionDef) -> bool:
    for d in fn.decorator_list:
        target = d.func if isinstance(d, ast.Call) else d
        name = target.attr if isinstance(target, ast.Attribute) else getattr(target, "id", "")
        if name in ("njit", "jit"):
            return True
    return False


def _functions(tree: ast.Module) -> list[tuple[ast.FunctionDef | ast.AsyncFunctionDef, bool]]:
    """Every function of a module with whether it is a method (its first argument is bound)."""
    found: list[tuple[ast.FunctionDef | ast.AsyncFunctionDef, bool]] = []

    def visit(node: ast.AST, in_class: bool) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef):
                static = any(getattr(d, "id", "") == "staticmethod" for d in child.decorator_list)
                found.append((child, in_class and not static))
                visit(child, False)
            elif isinstance(child, ast.ClassDef):
                visit(child, True)
            else:
                visit(child, in_class)

    visit(tree, False)
    return found


def _n_params(fn: ast.FunctionDef | ast.AsyncFunctionDef, method: bool) -> int:
    a = fn.args
    n = len(a.posonlyargs) + len(a.args) + len(a.kwonlyargs)
    n += (a.vararg is not None) + (a.kwarg is not None)
    return n - 1 if method and (a.posonlyargs or a.args) else n


def _body_lines(fn: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    body = fn.body
    has_doc = (
        isinstance(body[0], ast.Expr)
        and isinstance(body[0].value, ast.Constant)
        and isinstance(body[0].value.value, str)
    )
    first = body[1] if has_doc and len(body) > 1 else body[0]
    return int(fn.end_lineno or fn.lineno) - first.lineno + 1


def function_shape_violations() -> list[str]:
    bad = []
    for mod, path, tree in _modules():
        if _is_kernel_module(path):
            continue
        for fn, method in _functions(tree):
            key = f"{mod}:{fn.name}"
            if _is_compiled(fn) or key in FUNCTION_EXCEPTIONS:
                continue
            n, lines = _n_params(fn, method), _body_lines(fn)
            if n > MAX_PARAMS:
                bad.append(f"{key} ({path.name}:{fn.lineno}): {n} parameters")
            if lines > MAX_BODY_LINES:
                bad.append(f"{key} ({path.name}:{fn.lineno}): {lines} lines")
    return bad


def _resolve(mod: str, path: Path, node: ast.ImportFrom) -> str:
    if not node.level:
        return node.module or ""
    package = mod if path.name == "__init__.py" else mod.rpartition(".")[0]
    base = package.split(".")
    base = base[: len(base) - (node.level - 1)]
    return ".".join([*base, node.module] if node.module else base)


def _own_private_names(tree: ast.Module) -> set[str]:
    """Private names a module defines itself: defs, classes, assigned names and attributes,
    annotated fields and string constants (``__slots__``, ``object.__setattr__``)."""
    own: set[str] = set()
    for node in ast.walk(tree):
        name = None
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
            name = node.name
        elif isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
            name = node.id
        elif isinstance(node, ast.Attribute) and isinstance(node.ctx, ast.Store):
            name = node.attr
        elif isinstance(node, ast.Constant) and isinstance(node.value, str):
            name = node.value
        if name is not None and name.startswith("_"):
            own.add(name)
    return own


def _private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__")


def private_name_violations() -> list[str]:
    """``from other import _x`` and ``something._x`` where ``_x`` is not this module's own
    (attributes of ``self`` / ``cls`` and of other libraries' modules are not counted)."""
    bad = []
    for mod, path, tree in _modules():
        own = _own_private_names(tree)
        foreign_modules: set[str] = set()  # names bound to other libraries' modules (os, np)
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                for a in node.names:
                    if not a.name.startswith("planner"):
                        foreign_modules.add(a.asname or a.name.split(".")[0])
            elif isinstance(node, ast.ImportFrom):
                source = _resolve(mod, path, node)
                for a in node.names:
                    if _private(a.name) and source != mod:
                        key = f"{mod}:{a.name}"
                        if key not in PRIVATE_EXCEPTIONS:
                            bad.append(f"{key}: imports {a.name} from {source}")
        for node in ast.walk(tree):
            if not (isinstance(node, ast.Attribute) and _private(node.attr)):
                continue
            base = node.value
            if isinstance(base, ast.Name) and base.id in ("self", "cls", *foreign_modules):
                continue
            if node.attr in own:
                continue
            key = f"{mod}:{node.attr}"
            if key not in PRIVATE_EXCEPTIONS:
                bad.append(f"{key} ({path.name}:{node.lineno}): reads {ast.unparse(node)}")
    return bad


def test_functions_are_short_with_few_parameters() -> None:
    assert function_shape_violations() == []


def test_every_function_exception_is_still_needed() -> None:
    """An exception whose function is gone or now within the bounds is removed, not kept."""
    found = {}
    for mod, _, tree in _modules():
        for fn, method in _functions(tree):
            found[f"{mod}:{fn.name}"] = (_n_params(fn, method), _body_lines(fn))
    for key in FUNCTION_EXCEPTIONS:
        assert key in found, f"{key}: no such function"
        n, lines = found[key]
        assert n > MAX_PARAMS or lines > MAX_BODY_LINES, f"{key}: within the bounds now"


def test_no_module_reads_another_modules_private_names() -> None:
    assert private_name_violations() == []


def test_folders_and_modules_are_small() -> None:
    for folder in [PACKAGE, *(p for p in PACKAGE.rglob("*") if p.is_dir())]:
        if folder.name == "__pycache__":
            continue
        n = len(list(folder.glob("*.py")))
        assert n <= MAX_MODULES_PER_FOLDER, f"{folder}: {n} modules"
    long = []
    for mod, path, _ in _modules():
        n = len(path.read_text().splitlines())
        if n > MAX_MODULE_LINES and mod not in MODULE_EXCEPTIONS:
            long.append(f"{mod}: {n} lines")
    assert long == []


def test_the_checks_see_what_they_should(tmp_path: Path) -> None:
    """The parser counts what the rules mean (bound self not counted, docstring not counted)."""
    src = (
        "class A:\n"
        "    def m(self, a, b, c, d, e, f, g, h):\n"
        '        """doc"""\n'
        "        return 1\n"
        "def f(a, b, c, d, e, f, g, h, *, i):\n"
        "    x = 1\n" + "    x += 1\n" * 100 + "    return x\n"
    )
    fns = _functions(ast.parse(src))
    assert [(fn.name, _n_params(fn, m)) for fn, m in fns] == [("m", 8), ("f", 9)]
    assert _body_lines(fns[0][0]) == 1 and _body_lines(fns[1][0]) == 102
    own = _own_private_names(ast.parse("class B:\n    _x = 1\nobject.__setattr__(b, '_y', 2)\n"))
    assert own == {"_x", "_y"}
