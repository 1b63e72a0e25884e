"""Reading YAML files with positions, so that every error names the file, line and field.

:func:`load_yaml` parses a file into a tree of :class:`Node` objects. A node knows where it
came from (``file``, ``line``, dotted ``field`` path) and has typed accessors that raise the
caller's error class (``SceneError``, ``RobotDescriptionError``, ``ProgramError``) with all of
that filled in. Unknown keys are errors too, with the nearest known key suggested.
"""

from __future__ import annotations

import builtins
import difflib
import math
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

import yaml

from taskmatrix.errors import InputError

_NO_DEFAULT: Any = object()


def _type_name(value: Any) -> str:
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, int | float):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, dict):
        return "a mapping"
    if value is None:
        return "empty"
    return type(value).__name__


class Node:
    """A YAML value with its position: ``file``, 1-based ``line``, dotted ``field`` path."""

    def __init__(
        self,
        value: Any,
        *,
        file: str,
        line: int | None,
        field: str,
        error: type[InputError],
    ) -> None:
        self.value = value  # plain value, or dict[str, Node] / list[Node]
        self.file = file
        self.line = line
        self.field = field
        self.error = error

    # -- errors -----------------------------------------------------------------------------
    def fail(self, message: str) -> InputError:
        """An error of this node's class naming this node's file, line and field."""
        return self.error(message, file=self.file, line=self.line, field=self.field or None)

    # -- structure --------------------------------------------------------------------------
    def is_mapping(self) -> builtins.bool:
        """Whether this node is a mapping."""
        return isinstance(self.value, dict)

    def is_list(self) -> builtins.bool:
        """Whether this node is a list."""
        return isinstance(self.value, list)

    def mapping(self, allowed: Iterable[builtins.str] | None = None) -> dict[builtins.str, Node]:
        """This node as a mapping; with ``allowed``, any other key is an error."""
        if not isinstance(self.value, dict):
            raise self.fail(f"expected a mapping, got {_type_name(self.plain())}")
        if allowed is not None:
            allowed = list(allowed)
            for key, child in self.value.items():
                if key not in allowed:
                    hint = difflib.get_close_matches(key, allowed, n=1)
                    suggestion = f" (did you mean '{hint[0]}'?)" if hint else ""
                    raise child.fail(
                        f"unknown field '{key}'{suggestion}; known fields: {', '.join(allowed)}"
                    )
        return dict(self.value)

    def items(self) -> Iterator[tuple[builtins.str, Node]]:
        """Key and child of a mapping node."""
        return iter(self.mapping().items())

    def list(self) -> builtins.list[Node]:
        """This node as a list of nodes."""
        if not isinstance(self.value, list):
            raise self.fail(f"expected a list, got {_type_name(self.plain())}")
        return list(self.value)

    def has(self, key: builtins.str) -> builtins.bool:
        """Whether a mapping node has ``key``."""
        return isinstance(self.value, dict) and key in self.value

    def child(self, key: builtins.str) -> Node:
        """The child ``key`` of a mapping node; a missing key is an error."""
        m = self.mapping()
        if key not in m:
            raise self.fail(f"missing required field '{key}'")
        return m[key]

    def get(self, key: builtins.str, default: Any = _NO_DEFAULT) -> Node | None:
        """The child ``key``, or None when absent (and no default is given)."""
        m = self.mapping()
        if key in m:
            return m[key]
        if default is _NO_DEFAULT:
            return None
        return Node(
            default, file=self.file, line=self.line, field=self._sub(key), error=self.error
        )

    def _sub(self, key: builtins.str | builtins.int) -> builtins.str:
        if isinstance(key, int):
            return f"{self.field}[{key}]"
        return f"{self.field}.{key}" if self.field else key

    # -- scalars ----------------------------------------------------------------------------
    def plain(self) -> Any:
        """The plain Python value (dicts, lists, scalars), positions dropped."""
        if isinstance(self.value, dict):
            return {k: v.plain() for k, v in self.value.items()}
        if isinstance(self.value, list):
            return [v.plain() for v in self.value]
        return self.value

    def str(self) -> str:
        """This node as a non-empty string."""
        if not isinstance(self.value, str) or not self.value:
            raise self.fail(f"expected a non-empty string, got {_type_name(self.plain())}")
        return self.value

    def bool(self) -> bool:
        """This node as a boolean."""
        if not isinstance(self.value, bool):
            raise self.fail(f"expected true or false, got {_type_name(self.plain())}")
        return self.value

    def float(
        self,
        *,
        positive: builtins.bool = False,
        nonnegative: builtins.bool = False,
        minimum: builtins.float | None = None,
        maximum: builtins.float | None = None,
    ) -> builtins.float:
        """This node as a finite number, optionally bounded."""
        v = self.value
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise self.fail(f"expected a number, got {_type_name(self.plain())}")
        x = float(v)
        if not math.isfinite(x):
            raise self.fail(f"expected a finite number, got {v}")
        if positive and x <= 0:
            raise self.fail(f"must be positive, got {v}")
        if nonnegative and x < 0:
            raise self.fail(f"must not be negative, got {v}")
        if minimum is not None and x < minimum:
            raise self.fail(f"must be at least {minimum}, got {v}")
        if maximum is not None and x > maximum:
            raise self.fail(f"must be at most {maximum}, got {v}")
        return x

    def int(self, *, minimum: builtins.int | None = None) -> builtins.int:
        """This node as an integer."""
        v = self.value
        if isinstance(v, bool) or not isinstance(v, int):
            raise self.fail(f"expected a whole number, got {_type_name(self.plain())}")
        if minimum is not None and v < minimum:
            raise self.fail(f"must be at least {minimum}, got {v}")
        return v

    def floats(
        self, length: builtins.int | None = None, *, positive: builtins.bool = False
    ) -> builtins.list[builtins.float]:
        """This node as a list of numbers, of ``length`` items when given."""
        items = self.list()
        if length is not None and len(items) != length:
            raise self.fail(f"expected a list of {length} numbers, got {len(items)} items")
        return [item.float(positive=positive) for item in items]

    def strs(self) -> builtins.list[builtins.str]:
        """This node as a list of non-empty strings."""
        return [item.str() for item in self.list()]


