"""Safe, bounded YAML loading for scenes: YAML 1.2 scalars, no duplicate keys, limits on size.

PyYAML implements YAML 1.1, whose implicit typing surprises: ``1:30`` is the integer 90
(base 60), ``010`` is 8, ``yes``/``no``/``on``/``off`` are booleans, ``1e-3`` is a string.
:class:`SceneLoader` resolves plain scalars by the YAML 1.2 core schema instead: booleans are
only ``true``/``false``, integers are decimal, ``0o`` octal or ``0x`` hexadecimal, floats
include ``1e-3``, ``.inf`` and ``.nan``; everything else (``yes``, ``1:30``, ``1_000``,
``2024-01-01``, and numbers with a leading zero such as ``010``, which YAML 1.1 reads as 8 and
YAML 1.2 as 10) is a string, which the schema then refuses where a number is expected.
Explicit tags (``!!int 1:30``, ``!!bool yes``) follow the same rules. An integer literal has at
most :data:`MAX_INT_DIGITS` digits (Python refuses to convert more than 4,300, and a float
field could not hold one of 309).

Limits, checked before anything is built, so a hostile file fails fast in bounded memory:
at most :data:`MAX_BYTES` of text, :data:`MAX_DEPTH` levels of nesting, and
:data:`MAX_NODES` values once aliases are expanded (an "alias bomb" of nested anchors is a
few hundred bytes that expand to billions of values; recursive aliases are refused).
"""

from __future__ import annotations

import re
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import yaml
from yaml.constructor import ConstructorError

__all__ = [
    "FULL_LOADER",
    "MAX_BYTES",
    "MAX_DEPTH",
    "MAX_INT_DIGITS",
    "MAX_NODES",
    "SceneLoader",
    "YamlLimitError",
    "load_yaml_file",
    "load_yaml_text",
    "yaml_error_line",
]

#: Largest accepted YAML text [bytes].
MAX_BYTES = 16 * 1024 * 1024
#: Deepest accepted nesting of sequences and mappings.
MAX_DEPTH = 64
#: Most values (scalars, sequences, mappings) a document may expand to, aliases counted in full.
MAX_NODES = 1_000_000
#: Most digits of an integer literal (a seed needs 10; a float field holds up to 308).
MAX_INT_DIGITS = 100


class YamlLimitError(yaml.MarkedYAMLError):
    """The YAML text exceeds a limit (size, nesting depth, expanded size) or aliases itself."""


class SceneLoader(yaml.SafeLoader):
    """Safe loader with YAML 1.2 core-schema scalars and duplicate-key detection."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        """Build a mapping node, rejecting a key seen twice in it (merge keys ``<<`` are
        resolved as YAML 1.1 says: the mapping's own keys override the merged ones)."""
        seen: set[Any] = set()
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                continue
            key = self.construct_object(key_node, deep=deep)  # type: ignore[no-untyped-call]
            try:
                dup = key in seen
            except TypeError:
                continue
            if dup:
                raise ConstructorError(
                    "while constructing a mapping",
                    node.start_mark,
                    f"found duplicate key {key!r}",
                    key_node.start_mark,
                )
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


_INT = re.compile(r"^(?:[-+]?(?:0|[1-9][0-9]*)|0o[0-7]+|0x[0-9a-fA-F]+)$")
_FLOAT = re.compile(
    r"^(?:[-+]?(?:\.[0-9]+|(?:0|[1-9][0-9]*)(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
    r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$"
)
_BOOL = re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$")
_NULL = re.compile(r"^(?:~|null|Null|NULL|)$")

# Replace YAML 1.1's implicit resolvers by the 1.2 core schema (and keep the merge key `<<`).
SceneLoader.yaml_implicit_resolvers = {}
SceneLoader.add_implicit_resolver("tag:yaml.org,2002:bool", _BOOL, list("tTfF"))
SceneLoader.add_implicit_resolver("tag:yaml.org,2002:int", _INT, list("-+0123456789"))
SceneLoader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT, list("-+0123456789."))
SceneLoader.add_implicit_resolver("tag:yaml.org,2002:null", _NULL, ["~", "n", "N", ""])
SceneLoader.add_implicit_resolver("tag:yaml.org,2002:merge", re.compile(r"^(?:<<)$"), ["<"])


def _scalar(loader: SceneLoader, node: yaml.Node, pattern: re.Pattern[str], what: str) -> str:
    value = str(loader.construct_scalar(node))  # type: ignore[arg-type]
    if not pattern.match(value) or value == "":
        raise ConstructorError(None, None, f"{value!r} is not {what} (YAML 1.2)", node.start_mark)
    return value


