"""A Ray head on 127.0.0.1 for the tests, and the /proc helpers that check its processes end."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

#: Ray turns 127.0.0.1 into the machine's routable address unless told it is not a cluster
#: node: this variable, read when Ray is first imported (by the head and by the driver).
LOOPBACK = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"
_HEAD = textwrap.dedent(
    """
    import json, logging, sys
    import ray
    ray.init(address="local", num_cpus=2, include_dashboard=False, _node_ip_address="127.0.0.1",
             logging_level=logging.ERROR, log_to_driver=False)
    node = ray._private.worker._global_node
    print(json.dumps({"address": node.gcs_address}), flush=True)
    sys.stdin.read()
    ray.shutdown()
    """
)


def descendants(pid: int) -> set[int]:
    """Pids of every live descendant of `pid` (from /proc)."""
    children: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                ppid = int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            children.setdefault(ppid, []).append(int(entry.name))
    out, todo = set(), [pid]
    while todo:
        for c in children.get(todo.pop(), []):
            out.add(c)
            todo.append(c)
    return out


def alive(pid: int) -> bool:
    """Whether `pid` runs (not gone, not a zombie)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state != "Z"


@contextmanager
def ray_head(log: Path, pythonpath: str) -> Iterator[str]:
    """Start a Ray head (2 CPUs) in a subprocess; yield its address; stop every process of it."""
    saved = os.environ.get(LOOPBACK)
    os.environ[LOOPBACK] = "0"
    # Ray reads the variable when first imported: a driver that imported Ray before this
    # call must have had it set the same way (the callers import Ray only inside the block).
    env = dict(os.environ, RAY_USAGE_STATS_ENABLED="0")
    env["PYTHONPATH"] = os.pathsep.join([pythonpath, env.get("PYTHONPATH", "")])
    with log.open("w") as err:
        head = subprocess.Popen([sys.executable, "-c", _HEAD], stdin=subprocess.PIPE,
                                stdout=subprocess.PIPE, stderr=err, env=env, text=True)  # fmt: skip
    if head.stdout is None or head.stdin is None:
        raise RuntimeError("no pipes to the Ray head")
    try:
        line = head.stdout.readline()
        if not line:
            code = head.wait(60)
            raise RuntimeError(f"the Ray head did not start ({code}): {log.read_text()[-800:]}")
        yield json.loads(line)["address"]
    finally:
        if saved is None:
            os.environ.pop(LOOPBACK, None)
        else:
            os.environ[LOOPBACK] = saved
        started = descendants(head.pid)
        head.stdin.close()
        try:
            head.wait(60)
        except subprocess.TimeoutExpired:
            head.kill()
            head.wait(10)
        deadline = time.monotonic() + 30
        while any(alive(p) for p in started) and time.monotonic() < deadline:
            time.sleep(0.2)
        left = sorted(p for p in started if alive(p))
        for p in left:
            os.kill(p, signal.SIGKILL)
        if left:
            raise RuntimeError(f"Ray processes left running after shutdown: {left}")