def _convert(
    node: yaml.Node, file: str, field: str, error: type[InputError]
) -> Node:
    line = node.start_mark.line + 1
    if isinstance(node, yaml.MappingNode):
        out: dict[str, Node] = {}
        for key_node, value_node in node.value:
            key = key_node.value if isinstance(key_node, yaml.ScalarNode) else None
            if not isinstance(key, str):
                raise error("mapping keys must be strings", file=file,
                            line=key_node.start_mark.line + 1, field=field or None)
            sub = f"{field}.{key}" if field else key
            if key in out:
                raise error(f"duplicate key '{key}'", file=file,
                            line=key_node.start_mark.line + 1, field=sub)
            out[key] = _convert(value_node, file, sub, error)
        return Node(out, file=file, line=line, field=field, error=error)
    if isinstance(node, yaml.SequenceNode):
        items = [
            _convert(child, file, f"{field}[{i}]", error) for i, child in enumerate(node.value)
        ]
        return Node(items, file=file, line=line, field=field, error=error)
    value = yaml.safe_load(yaml.serialize(node)) if isinstance(node, yaml.ScalarNode) else None
    return Node(value, file=file, line=line, field=field, error=error)


def parse_yaml(text: str, *, file: str, error: type[InputError]) -> Node:
    """Parse YAML ``text`` (from ``file``, for messages) into a :class:`Node` tree."""
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark is not None else None
        raise error(f"not valid YAML: {exc.problem or exc}", file=file, line=line) from exc
    except yaml.YAMLError as exc:
        raise error(f"not valid YAML: {exc}", file=file) from exc
    if root is None:
        raise error("the file is empty", file=file)
    try:
        return _convert(root, file, "", error)
    except yaml.YAMLError as exc:  # a scalar that safe_load rejects (e.g. a bad timestamp)
        raise error(f"not valid YAML: {exc}", file=file) from exc


def load_yaml(path: str | Path, *, error: type[InputError]) -> Node:
    """Read and parse the YAML file at ``path``; a missing or unreadable file is an error."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError as exc:
        raise error("no such file", file=p) from exc
    except IsADirectoryError as exc:
        raise error("is a directory, not a file", file=p) from exc
    except UnicodeDecodeError as exc:
        raise error("not a text file (not UTF-8)", file=p) from exc
    except OSError as exc:
        raise error(f"cannot be read: {exc.strerror}", file=p) from exc
    return parse_yaml(text, file=str(p), error=error)