def _construct_int(loader: SceneLoader, node: yaml.Node) -> int:
    text = _scalar(loader, node, _INT, "an integer")
    digits = len(text.lstrip("+-"))
    if digits > MAX_INT_DIGITS:
        msg = f"an integer of {digits:,} digits (at most {MAX_INT_DIGITS})"
        raise ConstructorError(None, None, msg, node.start_mark)
    if text.startswith(("0o", "0x")):
        return int(text[2:], 8 if text[1] == "o" else 16)
    return int(text, 10)


def _construct_float(loader: SceneLoader, node: yaml.Node) -> float:
    text = _scalar(loader, node, _FLOAT, "a number")
    if len(text) > 400:  # float() is linear, but no float needs this many characters
        msg = f"a number of {len(text):,} characters (at most 400)"
        raise ConstructorError(None, None, msg, node.start_mark)
    low = text.lower()
    if low.endswith(".inf"):
        return float("-inf") if low.startswith("-") else float("inf")
    if low == ".nan":
        return float("nan")
    return float(text)


def _construct_bool(loader: SceneLoader, node: yaml.Node) -> bool:
    return _scalar(loader, node, _BOOL, "true or false").lower() == "true"


def _construct_null(loader: SceneLoader, node: yaml.Node) -> None:
    value = str(loader.construct_scalar(node))  # type: ignore[arg-type]
    if not _NULL.match(value):
        raise ConstructorError(None, None, f"{value!r} is not null (YAML 1.2)", node.start_mark)
    return None


SceneLoader.add_constructor("tag:yaml.org,2002:int", _construct_int)
SceneLoader.add_constructor("tag:yaml.org,2002:float", _construct_float)
SceneLoader.add_constructor("tag:yaml.org,2002:bool", _construct_bool)
SceneLoader.add_constructor("tag:yaml.org,2002:null", _construct_null)

if yaml.__with_libyaml__:
    from yaml.cyaml import CParser  # type: ignore[attr-defined]

    class CSceneLoader(CParser, SceneLoader):  # type: ignore[misc]
        """:class:`SceneLoader` with LibYAML's parser and composer (the pure-Python ones took
        80 s for the 1.5 MB of 20,000 obstacles, 2.5 s here): same resolvers and constructors."""

        def __init__(self, stream: str) -> None:
            CParser.__init__(self, stream)
            yaml.constructor.SafeConstructor.__init__(self)
            yaml.resolver.Resolver.__init__(self)

    FULL_LOADER: type[SceneLoader] = CSceneLoader
else:  # pragma: no cover - PyYAML wheels bundle LibYAML
    FULL_LOADER = SceneLoader


def yaml_error_line(exc: yaml.YAMLError) -> str:
    """ "line L, column C: problem" of a YAML error (one line), for messages."""
    mark = getattr(exc, "problem_mark", None)
    problem = getattr(exc, "problem", None) or str(exc)
    where = (
        f"line {mark.line + 1}, column {mark.column + 1}" if mark is not None else "unknown line"
    )
    return f"{where}: {' '.join(str(problem).split())}"


def _events(text: str) -> Iterator[yaml.Event]:
    """The event stream, by LibYAML when PyYAML has it (fast on any nesting), else pure Python.

    LibYAML (0.2.5 as bundled by PyYAML >= 6.0.2) refuses nesting beyond its own limit of 1000
    levels while scanning, before any event of the inner levels: that is deeper than
    :data:`MAX_DEPTH`, so it is reported as this module's limit. Any other LibYAML error
    replays the stream in pure Python (iterative: no recursion, whatever the nesting), which
    either meets the limit or the same syntax error; a syntax error ends the stream quietly,
    and the full parse reports it with PyYAML's message.
    """
    if yaml.__with_libyaml__:
        seen = 0
        try:
            for event in yaml.parse(text, Loader=yaml.CSafeLoader):
                seen += 1
                yield event
            return
        except yaml.MarkedYAMLError as exc:
            if "nesting depth" in str(exc.problem):
                msg = f"nested deeper than {MAX_DEPTH} levels"
                raise YamlLimitError(None, None, msg, exc.problem_mark) from None
        except yaml.YAMLError:
            pass
    else:
        seen = 0
    try:
        for i, event in enumerate(yaml.parse(text, Loader=SceneLoader)):
            if i >= seen:
                yield event
    except yaml.YAMLError:
        return


