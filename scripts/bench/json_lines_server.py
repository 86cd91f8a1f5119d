"""The peers' JSON-lines server loop, shared by the workers that run in the peers' own venvs.

Imports only the standard library: a worker (``mplib_worker.py``, ``pyroboplan_worker.py``) is
started as a script by its venv's interpreter, with this folder first on its path.
"""

from __future__ import annotations

import json
import os
import sys
from collections.abc import Callable, Iterable
from typing import Any, TextIO

Op = Callable[[dict[str, Any]], dict[str, Any]]


def serve(requests: Iterable[str], answers: TextIO, ops: dict[str, Op]) -> None:
    """Answer one JSON request per line with ``ops[op]`` until ``quit`` or the end of input."""
    for line in requests:
        if not line.strip():
            continue
        try:
            req = json.loads(line)
            op = req.get("op")
            if op == "quit":
                answer: dict[str, Any] = {"ok": True, "bye": True}
            elif op in ops:
                answer = ops[op](req)
            else:
                answer = {"ok": False, "error": f"unknown op {op!r}"}
        except Exception as exc:  # every failure is an answer: the benchmark reports it
            answer = {"ok": False, "error": f"{type(exc).__name__}: {exc}"}
        answers.write(json.dumps(answer) + "\n")
        answers.flush()
        if answer.get("bye"):
            return


def run(ops: dict[str, Op]) -> None:
    """Serve stdin on the original stdout; whatever the peer prints goes to stderr."""
    answers = os.fdopen(os.dup(sys.stdout.fileno()), "w")
    os.dup2(sys.stderr.fileno(), sys.stdout.fileno())
    serve(sys.stdin, answers, ops)
