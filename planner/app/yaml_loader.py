"""Safe YAML loading for scenes: YAML 1.2 floats, duplicate keys rejected, errors with a line."""

from __future__ import annotations

import re
from typing import Any

import yaml

__all__ = ["SceneLoader", "load_yaml_text", "yaml_error_line"]


class SceneLoader(yaml.SafeLoader):
    """Safe loader with YAML 1.2 floats (``1e-3``) and duplicate-key detection."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        """Build a mapping node, rejecting a key seen twice in it."""
        seen: set[Any] = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)  # type: ignore[no-untyped-call]
            try:
                dup = key in seen
            except TypeError:
                continue
            if dup:
                raise yaml.constructor.ConstructorError(
                    "while constructing a mapping",
                    node.start_mark,
                    f"found duplicate key {key!r}",
                    key_node.start_mark,
                )
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


SceneLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


def yaml_error_line(exc: yaml.YAMLError) -> str:
    """ "line L, column C: problem" of a YAML error (one line), for messages."""
    mark = getattr(exc, "problem_mark", None)
    problem = getattr(exc, "problem", None) or str(exc)
    where = (
        f"line {mark.line + 1}, column {mark.column + 1}" if mark is not None else "unknown line"
    )
    return f"{where}: {' '.join(str(problem).split())}"


def load_yaml_text(text: str) -> Any:
    """Parse YAML text with :class:`SceneLoader` (a SafeLoader subclass).

    Raises:
        yaml.YAMLError: syntax error or duplicate key (see :func:`yaml_error_line`).
    """
    return yaml.load(text, Loader=SceneLoader)
