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
import re
import stat

from robotol.core import limits
from robotol.core.errors import RoboTolError


class BoundedJSONError(RoboTolError):
    """A file that is not a JSON document within RoboTol's bounds."""


def read_json(path: str | os.PathLike[str], *, max_bytes: int = limits.MAX_PROJECT_BYTES) -> object:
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
    check_structure(data, shown)  # on the bytes: refused before a decoded copy is made
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise BoundedJSONError(f"{shown}: not UTF-8 text (byte {exc.start})") from None
    del data
    return parse_json(text, shown)


def check_structure(text: str | bytes, source: str = "document") -> None:
    """Refuse, before parsing, a document with more values or containers than a project may hold.

    Counts ``,`` and ``:`` (an upper bound of the values) and ``{`` and ``[`` (of the objects
    and arrays) — characters inside strings too, so the counts only over-estimate. Parsed, a
    document within :data:`~robotol.core.limits.MAX_JSON_VALUES` and
    :data:`~robotol.core.limits.MAX_JSON_CONTAINERS` takes at most about 100 MB.
    """
    comma, colon, brace, bracket = (",", ":", "{", "[") if isinstance(text, str) else \
        (b",", b":", b"{", b"[")
    values = text.count(comma) + text.count(colon)  # type: ignore[arg-type]
    if values > limits.MAX_JSON_VALUES:
        raise BoundedJSONError(f"{source}: about {values:,} values, more than the "
                               f"{limits.MAX_JSON_VALUES:,} a project file may hold")
    containers = text.count(brace) + text.count(bracket)  # type: ignore[arg-type]
    if containers > limits.MAX_JSON_CONTAINERS:
        raise BoundedJSONError(f"{source}: {containers:,} objects and lists, more than the "
                               f"{limits.MAX_JSON_CONTAINERS:,} a project file may hold")


def parse_json(text: str, source: str = "document") -> object:
    """Parse ``text`` as JSON within the bounds; errors name ``source``."""
    check_structure(text, source)
    depth = _max_depth(text)
    if depth > limits.MAX_NESTING:
        raise BoundedJSONError(f"{source}: nested {depth} levels deep, at most "
                               f"{limits.MAX_NESTING} are allowed")
    try:
        doc = json.loads(text, parse_int=lambda s: _integer(s, source),
                         parse_float=lambda s: _finite(s, source),
                         parse_constant=lambda s: _constant(s, source))
    except json.JSONDecodeError as exc:
        raise BoundedJSONError(f"{source}: not valid JSON (line {exc.lineno}: {exc.msg})") from None
    except RecursionError:  # the C parser guards its own recursion
        raise BoundedJSONError(f"{source}: nested too deeply (at most {limits.MAX_NESTING} "
                               f"levels are allowed)") from None
    return doc


#: A JSON string (its escapes included): removed before the brackets are counted.
_STRING = re.compile(r'"(?:[^"\\]|\\.)*"')
_BRACKETS = re.compile(r"[\[\]{}]")


def _max_depth(text: str) -> int:
    """Deepest nesting of objects and arrays in a JSON text, from its brackets outside strings.

    Run before parsing (no recursion, no parsed tree): the brackets are at most
    :data:`~robotol.core.limits.MAX_JSON_CONTAINERS` pairs once :func:`check_structure` passed.
    A text that is not JSON may count wrongly; the parser refuses it anyway.
    """
    brackets = _BRACKETS.findall(_STRING.sub("", text))
    depth = deepest = 0
    for bracket in brackets:
        if bracket in "[{":
            depth += 1
            deepest = max(deepest, depth)
        else:
            depth -= 1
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


__all__ = ["BoundedJSONError", "check_structure", "parse_json", "read_json"]
