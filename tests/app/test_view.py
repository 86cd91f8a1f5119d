"""The 3-D view (scene.html): rendered in headless Chromium, robot moving, failure highlighted.

Chromium (Debian's ``chromium``) is required: .ci/run installs it; without it these tests fail.
All pages are screenshot in one Chromium run (a grid of iframes, one per view) to keep the
module at one browser start-up: WebGL is rendered by SwiftShader on the CPU.
"""

from __future__ import annotations

import io
import json
import re
import shutil
import subprocess
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from planner.app.cli import main
from planner.app.outputs.view import (
    _Builder,
    _segments,
    failure_page,
    plan_page,
    write_failure_view,
)
from planner.app.outputs.view_html import PageInfo, SceneRecorder, render_page
from planner.app.pipeline import robot_for_scene
from planner.app.scene import load_scene, packaged_scene_path, parse_scene
from planner.errors import NoPlanError
from planner.robot.ik import GC
from planner.sets.collision import CollisionModel
from planner.sets.feasible import Blocker, BlockerKind

TILE = (320, 240)  # width, height of each screenshot [px]
DIFF = 40  # a pixel differs when its |R| + |G| + |B| difference exceeds this
ROBOT_ONLY = "start,end,obstacles,tool_path,Axes"
NOTHING = "robot,start,end,obstacles,tool_path,Axes"
URL = re.compile(r"https?://", re.IGNORECASE)