def _check_depth(text: str, list_limits: Mapping[str, int] | None = None) -> None:
    """Walk the event stream (iterative, no tree built) and refuse nesting beyond MAX_DEPTH,
    more than MAX_NODES values written out, or a list under a top-level key of `list_limits`
    longer than its limit (all before the slow tree is built)."""
    limits = dict(list_limits or {})
    depth, is_key, key, counted, items = 0, True, None, None, 0
    for n, event in enumerate(_events(text)):
        if n > MAX_NODES + 8:  # the stream's and document's start and end events
            msg = f"the document holds more than {MAX_NODES:,} values"
            raise YamlLimitError(None, None, msg, event.start_mark)  # type: ignore[arg-type]
        start = isinstance(event, (yaml.SequenceStartEvent, yaml.MappingStartEvent))
        leaf = isinstance(event, (yaml.ScalarEvent, yaml.AliasEvent))
        if counted is not None and depth == 2 and (start or leaf):
            items += 1  # an item of the counted list begins
        if start:
            if depth == 1:  # a key or value of the top-level mapping
                if is_key:
                    key = None
                elif key in limits and isinstance(event, yaml.SequenceStartEvent):
                    counted, items = key, 0
            depth += 1
            if depth > MAX_DEPTH:
                mark = event.start_mark
                msg = f"nested deeper than {MAX_DEPTH} levels"
                raise YamlLimitError(None, None, msg, mark)  # type: ignore[arg-type]
        elif isinstance(event, (yaml.SequenceEndEvent, yaml.MappingEndEvent)):
            depth -= 1
            if depth == 1:
                if counted is not None and items > limits[counted]:
                    msg = f"{counted}: at most {limits[counted]:,} {counted}, got {items:,}"
                    raise YamlLimitError(None, None, msg, event.start_mark)  # type: ignore[arg-type]
                counted, is_key = None, not is_key
        elif leaf and depth == 1:
            if is_key:
                key = event.value if isinstance(event, yaml.ScalarEvent) else None
            is_key = not is_key


def _check_expansion(root: yaml.Node) -> None:
    """Refuse a node graph that expands to more than MAX_NODES values, or contains a cycle."""
    size: dict[int, int] = {}
    on_path: set[int] = set()
    # Iterative post-order walk; an alias is the same node object reached twice (memoised).
    stack: list[tuple[yaml.Node, bool]] = [(root, False)]
    while stack:
        node, done = stack.pop()
        key = id(node)
        if done:
            on_path.discard(key)
            n = 1
            for child in _children(node):
                n += size[id(child)]
                if n > MAX_NODES:
                    raise YamlLimitError(
                        None,
                        None,
                        f"the document holds more than {MAX_NODES:,} values (aliases "
                        "counted in full)",
                        node.start_mark,
                    )
            size[key] = n
            continue
        if key in size:
            continue
        if key in on_path:
            raise YamlLimitError(None, None, "recursive alias", node.start_mark)
        on_path.add(key)
        stack.append((node, True))
        for child in _children(node):
            if id(child) in on_path:
                raise YamlLimitError(None, None, "recursive alias", child.start_mark)
            if id(child) not in size:
                stack.append((child, False))


def _children(node: yaml.Node) -> list[yaml.Node]:
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    if isinstance(node, yaml.MappingNode):
        return [n for pair in node.value for n in pair]
    return []


def load_yaml_text(text: str, list_limits: Mapping[str, int] | None = None) -> Any:
    """Parse YAML text with :class:`SceneLoader` within the limits of the module docstring and
    `list_limits` (top-level key -> most items of a list written there, counted before the tree
    is built: ``{"obstacles": 1000}``).

    Raises:
        yaml.YAMLError: syntax error, duplicate key, a scalar that its explicit tag refuses, or
            a limit exceeded (:class:`YamlLimitError`); see :func:`yaml_error_line`.
    """
    if len(text) > MAX_BYTES:
        raise YamlLimitError(None, None, f"longer than {MAX_BYTES:,} characters", None)
    _check_depth(text, list_limits)
    loader: SceneLoader = FULL_LOADER(text)
    try:
        try:
            root = loader.get_single_node()  # type: ignore[no-untyped-call]
        except yaml.YAMLError:
            if FULL_LOADER is SceneLoader:
                raise
            # LibYAML's own refusals (a lone surrogate escape): PyYAML's parse and message
            loader.dispose()  # type: ignore[no-untyped-call]
            loader = SceneLoader(text)
            root = loader.get_single_node()  # type: ignore[no-untyped-call]
        if root is None:
            return None
        _check_expansion(root)
        return loader.construct_document(root)  # type: ignore[no-untyped-call]
    finally:
        loader.dispose()  # type: ignore[no-untyped-call]


def load_yaml_file(path: Path, list_limits: Mapping[str, int] | None = None) -> Any:
    """Read and parse a YAML file like :func:`load_yaml_text` (at most MAX_BYTES are read).

    Raises:
        OSError, UnicodeDecodeError: the file cannot be read as UTF-8.
        yaml.YAMLError: as :func:`load_yaml_text`.
    """
    with open(path, "rb") as fh:
        raw = fh.read(MAX_BYTES + 1)
    if len(raw) > MAX_BYTES:
        raise YamlLimitError(None, None, f"file larger than {MAX_BYTES:,} bytes", None)
    return load_yaml_text(raw.decode("utf-8"), list_limits)
