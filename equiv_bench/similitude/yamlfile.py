"""Reading YAML input files (systems, designs, experiments) so that hostile input cannot hurt.

PyYAML's safe loader, with four bounds a config file never needs to exceed:

- a **duplicate key** in a mapping (``m1: 60 kg`` then ``m1: 6 kg``) is an error naming both
  lines, never "the last one wins" (a merge key ``<<`` may still be overridden, as YAML says);
- at most :data:`MAX_BYTES` of text and :data:`MAX_ALIASES` aliases;
- at most :data:`MAX_NODES` nodes once aliases are expanded, so an alias bomb ("billion laughs")
  is refused when loaded instead of hanging whatever walks the data afterwards;
- lists and mappings nested at most :data:`MAX_DEPTH` deep (100,000 nested ``[`` was a
  3,000-line RecursionError from the parser).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import yaml

from equiv_bench.errors import InputError
from equiv_bench.files import note_input

#: Largest input file, in bytes.
MAX_BYTES = 1_000_000
#: Most aliases (``*name``) in one file.
MAX_ALIASES = 100
#: Most nodes (scalars, lists, mappings) with every alias expanded.
MAX_NODES = 100_000
#: Deepest nesting of lists and mappings (the deepest a shipped file goes is 5).
MAX_DEPTH = 50


class _RefusedError(Exception):
    """A bound of this module was passed (carries the key and what was expected)."""

    def __init__(self, where: str, value: object, expected: str) -> None:
        super().__init__(expected)
        self.where, self.value, self.expected = where, value, expected


class StrictLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` that refuses duplicate keys and counts aliases."""

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self.aliases = 0
        self.depth = 0

    def compose_node(self, parent: yaml.Node | None, index: object) -> yaml.Node:  # type: ignore[override]
        if self.check_event(yaml.AliasEvent):
            self.aliases += 1
            if self.aliases > MAX_ALIASES:
                mark = self.peek_event().start_mark
                raise _RefusedError(f"line {mark.line + 1}", f"{self.aliases} aliases", f"at most {MAX_ALIASES} aliases (*name) in one file")
        self.depth += 1
        try:
            if self.depth > MAX_DEPTH:
                mark = self.peek_event().start_mark
                raise _RefusedError(f"line {mark.line + 1}", f"lists or mappings nested over {MAX_DEPTH} deep", f"at most {MAX_DEPTH} levels of nesting")
            return super().compose_node(parent, index)
        finally:
            self.depth -= 1

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        seen: dict[Any, int] = {}
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                continue
            key = self.construct_object(key_node, deep=True)
            try:
                first = seen.get(key)
            except TypeError:  # an unhashable key: the base class reports it
                continue
            line = key_node.start_mark.line + 1
            if first is not None:
                raise _RefusedError(f"line {line}", key, f"each key once in a mapping ({key!r} is also on line {first}; which one was meant?)")
            seen[key] = line
        return super().construct_mapping(node, deep)


def expanded_size(root: yaml.Node, limit: int = MAX_NODES) -> int:
    """Nodes of the document with every alias expanded (stops counting past ``limit``)."""
    memo: dict[int, int] = {}
    active: set[int] = set()

    def size(node: yaml.Node) -> int:
        key = id(node)
        if key in memo:
            return memo[key]
        if key in active:
            raise _RefusedError(f"line {node.start_mark.line + 1}", "an alias inside itself", "no recursive aliases")
        active.add(key)
        total = 1
        if isinstance(node, yaml.SequenceNode):
            children = node.value
        elif isinstance(node, yaml.MappingNode):
            children = [n for pair in node.value for n in pair]
        else:
            children = []
        for child in children:
            total += size(child)
            if total > limit:
                break
        active.discard(key)
        memo[key] = min(total, limit + 1)
        return memo[key]

    return size(root)


def read_yaml(path: str | Path) -> dict[str, Any]:
    """Read a YAML mapping; a missing, unreadable, oversized or malformed file is an :class:`InputError`."""
    if not isinstance(path, (str, os.PathLike)):
        raise InputError("<argument>", "path", type(path).__name__, "the path of a YAML file (a str or a pathlib.Path)")
    p = Path(path)
    try:
        raw = p.read_bytes() if p.stat().st_size <= MAX_BYTES else None
    except FileNotFoundError:
        raise InputError(p, "<file>", str(p), "an existing YAML file") from None
    except OSError as exc:  # a directory, no permission
        raise InputError(p, "<file>", str(p), f"a readable UTF-8 YAML file ({exc.strerror or type(exc).__name__})") from None
    if raw is None:
        raise InputError(p, "<file>", f"{p.stat().st_size} bytes", f"a YAML file of at most {MAX_BYTES} bytes")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise InputError(p, "<file>", str(p), "a readable UTF-8 YAML file (it is not UTF-8 text)") from None
    loader = StrictLoader(text)
    try:
        root = loader.get_single_node()
        if root is not None and expanded_size(root) > MAX_NODES:
            raise _RefusedError("<file>", "its aliases", f"at most {MAX_NODES} values once aliases are expanded (an alias bomb?)")
        data = loader.construct_document(root) if root is not None else None
    except _RefusedError as exc:
        raise InputError(p, exc.where, exc.value, exc.expected) from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}" if mark is not None else "<file>"
        raise InputError(p, where, getattr(exc, "problem", None) or str(exc).splitlines()[0], "valid YAML") from None
    finally:
        loader.dispose()
    if not isinstance(data, dict):
        raise InputError(p, "<top level>", type(data).__name__, "a mapping of keys to values")
    note_input(p)
    return data


def file_kind(data: dict[str, Any]) -> str | None:
    """What a YAML mapping looks like: ``system``, ``design`` or ``experiment`` (``None``: none of them)."""
    if "kind" in data and "parameters" in data:
        return "system"
    if "fix" in data and "system" in data:
        return "design"
    if "system1" in data and "system2" in data:
        return "experiment"
    return None