def run(*argv: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    code = main(list(argv), out=out, err=err)
    return code, out.getvalue(), err.getvalue()


def chromium() -> str:
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        pytest.fail("chromium is not installed: `apt-get install -y chromium` (.ci/run does it)")
    return exe


def screenshots(pages: list[str], folder: Path) -> list[np.ndarray]:
    """One RGB image (H, W, 3) per page URL (relative to ``folder``), in one Chromium run."""
    from PIL import Image

    w, h = TILE
    frames = "".join(f'<iframe src="{p}"></iframe>' for p in pages)
    grid = folder / "grid.html"
    grid.write_text(
        "<!DOCTYPE html><html><head><style>body{margin:0;overflow:hidden}"
        f"iframe{{border:0;width:{w}px;height:{h}px;float:left;display:block}}"
        f"</style></head><body>{frames}</body></html>"
    )
    png = folder / "grid.png"
    cmd = [
        chromium(),
        "--headless",
        "--no-sandbox",
        "--enable-unsafe-swiftshader",
        "--use-angle=swiftshader",
        "--hide-scrollbars",
        f"--user-data-dir={folder / 'profile'}",
        f"--window-size={w * len(pages)},{h}",
        "--virtual-time-budget=4000",
        f"--screenshot={png}",
        grid.as_uri(),
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300, check=False)
    assert png.is_file(), f"chromium wrote no screenshot (exit {proc.returncode}): {proc.stderr}"
    img = np.asarray(Image.open(png).convert("RGB"), dtype=int)
    assert img.shape[:2] == (h, w * len(pages))
    return [img[:, k * w : (k + 1) * w] for k in range(len(pages))]


def differs(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.abs(a - b).sum(axis=2) > DIFF


def grow(mask: np.ndarray, r: int) -> np.ndarray:
    out = mask.copy()
    for dy in range(-r, r + 1):
        for dx in range(-r, r + 1):
            out |= np.roll(np.roll(mask, dy, axis=0), dx, axis=1)
    return out


def red(img: np.ndarray) -> np.ndarray:
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return (r > 150) & (g < 70) & (b < 70)


def colliding_pose(scene):  # the oracle: coal says this pose penetrates an obstacle
    robot = robot_for_scene(scene)
    cm = CollisionModel.from_scene(scene, robot)
    T = scene.task.path.build().pose(0.25)
    psi = np.linspace(-np.pi, np.pi, 361)
    c = cm.clearance(T, GC(1, 1, 1), psi)
    k = int(np.argmin(c.obstacle_distance))
    assert c.obstacle_distance[k] < -0.05
    obstacles = {o.name for o in scene.obstacles}
    link = next(n for n in c.pair[k] if n not in obstacles)
    obstacle = next(n for n in c.pair[k] if n in obstacles)
    return robot, float(psi[k]), link, obstacle


@pytest.fixture(scope="module")
def views(tmp_path_factory):
    folder = tmp_path_factory.mktemp("view")
    code, out, err = run("plan", "--out", str(folder / "plan"), "--no-plots", "--quiet", "--json")
    assert code == 0, err
    summary = json.loads(out)
    assert summary["files"]["view"] == str(folder / "plan" / "scene.html")
    scene = load_scene(packaged_scene_path("default"))
    robot, psi, link, obstacle = colliding_pose(scene)
    blocker = Blocker(BlockerKind.OBSTACLE, names=(link, obstacle))
    hit = NoPlanError("no plan: collision", s=0.25, gc=GC(1, 1, 1), psi=psi, blocker=blocker)
    write_failure_view(scene, hit, folder / "fail" / "scene.html", robot=robot)
    dur = summary["duration_s"]
    pages = [  # meshcat's world axes (red x) are hidden everywhere: red means highlighted
        f"plan/scene.html#ui=0&hide={NOTHING}",
        "plan/scene.html#ui=0&t=0&hide=Axes",
        f"plan/scene.html#ui=0&t={dur / 2}&hide=Axes",
        f"plan/scene.html#ui=0&t=0&hide={ROBOT_ONLY}",
        f"plan/scene.html#ui=0&t={dur / 2}&hide={ROBOT_ONLY}",
        "fail/scene.html#ui=0&hide=Axes",
    ]
    shots = screenshots(pages, folder)
    names = ["empty", "t0", "t1", "robot0", "robot1", "fail"]
    tiles = dict(zip(names, shots, strict=True))
    return SimpleNamespace(folder=folder, link=link, obstacle=obstacle, **tiles)


def test_scene_is_drawn(views) -> None:
    drawn = differs(views.t0, views.empty)
    assert drawn.mean() > 0.10, f"only {drawn.mean():.1%} of the page differs from the background"
    robot = differs(views.robot0, views.empty)
    assert 0.005 < robot.mean() < drawn.mean()


def test_robot_moves_and_nothing_else(views) -> None:
    region = differs(views.robot0, views.empty) | differs(views.robot1, views.empty)
    moved = differs(views.t0, views.t1)
    assert moved[region].mean() > 0.15, f"robot region changed by {moved[region].mean():.1%}"
    outside = moved & ~grow(region, 2)
    assert outside.mean() < 0.002, f"{outside.mean():.2%} changed outside the robot"


def test_failure_view_shows_the_colliding_pair_in_red(views) -> None:
    hit, plain = red(views.fail).mean(), red(views.t0).mean()
    assert hit > 0.004, f"{hit:.2%} red pixels in the failure view"
    assert plain < 0.0005, f"{plain:.2%} red pixels in the view of a plan"
    html = (views.folder / "fail" / "scene.html").read_text()
    assert views.link in html and views.obstacle in html and "no plan" in html


def test_pages_are_self_contained_and_small(views) -> None:
    for name in ("plan", "fail"):
        html = (views.folder / name / "scene.html").read_text()
        assert not URL.search(html)
        assert not re.search(r"<(script|img|link|iframe)[^>]*\b(src|href)\s*=", html, re.I)
        size = len(html.encode())
        assert 0.5e6 < size < 3e6, f"{name}/scene.html is {size / 1e6:.2f} MB"


def test_no_view_and_view_command(tmp_path, monkeypatch) -> None:
    fig27 = str(packaged_scene_path("paper_fig27"))  # a short plan
    code, _, err = run("plan", fig27, "--out", str(tmp_path), "--no-plots", "--quiet", "--no-view")
    assert code == 0, err
    assert (tmp_path / "trajectory.csv").is_file() and not (tmp_path / "scene.html").exists()
    code, out, err = run("view", str(tmp_path))
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1
    assert "scene.html" in err and str(tmp_path) in err
    (tmp_path / "scene.html").write_text("<html></html>")
    for var in ("DISPLAY", "WAYLAND_DISPLAY"):
        monkeypatch.delenv(var, raising=False)
    code, out, err = run("view", str(tmp_path))
    assert code == 0 and err == ""
    assert out.strip() == str((tmp_path / "scene.html").resolve())


def test_failed_plan_writes_its_view(tmp_path) -> None:
    data = {
        "obstacles": [{"name": "wall", "type": "box", "size": [0.1, 2, 2], "pose": {}}],
        "task": {
            "gc": [1, 1, 1],
            "path": {
                "type": "line",
                "from": {"xyz": [0.5, -0.2, 0.4], "rpy": [3.14159, 0, 0]},
                "to": {"xyz": [0.5, 0.2, 0.4], "rpy": [3.14159, 0, 0]},
            },
        },
    }
    data["obstacles"][0]["pose"] = {"xyz": [0.5, 0.0, 0.4]}  # the tool path runs inside it
    import yaml

    path = tmp_path / "blocked.yaml"
    path.write_text(yaml.safe_dump(data))
    code, _, err = run("plan", str(path), "--out", str(tmp_path / "out"), "--quiet")
    assert code == 3, err
    html = (tmp_path / "out" / "scene.html").read_text()
    assert "blocked.yaml: no plan" in html and not URL.search(html)


def test_every_obstacle_type_is_drawn(caplog) -> None:
    mesh = load_scene(packaged_scene_path("mesh_bin"))
    data = {
        "obstacles": [
            {"name": "b", "type": "box", "size": [0.1, 0.2, 0.3], "pose": {"xyz": [1, 0, 0]}},
            {"name": "c", "type": "cylinder", "radius": 0.1, "length": 0.3},
            {"name": "s", "type": "sphere", "radius": 0.1, "pose": {"xyz": [0, 1, 0]}},
            {"name": "k", "type": "capsule", "radius": 0.1, "length": 0.3},
        ]
    }
    scene = parse_scene(data, base_dir=".")
    b = _Builder(PageInfo("t"))
    with caplog.at_level("WARNING"):
        b.obstacles([*scene.obstacles, mesh.obstacle("bin")])
    assert not caplog.records, [r.getMessage() for r in caplog.records]
    visuals = b.recorder._tree["meshcat"]["obstacles"]["visuals"]
    assert set(visuals) == {"b", "c", "s", "k", "bin"}
    assert all(visuals[n].object is not None for n in visuals)


def test_segments_from_result_attributes() -> None:
    t = np.array([0.0, 0.5, 1.0, 1.5, 2.0])
    none = SimpleNamespace()
    assert _segments(none, t) == ()
    one = SimpleNamespace(segment_names=("approach",))
    assert _segments(one, t) == ((0.0, "approach"),)
    two = SimpleNamespace(segment_names=("approach", "trace"), segment_index=[0, 0, 1, 1, 1])
    assert _segments(two, t) == ((0.0, "approach"), (1.0, "trace"))


def test_segment_names_reach_the_page() -> None:
    from planner.app.pipeline import plan_scene

    result = plan_scene(load_scene(packaged_scene_path("paper_fig27")))  # a short plan
    n = result.trajectory.t.size
    fake = SimpleNamespace(
        **{k: getattr(result, k) for k in ("scene", "robot", "trajectory", "gc", "planner_name")},
        min_clearance_m=result.min_clearance_m,
        segment_names=("first half", "second half"),
        segment_index=[0] * (n // 2) + [1] * (n - n // 2),
    )
    html = plan_page(fake)
    page = json.loads(re.search(r"var PAGE = (.*);", html).group(1))
    t_half = float(result.trajectory.t[n // 2])
    assert page["segments"] == [[0.0, "first half"], [t_half, "second half"]]


def test_recorder_keeps_meshcat_server_semantics() -> None:
    import meshcat
    import meshcat.geometry as mg
    import umsgpack

    rec = SceneRecorder()
    vis = meshcat.Visualizer(window=rec)
    vis["a"].set_object(mg.Box([1, 1, 1]))
    vis["a"].set_property("visible", False)
    vis["a"].set_object(mg.Sphere(1.0))  # replaces the object, drops its properties
    vis["b"]["c"].set_object(mg.Box([1, 2, 3]))
    vis["b"].delete()
    cmds = [umsgpack.unpackb(c) for c in rec.commands()]
    assert [(c["type"], c["path"]) for c in cmds] == [("set_object", "/meshcat/a")]
    assert cmds[0]["object"]["geometries"][0]["type"] == "SphereGeometry"
    html = render_page(rec.commands(), PageInfo("a http://x title", lines=("</script>",)))
    assert not URL.search(html) and html.count("</script>") == 2


def page_colors(html: str) -> dict[str, int]:
    """Material colour of every object the page sets, by its scene path."""
    import base64

    import umsgpack

    cmds = re.search(r"var COMMANDS = \[(.*?)\];", html, re.S).group(1)
    out = {}
    for b64 in re.findall(r'"([A-Za-z0-9+/=]+)"', cmds):
        c = umsgpack.unpackb(base64.b64decode(b64))
        if c["type"] == "set_object" and c["object"].get("materials"):
            out[c["path"]] = c["object"]["materials"][0]["color"]
    return out


@pytest.mark.parametrize(
    ("blocker", "red_links"),
    [
        (Blocker(BlockerKind.SELF, names=("iiwa_link_2", "iiwa_link_6")), {"2", "6"}),
        (Blocker(BlockerKind.JOINT_LIMITS, joint=4), {"4"}),
        (Blocker(BlockerKind.COLLISION), set()),
    ],
)
def test_failure_colours_follow_the_blocker(blocker, red_links) -> None:
    scene = load_scene(packaged_scene_path("default"))
    error = NoPlanError("no plan", s=0.5, gc=GC(1, 1, 1), psi=0.3, blocker=blocker)
    colors = page_colors(failure_page(scene, error))
    red = 0xF21919  # HIT_RGBA as meshcat's integer colour (int(0.95 * 255) = 242, 25, 25)
    robot = {p: c for p, c in colors.items() if p.startswith("/meshcat/robot/")}
    assert len(robot) == 10  # every collision geometry of the iiwa is drawn
    hit = {p.split("/")[-1].split("_")[2] for p, c in robot.items() if c == red}
    assert hit == red_links
    obstacles = [c for p, c in colors.items() if p.startswith("/meshcat/obstacles/")]
    assert len(obstacles) == 3 and red not in obstacles


def _robot_parts(html: str) -> dict[str, int]:
    return {p: c for p, c in page_colors(html).items() if p.startswith("/meshcat/robot/")}


def test_failure_without_an_arm_angle_draws_the_nearest_miss() -> None:
    """An empty feasible set at the failing s (no Ψ to show): the view draws the sampled arm
    angle with the most clearance, in red where it still collides, and says so."""
    scene = load_scene(packaged_scene_path("default"))
    robot, _, link, obstacle = colliding_pose(scene)
    blocker = Blocker(BlockerKind.OBSTACLE, names=(link, obstacle))
    error = NoPlanError("no plan", s=0.25, blocker=blocker)  # no gc, no psi
    html = failure_page(scene, error, robot=robot)
    assert len(_robot_parts(html)) == 10 and "nearest miss at s = 0.2500, gc (" in html
    label = re.search(r"nearest miss at s = 0.2500, gc \(([-0-9, ]+)\), psi = ([-0-9.]+) rad", html)
    assert label is not None
    # the oracle: no sampled arm angle of any configuration clears more than the one shown
    cm = CollisionModel.from_scene(scene, robot)
    T = scene.task.path.build().pose(0.25)
    gc, psi = GC(*map(int, label.group(1).split(", "))), float(label.group(2))
    shown = cm.clearance_q(robot.ik(T, psi, gc)[None]).distance[0]
    for g in GC.all():
        q = robot.ik(T, np.linspace(-np.pi, np.pi, 181), g)
        inside = np.all((q >= robot.lower) & (q <= robot.upper), axis=1)
        if inside.any():
            assert cm.clearance_q(q[inside]).distance.max() <= shown + 1e-12


def test_reach_failure_draws_the_start_or_the_nearest_miss(tmp_path) -> None:
    import yaml

    data = yaml.safe_load(packaged_scene_path("tabletop_reach").read_text())
    data["task"]["goal"]["xyz"] = [1.6, -0.25, 0.12]  # out of reach: the robot at its start
    far = tmp_path / "far.yaml"
    far.write_text(yaml.safe_dump(data))
    assert run("plan", str(far), "--out", str(tmp_path / "far"), "--quiet")[0] == 3
    html = (tmp_path / "far" / "scene.html").read_text()
    assert "robot at its start configuration" in html and len(_robot_parts(html)) == 10
    data["task"]["goal"]["xyz"] = [0.55, 0.0, 0.1]  # inside the crate: the nearest miss, red
    inside = tmp_path / "inside.yaml"
    inside.write_text(yaml.safe_dump(data))
    assert run("plan", str(inside), "--out", str(tmp_path / "inside"), "--quiet")[0] == 3
    html = (tmp_path / "inside" / "scene.html").read_text()
    assert "nearest miss at segment 0, gc (" in html
    red = 0xF21919
    colors = page_colors(html)
    assert colors["/meshcat/robot/visuals/iiwa_link_7_0"] == red  # the link in the crate
    assert colors["/meshcat/obstacles/visuals/crate"] == red
    assert colors["/meshcat/obstacles/visuals/table"] != red
