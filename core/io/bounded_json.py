"""Read a JSON document from an untrusted file within fixed bounds.

A project file may come from anywhere: a FIFO, ``/dev/zero``, a 5,000-digit integer,
``Infinity``, ten thousand nested brackets. :func:`read_json` refuses each of these with a
:class:`BoundedJSONError` naming the file, before it can hang, allocate gigabytes or raise
anything else. The limits are those of :mod:`robotol.core.limits`.
"""

from __future__ import annotations

import json
import math
import os
import stat
from collections.abc import Iterable
from typing import Any

from robotol.core import limits
from robotol.core.errors import RoboTolError


class BoundedJSONError(RoboTolError):
    """A file that is not a JSON document within RoboTol's bounds."""


def read_json(path: str | os.PathLike[str], *, max_bytes: int = limits.MAX_PROJECT_BYTES) -> Any:
    """The JSON document in the regular file ``path`` (UTF-8), checked against the bounds.

    Raises
    ------
    BoundedJSONError
        Not a regular file, larger than ``max_bytes``, not UTF-8, not JSON, or beyond a bound
        (integer digits, non-finite numbers, nesting depth); the message names the file.
    FileNotFoundError
        ``path`` does not exist.
    """
    shown = os.fspath(path)
    info = os.stat(path)  # FileNotFoundError is the caller's to word
    if not stat.S_ISREG(info.st_mode):
        raise BoundedJSONError(f"{shown}: not a regular file")
    if info.st_size > max_bytes:
        raise BoundedJSONError(f"{shown}: {info.st_size:,} bytes, more than the {max_bytes:,} "
                               f"a project file may have")
    try:
        with open(path, "rb") as handle:
            data = handle.read(max_bytes + 1)  # the file may have grown since the stat
    except OSError as exc:
        raise BoundedJSONError(f"{shown}: cannot read: {exc.strerror or exc}") from None
    if len(data) > max_bytes:
        raise BoundedJSONError(f"{shown}: more than the {max_bytes:,} bytes a project file may have")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise BoundedJSONError(f"{shown}: not UTF-8 text (byte {exc.start})") from None
    return parse_json(text, shown)


def parse_json(text: str, source: str = "document") -> Any:
    """Parse ``text`` as JSON within the bounds; errors name ``source``."""
    try:
        doc = json.loads(text, parse_int=lambda s: _integer(s, source),
                         parse_float=lambda s: _finite(s, source),
                         parse_constant=lambda s: _constant(s, source))
    except json.JSONDecodeError as exc:
        raise BoundedJSONError(f"{source}: not valid JSON (line {exc.lineno}: {exc.msg})") from None
    except RecursionError:  # the C parser guards its own recursion
        raise BoundedJSONError(f"{source}: nested too deeply (at most {limits.MAX_NESTING} "
                               f"levels are allowed)") from None
    depth = _max_depth(doc)
    if depth > limits.MAX_NESTING:
        raise BoundedJSONError(f"{source}: nested {depth} levels deep, at most "
                               f"{limits.MAX_NESTING} are allowed")
    return doc


def _max_depth(doc: object) -> int:
    """Deepest nesting of objects and arrays in a parsed document (iterative, no recursion)."""
    deepest = 0
    stack = [(doc, 1)]
    while stack:
        node, depth = stack.pop()
        children: Iterable[object]
        if isinstance(node, dict):
            children = node.values()
        elif isinstance(node, list):
            children = node
        else:
            continue
        deepest = max(deepest, depth)
        if depth > limits.MAX_NESTING:
            return depth
        stack.extend((child, depth + 1) for child in children)
    return deepest


def _integer(token: str, source: str) -> int:
    digits = len(token.lstrip("-"))
    if digits > limits.MAX_INTEGER_DIGITS:
        raise BoundedJSONError(f"{source}: an integer of {digits:,} digits; at most "
                               f"{limits.MAX_INTEGER_DIGITS} are allowed")
    return int(token)


def _finite(token: str, source: str) -> float:
    value = float(token)
    if not math.isfinite(value):
        shown = token if len(token) <= 30 else token[:27] + "..."
        raise BoundedJSONError(f"{source}: the number {shown} is too large (beyond ±1.8e308)")
    return value


def _constant(token: str, source: str) -> float:
    raise BoundedJSONError(f"{source}: {token} is not a number RoboTol accepts (values must be finite)")


__all__ = ["BoundedJSONError", "parse_json", "read_json"]
