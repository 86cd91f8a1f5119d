"""mkdocs hook: the command-line reference, generated from the `planner` argparse parser.

A page that holds the line ``<!-- cli-reference -->`` gets it replaced, at build time, by one
section per subcommand (its usage line and a table of its arguments), read from
:func:`planner.app.cli.build_parser`; so the reference follows the parser's help strings and
never goes stale. The repository root must be importable (``PYTHONPATH=.`` or an installed
planner); the parser imports no numpy or native library.
"""

from __future__ import annotations

import argparse
import html
from typing import Any

MARKER = "<!-- cli-reference -->"


def _cell(text: str) -> str:
    """Table-cell text: one line, pipes escaped."""
    return " ".join(text.split()).replace("|", "\\|")


def _flags(action: argparse.Action) -> str:
    if action.option_strings:
        metavar = action.metavar
        if action.nargs == 0:
            shown = ""
        elif isinstance(metavar, tuple):
            shown = " " + " ".join(metavar)
        else:
            name = metavar or action.dest.upper()
            n = action.nargs
            shown = " " + (" ".join([name] * n) if isinstance(n, int) else name)
        return ", ".join(f"`{o}{shown}`" for o in action.option_strings)
    name = action.metavar or action.dest
    return f"`{name}`"


def _details(action: argparse.Action) -> str:
    parts = []
    if action.help and action.help != argparse.SUPPRESS:
        parts.append(action.help.replace("%(default)s", str(action.default)))
    if action.choices is not None and not isinstance(action.choices, dict):
        parts.append("choices: " + ", ".join(f"`{c}`" for c in action.choices))
    if action.required and action.option_strings:
        parts.append("required")
    if not action.option_strings and action.nargs in ("?", "*"):
        parts.append("optional")
    if action.nargs == argparse.ONE_OR_MORE:
        parts.append("one or more")
    if isinstance(action, argparse._AppendAction) and "repeatable" not in (action.help or ""):
        parts.append("repeatable")
    return _cell("; ".join(parts)).replace("<", "&lt;").replace(">", "&gt;")


def _groups(parser: argparse.ArgumentParser) -> dict[int, str]:
    """Action id -> a note for mutually exclusive groups (one of ... is required)."""
    notes: dict[int, str] = {}
    for group in parser._mutually_exclusive_groups:
        names = " / ".join(a.option_strings[0] for a in group._group_actions)
        note = f"exactly one of {names}" if group.required else f"at most one of {names}"
        for a in group._group_actions:
            notes[id(a)] = note
    return notes


def _subcommands(parser: argparse.ArgumentParser) -> list[tuple[str, str, argparse.ArgumentParser]]:
    out = []
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            helps = {a.dest: a.help or "" for a in action._choices_actions}
            for name, sub in action.choices.items():
                out.append((name, helps.get(name, ""), sub))
    return out


def _table(parser: argparse.ArgumentParser) -> list[str]:
    notes = _groups(parser)
    rows = ["| argument | what it does |", "|---|---|"]
    for action in parser._actions:
        if isinstance(action, (argparse._HelpAction, argparse._SubParsersAction)):
            continue
        details = _details(action)
        if id(action) in notes:
            details = f"{details}; {notes[id(action)]}" if details else notes[id(action)]
        rows.append(f"| {_flags(action)} | {details} |")
    return rows


def cli_reference() -> str:
    """Markdown of every subcommand of `planner`: usage and arguments, from the parser."""
    from planner.app.cli import build_parser

    parser = build_parser()
    lines = [
        "## Global options",
        "",
        "```text",
        parser.format_usage().strip(),
        "```",
        "",
        *_table(parser),
        "",
    ]
    for name, summary, sub in _subcommands(parser):
        sub.prog = f"planner {name}"
        lines += [
            f"## `planner {name}`",
            "",
            html.escape(summary, quote=False),
            "",
            "```text",
            sub.format_usage().strip(),
            "```",
            "",
            *_table(sub),
            "",
        ]
    return "\n".join(lines)


def on_page_markdown(markdown: str, page: Any, config: Any, files: Any) -> str:
    """mkdocs event: replace the marker by the generated reference."""
    if MARKER not in markdown:
        return markdown
    return markdown.replace(MARKER, cli_reference())
