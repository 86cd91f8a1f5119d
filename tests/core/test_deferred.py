"""Deferred imports: a stand-in until first use, the real module afterwards."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from planner.core.deferred import deferred


@pytest.fixture
def modules(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """slowmod (counts its imports in a file) and dep, which imports it at import time."""
    log = tmp_path / "imports.txt"
    (tmp_path / "slowmod.py").write_text(
        textwrap.dedent(f"""
        with open({str(log)!r}, "a") as f:
            f.write("x")
        def greet(name):
            return "hello " + name
        VALUE = 42
        """)
    )
    (tmp_path / "dep.py").write_text(
        "import slowmod\nfrom slowmod import greet\n\ndef use():\n    return slowmod.VALUE\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    for name in ("slowmod", "dep"):
        monkeypatch.delitem(sys.modules, name, raising=False)
    return log


def test_stand_in_imports_the_real_module_on_first_use(modules: Path) -> None:
    with deferred("slowmod", callables=("greet",)):
        import dep
    assert not modules.exists()  # dep imported, slowmod not
    assert "slowmod" not in sys.modules  # the stand-in is gone after the block
    assert dep.greet("you") == "hello you"  # forwarded call imports the real module
    assert modules.read_text() == "x"
    assert dep.use() == 42  # attribute access on the stand-in reaches the real module
    import slowmod

    assert slowmod.VALUE == 42 and modules.read_text() == "x"  # imported once


def test_attribute_access_first(modules: Path) -> None:
    with deferred("slowmod", callables=("greet",)):
        import dep
    assert dep.use() == 42
    assert modules.read_text() == "x"
    assert sys.modules["slowmod"].greet("a") == "hello a"


def test_an_imported_module_is_left_alone(modules: Path) -> None:
    import slowmod

    with deferred("slowmod"):
        import dep
    assert dep.slowmod is slowmod
    assert modules.read_text() == "x"


def test_a_submodule_defers_its_package_too(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """``import pkg.sub as s`` inside the block imports neither pkg nor pkg.sub."""
    log = tmp_path / "imports.txt"
    pkg = tmp_path / "slowpkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text(f"open({str(log)!r}, 'a').write('p')\n")
    (pkg / "sub.py").write_text(f"open({str(log)!r}, 'a').write('s')\nVALUE = 7\n")
    (tmp_path / "user.py").write_text("import slowpkg.sub as s\n\ndef use():\n    return s.VALUE\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    for name in ("slowpkg", "slowpkg.sub", "user"):
        monkeypatch.delitem(sys.modules, name, raising=False)
    with deferred("slowpkg.sub"):
        import user
    assert not log.exists()
    assert "slowpkg" not in sys.modules and "slowpkg.sub" not in sys.modules
    assert user.use() == 7
    assert log.read_text() == "ps"
    import slowpkg.sub

    assert slowpkg.sub.VALUE == 7 and log.read_text() == "ps"  # imported once


def test_toppra_and_meshcat_without_their_notebook_and_plot_modules() -> None:
    """In a fresh interpreter: importing toppra and meshcat through the helpers imports neither
    matplotlib (not even the package), IPython nor trimesh; each still imports and works
    afterwards."""
    code = textwrap.dedent("""
        import sys
        from planner.planning.timing.toppra_import import import_toppra
        from planner.app.outputs.view_html import meshcat_visualizer_class
        tp = import_toppra()
        cls = meshcat_visualizer_class()
        heavy = ("matplotlib", "matplotlib.pyplot", "IPython", "IPython.display", "trimesh")
        print(sorted(m for m in heavy if m in sys.modules))
        import trimesh, IPython.display, matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        import toppra.algorithm.algorithm as alg
        import meshcat.visualizer as mv
        print(alg.plt.figure is plt.figure, type(mv.HTML("<b/>")).__name__,
              trimesh.creation.box().is_watertight, cls.__name__)
    """)
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120
    ).stdout.split("\n")
    assert out[0] == "[]"
    assert out[1] == "True HTML True MeshcatVisualizer"
