"""compile_all covers the product: afterwards a plan compiles nothing, one signature per kernel.

Run in fresh processes (numba's dispatchers are process-wide). The oracle is numba itself: the
signatures each dispatcher holds and its compile events (``numba:compile``) during the plan.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]

_CHECK = r"""
import io, json, sys
from numba.core import event as ev
from numba.core.dispatcher import Dispatcher
from planner.app.kernels import compile_all
from planner.app.cli import main


def dispatchers():
    out = {}
    for name, mod in list(sys.modules.items()):
        if name.startswith("planner"):
            for attr, obj in vars(mod).items():
                if isinstance(obj, Dispatcher) and obj.py_func.__module__ == name:
                    out[f"{name}.{attr}"] = [str(s) for s in obj.signatures]
    return out


class Compiles(ev.Listener):
    def __init__(self):
        self.names = []

    def on_start(self, event):
        f = event.data["dispatcher"].py_func
        self.names.append(f"{f.__module__}.{f.__qualname__}")

    def on_end(self, event):
        pass


compile_all()
before = dispatchers()
listener = Compiles()
with ev.install_listener("numba:compile", listener):
    code = main(["plan", *sys.argv[1:], "--seed", "0", "--json"], out=io.StringIO(),
                err=io.StringIO())
print(json.dumps({"code": code, "before": before, "after": dispatchers(),
                  "compiled": [n for n in listener.names if n.startswith("planner")]}))
"""


def _check(env: dict[str, str], *scene: str) -> dict[str, object]:
    proc = subprocess.run(
        [sys.executable, "-c", _CHECK, *scene],
        capture_output=True,
        text=True,
        env=env,
        cwd=REPO,
        timeout=900,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])  # type: ignore[no-any-return]


def _env(**extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), env.get("PYTHONPATH", "")])
    return {**env, **extra}


def _assert_covered(res: dict[str, object]) -> None:
    assert res["code"] == 0
    before, after = res["before"], res["after"]
    assert isinstance(before, dict) and isinstance(after, dict)
    assert res["compiled"] == []  # the plan compiled no planner kernel
    for name, sigs in after.items():
        assert len(sigs) <= 1, (name, sigs)  # one specialisation per kernel
        if sigs:  # a kernel the plan used was compiled or loaded by compile_all already
            assert before.get(name) == sigs, name
    for name in (
        "planner.robot.kernels_ik.prepare_pose",
        "planner.robot.kernels_ik.joints_one",
        "planner.robot.kernels_ik.prepare_flanges",
        "planner.robot.kernels_ik.joints_indexed",
        "planner.robot.kernels_limits.joint_limit_sets",
        "planner.planning.strategies.margin.lazy_dp._forward",
        "planner.planning.strategies.margin.lazy_dp._back",
        "planner.planning.maps.corridor_arrays._inside",
    ):
        assert len(before[name]) == 1, name


def test_compile_all_covers_the_default_plan() -> None:
    """With the tree's cache (warm after the first run): the plan adds no signature."""
    _assert_covered(_check(_env()))


def test_compile_all_covers_a_clutter_scene() -> None:
    _assert_covered(_check(_env(), str(REPO / "configs" / "scenes" / "shelf.yaml")))


@pytest.mark.slow
def test_every_helper_compiles_once_from_an_empty_cache(tmp_path: Path) -> None:
    """From an empty cache every dispatcher, the @njit helpers included, is compiled for one
    signature only (a constant int argument would compile a literal specialisation)."""
    res = _check(_env(NUMBA_CACHE_DIR=str(tmp_path / "cache")))
    _assert_covered(res)
    before = res["before"]
    assert isinstance(before, dict)
    helpers = [n for n, s in before.items() if n.rsplit(".", 1)[1].startswith("_") and s]
    assert len(helpers) >= 15, helpers  # compiled here, not loaded: their signatures are seen
