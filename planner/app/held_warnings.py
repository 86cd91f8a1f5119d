"""Warnings held back while a command runs, each as one line, printed only if it succeeds.

Logging records of level WARNING and above, and Python warnings routed to logging
(``logging.captureWarnings``, so numpy's floating-point warnings too), become
``planner: warning: ...`` lines, whitespace folded, duplicates dropped. A refusal prints only
its own line, so a warning that came before it is not shown (``--debug`` streams everything).
"""

from __future__ import annotations

import logging

__all__ = ["HeldWarnings"]


class HeldWarnings(logging.Handler):
    """Collects WARNING records as one line each (``lines``), for the command to print them
    only when it succeeds."""

    def __init__(self) -> None:
        super().__init__(logging.WARNING)
        self.lines: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        if record.name == "py.warnings":  # "path:line: Category: message\n  source line"
            text = record.getMessage()
            first = text.splitlines()[0] if text.strip() else text
            head, _, msg = first.rpartition(": ")
            category = head.rpartition(": ")[2] if head else "warning"
            line = f"planner: warning: {category}: {msg}" if head else f"planner: warning: {first}"
        else:
            line = f"planner: warning: {' '.join(record.getMessage().split())}"
        if line not in self.lines:
            self.lines.append(line)
